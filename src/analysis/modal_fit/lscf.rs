//! The least-squares complex-frequency estimator (common denominator, real coefficients,
//! z-domain basis `Ω = exp(−iωΔt)`, `Δt = 1/(2 f_max)`): poles for the model orders 2, 4, …,
//! max. See the module doc of [`super`] for the equations.
//!
//! The normal-equation blocks are Toeplitz in the lag `j − i` (their entries are sums of
//! `exp(−i ω Δt (j − i))` over the lines), so each is built from one sequence of lags per
//! channel, computed once for the highest order; every order then takes the leading blocks.

use super::{FrfSet, ModalFitError, pole_freq_damping};
use nalgebra::{Complex, DMatrix, DVector};
use serde::Serialize;

/// One pole of one model order.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Pole {
    /// λ, rad/s (upper half plane).
    pub pole: Complex<f64>,
    pub freq_hz: f64,
    pub damping_ratio: f64,
    /// Per channel the pole's vector for the stabilisation's MAC: the scalar fit's numerators at
    /// the root (the residue vector up to a common factor); the poly-reference fit's mode
    /// shape `N_o(z) v`, repeated over each response's channels. Not serialised (channels ×
    /// poles × orders).
    #[serde(skip)]
    pub vector: Vec<Complex<f64>>,
    /// Per channel the pole's participation: the poly-reference fit's left null vector of its
    /// matrix denominator at the root, `wᵀ D(z) = 0`, over each response's references (0 on
    /// the channels of a reference that excites nothing); the residue of channel `(o, r)` is
    /// `ψ_o w_r` (PolyMAX's residue form). Empty for the scalar fit.
    #[serde(skip)]
    pub participation: Vec<Complex<f64>>,
}

/// The physical poles of one model order, ascending in frequency.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OrderPoles {
    pub order: usize,
    pub poles: Vec<Pole>,
}

/// Lag sequences of the normal equations (see the module doc).
struct Lags {
    /// Σ_k cos(x_k d), d = 0..=P.
    r: Vec<f64>,
    /// Σ_o Σ_k w_o |H_o|² cos(x_k d), d = 0..=P (weights included; only the sum over the
    /// channels enters M).
    t: Vec<f64>,
    /// Per channel: −Re Σ_k H e^{−i x_k d}, d = −P..=P (index d + P).
    s: Vec<Vec<f64>>,
    /// Per channel weight 1/mean|H|² (0 for a channel of rounding noise or zeros).
    w: Vec<f64>,
}

fn lags(set: &FrfSet, lines: &[usize], x: &[f64], max_order: usize) -> Lags {
    let p = max_order;
    let (cos, sin): (Vec<Vec<f64>>, Vec<Vec<f64>>) = x
        .iter()
        .map(|&xk| {
            (0..=p)
                .map(|d| ((xk * d as f64).cos(), (xk * d as f64).sin()))
                .unzip()
        })
        .unzip();
    let r: Vec<f64> = (0..=p)
        .map(|d| cos.iter().map(|c| c[d]).sum::<f64>())
        .collect();
    let mean_square: Vec<f64> = set
        .channels
        .iter()
        .map(|ch| lines.iter().map(|&k| ch.values[k].norm_sqr()).sum::<f64>() / lines.len() as f64)
        .collect();
    let top = mean_square.iter().cloned().fold(0.0, f64::max);
    let mut t = vec![0.0; p + 1];
    let mut s = Vec::new();
    let mut w = Vec::new();
    for (ch, &ms) in set.channels.iter().zip(&mean_square) {
        // A channel whose RMS is below 1e-8 of the largest is rounding noise of a response that
        // is zero by symmetry: normalised to unit RMS it would swamp the others, so it is left
        // out of the denominator (its residues still come from LSFD).
        let wo = if ms > 1e-16 * top { 1.0 / ms } else { 0.0 };
        w.push(wo);
        let mut sc = vec![0.0; 2 * p + 1];
        if wo > 0.0 {
            // Σ_k H e^{−ixd}: Re = Σ a cos + b sin; for the lag −d: Σ a cos − b sin.
            let (mut ac, mut bs) = (vec![0.0; p + 1], vec![0.0; p + 1]);
            for (&k, (c, sn)) in lines.iter().zip(cos.iter().zip(&sin)) {
                let v = ch.values[k];
                let m2 = wo * v.norm_sqr();
                for d in 0..=p {
                    t[d] += m2 * c[d];
                    ac[d] += v.re * c[d];
                    bs[d] += v.im * sn[d];
                }
            }
            for d in 0..=p {
                sc[p + d] = -(ac[d] + bs[d]);
                sc[p - d] = -(ac[d] - bs[d]);
            }
        }
        s.push(sc);
    }
    Lags { r, t, s, w }
}

/// The z-domain basis of a fit on the band lines: `Δt = 1/(2 f_max)` and `x_k = ω_k Δt`, with
/// the band's edges (shared by [`lscf`] and [`super::plscf`]).
pub(super) struct ZBasis {
    pub(super) dt: f64,
    pub(super) x: Vec<f64>,
    pub(super) band_hz: [f64; 2],
}

impl ZBasis {
    /// The basis for `max_order` on `lines`, refusing an order below 2 or not below the lines.
    pub(super) fn new(
        set: &FrfSet,
        lines: &[usize],
        max_order: usize,
    ) -> Result<Self, ModalFitError> {
        if max_order < 2 || max_order >= lines.len() {
            return Err(ModalFitError::Order {
                max_order,
                lines: lines.len(),
            });
        }
        let band_hz = [set.freq_hz[lines[0]], set.freq_hz[lines[lines.len() - 1]]];
        let dt = 0.5 / band_hz[1];
        let x = lines
            .iter()
            .map(|&k| std::f64::consts::TAU * set.freq_hz[k] * dt)
            .collect();
        Ok(Self { dt, x, band_hz })
    }
}

/// Poles of the common-denominator model for the orders 2, 4, …, `max_order` on the band
/// lines `lines` of `set` (see [`FrfSet::band_lines`]).
pub fn lscf(
    set: &FrfSet,
    lines: &[usize],
    max_order: usize,
) -> Result<Vec<OrderPoles>, ModalFitError> {
    let z = ZBasis::new(set, lines, max_order)?;
    let lg = lags(set, lines, &z.x, max_order);
    if lg.w.iter().all(|&w| w == 0.0) {
        return Err(ModalFitError::AllZero);
    }
    let mut out = Vec::new();
    for order in (2..=max_order).step_by(2) {
        let poles = order_poles(&lg, order, z.dt, z.band_hz).unwrap_or_default();
        out.push(OrderPoles { order, poles });
    }
    Ok(out)
}

/// The pole `λ = −ln z / Δt` of a root `z`, with its frequency and damping, if it is physical:
/// upper half plane, stable, inside the band (shared with [`super::plscf`]).
pub(super) fn physical_pole(
    z: Complex<f64>,
    dt: f64,
    band_hz: [f64; 2],
) -> Option<(Complex<f64>, f64, f64)> {
    let lambda = -z.ln() / dt;
    let (freq_hz, damping_ratio) = pole_freq_damping(lambda);
    let physical =
        lambda.im > 0.0 && lambda.re < 0.0 && freq_hz >= band_hz[0] && freq_hz <= band_hz[1];
    physical.then_some((lambda, freq_hz, damping_ratio))
}

/// The physical poles of one order (`None` when its normal equations are singular).
fn order_poles(lg: &Lags, order: usize, dt: f64, band_hz: [f64; 2]) -> Option<Vec<Pole>> {
    let n = order + 1;
    let pm = lg.r.len() - 1;
    let r = DMatrix::from_fn(n, n, |i, j| lg.r[i.abs_diff(j)]);
    let chol = r.cholesky()?;
    let used: Vec<usize> = (0..lg.w.len()).filter(|&o| lg.w[o] > 0.0).collect();
    let mut s_all = DMatrix::zeros(n, n * used.len());
    for (b, &o) in used.iter().enumerate() {
        for j in 0..n {
            for i in 0..n {
                s_all[(i, b * n + j)] = lg.s[o][pm + j - i];
            }
        }
    }
    // X_o = L⁻¹ S_o for every channel at once, by the explicit inverse of the (well
    // conditioned) Cholesky factor: one blocked product instead of 36n triangular solves.
    let l_inv = chol.l().solve_lower_triangular(&DMatrix::identity(n, n))?;
    let x_all = &l_inv * &s_all;
    let mut m = DMatrix::from_fn(n, n, |i, j| lg.t[i.abs_diff(j)]);
    for (b, &o) in used.iter().enumerate() {
        let xo = x_all.columns(b * n, n);
        // `transpose() *` goes through the blocked matrix product (tr_mul does not).
        m -= xo.transpose() * xo * lg.w[o];
    }
    // α_p = 1: the first p coefficients solve M[..p, ..p] α = −M[..p, p].
    let a = m.view((0, 0), (order, order)).into_owned();
    let rhs = -m.view((0, order), (order, 1)).into_owned();
    let head = match a.clone().cholesky() {
        Some(c) => c.solve(&rhs),
        None => a.lu().solve(&rhs)?,
    };
    let mut alpha = DVector::from_element(n, 1.0);
    alpha.rows_mut(0, order).copy_from(&head);
    if !alpha.iter().all(|v| v.is_finite()) {
        return None;
    }
    // Roots of Σ α_j z^j: eigenvalues of the companion matrix.
    let mut comp = DMatrix::zeros(order, order);
    for i in 1..order {
        comp[(i, i - 1)] = 1.0;
    }
    for i in 0..order {
        comp[(i, order - 1)] = -alpha[i];
    }
    let roots = nalgebra::Schur::try_new(comp, 1e-14, 10_000)?.complex_eigenvalues();
    // Numerator coefficients β_o = −R⁻¹ S_o α = −L⁻ᵀ (X_o α).
    let l_inv_t = l_inv.transpose();
    let betas: Vec<DVector<f64>> = (0..used.len())
        .map(|b| -(&l_inv_t * (x_all.columns(b * n, n) * &alpha)))
        .collect();
    let mut poles: Vec<Pole> = roots
        .iter()
        .filter_map(|z| {
            let (lambda, freq_hz, damping_ratio) = physical_pole(*z, dt, band_hz)?;
            Some({
                let mut vector = vec![Complex::new(0.0, 0.0); lg.w.len()];
                for (b, &o) in used.iter().enumerate() {
                    vector[o] = betas[b]
                        .iter()
                        .rev()
                        .fold(Complex::new(0.0, 0.0), |acc, &c| acc * z + c);
                }
                Pole {
                    pole: lambda,
                    freq_hz,
                    damping_ratio,
                    vector,
                    participation: Vec::new(),
                }
            })
        })
        .collect();
    poles.sort_by(|a, b| a.freq_hz.total_cmp(&b.freq_hz));
    Some(poles)
}
