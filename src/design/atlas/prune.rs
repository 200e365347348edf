//! Exact pruning of the search for the extremes of the ICN over the working square (2.1.2):
//! most positions of a pair provably hold neither the minimum nor the maximum, and are skipped.
//!
//! Owns the cell layout of the half square (`y ≥ 0`) and the per-pair driver. Uses only
//! [`super::kernel`] (the closed-form ratio, and the eigen-data at a block of positions).
//!
//! ## Why skipping is exact
//! The half square is cut into boxes of [`CELL_X`] × [`CELL_Y`] lattice steps whose four corners
//! are sample positions. On a box with centre `c` and half-diagonal `ρ`, `A(p) = JᵀJ` differs
//! from its first-order Taylor polynomial `Lin(p)` by at most `ε` in the 2-norm, with
//! (row `j_i = (g(d_i), 1)`, `g(d) = d/h`, `h = sqrt(L² − |d|²)`, `|g'(d)| = L²/h³`,
//! `|g''(d)| ≤ 3|d|L²/h⁵`):
//!
//! `ε = Σ_i 2 (L/h_c) e_i + (t_i + e_i)²`, `t_i = ρ L²/h_c³`, `e_i = 1.5 ρ² d_max L²/h_min⁵`,
//!
//! where `h_min`, `d_max` are taken over the box's corners (`|d_i|²` is convex, so its maximum on
//! the box is at a corner). `λmin` of an affine matrix function is concave and `λmax` convex, so on
//! the box `λmin(Lin) ≥ min over corners` and `λmax(Lin) ≤ max over corners`; and for any vector
//! `u`, `λmin(Lin(p)) ≤ uᵀLin(p)u/uᵀu`, an affine function whose maximum is at a corner (likewise
//! `λmax ≥ wᵀLin w/wᵀw`). Going from `Lin` to `A` at the corners and at `p` costs `2ε`, and
//! `λmax ≥ A_zz = 3`. So every ratio `λmin/λmax` of the box lies in `[r_lo, r_hi]` computed from
//! the four corners alone; a box with `r_lo` above the smallest ratio found so far and `r_hi`
//! below the largest (each by a margin [`MARGIN`], far above the kernel's 1e-15 error) cannot
//! change either extreme. The result is bit-identical to evaluating every position (tested).
//!
//! With `u`, `w` the eigenvectors at one corner, the bounds are second order in the box size:
//! on the thesis grid about one box in eight is evaluated. The bounds of a column of cells are
//! computed in one branch-free pass over contiguous corner data; the cells most likely to hold
//! an extreme (smallest `r_lo`, largest `r_hi`) are evaluated first.

use super::kernel::{self, EigenData, Extremes, LANES, PairGeometry, Simd};
use crate::kinematics::inverse_condition_number;

/// Lattice steps per cell along `x` and `y`: a cell owns `CELL_X × CELL_Y` positions, one block.
pub const CELL_X: i64 = 8;
pub const CELL_Y: i64 = 4;
const _: () = assert!((CELL_X * CELL_Y) as usize == LANES);

/// How far a cell's bound must clear the extremes found so far to skip it (ratio units).
pub const MARGIN: f64 = 1e-11;

/// The cells of the half square `kx = −n..=n`, `ky = 0..=n` (positions `k · step`). Corners are
/// stored column by column (`x` outer), `ny` per column; cell `(a, b)` (index `a (ny − 1) + b`)
/// has corners `(a, b)`, `(a, b + 1)`, `(a + 1, b)`, `(a + 1, b + 1)`.
#[derive(Debug, Clone)]
pub struct Cells {
    corner_x: Vec<f64>,
    corner_y: Vec<f64>,
    /// Corners per column (`y` cuts) and columns (`x` cuts).
    ny: usize,
    nx: usize,
    /// Per cell: the centre and the half-diagonal of its box.
    centre_x: Vec<f64>,
    centre_y: Vec<f64>,
    rho: Vec<f64>,
    /// The positions each cell owns, [`LANES`] per cell (padded with the cell's first one).
    pts_x: Vec<f64>,
    pts_y: Vec<f64>,
    /// Number of distinct positions over all cells (the half square).
    pub positions: usize,
}

/// Cut points `from, from + s, …` (below `to`), then `to`.
fn cuts(from: i64, to: i64, s: i64) -> Vec<i64> {
    let mut v: Vec<i64> = (from..to).step_by(s as usize).collect();
    v.push(to);
    v
}

impl Cells {
    /// The layout for the square sample of half-width `n` steps.
    pub fn square(n: i64, step: f64) -> Self {
        let at = |k: i64| k as f64 * step;
        let xs = cuts(-n, n, CELL_X);
        let ys = cuts(0, n, CELL_Y);
        let mut corner_x = Vec::new();
        let mut corner_y = Vec::new();
        for &kx in &xs {
            for &ky in &ys {
                corner_x.push(at(kx));
                corner_y.push(at(ky));
            }
        }
        let mut c = Self {
            corner_x,
            corner_y,
            ny: ys.len(),
            nx: xs.len(),
            centre_x: Vec::new(),
            centre_y: Vec::new(),
            rho: Vec::new(),
            pts_x: Vec::new(),
            pts_y: Vec::new(),
            positions: 0,
        };
        for a in 0..xs.len() - 1 {
            for b in 0..ys.len() - 1 {
                let (x0, x1, y0, y1) = (xs[a], xs[a + 1], ys[b], ys[b + 1]);
                // Half-open ranges, closed at the far edge of the square.
                let x_end = if a + 2 == xs.len() { x1 + 1 } else { x1 };
                let y_end = if b + 2 == ys.len() { y1 + 1 } else { y1 };
                let start = c.pts_x.len();
                for kx in x0..x_end {
                    for ky in y0..y_end {
                        c.pts_x.push(at(kx));
                        c.pts_y.push(at(ky));
                    }
                }
                c.positions += c.pts_x.len() - start;
                while c.pts_x.len() - start < LANES {
                    c.pts_x.push(c.pts_x[start]);
                    c.pts_y.push(c.pts_y[start]);
                }
                let (hx, hy) = (0.5 * (at(x1) - at(x0)), 0.5 * (at(y1) - at(y0)));
                c.centre_x.push(0.5 * (at(x0) + at(x1)));
                c.centre_y.push(0.5 * (at(y0) + at(y1)));
                c.rho.push((hx * hx + hy * hy).sqrt());
            }
        }
        while !c.corner_x.len().is_multiple_of(LANES) {
            c.corner_x.push(c.corner_x[0]);
            c.corner_y.push(c.corner_y[0]);
        }
        c
    }

    /// Cells in the layout.
    pub fn len(&self) -> usize {
        self.rho.len()
    }

    /// True when there is no cell (never for a valid sample).
    pub fn is_empty(&self) -> bool {
        self.rho.is_empty()
    }

    /// Extremes of `λmin/λmax` over the half square, bit-identical to evaluating every position;
    /// the second value counts the positions evaluated (corners and cells, padding included).
    /// The pair must have been checked with [`PairGeometry::reaches_all`].
    pub fn extremes(&self, simd: Simd, g: &PairGeometry, s: &mut Scratch) -> (Extremes, u64) {
        #[cfg(target_arch = "x86_64")]
        {
            match simd {
                Simd::Avx512 if Simd::detect() == Simd::Avx512 => {
                    // SAFETY: the CPU supports every feature the function is compiled for.
                    return unsafe { self.extremes_avx512(simd, g, s) };
                }
                Simd::Avx2 if Simd::detect() != Simd::Baseline => {
                    // SAFETY: AVX2 and FMA are present (Avx512 implies them).
                    return unsafe { self.extremes_avx2(simd, g, s) };
                }
                _ => {}
            }
        }
        self.extremes_generic(simd, g, s)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f,avx512dq,avx2,fma")]
    fn extremes_avx512(&self, simd: Simd, g: &PairGeometry, s: &mut Scratch) -> (Extremes, u64) {
        self.extremes_generic(simd, g, s)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn extremes_avx2(&self, simd: Simd, g: &PairGeometry, s: &mut Scratch) -> (Extremes, u64) {
        self.extremes_generic(simd, g, s)
    }

    /// [`Cells::extremes`], compiled once per instruction set (the bounds vectorise).
    #[inline(always)]
    fn extremes_generic(&self, simd: Simd, g: &PairGeometry, s: &mut Scratch) -> (Extremes, u64) {
        let n = self.corner_x.len();
        s.eigen.resize(n);
        s.ratio.resize(n, 0.0);
        s.flag.resize(n, false);
        s.r_lo.resize(self.len(), 0.0);
        s.r_hi.resize(self.len(), 0.0);
        let mut lo = f64::INFINITY;
        let mut hi = 0.0f64;
        let mut svd_fallbacks = 0;
        for off in (0..n).step_by(LANES) {
            let r = off..off + LANES;
            corners(
                simd,
                g,
                self.corner_x[r.clone()].try_into().expect("one block"),
                self.corner_y[r.clone()].try_into().expect("one block"),
                (&mut s.ratio[r.clone()]).try_into().expect("one block"),
                (&mut s.flag[r]).try_into().expect("one block"),
                (&mut s.eigen, off),
            );
        }
        for k in 0..n {
            lo = lo.min(s.ratio[k]);
            hi = hi.max(s.ratio[k]);
            if s.flag[k] {
                svd_fallbacks += 1;
                // No bound from a corner whose eigen-data is not trusted (NaN propagates).
                s.eigen.lam_min[k] = f64::NAN;
            }
        }
        let link = g.link_sq.sqrt();
        for a in 0..self.nx - 1 {
            self.column_bounds(a, g, link, s);
        }
        // The cells most likely to hold the extremes first, so that the others are compared
        // with tight values.
        let mut seeds = [argmin(&s.r_lo), argmax(&s.r_hi)];
        if seeds[0] == seeds[1] {
            seeds[1] = None;
        }
        let mut evaluated = n as u64;
        let mut evaluate = |k: usize, lo: &mut f64, hi: &mut f64| {
            let r = k * LANES..(k + 1) * LANES;
            let e = simd.extremes(g, &self.pts_x[r.clone()], &self.pts_y[r]);
            *lo = lo.min(e.min_ratio);
            *hi = hi.max(e.max_ratio);
            svd_fallbacks += e.svd_fallbacks;
            evaluated += LANES as u64;
        };
        for k in seeds.into_iter().flatten() {
            evaluate(k, &mut lo, &mut hi);
        }
        for k in 0..self.len() {
            let skip = s.r_lo[k] - MARGIN > lo && s.r_hi[k] + MARGIN < hi;
            if !skip && !seeds.contains(&Some(k)) {
                evaluate(k, &mut lo, &mut hi);
            }
        }
        let e = Extremes {
            min_ratio: lo,
            max_ratio: hi,
            svd_fallbacks,
        };
        (e, evaluated)
    }

    /// `[r_lo, r_hi]` of every cell of column `a` into `s.r_lo`, `s.r_hi` (NaN where the corners
    /// cannot bound the cell: a corner needed the SVD, or the numbers are degenerate).
    #[inline(always)]
    fn column_bounds(&self, a: usize, g: &PairGeometry, link: f64, s: &mut Scratch) {
        let m = self.ny - 1;
        let (c0, c1) = (a * self.ny, (a + 1) * self.ny);
        let e = &s.eigen;
        // The four corners of cells b = 0..m: (a, b), (a, b + 1), (a + 1, b), (a + 1, b + 1).
        let (lmin, lmax) = (
            four_corners(&e.lam_min, c0, c1, m),
            four_corners(&e.lam_max, c0, c1, m),
        );
        let am: [[&[f64]; 4]; 5] = std::array::from_fn(|q| four_corners(&e.a[q], c0, c1, m));
        let hs: [[&[f64]; 4]; 3] = std::array::from_fn(|i| four_corners(&e.h_sq[i], c0, c1, m));
        let u: [&[f64]; 3] = std::array::from_fn(|q| &e.u[q][c0..c0 + m]);
        let w: [&[f64]; 3] = std::array::from_fn(|q| &e.w[q][c0..c0 + m]);
        let cells = a * m..(a + 1) * m;
        let (cx, cy, rho) = (
            &self.centre_x[cells.clone()],
            &self.centre_y[cells.clone()],
            &self.rho[cells.clone()],
        );
        let (r_lo, r_hi) = (&mut s.r_lo[cells.clone()], &mut s.r_hi[cells]);
        // Cells in groups of `BOUND_LANES`, each step's arithmetic written lane by lane on
        // arrays so that it compiles to packed instructions (the bounds' square roots and
        // divisions were scalar: ≈ 44 % of the atlas's time). The last group repeats the
        // column's last cell and writes only the cells that exist. Same operations in the
        // same order as one cell at a time: the same bounds, bit for bit.
        for b0 in (0..m).step_by(BOUND_LANES) {
            let idx: [usize; BOUND_LANES] = std::array::from_fn(|k| (b0 + k).min(m - 1));
            let ld = |v: &[f64]| -> [f64; BOUND_LANES] { std::array::from_fn(|k| v[idx[k]]) };
            let (cxb, cyb, rb) = (ld(cx), ld(cy), ld(rho));
            let hq: [[[f64; BOUND_LANES]; 4]; 3] =
                std::array::from_fn(|i| std::array::from_fn(|c| ld(hs[i][c])));
            let eps = remainder(g, link, &hq, (&cxb, &cyb), &rb);
            let uu: [[f64; BOUND_LANES]; 3] = std::array::from_fn(|q| ld(u[q]));
            let ww: [[f64; BOUND_LANES]; 3] = std::array::from_fn(|q| ld(w[q]));
            let mut sum = eps;
            let mut lmin_lo = [f64::INFINITY; BOUND_LANES];
            let mut lmax_hi = [f64::NEG_INFINITY; BOUND_LANES];
            let mut qu_hi = [f64::NEG_INFINITY; BOUND_LANES];
            let mut qw_lo = [f64::INFINITY; BOUND_LANES];
            for c in 0..4 {
                let ac: [[f64; BOUND_LANES]; 5] = std::array::from_fn(|q| ld(am[q][c]));
                let (lmn, lmx) = (ld(lmin[c]), ld(lmax[c]));
                for k in 0..BOUND_LANES {
                    let a5 = [ac[0][k], ac[1][k], ac[2][k], ac[3][k], ac[4][k]];
                    let qu = quadratic_form(&a5, &[uu[0][k], uu[1][k], uu[2][k]]);
                    let qw = quadratic_form(&a5, &[ww[0][k], ww[1][k], ww[2][k]]);
                    // `min`/`max` drop a NaN, so every input also enters a sum that keeps it.
                    sum[k] += lmn[k] + lmx[k] + qu + qw;
                    lmin_lo[k] = lmin_lo[k].min(lmn[k]);
                    lmax_hi[k] = lmax_hi[k].max(lmx[k]);
                    qu_hi[k] = qu_hi[k].max(qu);
                    qw_lo[k] = qw_lo[k].min(qw);
                }
            }
            for k in 0..BOUND_LANES {
                if b0 + k >= m {
                    break;
                }
                // Rounding of the bound itself.
                let eps2 = 2.0 * eps[k] * (1.0 + 1e-9);
                let vu = [uu[0][k], uu[1][k], uu[2][k]];
                let vw = [ww[0][k], ww[1][k], ww[2][k]];
                let (nu, nw) = (dot(&vu, &vu), dot(&vw, &vw));
                let lo = (lmin_lo[k] - eps2).max(0.0) / (lmax_hi[k] + eps2);
                let hi = ((qu_hi[k] / nu + eps2) / (qw_lo[k] / nw - eps2).max(3.0)).min(1.0);
                let ok =
                    sum[k].is_finite() && nu > 0.0 && nw > 0.0 && lo.is_finite() && hi.is_finite();
                r_lo[b0 + k] = if ok { lo } else { f64::NAN };
                r_hi[b0 + k] = if ok { hi } else { f64::NAN };
            }
        }
    }
}

/// The bound `ε` on `‖A − Lin‖` of [`BOUND_LANES`] cells (the module doc's formula), from the
/// squared heights `h²` at each cell's four corners (`hq[i][c]`, per actuator `i`), the cells'
/// centres and half-diagonals `rho`. Lane by lane on arrays, the operations in the order of the
/// one-cell formula (so the same bits).
#[inline(always)]
fn remainder(
    g: &PairGeometry,
    link: f64,
    hq: &[[[f64; BOUND_LANES]; 4]; 3],
    (cx, cy): (&[f64; BOUND_LANES], &[f64; BOUND_LANES]),
    rho: &[f64; BOUND_LANES],
) -> [f64; BOUND_LANES] {
    let l2 = g.link_sq;
    let mut eps = [0.0; BOUND_LANES];
    for (i, h) in hq.iter().enumerate() {
        for k in 0..BOUND_LANES {
            let h_min_sq = h[0][k].min(h[1][k]).min(h[2][k]).min(h[3][k]);
            let (dx, dy) = (cx[k] - g.axis_x[i], cy[k] - g.axis_y[i]);
            let hc_sq = l2 - (dx * dx + dy * dy);
            let ih = 1.0 / hc_sq.sqrt();
            // t_i = ρ L²/h_c³; e_i = 1.5 ρ² d_max L²/h_min⁵ = 1.5 ρ² d_max q⁵/L³ with
            // q = L/h_min.
            let t = rho[k] * l2 * ih * ih * ih;
            let q = (l2 / h_min_sq).sqrt();
            let q2 = q * q;
            let d_max = (l2 - h_min_sq).max(0.0).sqrt();
            let e = 1.5 * rho[k] * rho[k] * d_max * q2 * q2 * q / (l2 * link);
            eps[k] += 2.0 * link * ih * e + (t + e) * (t + e);
        }
    }
    eps
}

/// Cells whose bounds are computed together (one AVX2 register of `f64`).
const BOUND_LANES: usize = 4;

/// The corner data of cells `0..m` of a column: corners `(a, b)`, `(a, b + 1)`, `(a + 1, b)`,
/// `(a + 1, b + 1)` start at `c0`, `c0 + 1`, `c1`, `c1 + 1`.
fn four_corners(v: &[f64], c0: usize, c1: usize, m: usize) -> [&[f64]; 4] {
    [
        &v[c0..c0 + m],
        &v[c0 + 1..c0 + 1 + m],
        &v[c1..c1 + m],
        &v[c1 + 1..c1 + 1 + m],
    ]
}

/// Index of the smallest non-NaN value.
fn argmin(v: &[f64]) -> Option<usize> {
    (0..v.len())
        .filter(|&k| !v[k].is_nan())
        .min_by(|&i, &j| v[i].total_cmp(&v[j]))
}

/// Index of the largest non-NaN value.
fn argmax(v: &[f64]) -> Option<usize> {
    (0..v.len())
        .filter(|&k| !v[k].is_nan())
        .max_by(|&i, &j| v[i].total_cmp(&v[j]))
}

/// Per-thread buffers of [`Cells::extremes`] (the corners' eigen-data, the cells' bounds).
#[derive(Debug, Default)]
pub struct Scratch {
    eigen: EigenData,
    ratio: Vec<f64>,
    flag: Vec<bool>,
    r_lo: Vec<f64>,
    r_hi: Vec<f64>,
}

/// The ratio of every lane (SVD-corrected where flagged, exactly as [`Simd::extremes`] takes
/// it), the flags, and the [`EigenData`] from position `full.1` on, for one block of corners.
#[inline(always)]
fn corners_generic(
    g: &PairGeometry,
    px: &[f64; LANES],
    py: &[f64; LANES],
    ratio: &mut [f64; LANES],
    flag: &mut [bool; LANES],
    full: (&mut EigenData, usize),
) {
    let mut sep = [0.0; LANES];
    let a = kernel::far_coefficients();
    kernel::block::<true>(g, px, py, a, ratio, flag, &mut sep, Some(full));
    for k in 0..LANES {
        if flag[k] {
            let icn = inverse_condition_number(&g.jacobian(px[k], py[k]));
            ratio[k] = icn * icn;
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512dq,avx2,fma")]
fn corners_avx512(
    g: &PairGeometry,
    px: &[f64; LANES],
    py: &[f64; LANES],
    ratio: &mut [f64; LANES],
    flag: &mut [bool; LANES],
    full: (&mut EigenData, usize),
) {
    corners_generic(g, px, py, ratio, flag, full)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn corners_avx2(
    g: &PairGeometry,
    px: &[f64; LANES],
    py: &[f64; LANES],
    ratio: &mut [f64; LANES],
    flag: &mut [bool; LANES],
    full: (&mut EigenData, usize),
) {
    corners_generic(g, px, py, ratio, flag, full)
}

/// [`corners_generic`] in the version `simd` names (the same bits in every version: no fused
/// multiply-add is used).
fn corners(
    simd: Simd,
    g: &PairGeometry,
    px: &[f64; LANES],
    py: &[f64; LANES],
    ratio: &mut [f64; LANES],
    flag: &mut [bool; LANES],
    full: (&mut EigenData, usize),
) {
    #[cfg(target_arch = "x86_64")]
    {
        match simd {
            Simd::Avx512 if Simd::detect() == Simd::Avx512 => {
                // SAFETY: the CPU supports every feature the function is compiled for.
                return unsafe { corners_avx512(g, px, py, ratio, flag, full) };
            }
            Simd::Avx2 if Simd::detect() != Simd::Baseline => {
                // SAFETY: AVX2 and FMA are present (Avx512 implies them).
                return unsafe { corners_avx2(g, px, py, ratio, flag, full) };
            }
            _ => {}
        }
    }
    corners_generic(g, px, py, ratio, flag, full)
}

fn dot(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// `vᵀAv` with `A = [[xx, xy, xz], [xy, yy, yz], [xz, yz, 3]]`, `a = [xx, yy, xy, xz, yz]`.
#[inline(always)]
fn quadratic_form(a: &[f64; 5], v: &[f64; 3]) -> f64 {
    let [xx, yy, xy, xz, yz] = *a;
    let [x, y, z] = *v;
    xx * x * x + yy * y * y + 3.0 * z * z + 2.0 * (xy * x * y + xz * x * z + yz * y * z)
}
