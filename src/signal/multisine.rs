//! The thesis pseudo-random multisine (2.2) as sampled records, and the 25-set design recipe of
//! [`super::analytic`] sampled ([`design_signal_sets`]).
//!
//! A multisine of duration `T` holds every harmonic `f_k = k / T` inside `[f_lo, f_hi]`, all with
//! the same amplitude `A / N` (N = number of harmonics) and random phases. Because every
//! component runs an integer number of periods in `T`, the record is exactly one period: its
//! mean is zero and it integrates twice without drift (2.2), and its DFT over `T` is exactly
//! flat in the band and zero outside (no leakage).
//!
//! Synthesis is exact to rounding: the harmonic lines are placed in DFT bins and one inverse
//! FFT gives `a[n] = Σ_k A_k cos(2π f_k n / fs + φ_k)`, identical to summing cosines but
//! `O(n log n)`.

use rand_chacha::ChaCha8Rng;
use rustfft::{FftPlanner, num_complex::Complex64};
use serde::Serialize;

use super::analytic::{self, DesignSignalSpec};
use super::error::{SignalError, check_band, check_positive};
use super::rng::uniform01;
use super::sample_count;
use super::triaxial::ThreeAxisSignal;

/// How the harmonic phases are chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum PhaseKind {
    /// Independent uniform phases in `[0, 2π)` from the seeded generator (the thesis).
    Random,
    /// Schroeder phases `φ_k = −π k (k − 1) / N`, `k = 1..N` over the harmonics in the band: a
    /// deterministic low-crest-factor choice (Schroeder 1970). Consumes no random numbers.
    Schroeder,
}

/// Request for one multisine record.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MultisineSpec {
    /// Lowest frequency included, Hz (harmonics `k/T >= f_lo_hz`, and `k >= 1`).
    pub f_lo_hz: f64,
    /// Highest frequency included, Hz (harmonics `k/T <= f_hi_hz`); must be below `fs_hz / 2`.
    pub f_hi_hz: f64,
    /// Record duration `T`, s; also the period of the signal and `1/Δf`.
    pub duration_s: f64,
    /// Sampling rate, Hz; `duration_s · fs_hz` must be an integer.
    pub fs_hz: f64,
    /// Total amplitude `A`, m/s²: each harmonic gets peak amplitude `A / N` (thesis 2.2:
    /// "10 m/s² divided by the number of harmonics").
    pub amplitude_mps2: f64,
    /// Phase choice.
    pub phases: PhaseKind,
    /// If set, the record is divided by its own RMS and multiplied by this value, m/s² (2.2);
    /// the harmonic amplitudes are scaled by the same factor.
    pub target_rms_mps2: Option<f64>,
}

/// One harmonic line: `amplitude_mps2 · cos(2π freq_hz t + phase_rad)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Harmonic {
    /// Frequency, Hz (an exact multiple `bin / T`).
    pub freq_hz: f64,
    /// Index `k` of the line in a DFT over the whole record (`freq_hz = k / T`).
    pub bin: usize,
    /// Peak amplitude, m/s².
    pub amplitude_mps2: f64,
    /// Phase at `t = 0`, rad.
    pub phase_rad: f64,
}

/// A synthesised multisine: the samples and the exact line list they are made of.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Multisine {
    /// Sampling rate, Hz.
    pub fs_hz: f64,
    /// Duration (= period), s.
    pub duration_s: f64,
    /// Acceleration samples at `t_n = n / fs_hz`, m/s².
    pub accel_mps2: Vec<f64>,
    /// The harmonic lines, in increasing frequency.
    pub harmonics: Vec<Harmonic>,
}

impl Multisine {
    /// Analytic acceleration at any time `t_s` (m/s²), summing the lines: `O(N)` per call.
    pub fn accel_at(&self, t_s: f64) -> f64 {
        self.harmonics
            .iter()
            .map(|h| {
                h.amplitude_mps2 * (std::f64::consts::TAU * h.freq_hz * t_s + h.phase_rad).cos()
            })
            .sum()
    }

    /// Analytic zero-mean velocity at `t_s`, m/s: `Σ A/ω sin(ωt + φ)`.
    pub fn velocity_at(&self, t_s: f64) -> f64 {
        self.harmonics
            .iter()
            .map(|h| {
                let w = std::f64::consts::TAU * h.freq_hz;
                h.amplitude_mps2 / w * (w * t_s + h.phase_rad).sin()
            })
            .sum()
    }

    /// Analytic zero-mean position at `t_s`, m: `−Σ A/ω² cos(ωt + φ)`.
    pub fn position_at(&self, t_s: f64) -> f64 {
        self.harmonics
            .iter()
            .map(|h| {
                let w = std::f64::consts::TAU * h.freq_hz;
                -h.amplitude_mps2 / (w * w) * (w * t_s + h.phase_rad).cos()
            })
            .sum()
    }

    /// Multiplies samples and line amplitudes by `factor`.
    pub fn scaled(mut self, factor: f64) -> Self {
        self.accel_mps2.iter_mut().for_each(|v| *v *= factor);
        self.harmonics
            .iter_mut()
            .for_each(|h| h.amplitude_mps2 *= factor);
        self
    }
}

/// Builds a multisine as in thesis 2.2. Random phases are drawn from `rng` in increasing
/// frequency order, one [`uniform01`] each.
///
/// Errors: non-positive duration, rate or amplitude; non-integer sample count; empty band,
/// band edge at/above Nyquist; no multiple of `1/T` in the band; zero RMS with a target.
pub fn multisine(spec: &MultisineSpec, rng: &mut ChaCha8Rng) -> Result<Multisine, SignalError> {
    let n = sample_count(spec.duration_s, spec.fs_hz)?;
    check_positive("amplitude_mps2", spec.amplitude_mps2)?;
    check_band(spec.f_lo_hz, spec.f_hi_hz, spec.fs_hz)?;
    let bins = band_bins(spec.f_lo_hz, spec.f_hi_hz, spec.duration_s)?;
    let count = bins.len();
    let amp = spec.amplitude_mps2 / count as f64;
    let harmonics: Vec<Harmonic> = bins
        .iter()
        .enumerate()
        .map(|(i, &bin)| {
            let phase_rad = match spec.phases {
                PhaseKind::Random => std::f64::consts::TAU * uniform01(rng),
                PhaseKind::Schroeder => {
                    let k = (i + 1) as f64;
                    -std::f64::consts::PI * k * (k - 1.0) / count as f64
                }
            };
            Harmonic {
                freq_hz: bin as f64 / spec.duration_s,
                bin,
                amplitude_mps2: amp,
                phase_rad,
            }
        })
        .collect();
    let lines: Vec<(usize, Complex64)> = harmonics
        .iter()
        .map(|h| (h.bin, Complex64::from_polar(h.amplitude_mps2, h.phase_rad)))
        .collect();
    let accel_mps2 = synthesize_lines(n, &lines);
    let ms = Multisine {
        fs_hz: spec.fs_hz,
        duration_s: spec.duration_s,
        accel_mps2,
        harmonics,
    };
    match spec.target_rms_mps2 {
        None => Ok(ms),
        Some(target) => {
            check_positive("target_rms_mps2", target)?;
            let own = super::rms(&ms.accel_mps2);
            if own == 0.0 {
                return Err(SignalError::ZeroRms { target_rms: target });
            }
            Ok(ms.scaled(target / own))
        }
    }
}

/// DFT bins `k >= 1` of a record of duration `T` with `f_lo <= k/T <= f_hi` (edges included
/// with a 1e-9 relative tolerance, so `0.5 Hz` at `T = 2 s` is bin 1).
pub(crate) fn band_bins(
    f_lo_hz: f64,
    f_hi_hz: f64,
    duration_s: f64,
) -> Result<Vec<usize>, SignalError> {
    let lo = (f_lo_hz * duration_s * (1.0 - 1e-9)).ceil().max(1.0) as usize;
    let hi = (f_hi_hz * duration_s * (1.0 + 1e-9)).floor() as usize;
    if hi < lo {
        return Err(SignalError::NoHarmonicInBand {
            f_lo_hz,
            f_hi_hz,
            duration_s,
        });
    }
    Ok((lo..=hi).collect())
}

/// Real record of `n` samples `x[m] = Σ_j |c_j| cos(2π k_j m / n + arg c_j)` for lines
/// `(k_j, c_j)` with `0 < k_j < n/2`, by one inverse FFT (unnormalised, so each line enters as
/// `c/2` at `k` and `conj(c)/2` at `n − k`).
pub(crate) fn synthesize_lines(n: usize, lines: &[(usize, Complex64)]) -> Vec<f64> {
    let mut buf = vec![Complex64::new(0.0, 0.0); n];
    for &(k, c) in lines {
        debug_assert!(k > 0 && 2 * k < n, "line {k} outside (0, n/2) for n = {n}");
        buf[k] += c * 0.5;
        buf[n - k] += c.conj() * 0.5;
    }
    FftPlanner::new().plan_fft_inverse(n).process(&mut buf);
    buf.into_iter().map(|c| c.re).collect()
}

/// The design signal sets of 2.2 ([`analytic::Multisine::design_set`], the one recipe),
/// sampled at `spec.fs_hz`: `sets` × (X, Y, Z) records, not RMS-scaled, Z multiplied by
/// `vertical_factor`. Element `[i][j]` is set `i`, axis `j` (X, Y, Z).
pub fn design_signal_sets(spec: &DesignSignalSpec) -> Result<Vec<[Multisine; 3]>, SignalError> {
    check_positive("vertical_factor", spec.vertical_factor)?;
    if spec.sets == 0 {
        return Err(SignalError::Empty { name: "sets" });
    }
    let n = sample_count(spec.duration_s, spec.fs_hz)?;
    check_positive("amplitude_mps2", spec.amplitude_mps2)?;
    check_band(spec.f_lo_hz, spec.f_hi_hz, spec.fs_hz)?;
    (0..spec.sets)
        .map(|set| {
            let three = analytic::Multisine::design_set(spec, set);
            Ok(std::array::from_fn(|axis| {
                sampled(&three.axes[axis], n, spec.duration_s, spec.fs_hz)
            }))
        })
        .collect()
}

/// One axis of an analytic multisine with integer-period lines, sampled by one inverse FFT.
fn sampled(lines: &[analytic::Harmonic], n: usize, duration_s: f64, fs_hz: f64) -> Multisine {
    let harmonics: Vec<Harmonic> = lines
        .iter()
        .map(|h| Harmonic {
            freq_hz: h.freq_hz,
            bin: (h.freq_hz * duration_s).round() as usize,
            amplitude_mps2: h.amp_mps2,
            phase_rad: h.phase_rad,
        })
        .collect();
    let spectrum: Vec<(usize, Complex64)> = harmonics
        .iter()
        .map(|h| (h.bin, Complex64::from_polar(h.amplitude_mps2, h.phase_rad)))
        .collect();
    Multisine {
        fs_hz,
        duration_s,
        accel_mps2: synthesize_lines(n, &spectrum),
        harmonics,
    }
}

impl ThreeAxisSignal {
    /// Collects three multisines of equal rate and length into one three-axis signal.
    pub fn from_multisines(axes: &[Multisine; 3]) -> Result<Self, SignalError> {
        ThreeAxisSignal::new(
            axes[0].fs_hz,
            axes[0].accel_mps2.clone(),
            axes[1].accel_mps2.clone(),
            axes[2].accel_mps2.clone(),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::signal::rng::seeded_rng;

    fn spec() -> MultisineSpec {
        MultisineSpec {
            f_lo_hz: 0.5,
            f_hi_hz: 30.0,
            duration_s: 2.0,
            fs_hz: 256.0,
            amplitude_mps2: 10.0,
            phases: PhaseKind::Random,
            target_rms_mps2: None,
        }
    }

    #[test]
    fn thesis_band_has_sixty_harmonics_of_a_sixtieth() {
        let ms = multisine(&spec(), &mut seeded_rng(1, 0)).unwrap();
        assert_eq!(ms.harmonics.len(), 60);
        assert_eq!(ms.harmonics[0].bin, 1);
        assert_eq!(ms.harmonics[59].freq_hz, 30.0);
        for h in &ms.harmonics {
            assert!((h.amplitude_mps2 - 10.0 / 60.0).abs() < 1e-15);
        }
    }

    #[test]
    fn ifft_synthesis_equals_direct_cosine_sum() {
        let ms = multisine(&spec(), &mut seeded_rng(2, 0)).unwrap();
        for (i, &a) in ms.accel_mps2.iter().enumerate().step_by(7) {
            let direct = ms.accel_at(i as f64 / ms.fs_hz);
            assert!((a - direct).abs() < 1e-12, "sample {i}: {a} vs {direct}");
        }
    }

    #[test]
    fn rms_scaling_hits_the_target_and_scales_the_lines() {
        let mut s = spec();
        s.target_rms_mps2 = Some(1.0);
        let ms = multisine(&s, &mut seeded_rng(3, 0)).unwrap();
        assert!((crate::signal::rms(&ms.accel_mps2) - 1.0).abs() < 1e-12);
        // Parseval on the lines: rms² = Σ A²/2.
        let p: f64 = ms
            .harmonics
            .iter()
            .map(|h| h.amplitude_mps2.powi(2) / 2.0)
            .sum();
        assert!((p - 1.0).abs() < 1e-12);
    }

    #[test]
    fn schroeder_phases_follow_the_formula_and_use_no_randomness() {
        let mut s = spec();
        s.phases = PhaseKind::Schroeder;
        let a = multisine(&s, &mut seeded_rng(1, 0)).unwrap();
        let b = multisine(&s, &mut seeded_rng(99, 5)).unwrap();
        assert_eq!(a, b);
        let n = a.harmonics.len() as f64;
        let k = 3.0;
        let expected = -std::f64::consts::PI * k * (k - 1.0) / n;
        assert!((a.harmonics[2].phase_rad - expected).abs() < 1e-15);
        // Schroeder's point: a lower crest factor than typical random phases.
        let crest =
            |x: &[f64]| x.iter().fold(0.0f64, |m, v| m.max(v.abs())) / crate::signal::rms(x);
        assert!(crest(&a.accel_mps2) < 2.0, "crest {}", crest(&a.accel_mps2));
    }

    #[test]
    fn band_above_nyquist_is_refused_naming_the_edge() {
        let mut s = spec();
        s.f_hi_hz = 128.0;
        let err = multisine(&s, &mut seeded_rng(1, 0)).unwrap_err();
        assert_eq!(
            err,
            SignalError::BandAboveNyquist {
                f_hi_hz: 128.0,
                nyquist_hz: 128.0
            }
        );
    }

    #[test]
    fn design_sets_follow_the_recipe() {
        let sets = design_signal_sets(&DesignSignalSpec::thesis(256.0, 11)).unwrap();
        assert_eq!(sets.len(), 25);
        for set in &sets {
            assert_eq!(set[0].harmonics.len(), 60);
            assert!((set[0].harmonics[0].amplitude_mps2 - 10.0 / 60.0).abs() < 1e-15);
            assert!((set[2].harmonics[0].amplitude_mps2 - 1.5 * 10.0 / 60.0).abs() < 1e-15);
            assert_eq!(set[0].accel_mps2.len(), 512);
        }
        // Every set and axis is a different draw.
        assert_ne!(
            sets[0][0].harmonics[0].phase_rad,
            sets[0][1].harmonics[0].phase_rad
        );
        assert_ne!(
            sets[0][0].harmonics[0].phase_rad,
            sets[1][0].harmonics[0].phase_rad
        );
        // A set is the analytic recipe's set, sampled.
        let alone = analytic::Multisine::design_set(&DesignSignalSpec::thesis(256.0, 11), 4);
        for (h, line) in sets[4][1].harmonics.iter().zip(&alone.axes[1]) {
            assert_eq!(h.phase_rad, line.phase_rad);
        }
        let t = 17.0 / 256.0;
        assert!((sets[4][1].accel_mps2[17] - alone.accel_mps2(t).y).abs() < 1e-12);
    }
}
