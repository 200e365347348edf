//! The modal assurance criterion of complex vectors:
//! `MAC(a, b) = |aᴴ b|² / ((aᴴ a)(bᴴ b))`, in [0, 1], 1 when one is a complex multiple of the
//! other; 0 when either is zero. And its subspace form for repeated or nearly repeated roots
//! (the platform's pitch pair, 0.1 % apart): inside such a pair any combination of the two
//! shapes is a shape, so a test's shape is compared with the pair's span, not with one member.

use super::ModalFitError;
use nalgebra::{Complex, DMatrix};

/// MAC of two vectors of equal length.
pub fn mac(a: &[Complex<f64>], b: &[Complex<f64>]) -> Result<f64, ModalFitError> {
    if a.len() != b.len() {
        return Err(ModalFitError::LengthMismatch {
            a_len: a.len(),
            b_len: b.len(),
        });
    }
    let cross: Complex<f64> = a.iter().zip(b).map(|(x, y)| x.conj() * y).sum();
    let na: f64 = a.iter().map(|x| x.norm_sqr()).sum();
    let nb: f64 = b.iter().map(|x| x.norm_sqr()).sum();
    if na == 0.0 || nb == 0.0 {
        return Ok(0.0);
    }
    // Clamp the rounding of a perfect match (|aᴴb|² may exceed aᴴa bᴴb by an ulp).
    Ok((cross.norm_sqr() / (na * nb)).min(1.0))
}

/// MAC of every pair: rows `a`, columns `b`.
pub fn mac_matrix(
    a: &[Vec<Complex<f64>>],
    b: &[Vec<Complex<f64>>],
) -> Result<DMatrix<f64>, ModalFitError> {
    let mut m = DMatrix::zeros(a.len(), b.len());
    for (i, x) in a.iter().enumerate() {
        for (j, y) in b.iter().enumerate() {
            m[(i, j)] = mac(x, y)?;
        }
    }
    Ok(m)
}

/// Share of `a`'s squared norm in the span of `basis` (complex vectors of `a`'s length):
/// `‖Q_rᴴ a‖² / ‖a‖²`, `Q_r` the columns of the basis matrix's column-pivoted QR whose `|R_kk|`
/// exceed `1e-10` of the largest (so a dependent basis vector spans no extra direction). In
/// [0, 1]; equals [`mac`] for one basis vector; 1 when `a` is any combination of the basis;
/// 0 when either is zero. Why QR and not the SVD: nalgebra 0.35's SVD returned a wrong
/// decomposition for a rank-deficient complex 6 × 3 basis (reconstruction 1.5e-3 off;
/// dimforge/nalgebra#1172, open), the case this function must handle; its pivoted QR is exact
/// there (the property test in `tests/it/analysis/modal_fit.rs`).
pub fn subspace_mac(a: &[Complex<f64>], basis: &[Vec<Complex<f64>>]) -> Result<f64, ModalFitError> {
    if let Some(b) = basis.iter().find(|b| b.len() != a.len()) {
        return Err(ModalFitError::LengthMismatch {
            a_len: a.len(),
            b_len: b.len(),
        });
    }
    let na: f64 = a.iter().map(|x| x.norm_sqr()).sum();
    if na == 0.0 || basis.is_empty() {
        return Ok(0.0);
    }
    let qr = DMatrix::from_fn(a.len(), basis.len(), |i, j| basis[j][i]).col_piv_qr();
    let (q, r) = (qr.q(), qr.r());
    let rank_max = r.nrows().min(r.ncols());
    let top = (0..rank_max).map(|k| r[(k, k)].norm()).fold(0.0, f64::max);
    if top == 0.0 {
        return Ok(0.0);
    }
    let projected: f64 = (0..rank_max)
        .filter(|&k| r[(k, k)].norm() > 1e-10 * top)
        .map(|k| {
            let c: Complex<f64> = q.column(k).iter().zip(a).map(|(x, y)| x.conj() * y).sum();
            c.norm_sqr()
        })
        .sum();
    Ok((projected / na).min(1.0))
}
