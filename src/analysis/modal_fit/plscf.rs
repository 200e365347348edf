//! The poly-reference least-squares complex-frequency estimator (PolyMAX's pole step): a
//! right matrix-fraction model per response, `H_o(ω) ≈ N_o(Ω) D(Ω)⁻¹` over the `l` references, with
//! the matrix denominator `D(Ω) = Σ_j Ω^j α_j` (`α_j` real `l × l`, `α_p = I`) common to all
//! responses; the same z-domain basis and weighting as [`super::lscf`]. The poles are the
//! eigenvalues of the block companion matrix of `D`: `p l` roots per order, so a repeated pair
//! (the twin's pitch pairs, 0.01–0.13 % apart) comes back as two poles, which the scalar
//! denominator merges or misses on the twin's FRFs.
//!
//! Normal equations per response `o` (lags `d = j − i` of `e^{−i x d}` sums, as in
//! [`super::lscf`]): `R` (`n × n`, `n = p + 1`), `S_o` (`n × n l`, the scalar `S` of its
//! channels interleaved, column `j l + r`), `T_o` (`n l × n l`, blocks `Re Σ H̄_or H_or′ e^{−i x d}`);
//! the numerators are eliminated, `M = Σ_o w_o (T_o − S_oᵀ R⁻¹ S_o)`, and `[α_0 … α_{p−1}] =
//! −M_aa⁻¹ M_ab` (the unknowns ordered coefficient-major, reference-minor). After Guillaume et
//! al., IMAC 2003 (cited in [`super`]).

use super::lscf::{OrderPoles, Pole, ZBasis, physical_pole};
use super::{FrfSet, ModalFitError};
use nalgebra::{Complex, DMatrix, DVector};

/// The channels of `set` as a complete response × reference grid: `grid[o][r]` is the channel
/// index of response `o`, reference `r` (both in order of first appearance). Refused: a
/// (response, reference) pair twice, a pair missing, more references than responses.
pub fn reference_grid(set: &FrfSet) -> Result<Vec<Vec<usize>>, ModalFitError> {
    let mut responses: Vec<&str> = Vec::new();
    let mut references: Vec<&str> = Vec::new();
    for (i, c) in set.channels.iter().enumerate() {
        let twice = set.channels[..i]
            .iter()
            .any(|d| d.response == c.response && d.reference == c.reference);
        if twice {
            return Err(ModalFitError::DuplicateChannel { channel: c.name() });
        }
        if !responses.contains(&c.response.as_str()) {
            responses.push(&c.response);
        }
        if !references.contains(&c.reference.as_str()) {
            references.push(&c.reference);
        }
    }
    responses
        .iter()
        .map(|resp| {
            references
                .iter()
                .map(|refe| {
                    set.channels
                        .iter()
                        .position(|c| c.response == *resp && c.reference == *refe)
                        .ok_or_else(|| ModalFitError::IncompleteGrid {
                            response: resp.to_string(),
                            reference: if refe.is_empty() {
                                "(no reference)".to_string()
                            } else {
                                refe.to_string()
                            },
                        })
                })
                .collect()
        })
        .collect()
}

/// The grid without the references that excite nothing (a reference's energy over all its
/// channels below 1e-16 of the largest reference's, i.e. its RMS below 1e-8: e.g. hits on a
/// base bolted to the ground). Such a reference would make the
/// matrix denominator singular; its channels still get residues from LSFD.
fn excited_references(set: &FrfSet, grid: &[Vec<usize>], lines: &[usize]) -> Vec<Vec<usize>> {
    let energy = |r: usize| -> f64 {
        grid.iter()
            .map(|row| {
                lines
                    .iter()
                    .map(|&k| set.channels[row[r]].values[k].norm_sqr())
                    .sum::<f64>()
            })
            .sum()
    };
    let refs = grid.first().map_or(0, |row| row.len());
    let e: Vec<f64> = (0..refs).map(energy).collect();
    let top = e.iter().cloned().fold(0.0, f64::max);
    let keep: Vec<usize> = (0..refs).filter(|&r| e[r] > 1e-16 * top).collect();
    grid.iter()
        .map(|row| keep.iter().map(|&r| row[r]).collect())
        .collect()
}

/// Lag sequences: `r[d]` (d = 0..=P); per channel `s[c][d + P]` = −Re Σ H e^{−ixd}; per
/// response and reference pair `t[o][r][r′][d + P]` = w_o Re Σ H̄_or H_or′ e^{−ixd}.
struct Lags {
    r: Vec<f64>,
    s: Vec<Vec<f64>>,
    t: Vec<Vec<Vec<Vec<f64>>>>,
    w: Vec<f64>,
}

fn lags(set: &FrfSet, grid: &[Vec<usize>], lines: &[usize], x: &[f64], p: usize) -> Lags {
    // e^{−i x_k d} for d = −P..=P.
    let phase: Vec<Vec<Complex<f64>>> = x
        .iter()
        .map(|&xk| {
            (0..=2 * p)
                .map(|i| Complex::from_polar(1.0, -xk * (i as f64 - p as f64)))
                .collect()
        })
        .collect();
    let r = (0..=p)
        .map(|d| phase.iter().map(|e| e[p + d].re).sum())
        .collect();
    let lagged = |f: &dyn Fn(usize) -> Complex<f64>| -> Vec<f64> {
        (0..=2 * p)
            .map(|i| (0..lines.len()).map(|k| (f(k) * phase[k][i]).re).sum())
            .collect()
    };
    let s = set
        .channels
        .iter()
        .map(|ch| lagged(&|k| -ch.values[lines[k]]))
        .collect();
    let mean_square = |o: usize| {
        let sum: f64 = grid[o]
            .iter()
            .map(|&c| {
                lines
                    .iter()
                    .map(|&k| set.channels[c].values[k].norm_sqr())
                    .sum::<f64>()
            })
            .sum();
        sum / (lines.len() * grid[o].len()) as f64
    };
    let ms: Vec<f64> = (0..grid.len()).map(mean_square).collect();
    let top = ms.iter().cloned().fold(0.0, f64::max);
    // A response of rounding noise (zero by symmetry) is left out, as in `lscf`.
    let w: Vec<f64> = ms
        .iter()
        .map(|&m| if m > 1e-16 * top { 1.0 / m } else { 0.0 })
        .collect();
    let t = grid
        .iter()
        .enumerate()
        .map(|(o, row)| {
            row.iter()
                .map(|&ca| {
                    row.iter()
                        .map(|&cb| {
                            let (ha, hb) = (&set.channels[ca].values, &set.channels[cb].values);
                            let v = lagged(&|k| ha[lines[k]].conj() * hb[lines[k]]);
                            v.into_iter().map(|e| e * w[o]).collect()
                        })
                        .collect()
                })
                .collect()
        })
        .collect();
    Lags { r, s, t, w }
}

/// Poles of the matrix-denominator model for the orders 2, 4, …, `max_order` (denominator
/// degree; `max_order × references` roots each).
pub fn plscf(
    set: &FrfSet,
    lines: &[usize],
    max_order: usize,
) -> Result<Vec<OrderPoles>, ModalFitError> {
    let z = ZBasis::new(set, lines, max_order)?;
    let grid = excited_references(set, &reference_grid(set)?, lines);
    let (responses, references) = (grid.len(), grid.first().map_or(0, |r| r.len()));
    if references > responses {
        return Err(ModalFitError::TooManyReferences {
            references,
            responses,
        });
    }
    let lg = lags(set, &grid, lines, &z.x, max_order);
    if lg.w.iter().all(|&w| w == 0.0) {
        return Err(ModalFitError::AllZero);
    }
    Ok((2..=max_order)
        .step_by(2)
        .map(|order| OrderPoles {
            order,
            poles: order_poles(&lg, &grid, order, z.dt, z.band_hz).unwrap_or_default(),
        })
        .collect())
}

/// `M` and, per used response, `X_o = L⁻¹ S_o` (for the numerators) at one order.
struct Reduced {
    m: DMatrix<f64>,
    l_inv: DMatrix<f64>,
    x: Vec<(usize, DMatrix<f64>)>,
}

fn reduce(lg: &Lags, grid: &[Vec<usize>], n: usize) -> Option<Reduced> {
    let pm = lg.r.len() - 1;
    let nl = grid[0].len();
    let r = DMatrix::from_fn(n, n, |i, j| lg.r[i.abs_diff(j)]);
    let l_inv = r
        .cholesky()?
        .l()
        .solve_lower_triangular(&DMatrix::identity(n, n))?;
    let mut m = DMatrix::zeros(n * nl, n * nl);
    let mut x = Vec::new();
    for (o, row) in grid.iter().enumerate().filter(|(o, _)| lg.w[*o] > 0.0) {
        // Unknowns coefficient-major: column j·l + r.
        let s = DMatrix::from_fn(n, n * nl, |i, col| lg.s[row[col % nl]][pm + col / nl - i]);
        let xo = &l_inv * s;
        let t = DMatrix::from_fn(n * nl, n * nl, |a, b| {
            lg.t[o][a % nl][b % nl][pm + b / nl - a / nl]
        });
        m += t - xo.transpose() * &xo * lg.w[o];
        x.push((o, xo));
    }
    Some(Reduced { m, l_inv, x })
}

/// The physical poles of one order (`None` when its equations are singular).
fn order_poles(
    lg: &Lags,
    grid: &[Vec<usize>],
    order: usize,
    dt: f64,
    band_hz: [f64; 2],
) -> Option<Vec<Pole>> {
    let (n, nl) = (order + 1, grid[0].len());
    let red = reduce(lg, grid, n)?;
    let pl = order * nl;
    let a = red.m.view((0, 0), (pl, pl)).into_owned();
    let b = red.m.view((0, pl), (pl, nl)).into_owned();
    let head = a.lu().solve(&(-b))?;
    if !head.iter().all(|v| v.is_finite()) {
        return None;
    }
    // α (n l × l): the head over α_p = I.
    let mut alpha = DMatrix::zeros(n * nl, nl);
    alpha.view_mut((0, 0), (pl, nl)).copy_from(&head);
    alpha
        .view_mut((pl, 0), (nl, nl))
        .copy_from(&DMatrix::identity(nl, nl));
    let mut comp = DMatrix::zeros(pl, pl);
    for i in 0..pl - nl {
        comp[(i, i + nl)] = 1.0;
    }
    for j in 0..order {
        let block = -alpha.view((j * nl, 0), (nl, nl));
        comp.view_mut((pl - nl, j * nl), (nl, nl)).copy_from(&block);
    }
    let roots = nalgebra::Schur::try_new(comp, 1e-14, 10_000)?.complex_eigenvalues();
    // Numerators β_o = −R⁻¹ S_o α = −L⁻ᵀ X_o α (n × l).
    let l_inv_t = red.l_inv.transpose();
    let betas: Vec<(usize, DMatrix<f64>)> = red
        .x
        .iter()
        .map(|(o, xo)| (*o, -(&l_inv_t * (xo * &alpha))))
        .collect();
    let mut poles: Vec<Pole> = roots
        .iter()
        .filter_map(|z| {
            let (lambda, freq_hz, damping_ratio) = physical_pole(*z, dt, band_hz)?;
            Some(Pole {
                pole: lambda,
                freq_hz,
                damping_ratio,
                vector: shape_vector(&alpha, &betas, grid, lg.s.len(), *z),
                participation: participation(&alpha, grid, lg.s.len(), *z),
            })
        })
        .collect();
    poles.sort_by(|a, b| a.freq_hz.total_cmp(&b.freq_hz));
    Some(poles)
}

/// `Σ_j z^j C_j` for the coefficient blocks `C_j` (`rows × l`) stacked in `coef`.
fn matrix_polynomial_at(
    coef: &DMatrix<f64>,
    rows: usize,
    nl: usize,
    z: Complex<f64>,
) -> DMatrix<Complex<f64>> {
    let mut acc = DMatrix::<Complex<f64>>::zeros(rows, nl);
    for j in (0..coef.nrows() / rows).rev() {
        let block = coef
            .view((j * rows, 0), (rows, nl))
            .map(|v| Complex::new(v, 0.0));
        acc = acc * z + block;
    }
    acc
}

/// The unit null vector of a (numerically) singular square matrix `m` (`m x = 0`), by inverse
/// iteration with a shift of 1e-12 of its norm (LU solves; not nalgebra's SVD, which can return
/// a wrong decomposition of a rank-deficient complex matrix: dimforge/nalgebra#1172). `None`
/// when a solve fails or the result leaves `|m x|` above 1e-6 of `|m|` (not a null vector).
fn null_vector(m: &DMatrix<Complex<f64>>) -> Option<DVector<Complex<f64>>> {
    let n = m.nrows();
    let norm_m = m.norm().max(1e-300);
    let mut shifted = m.clone();
    for i in 0..n {
        shifted[(i, i)] -= Complex::new(1e-12 * norm_m, 0.0);
    }
    let lu = shifted.lu();
    let mut x = DVector::from_fn(n, |i, _| {
        Complex::new(1.0 + 0.31 * i as f64, 0.17 * i as f64)
    });
    for _ in 0..3 {
        let next = lu.solve(&x)?;
        let norm = next.norm();
        if !(norm.is_finite() && norm > 0.0) {
            return None;
        }
        x = next / Complex::new(norm, 0.0);
    }
    ((m * &x).norm() <= 1e-6 * norm_m).then_some(x)
}

/// The pole's participation over the channels ([`Pole::participation`]): the left null
/// vector `w` of `D(z)` (`D(z)ᵀ w = 0`, [`null_vector`]), unit norm; channel `(o, r)` gets
/// `w_r`. Empty when no null vector is found (the fit then takes its residues channel by
/// channel, and says so: `ModalFit::residues_with_participation`).
fn participation(
    alpha: &DMatrix<f64>,
    grid: &[Vec<usize>],
    channels: usize,
    z: Complex<f64>,
) -> Vec<Complex<f64>> {
    let nl = grid[0].len();
    let Some(w) = null_vector(&matrix_polynomial_at(alpha, nl, nl, z).transpose()) else {
        return Vec::new();
    };
    let mut out = vec![Complex::new(0.0, 0.0); channels];
    for row in grid {
        for (r, &c) in row.iter().enumerate() {
            out[c] = w[r];
        }
    }
    out
}

/// The pole's vector over the channels for the stabilisation's MAC: per response the
/// numerator at the root times the denominator's null vector, `N_o(z) v` (the mode shape up to
/// a factor), repeated over the response's channels.
fn shape_vector(
    alpha: &DMatrix<f64>,
    betas: &[(usize, DMatrix<f64>)],
    grid: &[Vec<usize>],
    channels: usize,
    z: Complex<f64>,
) -> Vec<Complex<f64>> {
    let nl = grid[0].len();
    let at = |coef: &DMatrix<f64>, rows: usize| matrix_polynomial_at(coef, rows, nl, z);
    // The right null vector of D(z) (a zero vector when none is found: the stabilisation's
    // MAC then fails for this pole).
    let v = null_vector(&at(alpha, nl)).unwrap_or_else(|| DVector::zeros(nl));
    let mut out = vec![Complex::new(0.0, 0.0); channels];
    for (o, beta) in betas {
        let psi = (at(beta, 1) * &v)[(0, 0)];
        for &c in &grid[*o] {
            out[c] = psi;
        }
    }
    out
}
