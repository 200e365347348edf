//! Platform trajectories for the twin (thesis 2.2): target platform acceleration (3 axes) →
//! exact double integration → IK (eq 2.7) → slider set-points.
//!
//! The multisine here is the 2.2 recipe, kept local on purpose: `crate::signal` (written on
//! another branch) will own excitation signals; [`Multisine`] only needs `accel/velocity/
//! displacement` and can be swapped for it.
//!
//! Double integration is exact for sums of harmonics: each harmonic `A cos(ωt + φ)` integrates
//! to `(A/ω) sin(ωt + φ)` and `−(A/ω²) cos(ωt + φ)`. For integer-period multisines (frequencies
//! multiples of `1/T`) this is the drift-free double integral of the thesis.

use super::SimError;
use crate::kinematics::{Geometry, Limits};
use nalgebra::Vector3;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

/// One harmonic of an acceleration signal: `amp cos(2π f t + phase)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Harmonic {
    pub freq_hz: f64,
    pub amp_mps2: f64,
    pub phase_rad: f64,
}

/// A three-axis sum of harmonics (platform acceleration, m/s², x/y/z).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Multisine {
    pub axes: [Vec<Harmonic>; 3],
}

impl Multisine {
    /// The 2.2 design signal: harmonics `k/T` for `f_min ≤ k/T ≤ f_max`, each of amplitude
    /// `10 m/s² / N_harmonics` (vertical × 1.5), phases uniform in `[0, 2π)` from a
    /// `ChaCha8Rng` seeded with `seed` (axes drawn in the order x, y, z).
    pub fn design_2_2(seed: u64, duration_s: f64, f_min_hz: f64, f_max_hz: f64) -> Self {
        let k_min = (f_min_hz * duration_s).ceil().max(1.0) as u64;
        let k_max = (f_max_hz * duration_s + 1e-9).floor() as u64;
        let n = (k_max + 1).saturating_sub(k_min) as f64;
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let axes = std::array::from_fn(|axis| {
            let scale = if axis == 2 { 1.5 } else { 1.0 };
            (k_min..=k_max)
                .map(|k| Harmonic {
                    freq_hz: k as f64 / duration_s,
                    amp_mps2: scale * 10.0 / n,
                    phase_rad: rng.random::<f64>() * std::f64::consts::TAU,
                })
                .collect()
        });
        Self { axes }
    }

    /// A single sine `amp sin(2π f t)` on one axis (0 = x, 1 = y, 2 = z): starts at zero
    /// acceleration; its displacement `−amp/ω² sin` and velocity `−amp/ω cos` are exact.
    pub fn sine(axis: usize, freq_hz: f64, amp_mps2: f64) -> Self {
        let mut axes: [Vec<Harmonic>; 3] = Default::default();
        axes[axis.min(2)].push(Harmonic {
            freq_hz,
            amp_mps2,
            phase_rad: -std::f64::consts::FRAC_PI_2,
        });
        Self { axes }
    }

    /// A Schroeder-phased multisine on one axis (0 = x, 1 = y, 2 = z): `lines` equal harmonics
    /// `k · f1_hz` (k = 1..=lines) with phases `−π k (k − 1) / lines` (low crest factor) and a
    /// total RMS of `rms_mps2` (each amplitude `rms · sqrt(2 / lines)`); period `1 / f1_hz`.
    pub fn schroeder(axis: usize, f1_hz: f64, lines: usize, rms_mps2: f64) -> Self {
        let n = lines.max(1);
        let amp = rms_mps2 * (2.0 / n as f64).sqrt();
        let mut axes: [Vec<Harmonic>; 3] = Default::default();
        axes[axis.min(2)] = (1..=n)
            .map(|k| Harmonic {
                freq_hz: k as f64 * f1_hz,
                amp_mps2: amp,
                phase_rad: -std::f64::consts::PI * (k * (k - 1)) as f64 / n as f64,
            })
            .collect();
        Self { axes }
    }

    fn eval(&self, t: f64, order: i32) -> Vector3<f64> {
        let mut out = Vector3::zeros();
        for (axis, hs) in self.axes.iter().enumerate() {
            let mut s = 0.0;
            for h in hs {
                let w = std::f64::consts::TAU * h.freq_hz;
                let arg = w * t + h.phase_rad;
                s += match order {
                    0 => h.amp_mps2 * arg.cos(),
                    -1 => h.amp_mps2 / w * arg.sin(),
                    _ => -h.amp_mps2 / (w * w) * arg.cos(),
                };
            }
            out[axis] = s;
        }
        out
    }

    /// Acceleration at `t`, m/s².
    pub fn accel_mps2(&self, t: f64) -> Vector3<f64> {
        self.eval(t, 0)
    }
    /// Velocity at `t` (exact integral, zero mean), m/s.
    pub fn velocity_mps(&self, t: f64) -> Vector3<f64> {
        self.eval(t, -1)
    }
    /// Displacement from the mean pose at `t` (exact double integral, zero mean), m.
    pub fn displacement_m(&self, t: f64) -> Vector3<f64> {
        self.eval(t, -2)
    }
}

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

#[cfg(test)]
mod tests {
    use super::*;

    /// The Schroeder multisine has the stated RMS over its period and repeats with it.
    #[test]
    fn schroeder_multisine_rms_and_period() {
        let m = Multisine::schroeder(1, 2.0, 25, 1.5);
        let n = 20_000;
        let period = 0.5;
        let rms = ((0..n)
            .map(|k| m.accel_mps2(k as f64 * period / n as f64).y.powi(2))
            .sum::<f64>()
            / n as f64)
            .sqrt();
        assert!((rms - 1.5).abs() < 1e-9, "{rms}");
        let a = m.accel_mps2(0.123);
        let b = m.accel_mps2(0.123 + period);
        assert!((a - b).norm() < 1e-9 && a.x == 0.0 && a.z == 0.0);
    }

    #[test]
    fn design_signal_has_the_thesis_harmonics() {
        let s = Multisine::design_2_2(7, 2.0, 0.5, 30.0);
        assert_eq!(s.axes[0].len(), 60);
        assert!((s.axes[0][0].freq_hz - 0.5).abs() < 1e-12);
        assert!((s.axes[0][59].freq_hz - 30.0).abs() < 1e-12);
        assert!((s.axes[0][0].amp_mps2 - 10.0 / 60.0).abs() < 1e-12);
        assert!((s.axes[2][0].amp_mps2 - 1.5 * 10.0 / 60.0).abs() < 1e-12);
        // Integer periods: displacement and velocity return to their start after T.
        let d0 = s.displacement_m(0.0);
        let d1 = s.displacement_m(2.0);
        assert!((d0 - d1).norm() < 1e-12);
        // The double integral's second derivative is the acceleration (central differences).
        let h = 1e-4;
        let t = 0.37;
        let dd = (s.displacement_m(t + h) - s.displacement_m(t) * 2.0 + s.displacement_m(t - h))
            / (h * h);
        assert!((dd - s.accel_mps2(t)).norm() < 1e-4);
    }
}
