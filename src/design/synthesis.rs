//! Dimension synthesis by exhaustive grid search, thesis 2.1.1 (Fig. 12).
//!
//! For every link length `L` and base radius `s` of the grid (platform radius `b` fixed), the
//! inverse condition number is evaluated at every point of the horizontal working square. A pair
//! with an unreachable point ("imaginary value") is discarded; of the rest, those with
//! `Cmax > cmax_min` and `Cmin > cmin_min` are feasible, and the "smaller dimensions" pair is the
//! one with the smallest `L + s` (ties: smaller `s`). The thesis finds L = 215 mm, s = 420 mm with
//! Cmin 0.55, Cmax 0.91.

use super::{DesignError, check_evaluations, inclusive_range, positive};
use crate::kinematics::{Geometry, WorkArea, icn_extremes};
use crate::limits::Limit;
use rayon::prelude::*;
use serde::Serialize;

/// The search grid and thresholds (SI units).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SynthesisSpec {
    pub link_from_m: f64,
    pub link_to_m: f64,
    pub link_step_m: f64,
    pub base_from_m: f64,
    pub base_to_m: f64,
    pub base_step_m: f64,
    pub platform_radius_m: f64,
    pub area: WorkArea,
    /// Required: Cmax strictly above this.
    pub cmax_min: f64,
    /// Required: Cmin strictly above this.
    pub cmin_min: f64,
}

impl SynthesisSpec {
    /// The grid of thesis 2.1.1: L 150–250 mm step 5, s 250–500 mm step 10, b = 250 mm,
    /// ±20 mm square at 1 mm, Cmax > 0.9, Cmin > 0.55.
    pub fn thesis() -> Self {
        Self {
            link_from_m: 0.150,
            link_to_m: 0.250,
            link_step_m: 0.005,
            base_from_m: 0.250,
            base_to_m: 0.500,
            base_step_m: 0.010,
            platform_radius_m: 0.250,
            area: WorkArea {
                half_x_m: 0.020,
                half_y_m: 0.020,
                step_m: 0.001,
            },
            cmax_min: 0.9,
            cmin_min: 0.55,
        }
    }
}

/// One evaluated (L, s) pair.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SynthesisPair {
    pub link_length_m: f64,
    pub base_radius_m: f64,
    /// Minimum ICN over the working area.
    pub cmin: f64,
    /// Maximum ICN over the working area.
    pub cmax: f64,
}

/// The outcome of a grid search.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SynthesisResult {
    pub spec: SynthesisSpec,
    /// Pairs evaluated (reachable or not).
    pub pairs_total: usize,
    /// Pairs discarded for an unreachable point in the working area.
    pub pairs_unreachable: usize,
    /// Pairs meeting both thresholds, sorted by `L + s`, then `s`.
    pub feasible: Vec<SynthesisPair>,
    /// The smallest feasible pair, if any.
    pub choice: Option<SynthesisPair>,
}

/// Run the grid search of 2.1.1 (parallel over pairs; the result does not depend on the number
/// of threads because every pair is evaluated independently and the list is sorted).
pub fn synthesize(spec: &SynthesisSpec) -> Result<SynthesisResult, DesignError> {
    positive("platform_radius", spec.platform_radius_m)?;
    positive("area.step", spec.area.step_m)?;
    positive("area.half_x", spec.area.half_x_m)?;
    positive("area.half_y", spec.area.half_y_m)?;
    for (name, value) in [("cmax", spec.cmax_min), ("cmin", spec.cmin_min)] {
        // The ICN lies in [0, 1]: a threshold outside it (or NaN) selects nothing or everything.
        if !(0.0..1.0).contains(&value) {
            return Err(DesignError::InvalidParameter {
                name,
                value,
                expected: "a threshold in [0, 1) (the ICN lies in [0, 1])",
            });
        }
    }
    let per_side = |half: f64| 2.0 * half / spec.area.step_m + 1.0;
    let (nx, ny) = (per_side(spec.area.half_x_m), per_side(spec.area.half_y_m));
    let found = format!(
        "half side {} m, step {} m",
        spec.area.half_x_m, spec.area.step_m
    );
    Limit::GridValues.check("area", &found, nx.max(ny), "grid values per side")?;
    let area_points = nx * ny;
    let links = inclusive_range("link", spec.link_from_m, spec.link_to_m, spec.link_step_m)?;
    let bases = inclusive_range("base", spec.base_from_m, spec.base_to_m, spec.base_step_m)?;
    check_evaluations(
        "link × base × area",
        format!("{} × {} × {area_points}", links.len(), bases.len()),
        (links.len() * bases.len()) as f64 * area_points,
    )?;
    let combos: Vec<(f64, f64)> = links
        .iter()
        .flat_map(|&l| bases.iter().map(move |&s| (l, s)))
        .collect();
    let evaluated: Vec<Option<SynthesisPair>> = combos
        .par_iter()
        .map(|&(l, s)| {
            let g = Geometry::new(s, spec.platform_radius_m, l).ok()?;
            let (cmin, cmax) = icn_extremes(&g, &spec.area)?;
            Some(SynthesisPair {
                link_length_m: l,
                base_radius_m: s,
                cmin,
                cmax,
            })
        })
        .collect();
    let pairs_unreachable = evaluated.iter().filter(|e| e.is_none()).count();
    let mut feasible: Vec<SynthesisPair> = evaluated
        .into_iter()
        .flatten()
        .filter(|p| p.cmax > spec.cmax_min && p.cmin > spec.cmin_min)
        .collect();
    feasible.sort_by(|a, b| {
        (a.link_length_m + a.base_radius_m)
            .total_cmp(&(b.link_length_m + b.base_radius_m))
            .then(a.base_radius_m.total_cmp(&b.base_radius_m))
    });
    Ok(SynthesisResult {
        spec: *spec,
        pairs_total: combos.len(),
        pairs_unreachable,
        choice: feasible.first().copied(),
        feasible,
    })
}
