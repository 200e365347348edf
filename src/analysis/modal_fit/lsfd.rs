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

/// Residues of `poles` (upper half plane, rad/s) on the band lines `lines` of `set`.
pub fn lsfd(
    set: &FrfSet,
    lines: &[usize],
    poles: &[Complex<f64>],
) -> Result<Residues, ModalFitError> {
    let used: Vec<usize> = lines
        .iter()
        .copied()
        .filter(|&k| set.freq_hz[k] > 0.0)
        .collect();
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
    // Unit columns: the residual terms and the modes differ by orders of magnitude.
    let scale: Vec<f64> = (0..ncol)
        .map(|c| {
            let n = a.column(c).norm();
            if n > 0.0 { 1.0 / n } else { 1.0 }
        })
        .collect();
    for (c, s) in scale.iter().enumerate() {
        a.column_mut(c).scale_mut(*s);
    }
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
