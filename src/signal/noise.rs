//! Band-limited Gaussian white noise (drive FRF identification, thesis 3.1.2: 0.5–50 Hz,
//! 1 m/s² RMS, 120 s).
//!
//! Method: every DFT bin `k/T` inside `[f_lo, f_hi]` gets an independent complex Gaussian
//! coefficient (real and imaginary parts standard normal, drawn in increasing frequency order),
//! all other bins zero, then one inverse FFT. The result is exactly band-limited, each sample is
//! Gaussian (a linear combination of Gaussians), the expected spectrum is flat in the band
//! (bin amplitudes Rayleigh-distributed, unlike the multisine whose amplitudes are equal), and
//! the record is periodic with period `T` (so it can be looped and integrated without drift).
//! The record is finally scaled to the requested RMS exactly.

use rand_chacha::ChaCha8Rng;
use rustfft::num_complex::Complex64;
use serde::Serialize;

use super::error::{SignalError, check_band, check_positive};
use super::multisine::{band_bins, synthesize_lines};
use super::rng::standard_normal;
use super::sample_count;

/// Request for one band-limited white-noise record.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WhiteNoiseSpec {
    /// Band lower edge, Hz (inclusive; bins `k >= 1`).
    pub f_lo_hz: f64,
    /// Band upper edge, Hz (inclusive); below `fs_hz / 2`.
    pub f_hi_hz: f64,
    /// Duration (= period), s.
    pub duration_s: f64,
    /// Sampling rate, Hz.
    pub fs_hz: f64,
    /// RMS of the record, m/s² (exact).
    pub rms_mps2: f64,
}

/// Builds the noise record (see the module doc). Errors as for the multisine.
pub fn band_limited_white_noise(
    spec: &WhiteNoiseSpec,
    rng: &mut ChaCha8Rng,
) -> Result<Vec<f64>, SignalError> {
    let n = sample_count(spec.duration_s, spec.fs_hz)?;
    check_positive("rms_mps2", spec.rms_mps2)?;
    check_band(spec.f_lo_hz, spec.f_hi_hz, spec.fs_hz)?;
    let bins = band_bins(spec.f_lo_hz, spec.f_hi_hz, spec.duration_s)?;
    let lines: Vec<(usize, Complex64)> = bins
        .into_iter()
        .map(|k| {
            let re = standard_normal(rng);
            let im = standard_normal(rng);
            (k, Complex64::new(re, im))
        })
        .collect();
    let mut x = synthesize_lines(n, &lines);
    let own = super::rms(&x);
    if own == 0.0 {
        return Err(SignalError::ZeroRms {
            target_rms: spec.rms_mps2,
        });
    }
    let g = spec.rms_mps2 / own;
    x.iter_mut().for_each(|v| *v *= g);
    Ok(x)
}
