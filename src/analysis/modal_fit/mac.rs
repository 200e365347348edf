//! The modal assurance criterion of complex vectors:
//! `MAC(a, b) = |aᴴ b|² / ((aᴴ a)(bᴴ b))`, in [0, 1], 1 when one is a complex multiple of the
//! other; 0 when either is zero.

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
