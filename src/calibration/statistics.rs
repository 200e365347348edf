//! The identifiability of a calibration: the SVD of the Jacobian of the residuals w.r.t. the
//! log-parameters and the parameter covariance `σ² (JᵀJ)⁺` over the directions the data
//! identify.
//!
//! Owns [`Statistics`]. Uses nalgebra only (pure linear algebra on the fit's Jacobian).

use nalgebra::DMatrix;

/// The Jacobian's singular values (descending), its right singular vectors (columns, same
/// order) and the covariance of the log-parameters.
pub(super) struct Statistics {
    pub(super) singular_values: Vec<f64>,
    pub(super) vectors: DMatrix<f64>,
    pub(super) covariance: DMatrix<f64>,
}

/// SVD of the Jacobian; covariance `σ² V S⁻² Vᵀ` over the singular values above 1e-10 of the
/// largest (the others are directions the data do not identify: left out, and their
/// singular values printed near zero).
pub(super) fn statistics(j: &DMatrix<f64>, rel_sd: f64) -> Statistics {
    let n = j.ncols();
    let svd = j.clone().svd(false, true);
    let vt = svd.v_t.expect("v_t requested");
    let mut idx: Vec<usize> = (0..svd.singular_values.len()).collect();
    idx.sort_by(|&a, &b| svd.singular_values[b].total_cmp(&svd.singular_values[a]));
    let mut sv: Vec<f64> = idx.iter().map(|&i| svd.singular_values[i]).collect();
    sv.resize(n, 0.0);
    let mut vectors = DMatrix::zeros(n, n);
    for (c, &i) in idx.iter().enumerate() {
        vectors.set_column(c, &vt.row(i).transpose());
    }
    let smax = sv.first().copied().unwrap_or(0.0);
    let mut cov = DMatrix::zeros(n, n);
    for (c, &s) in sv.iter().enumerate() {
        if s > 1e-10 * smax && c < idx.len() {
            let v = vectors.column(c);
            cov += (v * v.transpose()) * (rel_sd * rel_sd / (s * s));
        }
    }
    Statistics {
        singular_values: sv,
        vectors,
        covariance: cov,
    }
}
