//! Analytic three-axis harmonic sums (thesis 2.2): the design multisine of 2.2, a single sine and
//! a Schroeder multisine, each a list of `amp cos(2π f t + phase)` lines per platform axis with
//! its exact integrals.
//!
//! Owns: the one 2.2 design-signal recipe ([`Multisine::design_set`], parameters in
//! [`DesignSignalSpec`]); [`super::multisine::design_signal_sets`] samples the same signals.
//!
//! Double integration is exact for sums of harmonics: each harmonic `A cos(ωt + φ)` integrates
//! to `(A/ω) sin(ωt + φ)` and `−(A/ω²) cos(ωt + φ)`. For integer-period multisines (frequencies
//! multiples of `1/T`) this is the drift-free double integral of the thesis.
//!
//! May use: nalgebra, [`super::rng`]. Pure math.

use super::rng::{seeded_rng, uniform01};
use nalgebra::Vector3;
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

/// The 2.2 design-signal recipe: `sets` three-axis multisines of duration `T`, harmonics `k/T`
/// in the band, each of amplitude `A / N_harmonics` (vertical × `vertical_factor`), random
/// phases.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DesignSignalSpec {
    /// Number of independent sets (thesis: 25).
    pub sets: usize,
    /// Duration of each record, s (thesis: 2).
    pub duration_s: f64,
    /// Band, Hz (thesis: 0.5–30).
    pub f_lo_hz: f64,
    /// Band, Hz (thesis: 0.5–30).
    pub f_hi_hz: f64,
    /// Total amplitude `A`, each harmonic `A / N`, m/s² (thesis: 10).
    pub amplitude_mps2: f64,
    /// Extra factor on the vertical (Z) axis (thesis: 1.5, "+50 %").
    pub vertical_factor: f64,
    /// Sampling rate of [`super::multisine::design_signal_sets`], Hz (not in the thesis; the
    /// analytic signals do not depend on it).
    pub fs_hz: f64,
    /// Seed: set `i` draws its phases from seed `seed + i` (axes in the order x, y, z).
    pub seed: u64,
}

impl DesignSignalSpec {
    /// Thesis 2.2: total amplitude 10 m/s² over the harmonics.
    pub const THESIS_AMPLITUDE_MPS2: f64 = 10.0;
    /// Thesis 2.2: the vertical axis 50 % stronger.
    pub const THESIS_VERTICAL_FACTOR: f64 = 1.5;

    /// The thesis values (25 sets × 2 s, 0.5–30 Hz) at the given sampling rate and seed.
    pub fn thesis(fs_hz: f64, seed: u64) -> Self {
        Self {
            sets: 25,
            duration_s: 2.0,
            f_lo_hz: 0.5,
            f_hi_hz: 30.0,
            amplitude_mps2: Self::THESIS_AMPLITUDE_MPS2,
            vertical_factor: Self::THESIS_VERTICAL_FACTOR,
            fs_hz,
            seed,
        }
    }
}

impl Multisine {
    /// Set `set` of the 2.2 recipe `spec`: harmonics `k/T` for `f_lo ≤ k/T ≤ f_hi` (k ≥ 1),
    /// each of amplitude `A / N_harmonics` (vertical × `vertical_factor`), phases uniform in
    /// `[0, 2π)` from a ChaCha8 generator seeded with `seed + set` ([`seeded_rng`] stream 0,
    /// [`uniform01`]; axes drawn in the order x, y, z).
    pub fn design_set(spec: &DesignSignalSpec, set: usize) -> Self {
        let (duration_s, seed) = (spec.duration_s, spec.seed + set as u64);
        let k_min = (spec.f_lo_hz * duration_s).ceil().max(1.0) as u64;
        let k_max = (spec.f_hi_hz * duration_s + 1e-9).floor() as u64;
        let n = (k_max + 1).saturating_sub(k_min) as f64;
        let mut rng = seeded_rng(seed, 0);
        let axes = std::array::from_fn(|axis| {
            let scale = if axis == 2 { spec.vertical_factor } else { 1.0 };
            (k_min..=k_max)
                .map(|k| Harmonic {
                    freq_hz: k as f64 / duration_s,
                    amp_mps2: scale * spec.amplitude_mps2 / n,
                    phase_rad: uniform01(&mut rng) * std::f64::consts::TAU,
                })
                .collect()
        });
        Self { axes }
    }

    /// The 2.2 design signal of seed `seed` over `[f_min_hz, f_max_hz]` with the thesis
    /// amplitudes ([`DesignSignalSpec::thesis`]): [`Self::design_set`] set 0.
    pub fn design_2_2(seed: u64, duration_s: f64, f_min_hz: f64, f_max_hz: f64) -> Self {
        let spec = DesignSignalSpec {
            sets: 1,
            duration_s,
            f_lo_hz: f_min_hz,
            f_hi_hz: f_max_hz,
            ..DesignSignalSpec::thesis(0.0, seed)
        };
        Self::design_set(&spec, 0)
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
