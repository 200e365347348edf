//! Bearing checks of the cardan joints, thesis 2.2 (Tables 5–6, eq 2.48).
//!
//! Equivalent static load `P0 = 0.5 Fr + Y0 Fa` (eq 2.48) and equivalent dynamic load
//! `P = Fr` when `Fa/Fr ≤ e`, else `P = X Fr + Y1 Fa`. Loads per bearing follow the thesis's
//! sharing hypotheses: the link's axial force is shared radially by the two BEP 7200 ball
//! bearings; the cardan's radial force is shared by the two 32912 tapered bearings while the axial
//! force acts on one only.

use super::{DesignError, positive};
pub use crate::model::components::Bearing;
use serde::Serialize;

/// Forces on one bearing, N.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BearingLoad {
    pub radial_n: f64,
    pub axial_n: f64,
}

/// Result of a bearing check.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BearingCheck {
    pub designation: String,
    pub load: BearingLoad,
    /// Eq 2.48, N.
    pub static_equivalent_n: f64,
    /// N.
    pub dynamic_equivalent_n: f64,
    /// `C0 / P0`.
    pub static_safety: f64,
    /// `C / P`.
    pub dynamic_safety: f64,
}

impl Bearing {
    /// Check one bearing under `load` (eq 2.48 and the dynamic equivalent load).
    pub fn check(&self, load: BearingLoad) -> Result<BearingCheck, DesignError> {
        positive("static_rating_n", self.static_rating_n)?;
        positive("dynamic_rating_n", self.dynamic_rating_n)?;
        for (name, v) in [("radial_n", load.radial_n), ("axial_n", load.axial_n)] {
            if !v.is_finite() || v < 0.0 {
                return Err(DesignError::InvalidParameter {
                    name,
                    value: v,
                    expected: "a finite force ≥ 0 N",
                });
            }
        }
        let p0 = 0.5 * load.radial_n + self.y0 * load.axial_n;
        let p = if load.radial_n > 0.0 && load.axial_n / load.radial_n <= self.e {
            load.radial_n
        } else {
            self.x * load.radial_n + self.y1 * load.axial_n
        };
        Ok(BearingCheck {
            designation: self.designation.clone(),
            load,
            static_equivalent_n: p0,
            dynamic_equivalent_n: p,
            static_safety: self.static_rating_n / p0,
            dynamic_safety: self.dynamic_rating_n / p,
        })
    }
}

/// Loads per BEP 7200 from the link axial force (shared radially by two bearings, no axial load).
pub fn ball_bearing_load(link_axial_force_n: f64) -> BearingLoad {
    BearingLoad {
        radial_n: 0.5 * link_axial_force_n,
        axial_n: 0.0,
    }
}

/// Loads per 32912 from the cardan radial and axial forces (radial shared by two, axial on one).
pub fn tapered_bearing_load(cardan_radial_n: f64, cardan_axial_n: f64) -> BearingLoad {
    BearingLoad {
        radial_n: 0.5 * cardan_radial_n,
        axial_n: cardan_axial_n,
    }
}
