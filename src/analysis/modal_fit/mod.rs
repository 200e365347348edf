//! # Modal parameter estimation from FRFs (issue 12 item 4; thesis 3.1, the EMA of the shaker)
//!
//! Owns: the FRF data set a fit reads ([`FrfSet`]: one frequency grid, named channels, each a
//! response / reference pair; the CSV reader of `deltatwin modal fit` and a UFF 58 reader both
//! produce it), the least-squares complex-frequency estimator ([`lscf`]: poles for a range of
//! model orders; [`plscf`], its poly-reference variant), the stabilisation test and the selection of stable poles
//! ([`stabilisation`]), least-squares residues with lower and upper residual terms ([`lsfd`]),
//! and the modal assurance criterion ([`mac()`]). [`fit`] runs the chain.
//!
//! It may use: nalgebra (normal equations, Cholesky, companion eigenvalues, SVD), serde,
//! thiserror. Pure: no file access, no plotting (the stabilisation diagram is drawn by
//! `report::modal_fit`).
//!
//! Method (after Guillaume, Verboven, Vanlanduit, Van der Auweraer, Peeters, "A poly-reference
//! implementation of the least-squares complex frequency-domain estimator", IMAC 2003, and
//! Peeters et al., "The PolyMAX frequency-domain method", Shock and Vibration 11, 2004; the
//! structure of the chain — z-domain basis, per-order poles, stabilisation by frequency and
//! damping, LSFD with residual terms — follows sdypy-EMA's `lscf`, `_stabilization` and `LSFD`,
//! <https://github.com/sdypy/sdypy-EMA>, read for its design, not copied):
//!
//! - Common-denominator model in the z-domain, `H_o(ω) ≈ N_o(Ω) / D(Ω)`, `Ω = exp(−iωΔt)`,
//!   `Δt = 1 / (2 f_max)` (the band maps onto the upper half of the unit circle, which keeps the
//!   normal equations well conditioned), real polynomial coefficients of degree `p` (the model
//!   order). The weighted equation error `W_o (N_o − H_o D)`, `W_o = 1 / rms|H_o|` (channels in
//!   different units count alike), gives per channel the blocks `R_o`, `S_o`, `T_o` of the
//!   normal equations; the numerators are eliminated, `M = Σ_o (T_o − S_oᵀ R_o⁻¹ S_o)`, and the
//!   denominator solves `M α = 0` with `α_p = 1`. Each root `z` of `D` is a pole
//!   `λ = −ln z / Δt`; the physical ones (Im λ > 0, Re λ < 0, in the band) are kept.
//! - Per pole, the numerators at the root give the residue vector over the channels (shape
//!   × participation, up to a factor common to all channels), used by the stabilisation test
//!   as the pole's vector.
//! - Stabilisation ([`StabilityThresholds`], defaults as in PolyMAX practice and sdypy-EMA's
//!   `select_closest_poles`): a pole is stable against the previous order when a pole there is
//!   within 1 % in frequency, 5 % in damping ratio (and, when required, has a vector MAC
//!   ≥ 0.98: off by default, see [`StabilityThresholds::require_vector`]). A pole is selected
//!   when it has been stable over at least [`StabilityThresholds::min_stable_orders`]
//!   consecutive orders; poles of different orders within the frequency and damping
//!   tolerances are one mode (the highest order's is kept).
//! - LSFD: for the selected poles, per channel, real unknowns `A_r` (complex residues of the
//!   displacement form), lower residual `L/(iω)²` and upper residual `U` (both complex), the FRF
//!   kind's factor `(iω)^k` applied (receptance 0, mobility 1, accelerance 2):
//!   `H(ω) = (iω)^k [Σ_r A_r/(iω − λ_r) + Ā_r/(iω − λ̄_r) + L/(iω)² + U]`.
//!
//! A scalar common denominator returns exactly repeated poles as one, and nearly repeated ones
//! (the twin's pitch pairs, 0.01–0.13 % apart, heavily damped) merged or not at all on the
//! twin's FRFs. The poly-reference variant ([`plscf`], [`FitOptions::poly_reference`]: a matrix
//! denominator over the references) separates them; it needs at least as many responses as
//! references (a right matrix fraction with more references than responses is
//! over-parametrised), each (response, reference) pair once. Two poles of a pair selected
//! from different orders within 1 % are still taken as one ([`select`]), and LSFD splits a near
//! pair's residues poorly (their single-mode shapes are not reliable, the pair's sum is).

mod lscf;
mod lsfd;
mod mac;
mod plscf;
mod stabilisation;

pub use lscf::{OrderPoles, Pole, lscf};
pub use lsfd::{Residues, lsfd, lsfd_with_participation, synthesize};
pub use mac::{mac, mac_matrix, subspace_mac};
pub use plscf::{plscf, reference_grid};
pub use stabilisation::{
    PoleStatus, SelectedPole, Stabilisation, StabilityThresholds, select, stabilise,
};

use nalgebra::Complex;
use serde::Serialize;
use thiserror::Error;

/// Fewest frequency lines a fit accepts.
pub const MIN_LINES: usize = 8;

/// Errors of the modal fit; every variant names the offending value.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ModalFitError {
    #[error("{lines} frequency lines, need at least {min}")]
    TooFewLines { lines: usize, min: usize },
    #[error(
        "frequency {freq_hz} Hz at line {line} must be finite, ≥ 0 and above the previous line"
    )]
    BadFrequency { line: usize, freq_hz: f64 },
    #[error("channel `{channel}` has {values} values for {lines} frequency lines")]
    ChannelLength {
        channel: String,
        values: usize,
        lines: usize,
    },
    #[error("channel `{channel}` value at line {line} is not finite ({re} + {im} i)")]
    NotFinite {
        channel: String,
        line: usize,
        re: f64,
        im: f64,
    },
    #[error("the FRF set has no channel")]
    NoChannel,
    #[error(
        "band [{lo_hz}, {hi_hz}] Hz is reversed, not finite or holds {lines} lines (need {min})"
    )]
    Band {
        lo_hz: f64,
        hi_hz: f64,
        lines: usize,
        min: usize,
    },
    #[error("model order {max_order} must be ≥ 2 and below the {lines} lines of the band")]
    Order { max_order: usize, lines: usize },
    #[error("every channel is zero in the band")]
    AllZero,
    #[error("the normal equations are singular at model order {order}")]
    Singular { order: usize },
    #[error(
        "poly-reference fit: no channel for response `{response}` and reference `{reference}` (every response needs every reference)"
    )]
    IncompleteGrid { response: String, reference: String },
    #[error(
        "poly-reference fit: channel `{channel}` appears twice (each response and reference once)"
    )]
    DuplicateChannel { channel: String },
    #[error(
        "poly-reference fit: {references} references for {responses} responses (need at most as many references as responses; the scalar fit takes any)"
    )]
    TooManyReferences { references: usize, responses: usize },
    #[error("vectors of lengths {a_len} and {b_len} cannot be compared")]
    LengthMismatch { a_len: usize, b_len: usize },
}

/// What an FRF measures per unit input: displacement, velocity or acceleration.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum FrfKind {
    #[default]
    Receptance,
    Mobility,
    Accelerance,
}

impl FrfKind {
    /// The power of `iω` relating this kind to the receptance.
    pub fn power(self) -> i32 {
        match self {
            FrfKind::Receptance => 0,
            FrfKind::Mobility => 1,
            FrfKind::Accelerance => 2,
        }
    }
}

/// One FRF: a response per reference, on the set's grid.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FrfChannel {
    /// Response name (a CSV column name, a UFF node and direction).
    pub response: String,
    /// Reference (input) name; empty when the source has none.
    pub reference: String,
    pub values: Vec<Complex<f64>>,
}

impl FrfChannel {
    /// `response` or `response/reference`.
    pub fn name(&self) -> String {
        if self.reference.is_empty() {
            self.response.clone()
        } else {
            format!("{}/{}", self.response, self.reference)
        }
    }
}

/// FRFs on one frequency grid (strictly increasing, not necessarily uniform).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FrfSet {
    pub freq_hz: Vec<f64>,
    pub kind: FrfKind,
    pub channels: Vec<FrfChannel>,
}

impl FrfSet {
    /// A checked set: ≥ [`MIN_LINES`] lines, frequencies finite, ≥ 0, strictly increasing,
    /// every channel one finite value per line (lines counted from 0).
    pub fn new(
        freq_hz: Vec<f64>,
        kind: FrfKind,
        channels: Vec<FrfChannel>,
    ) -> Result<Self, ModalFitError> {
        if freq_hz.len() < MIN_LINES {
            return Err(ModalFitError::TooFewLines {
                lines: freq_hz.len(),
                min: MIN_LINES,
            });
        }
        for (line, &f) in freq_hz.iter().enumerate() {
            let prev_ok = line == 0 || f > freq_hz[line - 1];
            if !(f.is_finite() && f >= 0.0 && prev_ok) {
                return Err(ModalFitError::BadFrequency { line, freq_hz: f });
            }
        }
        if channels.is_empty() {
            return Err(ModalFitError::NoChannel);
        }
        for c in &channels {
            if c.values.len() != freq_hz.len() {
                return Err(ModalFitError::ChannelLength {
                    channel: c.name(),
                    values: c.values.len(),
                    lines: freq_hz.len(),
                });
            }
            if let Some((line, v)) = c
                .values
                .iter()
                .enumerate()
                .find(|(_, v)| !(v.re.is_finite() && v.im.is_finite()))
            {
                return Err(ModalFitError::NotFinite {
                    channel: c.name(),
                    line,
                    re: v.re,
                    im: v.im,
                });
            }
        }
        Ok(Self {
            freq_hz,
            kind,
            channels,
        })
    }

    /// Indices of the lines inside `band_hz` (inclusive; the whole grid if `None`).
    pub fn band_lines(&self, band_hz: Option<[f64; 2]>) -> Result<Vec<usize>, ModalFitError> {
        let [lo, hi] = band_hz.unwrap_or([self.freq_hz[0], self.freq_hz[self.freq_hz.len() - 1]]);
        let lines: Vec<usize> = (0..self.freq_hz.len())
            .filter(|&k| self.freq_hz[k] >= lo && self.freq_hz[k] <= hi)
            .collect();
        if !(lo.is_finite() && hi.is_finite() && hi > lo && lines.len() >= MIN_LINES) {
            return Err(ModalFitError::Band {
                lo_hz: lo,
                hi_hz: hi,
                lines: lines.len(),
                min: MIN_LINES,
            });
        }
        Ok(lines)
    }
}

/// Settings of a fit.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FitOptions {
    /// Band fitted, Hz (`None`: the whole grid).
    pub band_hz: Option<[f64; 2]>,
    /// Highest model order (denominator degree; the orders 2, 4, …, max are computed).
    pub max_order: usize,
    pub thresholds: StabilityThresholds,
    /// The poles from the poly-reference estimator ([`plscf`]: a matrix denominator over the
    /// references, which separates repeated poles; the channels must form a complete response
    /// × reference grid) instead of the common scalar denominator ([`lscf`]).
    pub poly_reference: bool,
}

impl Default for FitOptions {
    fn default() -> Self {
        Self {
            band_hz: None,
            max_order: 40,
            thresholds: StabilityThresholds::default(),
            poly_reference: false,
        }
    }
}

/// One identified mode.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FittedMode {
    /// Natural frequency |λ|/2π, Hz.
    pub freq_hz: f64,
    /// −Re λ / |λ|.
    pub damping_ratio: f64,
    /// The pole λ, rad/s.
    pub pole: Complex<f64>,
    /// Model order it was taken from, and the consecutive lower orders it is stable over.
    pub order: usize,
    pub stable_orders: usize,
    /// Residue per channel (order of [`FrfSet::channels`]; displacement form, see the module
    /// doc): the mode shape times the reference's participation.
    pub residues: Vec<Complex<f64>>,
}

/// The outcome of [`fit`].
#[derive(Debug, Clone, Serialize)]
pub struct ModalFit {
    pub options: FitOptions,
    /// The band actually fitted (the first and last line inside the requested band), Hz.
    pub band_hz: [f64; 2],
    pub lines: usize,
    pub modes: Vec<FittedMode>,
    pub stabilisation: Stabilisation,
    /// Whether the residues were fitted with the poles' participations
    /// ([`lsfd_with_participation`]: the poly-reference fit when every selected pole has one)
    /// or channel by channel ([`lsfd`]).
    pub residues_with_participation: bool,
    /// Lower and upper residual terms per channel.
    pub lower_residual: Vec<Complex<f64>>,
    pub upper_residual: Vec<Complex<f64>>,
    /// ‖H − Ĥ‖ / ‖H‖ per channel over the band (0 for an all-zero channel).
    pub relative_error: Vec<f64>,
}

/// The whole chain: LSCF poles for orders 2…max, stabilisation, selection, LSFD residues.
pub fn fit(set: &FrfSet, options: &FitOptions) -> Result<ModalFit, ModalFitError> {
    let lines = set.band_lines(options.band_hz)?;
    let orders = if options.poly_reference {
        plscf(set, &lines, options.max_order)?
    } else {
        lscf(set, &lines, options.max_order)?
    };
    let stab = stabilise(orders, &options.thresholds);
    let selected = select(&stab, &options.thresholds);
    let poles: Vec<Complex<f64>> = selected.iter().map(|p| p.pole).collect();
    // The poly-reference fit's residues take its participations (a repeated pair's shapes);
    // the scalar fit's are fitted channel by channel.
    let with_participation = options.poly_reference
        && !selected.is_empty()
        && selected
            .iter()
            .all(|p| p.participation.len() == set.channels.len());
    let res = if with_participation {
        let parts: Vec<Vec<Complex<f64>>> =
            selected.iter().map(|p| p.participation.clone()).collect();
        lsfd_with_participation(set, &lines, &poles, &parts, &reference_grid(set)?)?
    } else {
        lsfd(set, &lines, &poles)?
    };
    let modes = selected
        .iter()
        .enumerate()
        .map(|(r, p)| FittedMode {
            freq_hz: p.freq_hz,
            damping_ratio: p.damping_ratio,
            pole: p.pole,
            order: p.order,
            stable_orders: p.stable_orders,
            residues: res.residues.iter().map(|ch| ch[r]).collect(),
        })
        .collect();
    Ok(ModalFit {
        options: options.clone(),
        band_hz: [set.freq_hz[lines[0]], set.freq_hz[lines[lines.len() - 1]]],
        lines: lines.len(),
        modes,
        stabilisation: stab,
        residues_with_participation: with_participation,
        lower_residual: res.lower,
        upper_residual: res.upper,
        relative_error: res.relative_error,
    })
}

/// Natural frequency (Hz) and damping ratio of a pole (rad/s).
pub fn pole_freq_damping(pole: Complex<f64>) -> (f64, f64) {
    let w = pole.norm();
    (
        w / std::f64::consts::TAU,
        if w > 0.0 { -pole.re / w } else { 0.0 },
    )
}

/// The pole of a natural frequency (Hz) and damping ratio (upper half plane).
pub fn pole_from(freq_hz: f64, damping_ratio: f64) -> Complex<f64> {
    let w = std::f64::consts::TAU * freq_hz;
    Complex::new(
        -damping_ratio * w,
        w * (1.0 - damping_ratio * damping_ratio).max(0.0).sqrt(),
    )
}
