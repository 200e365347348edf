//! Least-squares fits of 2.1.2: straight lines (eqs 2.31–2.32, 2.37), the median split of a
//! contour into two asymptotic branches, the rotated hyperbola of eqs 2.33–2.36 and a bounded
//! Levenberg–Marquardt solver for them and for the parameter laws.
//!
//! The thesis used MATLAB's interior-point method with bounds; here a projected
//! Levenberg–Marquardt (steps clipped to the box, accepted only when the cost decreases) solves the
//! same bounded problem. No maintained Rust crate offers bound constraints for nonlinear least
//! squares (`levenberg-marquardt` and `argmin`'s Gauss–Newton are unconstrained).

use super::contour::Point;
use nalgebra::{DMatrix, DVector};

/// `y = slope · x + intercept` fitted by least squares.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct LineFit {
    pub slope: f64,
    pub intercept: f64,
    /// Root mean square of the `y` residuals.
    pub rmse: f64,
    pub points: usize,
}

/// Ordinary least squares of `y` on `x`; `None` for fewer than two distinct `x`.
pub fn line_fit(points: &[Point]) -> Option<LineFit> {
    let n = points.len();
    if n < 2 {
        return None;
    }
    let nf = n as f64;
    let mx = points.iter().map(|p| p.0).sum::<f64>() / nf;
    let my = points.iter().map(|p| p.1).sum::<f64>() / nf;
    let sxx: f64 = points.iter().map(|p| (p.0 - mx) * (p.0 - mx)).sum();
    let sxy: f64 = points.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    if sxx.is_nan() || sxx <= 0.0 {
        return None;
    }
    let slope = sxy / sxx;
    let intercept = my - slope * mx;
    let sse: f64 = points
        .iter()
        .map(|p| {
            let r = p.1 - (slope * p.0 + intercept);
            r * r
        })
        .sum();
    Some(LineFit {
        slope,
        intercept,
        rmse: (sse / nf).sqrt(),
        points: n,
    })
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// The two straight lines of eqs 2.31–2.32 fitted to one contour line.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct TwoLines {
    /// Median point `(D, L)` (medians taken separately in `D` and in `L`).
    pub median: Point,
    /// Fit of the points above the line through the origin and the median (eq 2.32).
    pub sup: LineFit,
    /// Fit of the points below it (eq 2.31).
    pub inf: LineFit,
}

/// Split the contour points by the line through the origin and their median point; fit each side
/// with a straight line using its `n_far` points farthest from the origin (2.1.2: 750).
pub fn two_lines(points: &[Point], n_far: usize) -> Option<TwoLines> {
    if points.len() < 4 {
        return None;
    }
    let md = median(points.iter().map(|p| p.0).collect());
    let ml = median(points.iter().map(|p| p.1).collect());
    // Sign of the cross product (median × point): > 0 above the median line.
    let (mut sup, mut inf): (Vec<Point>, Vec<Point>) =
        points.iter().partition(|p| md * p.1 - ml * p.0 > 0.0);
    let farthest = |v: &mut Vec<Point>| {
        v.sort_by(|a, b| (b.0 * b.0 + b.1 * b.1).total_cmp(&(a.0 * a.0 + a.1 * a.1)));
        v.truncate(n_far);
    };
    farthest(&mut sup);
    farthest(&mut inf);
    Some(TwoLines {
        median: (md, ml),
        sup: line_fit(&sup)?,
        inf: line_fit(&inf)?,
    })
}

/// Result of [`levenberg_marquardt`].
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct LmResult {
    pub x: Vec<f64>,
    /// Sum of squared residuals at `x`.
    pub cost: f64,
    pub iterations: usize,
    pub converged: bool,
}

/// Minimise `Σ r_k(x)²` with `lower ≤ x ≤ upper` (use ±∞ for free parameters) by projected
/// Levenberg–Marquardt with a central-difference Jacobian. `residuals(x, r)` fills `r`
/// (length `m`); non-finite residuals count as an infinite cost, so a trial step into a
/// singularity is rejected.
pub fn levenberg_marquardt(
    residuals: &dyn Fn(&[f64], &mut [f64]),
    x0: &[f64],
    lower: &[f64],
    upper: &[f64],
    m: usize,
) -> LmResult {
    let n = x0.len();
    let project = |x: &mut [f64]| {
        for i in 0..n {
            x[i] = x[i].clamp(lower[i], upper[i]);
        }
    };
    let cost_of = |x: &[f64], r: &mut [f64]| -> f64 {
        residuals(x, r);
        let c: f64 = r.iter().map(|v| v * v).sum();
        if c.is_finite() { c } else { f64::INFINITY }
    };
    let mut x = x0.to_vec();
    project(&mut x);
    let mut r = vec![0.0; m];
    let mut cost = cost_of(&x, &mut r);
    let mut lambda = 1e-3;
    let mut converged = false;
    let mut iterations = 0;
    let mut rp = vec![0.0; m];
    let mut rm = vec![0.0; m];
    let mut trial_r = vec![0.0; m];
    for it in 0..500 {
        iterations = it + 1;
        // Jacobian by central differences (one-sided at a bound).
        let mut jac = DMatrix::<f64>::zeros(m, n);
        for k in 0..n {
            let h = 1e-7 * x[k].abs().max(1e-3);
            let mut xp = x.clone();
            let mut xm = x.clone();
            xp[k] = (x[k] + h).min(upper[k]);
            xm[k] = (x[k] - h).max(lower[k]);
            let dh = xp[k] - xm[k];
            if dh <= 0.0 {
                continue;
            }
            residuals(&xp, &mut rp);
            residuals(&xm, &mut rm);
            for i in 0..m {
                jac[(i, k)] = (rp[i] - rm[i]) / dh;
            }
        }
        let rv = DVector::from_column_slice(&r);
        let jtj = jac.transpose() * &jac;
        let g = jac.transpose() * rv;
        let mut improved = false;
        for _ in 0..30 {
            let mut a = jtj.clone();
            for k in 0..n {
                a[(k, k)] += lambda * jtj[(k, k)].max(1e-12);
            }
            let Some(step) = a.lu().solve(&(-&g)) else {
                lambda *= 10.0;
                continue;
            };
            let mut trial: Vec<f64> = (0..n).map(|k| x[k] + step[k]).collect();
            project(&mut trial);
            let c = cost_of(&trial, &mut trial_r);
            if c < cost {
                let rel = (cost - c) / cost.max(1e-300);
                let dx: f64 = (0..n)
                    .map(|k| ((trial[k] - x[k]) / x[k].abs().max(1e-12)).abs())
                    .fold(0.0, f64::max);
                x = trial;
                cost = c;
                std::mem::swap(&mut r, &mut trial_r);
                lambda = (lambda * 0.3).max(1e-12);
                improved = true;
                if rel < 1e-14 || dx < 1e-12 {
                    converged = true;
                }
                break;
            }
            lambda *= 10.0;
        }
        if !improved || converged {
            // No descent step exists within the box (a stationary point) or progress stalled.
            converged = true;
            break;
        }
    }
    LmResult {
        x,
        cost,
        iterations,
        converged,
    }
}

/// The rotated hyperbola of eqs 2.33–2.36 fitted to one `S_min` contour line.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct HyperbolaFit {
    /// First guess: the two asymptotic lines (eqs 2.31–2.32 applied to the `S_min` contour).
    pub lines: TwoLines,
    /// First-guess centre and angle (eqs 2.34–2.35).
    pub guess_dc: f64,
    pub guess_lc: f64,
    pub guess_psi: f64,
    /// First-guess oblique slope in the rotated frame (eq 2.36).
    pub guess_m: f64,
    /// Fitted centre `(DC, LC)`, angle `Ψ` (rad), oblique slope `m` and `f`.
    pub dc: f64,
    pub lc: f64,
    pub psi: f64,
    pub f: f64,
    pub m: f64,
    /// The four line parameters equivalent to the fitted `(DC, LC, Ψ, m)` through eqs 2.34–2.36.
    /// (The laws of eqs 2.42–2.45 describe the first-guess lines in `lines`, see
    /// [`super::laws::parameter`].)
    pub m_sup: f64,
    pub q_sup: f64,
    pub m_inf: f64,
    pub q_inf: f64,
    /// RMS of the `Y` residuals over the fitted points.
    pub rmse: f64,
    pub points: usize,
    pub converged: bool,
}

/// Rotate `(D, L)` about `(dc, lc)` by `psi` into the frame of eq 2.33.
#[inline]
pub fn to_hyperbola_frame(p: Point, dc: f64, lc: f64, psi: f64) -> Point {
    let (dx, dy) = (p.0 - dc, p.1 - lc);
    let (s, c) = psi.sin_cos();
    (c * dx - s * dy, s * dx + c * dy)
}

/// Back from the frame of eq 2.33 to `(D, L)`.
#[inline]
pub fn from_hyperbola_frame(q: Point, dc: f64, lc: f64, psi: f64) -> Point {
    let (s, c) = psi.sin_cos();
    (c * q.0 + s * q.1 + dc, -s * q.0 + c * q.1 + lc)
}

fn bounds_5pct(v: f64) -> (f64, f64) {
    let d = 0.05 * v.abs();
    (v - d, v + d)
}

/// Fit eqs 2.33–2.36 to the points of one `S_min` contour: asymptotes from [`two_lines`]
/// (`n_far` points per side), then `(DC, LC, Ψ, m, f)` by bounded least squares on the `n_near`
/// points closest to the origin (thesis: 750 and 160; "the boundaries of all the parameters"
/// ±5 % of the first guess, `f ∈ [0.1, 10]`, first guess `f = 1`). `m` is fitted too: holding it
/// at eq 2.36 gives `f` 5–25 % away from eq 2.46, fitting it brings `f` within ~3 % of the law
/// (levels 0.5–0.85), so that is taken as the thesis's procedure. The residual is the `Y` error
/// in the rotated frame.
pub fn hyperbola_fit(points: &[Point], n_far: usize, n_near: usize) -> Option<HyperbolaFit> {
    let lines = two_lines(points, n_far)?;
    let (ms, qs, mi, qi) = (
        lines.sup.slope,
        lines.sup.intercept,
        lines.inf.slope,
        lines.inf.intercept,
    );
    if (ms - mi).abs() < 1e-12 {
        return None;
    }
    let dc0 = (qi - qs) / (ms - mi); // eq 2.34
    let lc0 = mi * dc0 + qi;
    let psi0 = std::f64::consts::FRAC_PI_2 - ms.atan(); // eq 2.35
    let m = (std::f64::consts::FRAC_PI_2 - ms.atan() + mi.atan()).tan(); // eq 2.36
    let mut near: Vec<Point> = points.to_vec();
    near.sort_by(|a, b| (a.0 * a.0 + a.1 * a.1).total_cmp(&(b.0 * b.0 + b.1 * b.1)));
    near.truncate(n_near);
    let res = |x: &[f64], r: &mut [f64]| {
        for (k, &p) in near.iter().enumerate() {
            let (xx, yy) = to_hyperbola_frame(p, x[0], x[1], x[2]);
            r[k] = yy - (x[3] * xx * xx + x[4]) / xx;
        }
    };
    let (l0, u0) = bounds_5pct(dc0);
    let (l1, u1) = bounds_5pct(lc0);
    let (l2, u2) = bounds_5pct(psi0);
    let (l3, u3) = bounds_5pct(m);
    let lm = levenberg_marquardt(
        &res,
        &[dc0, lc0, psi0, m, 1.0],
        &[l0, l1, l2, l3, 0.1],
        &[u0, u1, u2, u3, 10.0],
        near.len(),
    );
    let guess_m = m;
    let [dc, lc, psi, m, f] = [lm.x[0], lm.x[1], lm.x[2], lm.x[3], lm.x[4]];
    let m_sup = (std::f64::consts::FRAC_PI_2 - psi).tan();
    let m_inf = (m.atan() - psi).tan();
    Some(HyperbolaFit {
        lines,
        guess_dc: dc0,
        guess_lc: lc0,
        guess_psi: psi0,
        guess_m,
        dc,
        lc,
        psi,
        f,
        m,
        m_sup,
        q_sup: lc - m_sup * dc,
        m_inf,
        q_inf: lc - m_inf * dc,
        rmse: (lm.cost / near.len() as f64).sqrt(),
        points: near.len(),
        converged: lm.converged,
    })
}
