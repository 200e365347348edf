//! The platform trajectory a run commands: a periodic target (whole periods) tiled over the run,
//! faded in from rest so that the machine starts at home with zero velocity and acceleration.
//!
//! With the periodic position `p(t)`, velocity `v(t)`, acceleration `a(t)` (exact spectral
//! integration, [`integrate_periodic`]) and a fade-in weight `w(t)` (quintic smoothstep over the
//! lead-in, 1 afterwards), the commanded motion is the product rule applied to `w p`:
//! `x = w p`, `ẋ = w' p + w v`, `ẍ = w'' p + 2 w' v + w a`. At `t = 0` all three vanish; after
//! the lead-in the command equals the periodic target exactly.

use super::SignalError;
use super::integrate::integrate_periodic;
use serde::Serialize;

/// A three-axis commanded platform motion at one sampling rate (platform axes X, Y, Z).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DriveTrajectory {
    pub fs_hz: f64,
    /// Samples of the fade-in before the periodic part is reached.
    pub lead_in_len: usize,
    /// Samples of one period of the target.
    pub period_len: usize,
    /// Displacement from home, m.
    pub position_m: [Vec<f64>; 3],
    pub velocity_mps: [Vec<f64>; 3],
    pub accel_mps2: [Vec<f64>; 3],
}

/// Quintic smoothstep `10τ³ − 15τ⁴ + 6τ⁵` and its first two derivatives w.r.t. τ.
fn smoothstep5(tau: f64) -> (f64, f64, f64) {
    if tau <= 0.0 {
        return (0.0, 0.0, 0.0);
    }
    if tau >= 1.0 {
        return (1.0, 0.0, 0.0);
    }
    let t = tau;
    (
        t * t * t * (10.0 + t * (-15.0 + 6.0 * t)),
        30.0 * t * t * (1.0 - t) * (1.0 - t),
        60.0 * t * (1.0 - t) * (1.0 - 2.0 * t),
    )
}

impl DriveTrajectory {
    /// Tile `period` (one period of the target acceleration per axis, m/s², whole samples)
    /// `repeats` times after a fade-in of `lead_in_periods` periods (the fade-in runs the same
    /// periodic signal, weighted). Total length: `(lead_in_periods + repeats) · period_len`.
    pub fn from_periodic(
        period_accel_mps2: &[Vec<f64>; 3],
        fs_hz: f64,
        lead_in_periods: usize,
        repeats: usize,
    ) -> Result<Self, SignalError> {
        let n = period_accel_mps2[0].len();
        Self::with_lead_in(period_accel_mps2, fs_hz, lead_in_periods * n, repeats)
    }

    /// Like [`Self::from_periodic`] with a fade-in of `lead_in_len` samples (any length): the
    /// fade-in plays the end of the period so that the periodic part starts exactly at sample
    /// `lead_in_len` with the period's first sample. For long periods (white noise, 120 s
    /// records) this avoids simulating a whole extra period.
    pub fn with_lead_in(
        period_accel_mps2: &[Vec<f64>; 3],
        fs_hz: f64,
        lead_in_len: usize,
        repeats: usize,
    ) -> Result<Self, SignalError> {
        let n = period_accel_mps2[0].len();
        if period_accel_mps2.iter().any(|c| c.len() != n) {
            return Err(SignalError::AxisLengthMismatch {
                x_len: period_accel_mps2[0].len(),
                y_len: period_accel_mps2[1].len(),
                z_len: period_accel_mps2[2].len(),
            });
        }
        if n < 2 {
            return Err(SignalError::TooShort { len: n, min_len: 2 });
        }
        if repeats == 0 {
            return Err(SignalError::Empty { name: "repeats" });
        }
        let lead = lead_in_len;
        let total = lead + repeats * n;
        let t_lead = lead as f64 / fs_hz;
        let mut position_m: [Vec<f64>; 3] = Default::default();
        let mut velocity_mps: [Vec<f64>; 3] = Default::default();
        let mut accel_mps2: [Vec<f64>; 3] = Default::default();
        for axis in 0..3 {
            let per = integrate_periodic(&period_accel_mps2[axis], fs_hz)?;
            // A periodic motion has no mean acceleration; drop it so (p, v, a) stay consistent.
            let mean_a = period_accel_mps2[axis].iter().sum::<f64>() / n as f64;
            let (mut x, mut v, mut a) = (
                Vec::with_capacity(total),
                Vec::with_capacity(total),
                Vec::with_capacity(total),
            );
            for k in 0..total {
                let j = (k as isize - lead as isize).rem_euclid(n as isize) as usize;
                let (p, pv, pa) = (
                    per.position_m[j],
                    per.velocity_mps[j],
                    period_accel_mps2[axis][j] - mean_a,
                );
                let (w, w1, w2) = if lead == 0 {
                    (1.0, 0.0, 0.0)
                } else {
                    let (w, d1, d2) = smoothstep5(k as f64 / fs_hz / t_lead);
                    (w, d1 / t_lead, d2 / (t_lead * t_lead))
                };
                x.push(w * p);
                v.push(w1 * p + w * pv);
                a.push(w2 * p + 2.0 * w1 * pv + w * pa);
            }
            position_m[axis] = x;
            velocity_mps[axis] = v;
            accel_mps2[axis] = a;
        }
        Ok(Self {
            fs_hz,
            lead_in_len: lead,
            period_len: n,
            position_m,
            velocity_mps,
            accel_mps2,
        })
    }

    /// Samples in the whole trajectory.
    pub fn len(&self) -> usize {
        self.accel_mps2[0].len()
    }

    /// True for an empty trajectory (never built by [`Self::from_periodic`]).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Duration, s.
    pub fn duration_s(&self) -> f64 {
        self.len() as f64 / self.fs_hz
    }

    /// Peak displacement from home per axis, m.
    pub fn peak_position_m(&self) -> [f64; 3] {
        self.position_m
            .clone()
            .map(|c| c.iter().fold(0.0f64, |m, v| m.max(v.abs())))
    }
}
