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
