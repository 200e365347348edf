//! Least-squares residues for given poles (LSFD) with lower and upper residual terms, and the
//! synthesis of an FRF from modal data (the same model, used for reconstruction and as the
//! tests' analytic oracle). Model (per channel, `k` the FRF kind's power of `iω`):
//! `H(ω) = (iω)^k [Σ_r A_r/(iω − λ_r) + Ā_r/(iω − λ̄_r) + L/(iω)² + U]`.
//! Lines at 0 Hz are left out of the fit (the lower residual is infinite there).

use super::{FrfKind, FrfSet, ModalFitError};
use nalgebra::{Complex, DMatrix};
use serde::Serialize;

/// Residues per channel and mode, and the residual terms per channel.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Residues {
    /// `[channel][mode]`.
    pub residues: Vec<Vec<Complex<f64>>>,
    pub lower: Vec<Complex<f64>>,
    pub upper: Vec<Complex<f64>>,
    /// ‖H − Ĥ‖ / ‖H‖ per channel over the fitted lines.
    pub relative_error: Vec<f64>,
}

const I: Complex<f64> = Complex::new(0.0, 1.0);

/// The complex basis functions at one frequency: per mode (Re A, Im A), then L (re, im), then
/// U (re, im).
fn basis(freq_hz: f64, kind: FrfKind, poles: &[Complex<f64>]) -> Vec<Complex<f64>> {
    let iw = I * std::f64::consts::TAU * freq_hz;
    let g = iw.powi(kind.power());
    let mut b = Vec::with_capacity(2 * poles.len() + 4);
    for &l in poles {
        let (e1, e2) = (g / (iw - l), g / (iw - l.conj()));
        b.push(e1 + e2);
        b.push(I * (e1 - e2));
    }
    let gl = g / (iw * iw);
    b.extend([gl, I * gl, g, I * g]);
    b
}

/// The FRF of modal data on `freq_hz` (see the module doc; `residues[r]` belongs to
/// `poles[r]`).
pub fn synthesize(
    freq_hz: &[f64],
    kind: FrfKind,
    poles: &[Complex<f64>],
    residues: &[Complex<f64>],
    lower: Complex<f64>,
    upper: Complex<f64>,
) -> Vec<Complex<f64>> {
    let mut coef: Vec<f64> = residues.iter().flat_map(|a| [a.re, a.im]).collect();
    coef.extend([lower.re, lower.im, upper.re, upper.im]);
    freq_hz
        .iter()
        .map(|&f| {
            basis(f, kind, poles)
                .iter()
                .zip(&coef)
                .map(|(b, c)| b * c)
                .sum()
        })
        .collect()
}

/// The band lines LSFD fits: those above 0 Hz (the lower residual is infinite there).
fn fitted_lines(set: &FrfSet, lines: &[usize]) -> Vec<usize> {
    lines
        .iter()
        .copied()
        .filter(|&k| set.freq_hz[k] > 0.0)
        .collect()
}

/// Residues of `poles` (upper half plane, rad/s) on the band lines `lines` of `set`.
pub fn lsfd(
    set: &FrfSet,
    lines: &[usize],
    poles: &[Complex<f64>],
) -> Result<Residues, ModalFitError> {
    let used = fitted_lines(set, lines);
    let nf = used.len();
    let ncol = 2 * poles.len() + 4;
    if nf < ncol {
        return Err(ModalFitError::Order {
            max_order: 2 * poles.len(),
            lines: nf,
        });
    }
    let mut a = DMatrix::zeros(2 * nf, ncol);
    for (row, &k) in used.iter().enumerate() {
        for (c, v) in basis(set.freq_hz[k], set.kind, poles).iter().enumerate() {
            a[(row, c)] = v.re;
            a[(nf + row, c)] = v.im;
        }
    }
    let (a, scale) = unit_columns(a);
    let nch = set.channels.len();
    let mut b = DMatrix::zeros(2 * nf, nch);
    for (o, ch) in set.channels.iter().enumerate() {
        for (row, &k) in used.iter().enumerate() {
            b[(row, o)] = ch.values[k].re;
            b[(nf + row, o)] = ch.values[k].im;
        }
    }
    let svd = a.clone().svd(true, true);
    let eps = 1e-13 * svd.singular_values.max();
    let x = svd.solve(&b, eps).map_err(|_| ModalFitError::Singular {
        order: 2 * poles.len(),
    })?;
    let fitted = &a * &x;
    let mut out = Residues {
        residues: Vec::with_capacity(nch),
        lower: Vec::with_capacity(nch),
        upper: Vec::with_capacity(nch),
        relative_error: Vec::with_capacity(nch),
    };
    for o in 0..nch {
        let c = |i: usize| x[(i, o)] * scale[i];
        out.residues.push(
            (0..poles.len())
                .map(|r| Complex::new(c(2 * r), c(2 * r + 1)))
                .collect(),
        );
        let m = 2 * poles.len();
        out.lower.push(Complex::new(c(m), c(m + 1)));
        out.upper.push(Complex::new(c(m + 2), c(m + 3)));
        let err = (fitted.column(o) - b.column(o)).norm();
        let norm = b.column(o).norm();
        out.relative_error
            .push(if norm > 0.0 { err / norm } else { 0.0 });
    }
    Ok(out)
}

/// Residues of `poles` with their participations fixed (PolyMAX's residue step): per response
/// `o` of the complete grid `grid[o][r]` the channel `(o, r)` is modelled as
/// `(iω)^k [Σ_p ψ_po w_pr/(iω − λ_p) + conj. + L_or/(iω)² + U_or]`, with `w_p` the pole's
/// participation per channel (`participation[p][channel]`, the same over responses) and the
/// shape `ψ_po` and residual terms unknown: one least-squares problem per response over all its
/// references together. Why: a repeated or nearly repeated pair (the bolted base's pitch pair,
/// two poles 0.01 % apart) has residues that the channel-by-channel fit cannot separate (its
/// two basis columns nearly equal), while with two independent participations the pair's two
/// shapes are determined. Returned per channel as [`lsfd`] does (residue `ψ_po w_pr`).
pub fn lsfd_with_participation(
    set: &FrfSet,
    lines: &[usize],
    poles: &[Complex<f64>],
    participation: &[Vec<Complex<f64>>],
    grid: &[Vec<usize>],
) -> Result<Residues, ModalFitError> {
    let used = fitted_lines(set, lines);
    let (nf, np, nl) = (used.len(), poles.len(), grid.first().map_or(0, |r| r.len()));
    let ncol = 2 * np + 4 * nl;
    if nf * nl < ncol || nl == 0 {
        return Err(ModalFitError::Order {
            max_order: 2 * np,
            lines: nf,
        });
    }
    let a = participation_design(set, &used, poles, participation, &grid[0]);
    let (a, scale) = unit_columns(a);
    let mut b = DMatrix::zeros(2 * nf * nl, grid.len());
    for (o, row) in grid.iter().enumerate() {
        for (r, &c) in row.iter().enumerate() {
            for (i, &k) in used.iter().enumerate() {
                let v = set.channels[c].values[k];
                b[(r * nf + i, o)] = v.re;
                b[(nl * nf + r * nf + i, o)] = v.im;
            }
        }
    }
    let svd = a.clone().svd(true, true);
    let eps = 1e-13 * svd.singular_values.max();
    let x = svd
        .solve(&b, eps)
        .map_err(|_| ModalFitError::Singular { order: 2 * np })?;
    let fitted = &a * &x;
    let nch = set.channels.len();
    let zero = Complex::new(0.0, 0.0);
    let mut out = Residues {
        residues: vec![vec![zero; np]; nch],
        lower: vec![zero; nch],
        upper: vec![zero; nch],
        relative_error: vec![0.0; nch],
    };
    for (o, row) in grid.iter().enumerate() {
        let coef = |i: usize| x[(i, o)] * scale[i];
        for (r, &c) in row.iter().enumerate() {
            out.residues[c] = (0..np)
                .map(|p| Complex::new(coef(2 * p), coef(2 * p + 1)) * participation[p][c])
                .collect();
            let m = 2 * np + 4 * r;
            out.lower[c] = Complex::new(coef(m), coef(m + 1));
            out.upper[c] = Complex::new(coef(m + 2), coef(m + 3));
            let rows: Vec<usize> = (0..nf)
                .flat_map(|i| [r * nf + i, nl * nf + r * nf + i])
                .collect();
            let err: f64 = rows
                .iter()
                .map(|&i| (fitted[(i, o)] - b[(i, o)]).powi(2))
                .sum();
            let norm: f64 = rows.iter().map(|&i| b[(i, o)].powi(2)).sum();
            out.relative_error[c] = if norm > 0.0 { (err / norm).sqrt() } else { 0.0 };
        }
    }
    Ok(out)
}

/// The design matrix of [`lsfd_with_participation`] (real rows: the real parts of every
/// reference's lines, then the imaginary parts): per pole the columns of `Re ψ` and `Im ψ`,
/// per reference its four residual columns. `template` is one response's channels (the
/// participations are the same on every response's).
fn participation_design(
    set: &FrfSet,
    used: &[usize],
    poles: &[Complex<f64>],
    participation: &[Vec<Complex<f64>>],
    template: &[usize],
) -> DMatrix<f64> {
    let (nf, np, nl) = (used.len(), poles.len(), template.len());
    let mut a = DMatrix::zeros(2 * nf * nl, 2 * np + 4 * nl);
    for (r, &c) in template.iter().enumerate() {
        for (i, &k) in used.iter().enumerate() {
            let iw = I * std::f64::consts::TAU * set.freq_hz[k];
            let g = iw.powi(set.kind.power());
            let mut put = |col: usize, v: Complex<f64>| {
                a[(r * nf + i, col)] = v.re;
                a[(nl * nf + r * nf + i, col)] = v.im;
            };
            for (p, &l) in poles.iter().enumerate() {
                let w = participation[p][c];
                let (e1, e2) = (w * g / (iw - l), w.conj() * g / (iw - l.conj()));
                put(2 * p, e1 + e2);
                put(2 * p + 1, I * (e1 - e2));
            }
            let gl = g / (iw * iw);
            let m = 2 * np + 4 * r;
            put(m, gl);
            put(m + 1, I * gl);
            put(m + 2, g);
            put(m + 3, I * g);
        }
    }
    a
}

/// The matrix with unit-norm columns (the residual terms and the modes differ by orders of
/// magnitude) and the scale of each column.
fn unit_columns(mut a: DMatrix<f64>) -> (DMatrix<f64>, Vec<f64>) {
    let scale: Vec<f64> = (0..a.ncols())
        .map(|c| {
            let n = a.column(c).norm();
            if n > 0.0 { 1.0 / n } else { 1.0 }
        })
        .collect();
    for (c, s) in scale.iter().enumerate() {
        a.column_mut(c).scale_mut(*s);
    }
    (a, scale)
}
