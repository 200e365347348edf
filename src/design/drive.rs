//! Drive-train sizing, thesis 2.2, eq 2.47.
//!
//! Each actuator is a servomotor, a coupling and a ball screw. Rotary inertia is reflected to the
//! slider through the screw lead `p` (m/rev): `m_refl = J_s (2π/p)²`. The largest vertical
//! acceleration the drive can give a translating mass `M` per actuator against gravity is
//! `A = (2π T_max − p M g) / (p (J_s (2π/p)² + M))` (eq 2.47), with `M` = total translating
//! mass / 3 and `J_s` = motor + screw (a solid steel cylinder) + coupling.

use super::{DesignError, positive};
pub use crate::model::components::DriveTrain;
use serde::Serialize;

/// Standard gravity, m/s².
pub const G_MPS2: f64 = 9.806_65;

/// What eq 2.47 gives for a drive train and a translating mass.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DriveSizing {
    /// Screw inertia as a solid cylinder, kg·m².
    pub screw_inertia_kgm2: f64,
    /// `J_s` = motor + screw + coupling, kg·m².
    pub rotary_inertia_kgm2: f64,
    /// `J_s (2π/p)²`, the rotary inertia seen at the slider, kg.
    pub reflected_mass_kg: f64,
    /// Total translating mass (platform, carriages, links, payload), kg.
    pub translating_mass_kg: f64,
    /// `M` = translating mass / 3, kg.
    pub mass_per_actuator_kg: f64,
    /// Eq 2.47 with the peak torque, m/s².
    pub max_vertical_accel_mps2: f64,
    /// Eq 2.47 with the nominal torque, m/s².
    pub nominal_vertical_accel_mps2: f64,
    /// Continuous slider force from the nominal torque, `2π T_n / p`, N.
    pub nominal_force_n: f64,
    /// Peak slider force from the peak torque, N.
    pub peak_force_n: f64,
    /// Slider speed at nominal motor speed, m/s.
    pub nominal_speed_mps: f64,
}

impl DriveTrain {
    /// Validate every field (finite, positive).
    pub fn validate(&self) -> Result<(), DesignError> {
        positive("motor_inertia_kgm2", self.motor_inertia_kgm2)?;
        positive("coupling_inertia_kgm2", self.coupling_inertia_kgm2)?;
        positive("screw_diameter_m", self.screw_diameter_m)?;
        positive("screw_length_m", self.screw_length_m)?;
        positive("screw_density_kgpm3", self.screw_density_kgpm3)?;
        positive("lead_m", self.lead_m)?;
        positive("nominal_torque_nm", self.nominal_torque_nm)?;
        positive("peak_torque_nm", self.peak_torque_nm)?;
        positive("nominal_speed_rpm", self.nominal_speed_rpm)?;
        Ok(())
    }

    /// Solid-cylinder screw inertia `½ m r²`, kg·m².
    pub fn screw_inertia_kgm2(&self) -> f64 {
        let r = 0.5 * self.screw_diameter_m;
        let m = std::f64::consts::PI * r * r * self.screw_length_m * self.screw_density_kgpm3;
        0.5 * m * r * r
    }

    /// `J_s`, kg·m².
    pub fn rotary_inertia_kgm2(&self) -> f64 {
        self.motor_inertia_kgm2 + self.coupling_inertia_kgm2 + self.screw_inertia_kgm2()
    }

    /// Transmission ratio `2π/p`, rad/m.
    pub fn ratio_rad_per_m(&self) -> f64 {
        2.0 * std::f64::consts::PI / self.lead_m
    }

    /// Rotary inertia reflected to the slider, kg.
    pub fn reflected_mass_kg(&self) -> f64 {
        self.rotary_inertia_kgm2() * self.ratio_rad_per_m().powi(2)
    }

    /// Slider force from a motor torque, N (ideal screw).
    pub fn force_from_torque_n(&self, torque_nm: f64) -> f64 {
        torque_nm * self.ratio_rad_per_m()
    }

    /// Eq 2.47 for a given motor torque and mass per actuator, m/s².
    pub fn vertical_accel_mps2(&self, torque_nm: f64, mass_per_actuator_kg: f64) -> f64 {
        let p = self.lead_m;
        let two_pi = 2.0 * std::f64::consts::PI;
        (two_pi * torque_nm - p * mass_per_actuator_kg * G_MPS2)
            / (p * (self.reflected_mass_kg() + mass_per_actuator_kg))
    }

    /// Size the drive for a total translating mass (kg), eq 2.47.
    pub fn size(&self, translating_mass_kg: f64) -> Result<DriveSizing, DesignError> {
        self.validate()?;
        positive("translating_mass_kg", translating_mass_kg)?;
        let m = translating_mass_kg / 3.0;
        Ok(DriveSizing {
            screw_inertia_kgm2: self.screw_inertia_kgm2(),
            rotary_inertia_kgm2: self.rotary_inertia_kgm2(),
            reflected_mass_kg: self.reflected_mass_kg(),
            translating_mass_kg,
            mass_per_actuator_kg: m,
            max_vertical_accel_mps2: self.vertical_accel_mps2(self.peak_torque_nm, m),
            nominal_vertical_accel_mps2: self.vertical_accel_mps2(self.nominal_torque_nm, m),
            nominal_force_n: self.force_from_torque_n(self.nominal_torque_nm),
            peak_force_n: self.force_from_torque_n(self.peak_torque_nm),
            nominal_speed_mps: self.nominal_speed_rpm / 60.0 * self.lead_m,
        })
    }
}
