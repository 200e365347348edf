//! A rubber's hysteretic damping as a generalised Maxwell (Prony) series (issue 14 item 1,
//! "hysteretic feet"; thesis 2.3: seven rubber feet, no damping data).
//!
//! Owns: the fit of a constant loss factor `η` over a band by an equilibrium spring `k∞` in
//! parallel with Maxwell branches (spring `k_b` in series with a damper `c_b = k_b τ_b`,
//! `τ_b = 1/(2π f_b)`), and the series' complex stiffness. Pure: nalgebra only; the rapier twin
//! ([`crate::sim`]) steps the branches, the linear model carries them as leaky integrators.
//!
//! Why a series and not `k (1 + iη)`: a constant complex stiffness is not causal, so it has no
//! time-domain form a simulation can step; a series of relaxations is causal and holds `η`
//! within a few per cent over the band of its relaxation frequencies (one per decade: ±5 %
//! over 3–300 Hz). Kramers–Kronig then makes the storage stiffness rise with frequency (≈ +9 %
//! from 25 to 100 Hz at η = 0.1), as a rubber's does; the stiffness the model file states is the
//! storage stiffness at its reference frequency.
//!
//! The fit: with `k∞ = 1`, least squares over 60 log-spaced frequencies from the first to the
//! last relaxation frequency of `K''(f) − η K'(f) = 0` (linear in the `k_b`), then every
//! stiffness scaled so that `K'(f_ref) = 1`.

use nalgebra::{Complex, DMatrix, DVector};
use thiserror::Error;

/// Errors of the fit.
#[derive(Debug, Error, PartialEq)]
pub enum RubberError {
    #[error(
        "relaxation frequencies {freqs_hz:?} Hz: expected at least one, finite, > 0 and increasing"
    )]
    BadFrequencies { freqs_hz: Vec<f64> },
    #[error("loss factor {loss_factor}: expected finite, > 0 and < 1")]
    BadLossFactor { loss_factor: f64 },
    #[error("reference frequency {freq_hz} Hz: expected finite and > 0")]
    BadReference { freq_hz: f64 },
    #[error(
        "loss factor {loss_factor} over {freqs_hz:?} Hz: the fit needs a branch of stiffness {stiffness}, expected > 0 (space the relaxation frequencies about a decade apart)"
    )]
    NegativeBranch {
        loss_factor: f64,
        freqs_hz: Vec<f64>,
        stiffness: f64,
    },
}

/// One Maxwell branch: its spring relative to the storage stiffness at the reference frequency
/// and its relaxation frequency `1/(2π τ)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MaxwellBranch {
    pub stiffness_ratio: f64,
    pub relaxation_frequency_hz: f64,
}

impl MaxwellBranch {
    /// `τ = c_b / k_b`, s.
    pub fn relaxation_time_s(&self) -> f64 {
        1.0 / (std::f64::consts::TAU * self.relaxation_frequency_hz)
    }
}

/// The series, every stiffness relative to the storage stiffness at the reference frequency.
#[derive(Debug, Clone, PartialEq)]
pub struct MaxwellSeries {
    /// `k∞ / K'(f_ref)`: the static stiffness.
    pub equilibrium_ratio: f64,
    pub branches: Vec<MaxwellBranch>,
}

const FIT_POINTS: usize = 60;

impl MaxwellSeries {
    /// The series holding loss factor `loss_factor` over `relaxation_hz` (see the module doc),
    /// normalised at `reference_hz`.
    pub fn constant_loss(
        loss_factor: f64,
        reference_hz: f64,
        relaxation_hz: &[f64],
    ) -> Result<Self, RubberError> {
        check(loss_factor, reference_hz, relaxation_hz)?;
        let (lo, hi) = (relaxation_hz[0], relaxation_hz[relaxation_hz.len() - 1]);
        let n = relaxation_hz.len();
        let points = if n == 1 { 1 } else { FIT_POINTS };
        let mut a = DMatrix::zeros(points, n);
        let mut b = DVector::zeros(points);
        for k in 0..points {
            let f = if points == 1 {
                lo
            } else {
                lo * (hi / lo).powf(k as f64 / (points - 1) as f64)
            };
            for (j, fb) in relaxation_hz.iter().enumerate() {
                let (storage, loss) = branch_parts(f / fb);
                a[(k, j)] = loss - loss_factor * storage;
            }
            b[k] = loss_factor;
        }
        // Normal equations: n ≤ a handful of well-separated branches, well conditioned.
        let k_b = (a.transpose() * &a)
            .cholesky()
            .map(|c| c.solve(&(a.transpose() * b)))
            .ok_or_else(|| RubberError::BadFrequencies {
                freqs_hz: relaxation_hz.to_vec(),
            })?;
        if let Some(&bad) = k_b.iter().find(|k| k.is_nan() || **k <= 0.0) {
            return Err(RubberError::NegativeBranch {
                loss_factor,
                freqs_hz: relaxation_hz.to_vec(),
                stiffness: bad,
            });
        }
        let unscaled = Self {
            equilibrium_ratio: 1.0,
            branches: relaxation_hz
                .iter()
                .zip(k_b.iter())
                .map(|(&f, &k)| MaxwellBranch {
                    stiffness_ratio: k,
                    relaxation_frequency_hz: f,
                })
                .collect(),
        };
        let scale = 1.0 / unscaled.complex_ratio(reference_hz).re;
        Ok(Self {
            equilibrium_ratio: scale,
            branches: unscaled
                .branches
                .iter()
                .map(|b| MaxwellBranch {
                    stiffness_ratio: b.stiffness_ratio * scale,
                    ..*b
                })
                .collect(),
        })
    }

    /// The complex stiffness `K*(f)` relative to the storage stiffness at the reference.
    pub fn complex_ratio(&self, freq_hz: f64) -> Complex<f64> {
        self.branches
            .iter()
            .fold(Complex::new(self.equilibrium_ratio, 0.0), |acc, b| {
                let (storage, loss) = branch_parts(freq_hz / b.relaxation_frequency_hz);
                acc + Complex::new(storage, loss) * b.stiffness_ratio
            })
    }

    /// The loss factor `K''/K'` at `freq_hz`.
    pub fn loss_factor(&self, freq_hz: f64) -> f64 {
        let k = self.complex_ratio(freq_hz);
        k.im / k.re
    }

    /// The stiffness at infinite frequency `k∞ + Σ k_b`, relative: what the branches' springs
    /// and the equilibrium spring give before any damper moves.
    pub fn instantaneous_ratio(&self) -> f64 {
        self.equilibrium_ratio + self.branches.iter().map(|b| b.stiffness_ratio).sum::<f64>()
    }
}

/// Storage and loss parts of a unit Maxwell branch at `x = f / f_b`: `x²/(1+x²)`, `x/(1+x²)`.
fn branch_parts(x: f64) -> (f64, f64) {
    let d = 1.0 + x * x;
    (x * x / d, x / d)
}

fn check(loss_factor: f64, reference_hz: f64, relaxation_hz: &[f64]) -> Result<(), RubberError> {
    if !(loss_factor.is_finite() && loss_factor > 0.0 && loss_factor < 1.0) {
        return Err(RubberError::BadLossFactor { loss_factor });
    }
    if !(reference_hz.is_finite() && reference_hz > 0.0) {
        return Err(RubberError::BadReference {
            freq_hz: reference_hz,
        });
    }
    let increasing = relaxation_hz.windows(2).all(|w| w[1] > w[0]);
    let valid = relaxation_hz.iter().all(|f| f.is_finite() && *f > 0.0);
    if relaxation_hz.is_empty() || !increasing || !valid {
        return Err(RubberError::BadFrequencies {
            freqs_hz: relaxation_hz.to_vec(),
        });
    }
    Ok(())
}
