//! The loader's checks: every number finite and physical, named by file, element and field
//! ([`Checker`]), inertia tensors physical, and the parameter file's limits, drive, bearings and
//! compliance sections in range.

use super::params::Params;
use super::{Inconsistency, ModelError};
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
    /// `v` finite and within `[lo, hi]` (physical plausibility: the loader refuses values
    /// that no machine of this kind can have, rather than simulate them).
    pub(super) fn within(
        &self,
        element: &str,
        field: &str,
        v: f64,
        [lo, hi]: [f64; 2],
        expected: &'static str,
    ) -> Result<f64, ModelError> {
        if v.is_finite() && (lo..=hi).contains(&v) {
            Ok(v)
        } else {
            Err(self.bad(element, field, v, expected))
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
    pub(super) fn inconsistent(
        &self,
        element: &str,
        problem: impl Into<Inconsistency>,
    ) -> ModelError {
        ModelError::Inconsistent {
            path: self.path.to_path_buf(),
            element: element.to_string(),
            problem: problem.into(),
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
    let len = "between 1 µm and 10 m";
    cp.within(
        "limits",
        "stroke_m",
        lp.stroke_m,
        ranges::LENGTH_LIMIT_M,
        len,
    )?;
    let swing = "between 0.001° and 90°";
    cp.within(
        "limits",
        "swing_max_deg",
        lp.swing_max_deg,
        ranges::SWING_DEG,
        swing,
    )?;
    for (k, v) in lp.workspace_half_m.iter().enumerate() {
        let key = format!("workspace_half_m[{k}]");
        cp.within("limits", &key, *v, ranges::LENGTH_LIMIT_M, len)?;
    }
    // The drive's catalogue data, checked here rather than by `design::DriveTrain::validate`:
    // the model must not depend on the design tools (ARCHITECTURE.md, layers).
    let d = &params.drive;
    for (f, v) in [
        ("motor_inertia_kgm2", d.motor_inertia_kgm2),
        ("coupling_inertia_kgm2", d.coupling_inertia_kgm2),
        ("screw_diameter_m", d.screw_diameter_m),
        ("screw_length_m", d.screw_length_m),
        ("screw_density_kgpm3", d.screw_density_kgpm3),
        ("lead_m", d.lead_m),
        ("nominal_torque_nm", d.nominal_torque_nm),
        ("peak_torque_nm", d.peak_torque_nm),
        ("nominal_speed_rpm", d.nominal_speed_rpm),
    ] {
        cp.positive("drive", f, v)?;
    }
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
        check_compliance(cp, c)?;
    }
    Ok(())
}

/// Plausible ranges of the model's numbers (issue 16: absurd physics is refused, not run).
/// Wide on purpose: they catch unit slips and typos (1e300, 1e-300, metres for millimetres),
/// not design choices; a what-if that needs more edits the bound here, with its why.
pub mod ranges {
    /// A link's mass, kg: 1 mg … 100 t.
    pub const MASS_KG: [f64; 2] = [1e-6, 1e5];
    /// Largest principal moment of inertia, kg·m² (> 0: a zero tensor would make rapier
    /// divide by zero).
    pub const INERTIA_KGM2: [f64; 2] = [1e-12, 1e5];
    /// Any coordinate of an origin, |m|.
    pub const COORD_M: f64 = 100.0;
    /// A visual primitive's size, m.
    pub const VISUAL_M: [f64; 2] = [1e-6, 100.0];
    /// Stroke and workspace half-extents, m.
    pub const LENGTH_LIMIT_M: [f64; 2] = [1e-6, 10.0];
    /// Swing limit of a cardan, degrees.
    pub const SWING_DEG: [f64; 2] = [1e-3, 90.0];
    /// A spring stiffness, N/m.
    pub const STIFFNESS_N_PER_M: [f64; 2] = [1.0, 1e13];
    /// A Young's modulus, Pa.
    pub const MODULUS_PA: [f64; 2] = [1e5, 1e13];
    /// A compliance-section length (spacings, deflections, spreads, sections), m.
    pub const COMPLIANCE_LENGTH_M: [f64; 2] = [1e-9, 10.0];
    /// A damping ratio or loss factor (dimensionless).
    pub const DAMPING: [f64; 2] = [0.0, 10.0];
    /// A rotational stiffness, N·m/rad.
    pub const ROTATIONAL_NM_PER_RAD: [f64; 2] = [1.0, 1e10];
    /// A dimensionless factor (asymmetry, what-if).
    pub const FACTOR: [f64; 2] = [1e-3, 1e3];
    /// Rubber feet under the base.
    pub const FEET_COUNT: [usize; 2] = [3, 64];
    /// A servo loop gain, 1/s or rad/s. The loop is an implicit motor spring (stable at any
    /// gain), but a loop much faster than the step is not resolved by it: 3e4 rad/s is ≈ 5 kHz,
    /// under the runner's 16 kHz step.
    pub const SERVO_GAIN: [f64; 2] = [1e-3, 3e4];
    /// A friction element's pre-sliding range, m (or 0: a pure Coulomb friction). Below 10 nm
    /// the element flips between ±level every step (noise, not friction).
    pub const PRESLIDING_RANGE_M: [f64; 2] = [1e-8, 1e-3];
    /// A PI velocity loop's integral time, s (or 0: a P loop). Below 1 ms the integral, an
    /// explicit force in the twin, is faster than a few steps (`Kv Kp h²/Ti` of order 1 at the
    /// runner's step); above 10 s it does nothing in the thesis's tests.
    pub const INTEGRAL_TIME_S: [f64; 2] = [1e-3, 10.0];
    /// A digital drive's controller rate, Hz: the outer bounds; the velocity loop's gain sets
    /// the working floor ([`MAX_LOOP_LAG_RAD`]).
    pub const CONTROLLER_RATE_HZ: [f64; 2] = [500.0, 1.0e6];
    /// The digital loop's lag `1.5 Kv / rate` at the velocity loop's bandwidth, rad: 0.5 rad
    /// (29°) leaves ≈ 50° of the ≈ 77° phase margin the shipped gains have continuous; the
    /// margin is gone at ≈ 1.45 kHz with those gains.
    pub const MAX_LOOP_LAG_RAD: f64 = 0.5;
    /// Relaxation frequencies of a hysteretic rubber's Maxwell series: at most this many (each
    /// adds six states to the linear model).
    pub const RELAXATION_FREQUENCIES: usize = 8;
    /// A friction force, N (the motor's peak thrust is 14 kN).
    pub const FRICTION_N: [f64; 2] = [0.0, 1e4];
    /// A stiffness-proportional damping β, s (ζ = π f β: 0.01 s is ζ 1.4 at 43 Hz).
    pub const STRUCTURAL_DAMPING_S: [f64; 2] = [0.0, 1e-2];
}

/// What a compliance value is, for its plausible range.
#[derive(Clone, Copy)]
enum Kind {
    Stiffness,
    Length,
    Modulus,
    Damping,
    /// A force or a frequency: finite and > 0.
    Positive,
    /// A rotational stiffness, N·m/rad.
    Rotational,
    /// A dimensionless what-if or asymmetry factor.
    Factor,
    /// A value that may be zero (an optional spring or damper).
    NonNegative,
    /// A servo loop gain.
    ServoGain,
    /// A friction level, N.
    Friction,
    /// A stiffness-proportional damping, s.
    DampingTime,
}

impl Kind {
    fn range(self) -> ([f64; 2], &'static str) {
        match self {
            Kind::Stiffness => (ranges::STIFFNESS_N_PER_M, "between 1 N/m and 1e13 N/m"),
            Kind::Length => (ranges::COMPLIANCE_LENGTH_M, "between 1 nm and 10 m"),
            Kind::Modulus => (ranges::MODULUS_PA, "between 1e5 and 1e13 Pa"),
            Kind::Damping => (ranges::DAMPING, "between 0 and 10"),
            Kind::Positive => ([f64::MIN_POSITIVE, f64::MAX], "a finite value > 0"),
            Kind::Rotational => (ranges::ROTATIONAL_NM_PER_RAD, "between 1 and 1e10 N·m/rad"),
            Kind::Factor => (ranges::FACTOR, "between 0.001 and 1000"),
            Kind::NonNegative => ([0.0, f64::MAX], "finite and ≥ 0"),
            Kind::ServoGain => (
                ranges::SERVO_GAIN,
                "between 1e-3 and 3e4 (a loop faster than ≈ 5 kHz is not resolved at the twin's step)",
            ),
            Kind::Friction => (ranges::FRICTION_N, "between 0 and 1e4 N"),
            Kind::DampingTime => (ranges::STRUCTURAL_DAMPING_S, "between 0 and 0.01 s"),
        }
    }
}

/// The `[compliance]` section: every value finite and within its kind's range.
fn check_compliance(cp: &Checker, c: &super::params::ComplianceParams) -> Result<(), ModelError> {
    use Kind::*;
    let values = [
        (
            "rail.vertex_stiffness_n_per_m",
            c.rail.vertex_stiffness_n_per_m,
            Stiffness,
        ),
        (
            "rail.vertex_spacing_along_m",
            c.rail.vertex_spacing_along_m,
            Length,
        ),
        (
            "rail.vertex_spacing_across_m",
            c.rail.vertex_spacing_across_m,
            Length,
        ),
        (
            "screw.axial_stiffness_n_per_m",
            c.screw.axial_stiffness_n_per_m,
            Stiffness,
        ),
        (
            "bearings.ball_radial_deflection_m",
            c.bearings.ball_radial_deflection_m,
            Length,
        ),
        (
            "bearings.ball_radial_load_n",
            c.bearings.ball_radial_load_n,
            Positive,
        ),
        (
            "bearings.tapered_radial_deflection_m",
            c.bearings.tapered_radial_deflection_m,
            Length,
        ),
        (
            "bearings.tapered_radial_load_n",
            c.bearings.tapered_radial_load_n,
            Positive,
        ),
        (
            "bearings.ball_pair_spread_m",
            c.bearings.ball_pair_spread_m,
            Length,
        ),
        (
            "bearings.tapered_pair_spread_m",
            c.bearings.tapered_pair_spread_m,
            Length,
        ),
        ("link.youngs_modulus_pa", c.link.youngs_modulus_pa, Modulus),
        ("link.section_side_m", c.link.section_side_m, Length),
        ("link.free_length_m", c.link.free_length_m, Length),
        (
            "link.twist_stiffness_nm_per_rad",
            c.link.twist_stiffness_nm_per_rad,
            Rotational,
        ),
        (
            "feet.foot_1_stiffness_factor",
            c.feet.foot_1_stiffness_factor,
            Factor,
        ),
        ("feet.circle_radius_m", c.feet.circle_radius_m, Length),
        (
            "feet.shear_stiffness_n_per_m",
            c.feet.shear_stiffness_n_per_m,
            Stiffness,
        ),
        (
            "feet.vertical_stiffness_n_per_m",
            c.feet.vertical_stiffness_n_per_m,
            Stiffness,
        ),
        (
            "feet.reference_frequency_hz",
            c.feet.reference_frequency_hz,
            Positive,
        ),
        ("rail.damping_ratio", c.rail.damping_ratio, Damping),
        ("screw.damping_ratio", c.screw.damping_ratio, Damping),
        ("link.damping_ratio", c.link.damping_ratio, Damping),
        ("feet.loss_factor", c.feet.loss_factor, Damping),
        (
            "cardan.outer_axis_stiffness_nm_per_rad",
            c.cardan.outer_axis_stiffness_nm_per_rad,
            NonNegative,
        ),
        (
            "cardan.outer_axis_damping_nms_per_rad",
            c.cardan.outer_axis_damping_nms_per_rad,
            NonNegative,
        ),
        (
            "cardan.outer_axis_friction_torque_nm",
            c.cardan.outer_axis_friction_torque_nm,
            NonNegative,
        ),
        (
            "servo.position_gain_per_s",
            c.servo.position_gain_per_s,
            ServoGain,
        ),
        (
            "servo.velocity_gain_rad_per_s",
            c.servo.velocity_gain_rad_per_s,
            ServoGain,
        ),
        (
            "servo.coulomb_friction_n",
            c.servo.coulomb_friction_n,
            Friction,
        ),
        (
            "servo.viscous_friction_nspm",
            c.servo.viscous_friction_nspm,
            NonNegative,
        ),
        (
            "servo.presliding_range_m",
            c.servo.presliding_range_m,
            NonNegative,
        ),
        (
            "structure.stiffness_proportional_damping_s",
            c.structure.stiffness_proportional_damping_s,
            DampingTime,
        ),
    ];
    for (key, v, kind) in values {
        let (range, expected) = kind.range();
        cp.within("compliance", key, v, range, expected)?;
    }
    if !(c.link.poisson_ratio > -1.0 && c.link.poisson_ratio < 0.5) {
        return Err(cp.bad(
            "compliance",
            "link.poisson_ratio",
            c.link.poisson_ratio,
            "between -1 and 0.5",
        ));
    }
    // A Dahl element needs a pre-sliding stiffness: its range Tc / σ0 would be infinite.
    if c.cardan.outer_axis_friction_torque_nm > 0.0
        && c.cardan.outer_axis_stiffness_nm_per_rad <= 0.0
    {
        return Err(cp.bad(
            "compliance",
            "cardan.outer_axis_stiffness_nm_per_rad",
            c.cardan.outer_axis_stiffness_nm_per_rad,
            "> 0 when cardan.outer_axis_friction_torque_nm > 0 (the friction's pre-sliding stiffness)",
        ));
    }
    zero_or_within(
        cp,
        ("servo.presliding_range_m", c.servo.presliding_range_m),
        ranges::PRESLIDING_RANGE_M,
        "0 (a pure Coulomb friction) or between 1e-8 and 1e-3 m",
    )?;
    zero_or_within(
        cp,
        (
            "servo.velocity_integral_time_s",
            c.servo.velocity_integral_time_s,
        ),
        ranges::INTEGRAL_TIME_S,
        "0 (a P velocity loop) or between 1e-3 and 10 s",
    )?;
    zero_or_within(
        cp,
        ("servo.controller_rate_hz", c.servo.controller_rate_hz),
        ranges::CONTROLLER_RATE_HZ,
        "0 (a continuous cascade) or between 500 Hz and 1 MHz",
    )?;
    // The digital loop's 1.5-period lag eats the velocity loop's phase margin (≈ 77° with the
    // shipped gains): at most 0.5 rad of lag at the loop's bandwidth Kv, ≈ 50° left.
    let rate = c.servo.controller_rate_hz;
    if rate > 0.0 && 1.5 * c.servo.velocity_gain_rad_per_s / rate > ranges::MAX_LOOP_LAG_RAD {
        return Err(cp.bad(
            "compliance",
            "servo.controller_rate_hz",
            rate,
            "at least 3 × servo.velocity_gain_rad_per_s (the loop's 1.5-period lag at most 0.5 rad at its bandwidth: 3770 Hz with the shipped gains)",
        ));
    }
    check_feet_damping(cp, &c.feet)?;
    // An elliptic ring within a factor of 5 of the circle (beyond, the feet crowd on one axis).
    let aspect = c.feet.layout_aspect;
    if !(aspect.is_finite() && (0.2..=5.0).contains(&aspect)) {
        return Err(cp.bad("compliance", "feet.layout_aspect", aspect, "0.2 to 5"));
    }
    let [lo, hi] = ranges::FEET_COUNT;
    if !(lo..=hi).contains(&c.feet.count) {
        let count = c.feet.count as f64;
        return Err(cp.bad("compliance", "feet.count", count, "3 to 64 feet"));
    }
    Ok(())
}

/// The hysteretic feet's relaxation frequencies: at most [`ranges::RELAXATION_FREQUENCIES`],
/// then a fit with every branch positive (`model::rubber`); a viscous law ignores the list.
fn check_feet_damping(cp: &Checker, feet: &super::params::FeetParams) -> Result<(), ModelError> {
    use super::params::FeetDampingLaw;
    let n = feet.relaxation_frequencies_hz.len();
    if feet.damping_law == FeetDampingLaw::Hysteretic && n > ranges::RELAXATION_FREQUENCIES {
        return Err(cp.bad(
            "compliance",
            "feet.relaxation_frequencies_hz",
            n as f64,
            "at most 8 frequencies (each adds 6 states to the linear model)",
        ));
    }
    feet.maxwell()
        .map(|_| ())
        .map_err(|source| ModelError::FeetDamping {
            path: cp.path.to_path_buf(),
            source,
        })
}

/// A compliance value that is 0 (the feature off) or within `[lo, hi]`.
fn zero_or_within(
    cp: &Checker,
    (field, v): (&str, f64),
    [lo, hi]: [f64; 2],
    expected: &'static str,
) -> Result<(), ModelError> {
    if v != 0.0 && !(lo..=hi).contains(&v) {
        return Err(cp.bad("compliance", field, v, expected));
    }
    Ok(())
}
