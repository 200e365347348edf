//! The loader's checks: every number finite and physical, named by file, element and field
//! ([`Checker`]), inertia tensors physical, and the parameter file's limits, drive, bearings and
//! compliance sections in range.

use super::ModelError;
use super::params::Params;
use nalgebra::Matrix3;
use std::path::Path;

/// Builds the loader's errors for one file.
pub(super) struct Checker<'a> {
    pub(super) path: &'a Path,
}

impl Checker<'_> {
    pub(super) fn finite(&self, element: &str, field: &str, v: f64) -> Result<f64, ModelError> {
        if v.is_finite() {
            Ok(v)
        } else {
            Err(self.bad(element, field, v, "a finite number"))
        }
    }
    pub(super) fn positive(&self, element: &str, field: &str, v: f64) -> Result<f64, ModelError> {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            Err(self.bad(element, field, v, "a finite value > 0"))
        }
    }
    pub(super) fn vec3(
        &self,
        element: &str,
        field: &str,
        v: [f64; 3],
    ) -> Result<[f64; 3], ModelError> {
        for (k, c) in v.iter().enumerate() {
            self.finite(element, &format!("{field}[{k}]"), *c)?;
        }
        Ok(v)
    }
    pub(super) fn bad(
        &self,
        element: &str,
        field: &str,
        value: f64,
        expected: &'static str,
    ) -> ModelError {
        ModelError::NonPhysical {
            path: self.path.to_path_buf(),
            element: element.to_string(),
            field: field.to_string(),
            value,
            expected,
        }
    }
    pub(super) fn inconsistent(&self, element: &str, message: String) -> ModelError {
        ModelError::Inconsistent {
            path: self.path.to_path_buf(),
            element: element.to_string(),
            message,
        }
    }
    pub(super) fn unknown(&self, element: &str, kind: &'static str, name: &str) -> ModelError {
        ModelError::UnknownName {
            path: self.path.to_path_buf(),
            element: element.to_string(),
            kind,
            name: name.to_string(),
        }
    }
}

/// Validate an inertia tensor: symmetric by construction, principal moments ≥ 0 and each at
/// most the sum of the other two (a physical mass distribution).
pub(super) fn check_inertia(
    c: &Checker,
    element: &str,
    i: &Matrix3<f64>,
) -> Result<(), ModelError> {
    let eig = i.symmetric_eigenvalues();
    let (a, b, d) = (eig[0], eig[1], eig[2]);
    let tol = 1e-12 * (a.abs() + b.abs() + d.abs()).max(1e-30);
    for (k, m) in [a, b, d].iter().enumerate() {
        if *m < -tol {
            return Err(c.bad(
                element,
                &format!("inertia principal moment {k}"),
                *m,
                "≥ 0 kg·m²",
            ));
        }
    }
    for (k, (m, o1, o2)) in [(a, b, d), (b, a, d), (d, a, b)].iter().enumerate() {
        if *m > o1 + o2 + tol {
            return Err(c.bad(
                element,
                &format!("inertia principal moment {k}"),
                *m,
                "at most the sum of the other two (triangle inequality)",
            ));
        }
    }
    Ok(())
}

/// The parameter file's own sections: limits, drive train, bearings, compliance.
pub(super) fn check_params(cp: &Checker, params: &Params) -> Result<(), ModelError> {
    let lp = &params.limits;
    cp.positive("limits", "stroke_m", lp.stroke_m)?;
    cp.positive("limits", "swing_max_deg", lp.swing_max_deg)?;
    for (k, v) in lp.workspace_half_m.iter().enumerate() {
        cp.positive("limits", &format!("workspace_half_m[{k}]"), *v)?;
    }
    params
        .drive
        .validate()
        .map_err(|e| cp.inconsistent("drive", e.to_string()))?;
    for (key, b) in [
        ("bearings.ball", &params.bearings.ball),
        ("bearings.tapered", &params.bearings.tapered),
    ] {
        for (f, v) in [
            ("bore_m", b.bore_m),
            ("outer_diameter_m", b.outer_diameter_m),
            ("width_m", b.width_m),
            ("dynamic_rating_n", b.dynamic_rating_n),
            ("static_rating_n", b.static_rating_n),
            ("e", b.e),
            ("y0", b.y0),
            ("y1", b.y1),
            ("x", b.x),
        ] {
            cp.positive(key, f, v)?;
        }
    }

    if let Some(c) = &params.compliance {
        for (key, v) in [
            (
                "rail.vertex_stiffness_n_per_m",
                c.rail.vertex_stiffness_n_per_m,
            ),
            ("rail.vertex_spacing_along_m", c.rail.vertex_spacing_along_m),
            (
                "rail.vertex_spacing_across_m",
                c.rail.vertex_spacing_across_m,
            ),
            (
                "screw.axial_stiffness_n_per_m",
                c.screw.axial_stiffness_n_per_m,
            ),
            (
                "bearings.ball_radial_deflection_m",
                c.bearings.ball_radial_deflection_m,
            ),
            ("bearings.ball_radial_load_n", c.bearings.ball_radial_load_n),
            (
                "bearings.tapered_radial_deflection_m",
                c.bearings.tapered_radial_deflection_m,
            ),
            (
                "bearings.tapered_radial_load_n",
                c.bearings.tapered_radial_load_n,
            ),
            ("bearings.ball_pair_spread_m", c.bearings.ball_pair_spread_m),
            (
                "bearings.tapered_pair_spread_m",
                c.bearings.tapered_pair_spread_m,
            ),
            ("link.youngs_modulus_pa", c.link.youngs_modulus_pa),
            ("link.section_side_m", c.link.section_side_m),
            ("link.free_length_m", c.link.free_length_m),
            (
                "link.twist_stiffness_nm_per_rad",
                c.link.twist_stiffness_nm_per_rad,
            ),
            (
                "feet.foot_1_stiffness_factor",
                c.feet.foot_1_stiffness_factor,
            ),
            ("feet.circle_radius_m", c.feet.circle_radius_m),
            (
                "feet.shear_stiffness_n_per_m",
                c.feet.shear_stiffness_n_per_m,
            ),
            (
                "feet.vertical_stiffness_n_per_m",
                c.feet.vertical_stiffness_n_per_m,
            ),
            ("feet.reference_frequency_hz", c.feet.reference_frequency_hz),
        ] {
            cp.positive("compliance", key, v)?;
        }
        for (key, v) in [
            ("rail.damping_ratio", c.rail.damping_ratio),
            ("screw.damping_ratio", c.screw.damping_ratio),
            ("link.damping_ratio", c.link.damping_ratio),
            ("feet.loss_factor", c.feet.loss_factor),
            (
                "cardan.outer_axis_stiffness_nm_per_rad",
                c.cardan.outer_axis_stiffness_nm_per_rad,
            ),
            (
                "cardan.outer_axis_damping_nms_per_rad",
                c.cardan.outer_axis_damping_nms_per_rad,
            ),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(cp.bad("compliance", key, v, "finite and ≥ 0"));
            }
        }
        if !(c.link.poisson_ratio > -1.0 && c.link.poisson_ratio < 0.5) {
            return Err(cp.bad(
                "compliance",
                "link.poisson_ratio",
                c.link.poisson_ratio,
                "between -1 and 0.5",
            ));
        }
        if c.feet.count < 3 {
            return Err(cp.bad(
                "compliance",
                "feet.count",
                c.feet.count as f64,
                "at least 3 feet",
            ));
        }
    }
    Ok(())
}
