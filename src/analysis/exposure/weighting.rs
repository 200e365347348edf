//! The ISO 2631-1 frequency weightings (Tables 3 and 4, Annex A): their analogue definition and
//! their realisation as cascaded biquads at the signal's rate (the design choice is argued in
//! the parent module's doc). Pure: nalgebra's complex numbers only.

use super::{ExposureError, MIN_RATE_OVER_F2};
use nalgebra::Complex;
use serde::Serialize;
use std::f64::consts::{PI, SQRT_2};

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
