//! Acceleration → velocity → position (thesis 2.2: "numerically integrated two times ... no
//! drift thanks to the way in which the signal was created").
//!
//! - [`integrate_periodic`]: for a record that is exactly one period (multisine, periodic
//!   noise), divide each DFT line by `iω` (velocity) and `(iω)² = −ω²` (position). This is the
//!   exact integral of the band-limited periodic signal the samples represent, with the
//!   integration constants chosen so that velocity and position have zero mean.
//! - [`integrate_detrended`]: for anything else (stepped sine, transients), cumulative
//!   trapezoidal integration twice, then the two unknown initial conditions `v0`, `x0` are
//!   chosen so that the position has no least-squares linear trend: `x = ∬a − (x0 + v0 t)` and
//!   `v = ∫a − v0`. Exactly two constants are removed (the initial conditions the record does
//!   not know), so velocity and position stay consistent; detrending the velocity first would
//!   remove part of the true motion's mean velocity and leave a quadratic drift in position.

use rustfft::{FftPlanner, num_complex::Complex64};
use serde::Serialize;

use super::error::{SignalError, check_positive};

/// Velocity and position of an integrated acceleration record, same length and rate.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Integrated {
    /// Velocity, m/s.
    pub velocity_mps: Vec<f64>,
    /// Position, m.
    pub position_m: Vec<f64>,
}

/// Exact spectral integration of one period (see the module doc). The mean of `accel_mps2`
/// (the DFT line at 0 Hz) cannot belong to a periodic motion and is discarded; the line at
/// exactly Nyquist (even length) is discarded for the velocity (its `1/(iω)` is not real) and
/// kept for the position. Errors: fewer than 2 samples, non-positive rate.
pub fn integrate_periodic(accel_mps2: &[f64], fs_hz: f64) -> Result<Integrated, SignalError> {
    check_positive("fs_hz", fs_hz)?;
    let n = accel_mps2.len();
    if n < 2 {
        return Err(SignalError::TooShort { len: n, min_len: 2 });
    }
    let mut planner = FftPlanner::new();
    let mut spec: Vec<Complex64> = accel_mps2.iter().map(|&a| Complex64::new(a, 0.0)).collect();
    planner.plan_fft_forward(n).process(&mut spec);
    let mut vel = vec![Complex64::new(0.0, 0.0); n];
    let mut pos = vec![Complex64::new(0.0, 0.0); n];
    for k in 1..n {
        // Signed frequency of bin k.
        let kk = if 2 * k <= n {
            k as f64
        } else {
            k as f64 - n as f64
        };
        let w = std::f64::consts::TAU * kk * fs_hz / n as f64;
        let iw = Complex64::new(0.0, w);
        if 2 * k != n {
            vel[k] = spec[k] / iw;
        }
        pos[k] = -spec[k] / (w * w);
    }
    let inv = planner.plan_fft_inverse(n);
    inv.process(&mut vel);
    inv.process(&mut pos);
    let scale = 1.0 / n as f64;
    Ok(Integrated {
        velocity_mps: vel.into_iter().map(|c| c.re * scale).collect(),
        position_m: pos.into_iter().map(|c| c.re * scale).collect(),
    })
}

/// Detrended trapezoidal double integration (see the module doc). Errors: fewer than 2
/// samples, non-positive rate.
pub fn integrate_detrended(accel_mps2: &[f64], fs_hz: f64) -> Result<Integrated, SignalError> {
    check_positive("fs_hz", fs_hz)?;
    let n = accel_mps2.len();
    if n < 2 {
        return Err(SignalError::TooShort { len: n, min_len: 2 });
    }
    let dt = 1.0 / fs_hz;
    let mut v = cumulative_trapezoid(accel_mps2, dt);
    let mut x = cumulative_trapezoid(&v, dt);
    // Slope per sample of the removed line = v0 · dt.
    let slope_per_sample = remove_linear_trend(&mut x);
    let v0 = slope_per_sample / dt;
    v.iter_mut().for_each(|vi| *vi -= v0);
    Ok(Integrated {
        velocity_mps: v,
        position_m: x,
    })
}

/// `y[0] = 0`, `y[i] = y[i−1] + dt (x[i−1] + x[i]) / 2`.
fn cumulative_trapezoid(x: &[f64], dt: f64) -> Vec<f64> {
    let mut y = Vec::with_capacity(x.len());
    let mut acc = 0.0;
    y.push(0.0);
    for w in x.windows(2) {
        acc += 0.5 * dt * (w[0] + w[1]);
        y.push(acc);
    }
    y
}

/// Subtracts the least-squares line `a + b i` (sample index `i`) and returns `b`.
pub fn remove_linear_trend(y: &mut [f64]) -> f64 {
    let n = y.len() as f64;
    let mean_i = (n - 1.0) / 2.0;
    let mean_y = y.iter().sum::<f64>() / n;
    let (mut sxy, mut sxx) = (0.0, 0.0);
    for (i, v) in y.iter().enumerate() {
        let di = i as f64 - mean_i;
        sxy += di * (v - mean_y);
        sxx += di * di;
    }
    let b = if sxx > 0.0 { sxy / sxx } else { 0.0 };
    for (i, v) in y.iter_mut().enumerate() {
        *v -= mean_y + b * (i as f64 - mean_i);
    }
    b
}
