//! Catalogue data of the machine's parts that the parameter file states and the design tools
//! check: the drive train (motor, coupling, ball screw; thesis 2.2, Table 4) and the cardan
//! bearings (Tables 5–6). Data only: the checks are [`crate::design`]'s (eq 2.47, eq 2.48).

use serde::{Deserialize, Serialize};

/// One actuator's drive train (catalogue data; see `models/delta_shaker.toml` for sources).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DriveTrain {
    /// Motor rotor inertia (with brake), kg·m².
    pub motor_inertia_kgm2: f64,
    /// Coupling inertia, kg·m².
    pub coupling_inertia_kgm2: f64,
    /// Screw nominal diameter, m.
    pub screw_diameter_m: f64,
    /// Screw shaft length taken as a solid cylinder, m.
    pub screw_length_m: f64,
    /// Screw material density, kg/m³.
    pub screw_density_kgpm3: f64,
    /// Screw lead (advance per revolution), m.
    pub lead_m: f64,
    /// Motor nominal (continuous) torque, N·m.
    pub nominal_torque_nm: f64,
    /// Motor peak (momentary) torque, N·m.
    pub peak_torque_nm: f64,
    /// Motor nominal speed, rpm.
    pub nominal_speed_rpm: f64,
}

/// Catalogue data of one bearing (SI units).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bearing {
    /// Designation, e.g. "BEP 7200".
    pub designation: String,
    pub bore_m: f64,
    pub outer_diameter_m: f64,
    pub width_m: f64,
    /// Basic dynamic load rating, N.
    pub dynamic_rating_n: f64,
    /// Basic static load rating, N.
    pub static_rating_n: f64,
    /// Limit of Fa/Fr below which `P = Fr`.
    pub e: f64,
    pub y0: f64,
    pub y1: f64,
    /// Radial factor X of `P = X Fr + Y1 Fa` when `Fa/Fr > e` (catalogue; see the model file).
    pub x: f64,
}
