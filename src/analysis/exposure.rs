//! # analysis::exposure: whole-body vibration exposure of a standing person (thesis Ch. I)
//!
//! Owns the ISO 2631-1:1997 frequency weightings (Annex A analogue definition), their digital
//! realisation at a signal's sampling rate, the exposure metrics computed from weighted
//! accelerations (weighted RMS, crest factor, running RMS and MTVV, VDV, vector sum) and the
//! daily exposure A(8) compared with Directive 2002/44/EC's action and limit values. The thesis
//! frames the machine with exactly these quantities (Ch. I: "Acceleration signals are then
//! filtered through proper frequency weighting curves … The acceleration level is obtained by
//! computing the RMS of the filtered signals and choosing the worst axis or the vector sum",
//! then "compared to the thresholds, commonly referred to as Exposure Action Value and Exposure
//! Limit Value"; digest §6).
//!
//! It may use `nalgebra` (its complex type), `serde` and `thiserror`; nothing of sim,
//! scenario, record or report. Pure math on slices of samples.
//!
//! ## Analogue definition (ISO 2631-1:1997 Annex A; the same in ISO 8041)
//! With `s = j 2π f`, `ωi = 2π fi`, every weighting is the product of
//! - band-limiting high-pass (2nd-order Butterworth, `Q1 = 1/√2`):
//!   `Hh = s² / (s² + √2 ω1 s + ω1²)`;
//! - band-limiting low-pass (Butterworth, `Q2 = 1/√2`): `Hl = ω2² / (s² + √2 ω2 s + ω2²)`;
//! - acceleration–velocity transition: `Ht = (1 + s/ω3) / (1 + s/(Q4 ω4) + s²/ω4²)`
//!   (`f3 = ∞`: numerator 1; `f4 = ∞`: `Ht = 1`);
//! - upward step: `Hs = (1 + s/(Q5 ω5) + s²/ω5²) / (1 + s/(Q6 ω6) + s²/ω6²) · (ω5/ω6)²`
//!   (`f5 = f6 = ∞`: `Hs = 1`).
//!
//! Parameters ([`Weighting::params`]), as tabulated by ISO 2631-1:1997 Annex A and repeated in
//! ISO 8041's parameter table (reproduced in the Larson Davis HVM200 Reference Manual, Table 3.1,
//! "source: ISO 8041"), all gains K = 1:
//!
//! | W  | f1 Hz | f2 Hz | f3 Hz | f4 Hz | Q4   | f5 Hz  | Q5   | f6 Hz | Q6   | use |
//! |----|-------|-------|-------|-------|------|--------|------|-------|------|-----|
//! | Wk | 0.4   | 100   | 12.5  | 12.5  | 0.63 | 2.37   | 0.91 | 3.35  | 0.91 | z, seated/standing/recumbent |
//! | Wd | 0.4   | 100   | 2     | 2     | 0.63 | ∞      |      | ∞     |      | x, y, seated/standing |
//! | Wc | 0.4   | 100   | 8     | 8     | 0.63 | ∞      |      | ∞     |      | seat back x |
//! | We | 0.4   | 100   | 1     | 1     | 0.63 | ∞      |      | ∞     |      | rotational |
//! | Wf | 0.08  | 0.63  | ∞     | 0.25  | 0.86 | 0.0625 | 0.80 | 0.10  | 0.80 | motion sickness |
//! | Wj | 0.4   | 100   | ∞     | ∞     |      | 3.75   | 0.91 | 5.32  | 0.91 | head, recumbent |
//!
//! ## Digital realisation: exact poles, magnitude-matched numerators
//! No Rust crate implements ISO 2631 weightings, so the filters are designed here; each factor
//! above becomes one second-order section (direct form II transposed) at the signal's rate.
//! The design rule, per section:
//! - **poles**: matched exactly, `z = e^{sT}` (the analogue resonances land where they are);
//! - **finite zeros** (the high-pass's double zero at `s = 0`, the upward step's pair): matched
//!   exactly too, gain set where the section is flat (high-pass at Nyquist, step at DC);
//! - **zeros at infinity** (low-pass: two; transition: one, or two with `f3 = ∞`) have no image
//!   under `z = e^{sT}`. Their numerator `b0 + b1 z⁻¹ + b2 z⁻²` is chosen so that
//!   `|Hd|² = |Ha|²` exactly at three frequencies: DC, the section's pole frequency `f0`
//!   (clipped to 0.002–0.4 fs) and a third `fm` — the top of the weighting's nominal range `0.8 f2`
//!   (80 Hz; 0.5 Hz for Wf) for sections below it, `0.45 fs` for the band-limiting low-pass
//!   itself, Nyquist when the top lies below 0.01 fs (the conditions would become singular to
//!   `(2π fm/fs)²` there). This is the magnitude-matching of M. Vicanek, "Matched second order digital
//!   filters" (2016), with the match points chosen for the nominal band. Writing
//!   `|B(e^{jω})|² = B0 cos²(ω/2) + B1 sin²(ω/2) + B2 sin²ω`, the three conditions are linear
//!   in `B0, B1, B2`, and `b0 = (S + √(S² + B2))/2`, `b1 = (√B0 − √B1)/2`, `b2 = −B2/(4 b0)` with
//!   `S = (√B0 + √B1)/2` is the minimum-phase factor.
//!
//! **Phase**: the digital phase is the analogue phase plus a constant time *advance* of about
//! one sample (1.09 samples for Wk at 1024 Hz; residual after removing it 0.06° from 0.5 to
//! 80 Hz, 2.3° at 250 Hz). A constant shift changes none of the metrics below (RMS, peak,
//! running RMS, VDV are shift-invariant), so the weighted history is the analogue one, shifted.
//!
//! Why not the alternatives (measured, see the README and `tests/analysis_exposure.rs`): the
//! bilinear transform pre-warped at each section's corner stays 0.12 dB off at 80 Hz with
//! 1024 Hz sampling (the transition's 1/f slope is compressed by `tan(πf/fs)/(πf/fs)`), and
//! plain pole-zero matching (zeros at infinity put at `z = −1`) is 0.56 dB off; the design above
//! is within 0.001 dB from 0.5 to 80 Hz at 1024 Hz, 0.05 dB at 400 Hz and 0.5 dB at 250 Hz.
//!
//! **Lowest sampling rate**: [`min_sample_rate_hz`] `= 2.5 f2` (250 Hz for the band-limited
//! weightings): the Nyquist frequency must lie above the band limit `f2` (at 2 f2 the low-pass
//! corner would sit on Nyquist and no second-order section can shape it); 1.25 f2 leaves the
//! low-pass corner at 0.8 Nyquist, where the design above still holds 0.5 dB in the nominal range.
//!
//! ## Metrics (ISO 2631-1:1997 clause 6; Directive 2002/44/EC Annex B)
//! - weighted RMS `a_w = [1/T ∫ a_w²(t) dt]^½` (eq. 1), discretely the mean over all samples;
//! - crest factor: `max |a_w(t)| / a_w` (6.2.1; the basic method suffices up to 9);
//! - running RMS with **linear integration** (eq. 5), `τ = 1 s`:
//!   `a_w(t0) = [1/τ ∫_{t0−τ}^{t0} a_w²(t) dt]^½`, evaluated at every sample with a full window;
//!   MTVV = its maximum (eq. 7);
//! - VDV `= [∫ a_w⁴(t) dt]^¼` in m/s^1.75 (eq. 8), the integral by the rectangle rule;
//! - vector sum `a_v = (kx² a_wx² + ky² a_wy² + kz² a_wz²)^½` (eq. 10) with the health factors
//!   `kx = ky = 1.4, kz = 1` (7.2.3, which the directive also uses) and with the comfort factors
//!   of a standing person on the floor `k = 1, 1, 1` (8.2.2); both are reported;
//! - daily exposure (directive, Annex B, seated or standing worker): `A(8) = max(1.4 a_wx,
//!   1.4 a_wy, a_wz) · √(T / 8 h)` against the action value 0.5 m/s² and the limit value
//!   1.15 m/s²; the daily VDV is `max(1.4 VDVx, 1.4 VDVy, VDVz)` extrapolated from the measured
//!   duration `Tm` to the exposure `T` as `VDV · (T / Tm)^¼` (the fourth-power dose adds over
//!   repeated periods like the one measured), against 9.1 and 21 m/s^1.75.
//!
//! ```
//! use deltatwin::analysis::exposure::{DigitalWeighting, Weighting};
//! let w = DigitalWeighting::design(Weighting::Wk, 1024.0).unwrap();
//! let exact = Weighting::Wk.analogue_gain(8.0);
//! assert!((w.gain(8.0) / exact - 1.0).abs() < 1e-3);
//! assert!((exact - 1.036).abs() < 0.001); // ISO 2631-1 Table 3: Wk(8 Hz) = 1036/1000
//! ```

use nalgebra::Complex;
use serde::Serialize;
use std::f64::consts::{PI, SQRT_2};

/// Running-RMS integration time of ISO 2631-1 eq. 5 for the MTVV, s.
pub const RUNNING_RMS_TAU_S: f64 = 1.0;
/// Multiplying factor of the horizontal axes for health (ISO 2631-1 7.2.3; Directive
/// 2002/44/EC Annex B for a seated or standing worker).
pub const K_HORIZONTAL_HEALTH: f64 = 1.4;
/// Directive 2002/44/EC Art. 3: daily exposure action value, A(8), m/s².
pub const ACTION_VALUE_A8_MPS2: f64 = 0.5;
/// Directive 2002/44/EC Art. 3: daily exposure limit value, A(8), m/s².
pub const LIMIT_VALUE_A8_MPS2: f64 = 1.15;
/// Directive 2002/44/EC Art. 3: action value as a vibration dose value, m/s^1.75.
pub const ACTION_VALUE_VDV_MPS1_75: f64 = 9.1;
/// Directive 2002/44/EC Art. 3: limit value as a vibration dose value, m/s^1.75.
pub const LIMIT_VALUE_VDV_MPS1_75: f64 = 21.0;
/// Reference duration of the daily exposure A(8), h.
pub const REFERENCE_DURATION_H: f64 = 8.0;
/// Ratio of the lowest accepted sampling rate to the band limit f2 (see the module doc).
pub const MIN_RATE_OVER_F2: f64 = 2.5;

/// Errors of the exposure computations: each names the offending value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ExposureError {
    #[error(
        "sampling rate {fs_hz} Hz is too low for weighting {weighting:?}: at least {min_hz} Hz \
         (2.5 × its band limit {f2_hz} Hz) is needed"
    )]
    SampleRateTooLow {
        weighting: Weighting,
        fs_hz: f64,
        min_hz: f64,
        f2_hz: f64,
    },
    #[error("sampling rate {fs_hz} Hz is not a finite positive number")]
    BadSampleRate { fs_hz: f64 },
    #[error(
        "{samples} samples at {fs_hz} Hz ({duration_s} s) are shorter than the {needed_s} s \
         running-RMS window"
    )]
    TooShort {
        samples: usize,
        fs_hz: f64,
        duration_s: f64,
        needed_s: f64,
    },
    #[error("sample {index} of axis {axis} is {value}, not a finite number")]
    NonFiniteSample {
        axis: &'static str,
        index: usize,
        value: f64,
    },
    #[error("the axes differ in length: x {x}, y {y}, z {z} samples")]
    LengthMismatch { x: usize, y: usize, z: usize },
    #[error("exposure time {hours} h is not a finite positive number")]
    BadExposureTime { hours: f64 },
    #[error("measured duration {seconds} s is not a finite positive number")]
    BadMeasuredDuration { seconds: f64 },
    #[error(
        "the {section} section of {weighting:?} has no real magnitude-matched numerator at \
         {fs_hz} Hz"
    )]
    DesignFailed {
        weighting: Weighting,
        section: &'static str,
        fs_hz: f64,
    },
}

/// The frequency weightings of ISO 2631-1:1997 (Tables 3 and 4, Annex A).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
pub enum Weighting {
    /// Vertical (z) for health, comfort and perception, seated, standing, recumbent.
    Wk,
    /// Horizontal (x, y) for health, comfort and perception, seated and standing.
    Wd,
    /// Seat-back x.
    Wc,
    /// Rotational vibration.
    We,
    /// Motion sickness (vertical).
    Wf,
    /// Vertical under the head of a recumbent person.
    Wj,
}

/// Parameters of one weighting's analogue definition; `f64::INFINITY` stands for the table's ∞.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct WeightingParams {
    pub f1_hz: f64,
    pub f2_hz: f64,
    pub f3_hz: f64,
    pub f4_hz: f64,
    pub q4: f64,
    pub f5_hz: f64,
    pub q5: f64,
    pub f6_hz: f64,
    pub q6: f64,
}

impl Weighting {
    pub const ALL: [Weighting; 6] = [
        Weighting::Wk,
        Weighting::Wd,
        Weighting::Wc,
        Weighting::We,
        Weighting::Wf,
        Weighting::Wj,
    ];

    /// ISO 2631-1:1997 Annex A parameters (table in the module doc).
    pub fn params(self) -> WeightingParams {
        const INF: f64 = f64::INFINITY;
        let (f1_hz, f2_hz, f3_hz, f4_hz, q4, f5_hz, q5, f6_hz, q6) = match self {
            Weighting::Wk => (0.4, 100.0, 12.5, 12.5, 0.63, 2.37, 0.91, 3.35, 0.91),
            Weighting::Wd => (0.4, 100.0, 2.0, 2.0, 0.63, INF, 1.0, INF, 1.0),
            Weighting::Wc => (0.4, 100.0, 8.0, 8.0, 0.63, INF, 1.0, INF, 1.0),
            Weighting::We => (0.4, 100.0, 1.0, 1.0, 0.63, INF, 1.0, INF, 1.0),
            Weighting::Wf => (0.08, 0.63, INF, 0.25, 0.86, 0.0625, 0.80, 0.10, 0.80),
            Weighting::Wj => (0.4, 100.0, INF, INF, 1.0, 3.75, 0.91, 5.32, 0.91),
        };
        WeightingParams {
            f1_hz,
            f2_hz,
            f3_hz,
            f4_hz,
            q4,
            f5_hz,
            q5,
            f6_hz,
            q6,
        }
    }

    /// Nominal frequency range of the weighting, Hz: 0.5–80 Hz for the band-limited ones,
    /// 0.1–0.5 Hz for Wf (ISO 2631-1 Tables 3, 4 span; `1.25 f1 … 0.8 f2`).
    pub fn nominal_range_hz(self) -> (f64, f64) {
        let p = self.params();
        (1.25 * p.f1_hz, 0.8 * p.f2_hz)
    }

    /// The analogue sections of Annex A, in cascade order.
    pub fn analogue_sections(self) -> Vec<AnalogueSection> {
        let p = self.params();
        let w = |f: f64| 2.0 * PI * f;
        let (w1, w2) = (w(p.f1_hz), w(p.f2_hz));
        let mut s = vec![
            AnalogueSection {
                kind: SectionKind::HighPass,
                num: [1.0, 0.0, 0.0],
                den: [SQRT_2 * w1, w1 * w1],
            },
            AnalogueSection {
                kind: SectionKind::LowPass,
                num: [0.0, 0.0, w2 * w2],
                den: [SQRT_2 * w2, w2 * w2],
            },
        ];
        if p.f4_hz.is_finite() {
            let w4 = w(p.f4_hz);
            // (1 + s/ω3)/(1 + s/(Q4 ω4) + s²/ω4²), multiplied through by ω4².
            let n1 = if p.f3_hz.is_finite() {
                w4 * w4 / w(p.f3_hz)
            } else {
                0.0
            };
            s.push(AnalogueSection {
                kind: SectionKind::Transition,
                num: [0.0, n1, w4 * w4],
                den: [w4 / p.q4, w4 * w4],
            });
        }
        if p.f5_hz.is_finite() {
            let (w5, w6) = (w(p.f5_hz), w(p.f6_hz));
            // The (ω5/ω6)² factor cancels against the ω5², ω6² of clearing the fractions.
            s.push(AnalogueSection {
                kind: SectionKind::Step,
                num: [1.0, w5 / p.q5, w5 * w5],
                den: [w6 / p.q6, w6 * w6],
            });
        }
        s
    }

    /// Exact analogue frequency response `H(j2πf)` of Annex A.
    pub fn analogue_response(self, freq_hz: f64) -> Complex<f64> {
        self.analogue_sections()
            .iter()
            .map(|s| s.response(freq_hz))
            .product()
    }

    /// `|H(j2πf)|`, the weighting factor of ISO 2631-1 Tables 3 and 4.
    pub fn analogue_gain(self, freq_hz: f64) -> f64 {
        self.analogue_response(freq_hz).norm()
    }
}

/// The four factors of Annex A.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum SectionKind {
    HighPass,
    LowPass,
    Transition,
    Step,
}

impl SectionKind {
    fn name(self) -> &'static str {
        match self {
            SectionKind::HighPass => "band-limiting high-pass",
            SectionKind::LowPass => "band-limiting low-pass",
            SectionKind::Transition => "acceleration-velocity transition",
            SectionKind::Step => "upward step",
        }
    }
}

/// `(n2 s² + n1 s + n0) / (s² + d1 s + d0)`: `num = [n2, n1, n0]`, `den = [d1, d0]`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct AnalogueSection {
    pub kind: SectionKind,
    pub num: [f64; 3],
    pub den: [f64; 2],
}

impl AnalogueSection {
    pub fn response(&self, freq_hz: f64) -> Complex<f64> {
        let s = Complex::new(0.0, 2.0 * PI * freq_hz);
        let n = s * s * self.num[0] + s * self.num[1] + self.num[2];
        let d = s * s + s * self.den[0] + self.den[1];
        n / d
    }

    /// Natural (pole) frequency `√d0 / 2π`, Hz.
    pub fn pole_freq_hz(&self) -> f64 {
        self.den[1].sqrt() / (2.0 * PI)
    }
}

/// `(b0 + b1 z⁻¹ + b2 z⁻²) / (1 + a1 z⁻¹ + a2 z⁻²)`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Biquad {
    pub b: [f64; 3],
    pub a: [f64; 2],
}

impl Biquad {
    /// `H(e^{jω})` at `ω = 2π f / fs`.
    pub fn response(&self, freq_hz: f64, fs_hz: f64) -> Complex<f64> {
        let w = 2.0 * PI * freq_hz / fs_hz;
        let z1 = Complex::from_polar(1.0, -w);
        let z2 = z1 * z1;
        (z1 * self.b[1] + z2 * self.b[2] + self.b[0]) / (z1 * self.a[0] + z2 * self.a[1] + 1.0)
    }
}

/// The `z`-domain image of the root pair of `s² + c1 s + c0` under `z = e^{sT}`, as the
/// polynomial `1 + p1 z⁻¹ + p2 z⁻²`.
fn matched_pair(c1: f64, c0: f64, t_s: f64) -> [f64; 2] {
    let disc = c1 * c1 - 4.0 * c0;
    let re = -0.5 * c1;
    if disc < 0.0 {
        let r = (re * t_s).exp();
        let theta = 0.5 * (-disc).sqrt() * t_s;
        [-2.0 * r * theta.cos(), r * r]
    } else {
        let z1 = ((re + 0.5 * disc.sqrt()) * t_s).exp();
        let z2 = ((re - 0.5 * disc.sqrt()) * t_s).exp();
        [-(z1 + z2), z1 * z2]
    }
}

/// `|1 + p1 e^{-jω} + p2 e^{-2jω}|²`.
fn poly_gain2(p: [f64; 2], w: f64) -> f64 {
    let z1 = Complex::from_polar(1.0, -w);
    (z1 * p[0] + z1 * z1 * p[1] + 1.0).norm_sqr()
}

/// A weighting realised as cascaded second-order sections at `fs_hz`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DigitalWeighting {
    pub weighting: Weighting,
    pub fs_hz: f64,
    pub sections: Vec<Biquad>,
}

/// Lowest sampling rate accepted for `w`: `2.5 f2` (module doc).
pub fn min_sample_rate_hz(w: Weighting) -> f64 {
    MIN_RATE_OVER_F2 * w.params().f2_hz
}

impl DigitalWeighting {
    /// Designs the sections by the rule of the module doc.
    pub fn design(weighting: Weighting, fs_hz: f64) -> Result<Self, ExposureError> {
        if !(fs_hz.is_finite() && fs_hz > 0.0) {
            return Err(ExposureError::BadSampleRate { fs_hz });
        }
        let min_hz = min_sample_rate_hz(weighting);
        if fs_hz < min_hz {
            return Err(ExposureError::SampleRateTooLow {
                weighting,
                fs_hz,
                min_hz,
                f2_hz: weighting.params().f2_hz,
            });
        }
        let top_hz = weighting.nominal_range_hz().1;
        let sections = weighting
            .analogue_sections()
            .iter()
            .map(|s| design_section(weighting, s, fs_hz, top_hz))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(DigitalWeighting {
            weighting,
            fs_hz,
            sections,
        })
    }

    /// Digital frequency response at `freq_hz` (must be below Nyquist to mean anything).
    pub fn response(&self, freq_hz: f64) -> Complex<f64> {
        self.sections
            .iter()
            .map(|b| b.response(freq_hz, self.fs_hz))
            .product()
    }

    pub fn gain(&self, freq_hz: f64) -> f64 {
        self.response(freq_hz).norm()
    }

    /// Filters `x` from rest (zero initial state), direct form II transposed per section.
    pub fn filter(&self, x: &[f64]) -> Vec<f64> {
        let mut y = x.to_vec();
        for q in &self.sections {
            let (mut s1, mut s2) = (0.0, 0.0);
            for v in y.iter_mut() {
                let input = *v;
                let out = q.b[0] * input + s1;
                s1 = q.b[1] * input - q.a[0] * out + s2;
                s2 = q.b[2] * input - q.a[1] * out;
                *v = out;
            }
        }
        y
    }
}

fn design_section(
    weighting: Weighting,
    s: &AnalogueSection,
    fs_hz: f64,
    top_hz: f64,
) -> Result<Biquad, ExposureError> {
    let t_s = 1.0 / fs_hz;
    let a = matched_pair(s.den[0], s.den[1], t_s);
    let omega = |f: f64| 2.0 * PI * f / fs_hz;
    match s.kind {
        SectionKind::HighPass => {
            // Double zero at z = 1 (the image of s = 0); gain matched at Nyquist.
            let target = s.response(0.5 * fs_hz).norm();
            let g = target * poly_gain2(a, PI).sqrt() / 4.0;
            Ok(Biquad {
                b: [g, -2.0 * g, g],
                a,
            })
        }
        SectionKind::Step => {
            // Zeros matched like the poles; gain matched at DC, (ω5/ω6)².
            let n = s.num;
            let zb = matched_pair(n[1] / n[0], n[2] / n[0], t_s);
            let target = s.response(0.0).norm();
            let g = target * poly_gain2(a, 0.0).sqrt() / poly_gain2(zb, 0.0).sqrt();
            Ok(Biquad {
                b: [g, g * zb[0], g * zb[1]],
                a,
            })
        }
        SectionKind::LowPass | SectionKind::Transition => {
            // Match points far below Nyquist (ω ≪ 1) carry no information on B1, B2: |B|²
            // differs from B0 there by O(ω²) only, lost in rounding (the 2×2 system below is
            // singular to ω², since sin²ω → 4 sin²(ω/2)). Hence the pole frequency is raised to
            // at least 0.002 fs (ω ≥ 0.0126), and when the top of the nominal range lies under
            // 0.01 fs Nyquist itself is the third point (Vicanek's original choice; at such
            // rates the error left between the points is negligible anyway).
            let f0 = s.pole_freq_hz().clamp(0.002 * fs_hz, 0.4 * fs_hz);
            let mut fm = if s.pole_freq_hz() >= 0.75 * top_hz {
                0.45 * fs_hz
            } else if top_hz < 0.01 * fs_hz {
                0.5 * fs_hz
            } else {
                top_hz
            };
            if fm < 1.1 * f0 {
                fm = 0.5 * fs_hz;
            }
            // |B|² targets: |Ha|² |A|² at DC, f0 and fm.
            let target = |f: f64| s.response(f).norm_sqr() * poly_gain2(a, omega(f));
            let b0_sq = target(0.0);
            let phis = |f: f64| {
                let w = omega(f);
                let (c, sn) = ((0.5 * w).cos(), (0.5 * w).sin());
                (c * c, sn * sn, w.sin() * w.sin())
            };
            let (p0a, p1a, p2a) = phis(f0);
            let (p0b, p1b, p2b) = phis(fm);
            let ra = target(f0) - b0_sq * p0a;
            let rb = target(fm) - b0_sq * p0b;
            let det = p1a * p2b - p2a * p1b;
            let fail = ExposureError::DesignFailed {
                weighting,
                section: s.kind.name(),
                fs_hz,
            };
            if det.abs() < 1e-300 {
                return Err(fail);
            }
            let b1_sq = (ra * p2b - p2a * rb) / det;
            let b2_coef = (p1a * rb - ra * p1b) / det;
            let (w0, v0) = (b0_sq.sqrt(), b1_sq.max(0.0).sqrt());
            let sum = 0.5 * (w0 + v0);
            // A double zero (the low-pass at high rates tends to (1 + z⁻¹)²) has disc = 0 exactly;
            // rounding may take it a hair below, which is the same double zero.
            let mut disc = sum * sum + b2_coef;
            if disc < 0.0 && disc > -1e-9 * sum * sum {
                disc = 0.0;
            }
            if !(disc >= 0.0 && sum > 0.0) {
                return Err(fail);
            }
            let b0 = 0.5 * (sum + disc.sqrt());
            Ok(Biquad {
                b: [b0, 0.5 * (w0 - v0), -b2_coef / (4.0 * b0)],
                a,
            })
        }
    }
}

/// Root mean square of `x` (0 for an empty slice).
pub fn rms(x: &[f64]) -> f64 {
    if x.is_empty() {
        return 0.0;
    }
    (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt()
}

/// Crest factor `max|x| / rms(x)`; 0 for a silent signal.
pub fn crest_factor(x: &[f64]) -> f64 {
    let r = rms(x);
    if r == 0.0 {
        return 0.0;
    }
    x.iter().fold(0.0f64, |m, v| m.max(v.abs())) / r
}

/// Running RMS with linear integration over `tau_s` (ISO 2631-1 eq. 5), one value per sample
/// from the first full window on: `out[k]` covers samples `k ..= k + N − 1`, `N = round(τ fs)`.
pub fn running_rms(x: &[f64], fs_hz: f64, tau_s: f64) -> Vec<f64> {
    let n = ((tau_s * fs_hz).round() as usize).max(1);
    if x.len() < n {
        return Vec::new();
    }
    // A fresh sum every window block keeps the subtraction error from accumulating.
    let mut out = Vec::with_capacity(x.len() - n + 1);
    let mut sum: f64 = x[..n].iter().map(|v| v * v).sum();
    out.push((sum.max(0.0) / n as f64).sqrt());
    for k in 1..=(x.len() - n) {
        if k % n == 0 {
            sum = x[k..k + n].iter().map(|v| v * v).sum();
        } else {
            sum += x[k + n - 1] * x[k + n - 1] - x[k - 1] * x[k - 1];
        }
        out.push((sum.max(0.0) / n as f64).sqrt());
    }
    out
}

/// Maximum transient vibration value: the maximum of [`running_rms`] (ISO 2631-1 eq. 7).
pub fn mtvv(x: &[f64], fs_hz: f64, tau_s: f64) -> f64 {
    running_rms(x, fs_hz, tau_s).into_iter().fold(0.0, f64::max)
}

/// Vibration dose value `[∫ x⁴ dt]^¼`, m/s^1.75 for `x` in m/s² (ISO 2631-1 eq. 8).
pub fn vdv(x: &[f64], fs_hz: f64) -> f64 {
    (x.iter().map(|v| (v * v) * (v * v)).sum::<f64>() / fs_hz).powf(0.25)
}

/// Exposure metrics of one axis.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AxisExposure {
    pub axis: &'static str,
    pub weighting: Weighting,
    /// Multiplying factor for health and the directive (1.4 horizontal, 1 vertical).
    pub k_health: f64,
    pub unweighted_rms_mps2: f64,
    pub weighted_rms_mps2: f64,
    pub weighted_peak_mps2: f64,
    pub crest_factor: f64,
    pub mtvv_mps2: f64,
    pub vdv_mps1_75: f64,
}

impl AxisExposure {
    /// Weights `accel_mps2` with `weighting` at `fs_hz` and computes every metric.
    pub fn compute(
        axis: &'static str,
        weighting: Weighting,
        k_health: f64,
        accel_mps2: &[f64],
        fs_hz: f64,
    ) -> Result<(Self, Vec<f64>), ExposureError> {
        check_samples(axis, accel_mps2, fs_hz)?;
        let w = DigitalWeighting::design(weighting, fs_hz)?.filter(accel_mps2);
        let e = AxisExposure {
            axis,
            weighting,
            k_health,
            unweighted_rms_mps2: rms(accel_mps2),
            weighted_rms_mps2: rms(&w),
            weighted_peak_mps2: w.iter().fold(0.0f64, |m, v| m.max(v.abs())),
            crest_factor: crest_factor(&w),
            mtvv_mps2: mtvv(&w, fs_hz, RUNNING_RMS_TAU_S),
            vdv_mps1_75: vdv(&w, fs_hz),
        };
        Ok((e, w))
    }
}

fn check_samples(axis: &'static str, x: &[f64], fs_hz: f64) -> Result<(), ExposureError> {
    if !(fs_hz.is_finite() && fs_hz > 0.0) {
        return Err(ExposureError::BadSampleRate { fs_hz });
    }
    let needed = (RUNNING_RMS_TAU_S * fs_hz).round() as usize;
    if x.len() < needed.max(1) {
        return Err(ExposureError::TooShort {
            samples: x.len(),
            fs_hz,
            duration_s: x.len() as f64 / fs_hz,
            needed_s: RUNNING_RMS_TAU_S,
        });
    }
    if let Some((index, &value)) = x.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(ExposureError::NonFiniteSample { axis, index, value });
    }
    Ok(())
}

/// Daily exposure by the directive's rule for a seated or standing worker.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DailyExposure {
    pub exposure_h: f64,
    pub measured_s: f64,
    /// The axis whose `k · a_w` is the highest.
    pub governing_axis: &'static str,
    /// `max(1.4 a_wx, 1.4 a_wy, a_wz)`, m/s².
    pub governing_weighted_rms_mps2: f64,
    /// `A(8) = governing a_w · √(T / 8 h)`, m/s².
    pub a8_mps2: f64,
    pub action_value_a8_mps2: f64,
    pub limit_value_a8_mps2: f64,
    pub a8_above_action: bool,
    pub a8_above_limit: bool,
    /// Axis of `max(1.4 VDVx, 1.4 VDVy, VDVz)`.
    pub vdv_governing_axis: &'static str,
    /// `max(1.4 VDVx, 1.4 VDVy, VDVz)` over the measured duration, m/s^1.75.
    pub vdv_measured_mps1_75: f64,
    /// The measured VDV extrapolated to the exposure time, `VDV (T / Tm)^¼`, m/s^1.75.
    pub vdv_daily_mps1_75: f64,
    pub action_value_vdv_mps1_75: f64,
    pub limit_value_vdv_mps1_75: f64,
    pub vdv_above_action: bool,
    pub vdv_above_limit: bool,
}

/// `A(8) = a_w √(T / 8 h)` for an exposure of `exposure_h` hours.
pub fn a8_mps2(weighted_rms_mps2: f64, exposure_h: f64) -> Result<f64, ExposureError> {
    check_hours(exposure_h)?;
    Ok(weighted_rms_mps2 * (exposure_h / REFERENCE_DURATION_H).sqrt())
}

fn check_hours(hours: f64) -> Result<(), ExposureError> {
    if hours.is_finite() && hours > 0.0 {
        Ok(())
    } else {
        Err(ExposureError::BadExposureTime { hours })
    }
}

fn governing(axes: &[AxisExposure], value: impl Fn(&AxisExposure) -> f64) -> (&'static str, f64) {
    axes.iter()
        .map(|a| (a.axis, a.k_health * value(a)))
        .fold(
            ("z", f64::NEG_INFINITY),
            |m, c| if c.1 > m.1 { c } else { m },
        )
}

impl DailyExposure {
    /// The directive's daily values from per-axis metrics over `measured_s`.
    pub fn from_axes(
        axes: &[AxisExposure],
        measured_s: f64,
        exposure_h: f64,
    ) -> Result<Self, ExposureError> {
        check_hours(exposure_h)?;
        if !(measured_s.is_finite() && measured_s > 0.0) {
            return Err(ExposureError::BadMeasuredDuration {
                seconds: measured_s,
            });
        }
        let (governing_axis, aw) = governing(axes, |a| a.weighted_rms_mps2);
        let (vdv_governing_axis, vdv_m) = governing(axes, |a| a.vdv_mps1_75);
        let a8 = a8_mps2(aw, exposure_h)?;
        let vdv_daily = vdv_m * (exposure_h * 3600.0 / measured_s).powf(0.25);
        Ok(DailyExposure {
            exposure_h,
            measured_s,
            governing_axis,
            governing_weighted_rms_mps2: aw,
            a8_mps2: a8,
            action_value_a8_mps2: ACTION_VALUE_A8_MPS2,
            limit_value_a8_mps2: LIMIT_VALUE_A8_MPS2,
            a8_above_action: a8 > ACTION_VALUE_A8_MPS2,
            a8_above_limit: a8 > LIMIT_VALUE_A8_MPS2,
            vdv_governing_axis,
            vdv_measured_mps1_75: vdv_m,
            vdv_daily_mps1_75: vdv_daily,
            action_value_vdv_mps1_75: ACTION_VALUE_VDV_MPS1_75,
            limit_value_vdv_mps1_75: LIMIT_VALUE_VDV_MPS1_75,
            vdv_above_action: vdv_daily > ACTION_VALUE_VDV_MPS1_75,
            vdv_above_limit: vdv_daily > LIMIT_VALUE_VDV_MPS1_75,
        })
    }
}

/// Whole-body exposure of a person standing on the measured surface.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StandingExposure {
    pub fs_hz: f64,
    pub samples: usize,
    pub duration_s: f64,
    pub running_rms_tau_s: f64,
    /// x, y (Wd, k = 1.4) and z (Wk, k = 1).
    pub axes: Vec<AxisExposure>,
    /// `(1.4² a_wx² + 1.4² a_wy² + a_wz²)^½` (ISO 2631-1 eq. 10, health factors), m/s².
    pub vector_sum_health_mps2: f64,
    /// `(a_wx² + a_wy² + a_wz²)^½` (eq. 10, comfort factors of a standing person), m/s².
    pub vector_sum_comfort_mps2: f64,
    pub daily: DailyExposure,
}

/// Weighted time histories of the three axes (m/s²), as [`assess_standing`] computed them.
#[derive(Clone, Debug, PartialEq)]
pub struct WeightedHistories {
    pub x_mps2: Vec<f64>,
    pub y_mps2: Vec<f64>,
    pub z_mps2: Vec<f64>,
}

/// ISO 2631-1 exposure of a standing person from the floor accelerations (x, y horizontal, z
/// vertical, m/s²) sampled at `fs_hz`, with the directive's daily values for `exposure_h` hours.
pub fn assess_standing(
    x_mps2: &[f64],
    y_mps2: &[f64],
    z_mps2: &[f64],
    fs_hz: f64,
    exposure_h: f64,
) -> Result<(StandingExposure, WeightedHistories), ExposureError> {
    if x_mps2.len() != y_mps2.len() || x_mps2.len() != z_mps2.len() {
        return Err(ExposureError::LengthMismatch {
            x: x_mps2.len(),
            y: y_mps2.len(),
            z: z_mps2.len(),
        });
    }
    check_hours(exposure_h)?;
    let k = K_HORIZONTAL_HEALTH;
    let (ex, wx) = AxisExposure::compute("x", Weighting::Wd, k, x_mps2, fs_hz)?;
    let (ey, wy) = AxisExposure::compute("y", Weighting::Wd, k, y_mps2, fs_hz)?;
    let (ez, wz) = AxisExposure::compute("z", Weighting::Wk, 1.0, z_mps2, fs_hz)?;
    let axes = vec![ex, ey, ez];
    let sum = |k: [f64; 3]| {
        axes.iter()
            .zip(k)
            .map(|(a, k)| (k * a.weighted_rms_mps2).powi(2))
            .sum::<f64>()
            .sqrt()
    };
    let duration_s = x_mps2.len() as f64 / fs_hz;
    let daily = DailyExposure::from_axes(&axes, duration_s, exposure_h)?;
    let e = StandingExposure {
        fs_hz,
        samples: x_mps2.len(),
        duration_s,
        running_rms_tau_s: RUNNING_RMS_TAU_S,
        vector_sum_health_mps2: sum([k, k, 1.0]),
        vector_sum_comfort_mps2: sum([1.0, 1.0, 1.0]),
        axes,
        daily,
    };
    Ok((
        e,
        WeightedHistories {
            x_mps2: wx,
            y_mps2: wy,
            z_mps2: wz,
        },
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_weighting_designs_at_the_lowest_rate_and_far_above() {
        for w in Weighting::ALL {
            for fs in [min_sample_rate_hz(w), 1024.0, 48_000.0] {
                let d = DigitalWeighting::design(w, fs).unwrap();
                let (lo, hi) = w.nominal_range_hz();
                let f = (lo * hi).sqrt();
                let db = 20.0 * (d.gain(f) / w.analogue_gain(f)).log10();
                assert!(db.abs() < 0.5, "{w:?} at {fs} Hz: {db} dB at {f} Hz");
            }
        }
    }

    #[test]
    fn too_low_a_rate_is_refused() {
        let e = DigitalWeighting::design(Weighting::Wk, 200.0).unwrap_err();
        assert!(matches!(e, ExposureError::SampleRateTooLow { min_hz, .. } if min_hz == 250.0));
    }
}
