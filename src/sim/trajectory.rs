//! Platform trajectories for the twin (thesis 2.2): target platform acceleration (3 axes) →
//! exact double integration → IK (eq 2.7) → slider set-points.
//!
//! The signals are [`crate::signal::analytic`]'s line sums ([`Multisine`], re-exported here):
//! their displacement is the exact double integral of the acceleration.

use super::SimError;
use crate::kinematics::{Geometry, Limits};
use nalgebra::Vector3;
use serde::Serialize;

pub use crate::signal::analytic::{Harmonic, Multisine};

/// Slider set-points sampled at the twin's step, checked against the hard limits.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SliderTrajectory {
    pub dt_s: f64,
    /// `q_i(t_n)` for `t_n = n dt`, n = 0..=steps, m.
    pub q_m: Vec<[f64; 3]>,
    /// Largest |displacement| per axis, m (for the ±20/±20/±30 mm workspace warning).
    pub peak_displacement_m: [f64; 3],
    /// Largest slider travel from home per actuator, m.
    pub peak_stroke_m: [f64; 3],
    /// Largest cardan swing per actuator, rad.
    pub peak_swing_rad: [f64; 3],
}

impl SliderTrajectory {
    /// Sample `home + displacement(t)` for `t = 0, dt, …, duration`, run the IK and the hard
    /// checks (reach, stroke, swing) at every sample. The first failing sample is reported with
    /// its time.
    pub fn from_signal(
        signal: &Multisine,
        geometry: &Geometry,
        limits: &Limits,
        dt_s: f64,
        duration_s: f64,
    ) -> Result<Self, SimError> {
        let steps = (duration_s / dt_s).round() as usize;
        Self::from_fn(
            |t| signal.displacement_m(t),
            geometry,
            limits,
            dt_s,
            0.0,
            steps,
        )
    }

    /// Sample `home + displacement(t)` at `t_n = t0 + n dt`, n = 0..=steps, with the IK and the
    /// hard checks at every sample.
    pub fn from_fn(
        displacement_m: impl Fn(f64) -> Vector3<f64>,
        geometry: &Geometry,
        limits: &Limits,
        dt_s: f64,
        t0_s: f64,
        steps: usize,
    ) -> Result<Self, SimError> {
        let home = Vector3::from(limits.home_m);
        let mut q_m = Vec::with_capacity(steps + 1);
        let mut peak_d = [0.0f64; 3];
        let mut peak_q = [0.0f64; 3];
        let mut peak_s = [0.0f64; 3];
        for n in 0..=steps {
            let t = t0_s + n as f64 * dt_s;
            let d = displacement_m(t);
            let check = limits
                .check(geometry, &(home + d))
                .map_err(|source| SimError::Trajectory { time_s: t, source })?;
            for i in 0..3 {
                peak_d[i] = peak_d[i].max(d[i].abs());
                peak_q[i] = peak_q[i].max(check.slider_from_home_m[i].abs());
                peak_s[i] = peak_s[i].max(check.swing_rad[i]);
            }
            q_m.push(check.q_m);
        }
        Ok(Self {
            dt_s,
            q_m,
            peak_displacement_m: peak_d,
            peak_stroke_m: peak_q,
            peak_swing_rad: peak_s,
        })
    }
}

/// Quintic smoothstep `10τ³ − 15τ⁴ + 6τ⁵` on `[0, 1]` (0 and 1 outside): its first and second
/// derivatives vanish at both ends, so a signal faded in with it starts from rest without a
/// velocity or acceleration jump.
pub fn smoothstep5(tau: f64) -> f64 {
    let t = tau.clamp(0.0, 1.0);
    t * t * t * (10.0 + t * (-15.0 + 6.0 * t))
}

/// What the pre-check found: workspace warnings and the peaks (hard limits passed).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Precheck {
    /// One line per axis that leaves the nominal ±20/±20/±30 mm box (a warning, thesis Ch. II).
    pub warnings: Vec<String>,
    pub peak_displacement_m: [f64; 3],
    pub peak_stroke_m: [f64; 3],
    pub peak_swing_deg: [f64; 3],
    /// Largest motor torque needed (rigid inverse dynamics + reflected inertia), N·m.
    pub peak_torque_nm: [f64; 3],
    pub torque_limit_nm: f64,
}

/// Check a platform signal before a run, every `dt_s` over `[0, duration_s]`: reach, stroke and
/// cardan swing (hard errors with time, actuator and value, via [`Limits::check`]), motor torque
/// (hard error [`SimError::TorqueLimit`]): `T = (f + m_r q̈) p / 2π` with `f` the rigid inverse
/// dynamics of `delta` and `m_r` the reflected mass of `drive`; the nominal workspace box is a
/// warning.
pub fn precheck(
    signal: &Multisine,
    delta: &crate::kinematics::dynamics::RigidDelta,
    limits: &Limits,
    workspace_half_m: [f64; 3],
    drive: &crate::design::DriveTrain,
    dt_s: f64,
    duration_s: f64,
) -> Result<Precheck, SimError> {
    use crate::kinematics::dynamics::PlatformState;
    let steps = (duration_s / dt_s).round() as usize;
    let traj = SliderTrajectory::from_signal(signal, &delta.geometry, limits, dt_s, duration_s)?;
    let home = Vector3::from(limits.home_m);
    let m_r = drive.reflected_mass_kg();
    let limit = drive.peak_torque_nm;
    let mut peak_t = [0.0f64; 3];
    for n in 0..=steps {
        let t = n as f64 * dt_s;
        let s = PlatformState {
            p_m: home + signal.displacement_m(t),
            v_mps: signal.velocity_mps(t),
            a_mps2: signal.accel_mps2(t),
        };
        let f = delta
            .actuator_forces_n(&s)
            .map_err(|source| SimError::Trajectory { time_s: t, source })?;
        // q̈ = d²/dt² IK(p(t)) by central differences of the exact displacement.
        let h = 1e-4;
        let q = |tt: f64| delta.geometry.inverse(&(home + signal.displacement_m(tt)));
        let (qp, q0, qm) = (q(t + h)?, q(t)?, q(t - h)?);
        for i in 0..3 {
            let qdd = (qp[i] - 2.0 * q0[i] + qm[i]) / (h * h);
            let torque = (f[i] + m_r * qdd) / drive.ratio_rad_per_m();
            peak_t[i] = peak_t[i].max(torque.abs());
            if torque.abs() > limit {
                return Err(SimError::TorqueLimit {
                    time_s: t,
                    actuator: i + 1,
                    torque_nm: torque,
                    limit_nm: limit,
                });
            }
        }
    }
    let mut warnings = Vec::new();
    for (k, name) in ["x", "y", "z"].iter().enumerate() {
        if traj.peak_displacement_m[k] > workspace_half_m[k] {
            warnings.push(format!(
                "{name}: peak displacement {:.1} mm exceeds the nominal workspace ±{:.0} mm",
                traj.peak_displacement_m[k] * 1e3,
                workspace_half_m[k] * 1e3
            ));
        }
    }
    Ok(Precheck {
        warnings,
        peak_displacement_m: traj.peak_displacement_m,
        peak_stroke_m: traj.peak_stroke_m,
        peak_swing_deg: traj.peak_swing_rad.map(f64::to_degrees),
        peak_torque_nm: peak_t,
        torque_limit_nm: limit,
    })
}
