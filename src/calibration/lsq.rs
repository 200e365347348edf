//! Bounded nonlinear least squares: Levenberg–Marquardt with box bounds by an active set and
//! projection, forward-difference Jacobian, on variables the caller has already scaled (the
//! calibration passes log-parameters).
//!
//! Written here rather than taken from a crate: `levenberg-marquardt` 0.15 (the well-kept Rust
//! one) is built on nalgebra 0.34 while the crate pins 0.35, and it has no bounds; `argmin` has
//! no bounded least-squares solver. Not [`crate::design`]'s atlas solver either
//! (`design::atlas::fit::levenberg_marquardt`, same family): the calibration needs fallible
//! evaluations (a model build can fail), a separate finite-difference evaluation that follows
//! the modes paired at the reference point across a pairing switch, and the final Jacobian for
//! the covariance. (Merging the crate's bounded LM solvers into one is a follow-up.) The algorithm is the textbook one (Moré 1978 damping on the
//! diagonal of JᵀJ; Kanzow, Yamashita & Fukushima 2004 projected LM for the bounds): a step
//! solves `(JᵀJ + λ D) δ = −Jᵀr` on the free variables (a variable at a bound whose gradient
//! points out of the box is held), is projected onto the box, and is kept when the cost falls
//! (λ ÷ 3), otherwise λ × 4. Deterministic: no randomness, a fixed evaluation order.

use nalgebra::{DMatrix, DVector};

/// Settings of one solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LsqOptions {
    pub max_iterations: usize,
    /// Forward-difference step on the (scaled) variables.
    pub fd_step: f64,
    /// Stop when the cost's relative decrease over an accepted step is below this.
    pub cost_tolerance: f64,
    /// Stop when the step's largest component is below this.
    pub step_tolerance: f64,
}

impl Default for LsqOptions {
    fn default() -> Self {
        Self {
            max_iterations: 100,
            fd_step: 1e-6,
            cost_tolerance: 1e-12,
            step_tolerance: 1e-10,
        }
    }
}

/// The result of one solve.
#[derive(Debug, Clone, PartialEq)]
pub struct LsqResult {
    pub x: Vec<f64>,
    pub residuals: Vec<f64>,
    /// ½ Σ r².
    pub cost: f64,
    /// Jacobian at `x` (residuals × variables).
    pub jacobian: DMatrix<f64>,
    pub iterations: usize,
    pub evaluations: usize,
}

fn cost(r: &[f64]) -> f64 {
    0.5 * r.iter().map(|v| v * v).sum::<f64>()
}

fn project(x: &mut [f64], lo: &[f64], hi: &[f64]) {
    for ((v, l), h) in x.iter_mut().zip(lo).zip(hi) {
        *v = v.clamp(*l, *h);
    }
}

/// Forward-difference Jacobian at `x` (steps taken into the box); `fd(xp, x)` gives the
/// residuals at `xp` for the difference with `x` (a caller may keep the structure of the
/// residuals at `x`, e.g. which mode each target is paired with, so that a difference never
/// straddles a switch).
fn jacobian<E>(
    f: &mut impl FnMut(&[f64], &[f64]) -> Result<Vec<f64>, E>,
    x: &[f64],
    r: &[f64],
    hi: &[f64],
    step: f64,
) -> Result<DMatrix<f64>, E> {
    let mut j = DMatrix::zeros(r.len(), x.len());
    for (k, (&xk, &hk)) in x.iter().zip(hi).enumerate() {
        let h = if xk + step <= hk { step } else { -step };
        let mut xp = x.to_vec();
        xp[k] += h;
        let rp = f(&xp, x)?;
        for (i, (a, b)) in rp.iter().zip(r).enumerate() {
            j[(i, k)] = (a - b) / h;
        }
    }
    Ok(j)
}

/// Minimise ½‖f(x)‖² over `lo ≤ x ≤ hi` from `x0`. `f` returns the residuals (a fixed count);
/// `fd(xp, x)` the residuals at `xp` for a finite difference about `x` (see [`jacobian`]; `f`
/// itself when the residuals have no such structure).
pub fn solve<E>(
    mut f: impl FnMut(&[f64]) -> Result<Vec<f64>, E>,
    mut fd: impl FnMut(&[f64], &[f64]) -> Result<Vec<f64>, E>,
    x0: &[f64],
    lo: &[f64],
    hi: &[f64],
    opts: &LsqOptions,
) -> Result<LsqResult, E> {
    let n = x0.len();
    let mut x = x0.to_vec();
    project(&mut x, lo, hi);
    let mut r = f(&x)?;
    let mut c = cost(&r);
    let mut evals = 1;
    let mut lambda = 1e-3;
    let mut j = jacobian(&mut fd, &x, &r, hi, opts.fd_step)?;
    evals += n;
    let mut iterations = 0;
    while iterations < opts.max_iterations && c > 0.0 {
        iterations += 1;
        let rv = DVector::from_column_slice(&r);
        let g = j.transpose() * &rv;
        let jtj = j.transpose() * &j;
        // Held variables: at a bound with the descent direction −g pointing outside.
        let free: Vec<usize> = (0..n)
            .filter(|&k| !((x[k] <= lo[k] && g[k] > 0.0) || (x[k] >= hi[k] && g[k] < 0.0)))
            .collect();
        if free.is_empty() {
            break;
        }
        let mut improved = false;
        let mut small_step = false;
        for _ in 0..30 {
            let m = free.len();
            let mut a = DMatrix::zeros(m, m);
            let mut b = DVector::zeros(m);
            for (p, &kp) in free.iter().enumerate() {
                b[p] = -g[kp];
                for (q, &kq) in free.iter().enumerate() {
                    a[(p, q)] = jtj[(kp, kq)];
                }
                a[(p, p)] += lambda * jtj[(kp, kp)].max(1e-12);
            }
            let Some(d) = a.cholesky().map(|ch| ch.solve(&b)) else {
                lambda *= 4.0;
                continue;
            };
            let mut xn = x.clone();
            for (p, &k) in free.iter().enumerate() {
                xn[k] += d[p];
            }
            project(&mut xn, lo, hi);
            let step = xn
                .iter()
                .zip(&x)
                .fold(0.0f64, |s, (a, b)| s.max((a - b).abs()));
            if step < opts.step_tolerance {
                small_step = true;
                break;
            }
            let rn = f(&xn)?;
            evals += 1;
            let cn = cost(&rn);
            if cn < c {
                let rel = (c - cn) / c.max(1e-300);
                x = xn;
                r = rn;
                c = cn;
                lambda = (lambda / 3.0).max(1e-12);
                improved = true;
                small_step = rel < opts.cost_tolerance;
                break;
            }
            lambda *= 4.0;
        }
        if !improved || small_step {
            break;
        }
        j = jacobian(&mut fd, &x, &r, hi, opts.fd_step)?;
        evals += n;
    }
    Ok(LsqResult {
        x,
        residuals: r,
        cost: c,
        jacobian: j,
        iterations,
        evaluations: evals,
    })
}
