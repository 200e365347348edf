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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::signal::rng::seeded_rng;
    use rustfft::FftPlanner;

    fn spec() -> WhiteNoiseSpec {
        WhiteNoiseSpec {
            f_lo_hz: 0.5,
            f_hi_hz: 50.0,
            duration_s: 10.0,
            fs_hz: 256.0,
            rms_mps2: 1.0,
        }
    }

    #[test]
    fn noise_has_the_target_rms_and_no_energy_outside_the_band() {
        let x = band_limited_white_noise(&spec(), &mut seeded_rng(5, 0)).unwrap();
        assert!((crate::signal::rms(&x) - 1.0).abs() < 1e-12);
        let n = x.len();
        let mut buf: Vec<Complex64> = x.iter().map(|&v| Complex64::new(v, 0.0)).collect();
        FftPlanner::new().plan_fft_forward(n).process(&mut buf);
        let peak = buf.iter().map(|c| c.norm()).fold(0.0, f64::max);
        for (k, c) in buf.iter().enumerate().take(n / 2 + 1) {
            let f = k as f64 / 10.0;
            if !(0.5..=50.0).contains(&f) {
                assert!(
                    c.norm() < 1e-12 * peak,
                    "bin {k} ({f} Hz) holds {}",
                    c.norm()
                );
            }
        }
    }

    #[test]
    fn noise_is_gaussian_enough_and_seed_dependent() {
        let mut s = spec();
        s.duration_s = 200.0;
        let x = band_limited_white_noise(&s, &mut seeded_rng(6, 0)).unwrap();
        let n = x.len() as f64;
        let m4 = x.iter().map(|v| v.powi(4)).sum::<f64>() / n;
        // Kurtosis of a Gaussian is 3 (rms is exactly 1 here).
        assert!((m4 - 3.0).abs() < 0.15, "kurtosis {m4}");
        let y = band_limited_white_noise(&s, &mut seeded_rng(7, 0)).unwrap();
        assert_ne!(x, y);
    }
}
