//! The fast exact inverse-condition-number kernel of the atlas.
//!
//! For one (L, D) pair and a set of platform positions it returns the extreme values of
//! `λmin/λmax` of `A = JᵀJ` (so `ICN = sqrt(λmin/λmax)`, eq 2.23), where `J` is the Jacobian of
//! [`crate::kinematics::Geometry::jacobian`]: rows `[d_x/h, d_y/h, 1]`, `d = p − D u_i`,
//! `h = sqrt(L² − |d|²)`.
//!
//! ## The closed form (eqs 2.24–2.30, done right)
//! With `m = tr A / 3`, `B = A − m I`, `p = tr(B²)/6`, `q = det(B)/2` and `c = q / p^{3/2}`
//! (clamped to [−1, 1]) the eigenvalues are `m + 2√p cos((acos c + 2πk)/3)`. Eq 2.28 of the thesis
//! writes the angle with `atan(−2√Δ/q)`, which loses the quadrant when `q > 0`; the form above
//! uses `acos` and is valid for every real-rooted cubic (a symmetric matrix always has one).
//!
//! No trigonometric call is made: with `s = sqrt((1 + c)/2) = cos(acos(c)/2)` the largest root is
//! `T(s) = cos(2 acos(s)/3)` and the smallest is `−T(s')` with `s' = sqrt((1 − c)/2)` (the roots
//! of `4t³ − 3t = c` change sign with `c`). Only the root *farthest from the other two* is taken
//! from the cubic: its argument `max(s, s') ≥ 1/√2`, where `T` is analytic and a 12-term Chebyshev
//! interpolant (coefficients computed once from `std` `acos`/`cos`) reproduces it to a few ulp.
//!
//! ## Repeated roots
//! Near a repeated eigenvalue the invariants `p, q` do not carry the two close roots to full
//! precision: measured against the SVD, taking both extremes from the cubic errs by ~1e-14/s
//! (4.8e-10 at `s ~ 1e-5`, 4e-7 below 1e-7), and such positions are common (the centre of the
//! square has `A = diag(a, a, 3)`; for large robots the whole square is within 1e-4 of it). So the
//! other two eigenvalues come from deflation: the eigenvector `v` of the far root (largest cross
//! product of two rows of `A − μI`), an orthonormal basis of `v⊥`, and the 2 × 2 compression of
//! `A`, whose eigenvalues `mid ± sqrt(((k11 − k22)/2)² + k12²)` have no cancellation. Only a
//! numerically isotropic `A` (undefined `v`) is recomputed with the SVD of `J`.
//!
//! ## Speed
//! Positions are processed in blocks of [`LANES`] with plain arithmetic only (no calls, no
//! branches) so that LLVM vectorises the block; the row driver is compiled three times
//! (AVX-512, AVX2, baseline) and picked at run time. No fused multiply-add is used, so the three
//! versions give bit-identical results.

use crate::kinematics::inverse_condition_number;
use nalgebra::Matrix3;
use std::sync::OnceLock;

/// Positions per block: four AVX-512 vectors. One vector's dependency chain (13 square roots and
/// divisions, the Chebyshev recurrence) is too long for out-of-order execution to overlap
/// consecutive blocks, so four independent chains are interleaved; 8 lanes ran 3–4× slower.
pub const LANES: usize = 32;

/// Terms of the interpolant of `T` on `s ∈ [1/√2, 1]` (the far root only needs that range;
/// the singularity at `s = −1` is then 12.6 half-widths away: 12 terms reach the rounding floor,
/// ~1.5e-15).
const FAR_TERMS: usize = 12;
/// The lower end of the far root's interpolation range, `1/√2`.
pub const FAR_LO: f64 = std::f64::consts::FRAC_1_SQRT_2;

pub(super) fn far_coefficients() -> &'static [f64; FAR_TERMS] {
    static COEF: OnceLock<[f64; FAR_TERMS]> = OnceLock::new();
    COEF.get_or_init(|| {
        let n = FAR_TERMS;
        let f: Vec<f64> = (0..n)
            .map(|j| {
                let x = (std::f64::consts::PI * (j as f64 + 0.5) / n as f64).cos();
                let s = FAR_LO + 0.5 * (x + 1.0) * (1.0 - FAR_LO);
                (2.0 * s.min(1.0).acos() / 3.0).cos()
            })
            .collect();
        let mut a = [0.0; FAR_TERMS];
        for (k, ak) in a.iter_mut().enumerate() {
            let mut sum = 0.0;
            for (j, fj) in f.iter().enumerate() {
                sum += fj * (std::f64::consts::PI * k as f64 * (j as f64 + 0.5) / n as f64).cos();
            }
            *ak = 2.0 * sum / n as f64;
        }
        a[0] *= 0.5;
        a
    })
}

/// `T(s)` for `s ∈ [1/√2, 1]`.
#[inline(always)]
fn far_unit_root(s: f64, a: &[f64; FAR_TERMS]) -> f64 {
    let x = (2.0 * s - (1.0 + FAR_LO)) * (1.0 / (1.0 - FAR_LO));
    let x2 = 2.0 * x;
    let mut b1 = 0.0;
    let mut b2 = 0.0;
    let mut k = FAR_TERMS - 1;
    while k >= 1 {
        let b0 = a[k] + x2 * b1 - b2;
        b2 = b1;
        b1 = b0;
        k -= 1;
    }
    a[0] + x * b1 - b2
}

/// Public for tests: the far-range evaluation of `cos(2 acos(s)/3)`, `s ∈ [1/√2, 1]`.
pub fn far_root(s: f64) -> f64 {
    far_unit_root(s, far_coefficients())
}

/// The actuator side of one (L, D) pair: `L²` and the axis positions `D u_i`.
#[derive(Debug, Clone, Copy)]
pub struct PairGeometry {
    pub link_sq: f64,
    pub axis_x: [f64; 3],
    pub axis_y: [f64; 3],
}

impl PairGeometry {
    /// `u_i` are the radial unit vectors of the thesis's actuators (0°, 120°, 240°), taken from
    /// [`crate::kinematics::Geometry::radial`] so that the positions are bit-identical to the
    /// reference computation.
    pub fn new(link: f64, offset: f64, radial: &[(f64, f64); 3]) -> Self {
        let mut axis_x = [0.0; 3];
        let mut axis_y = [0.0; 3];
        for i in 0..3 {
            axis_x[i] = radial[i].0 * offset;
            axis_y[i] = radial[i].1 * offset;
        }
        Self {
            link_sq: link * link,
            axis_x,
            axis_y,
        }
    }

    /// Squared horizontal link length `|p − D u_i|²`, written as the kinematics module does.
    #[inline(always)]
    pub fn reach_sq(&self, x: f64, y: f64, i: usize) -> f64 {
        let dx = x - self.axis_x[i];
        let dy = y - self.axis_y[i];
        dx * dx + dy * dy
    }

    /// True iff every position of `hull` (the vertices of the convex hull of the sample) is
    /// strictly within reach of every link. `|p − a|²` is convex in `p`, so its maximum over the
    /// sample is attained at a hull vertex: this is the "farthest corner within L" test.
    pub fn reaches_all(&self, hull: &[(f64, f64)]) -> bool {
        hull.iter()
            .all(|&(x, y)| (0..3).all(|i| self.reach_sq(x, y, i) < self.link_sq))
    }

    /// The Jacobian at `(x, y)` exactly as [`crate::kinematics::Geometry::jacobian`] builds it.
    pub fn jacobian(&self, x: f64, y: f64) -> Matrix3<f64> {
        let mut j = Matrix3::zeros();
        for i in 0..3 {
            let dx = x - self.axis_x[i];
            let dy = y - self.axis_y[i];
            let h = (self.link_sq - (dx * dx + dy * dy)).sqrt();
            j[(i, 0)] = dx / h;
            j[(i, 1)] = dy / h;
            j[(i, 2)] = 1.0;
        }
        j
    }
}

/// Extremes of `λmin/λmax` over a block of positions, plus how many needed the SVD.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Extremes {
    pub min_ratio: f64,
    pub max_ratio: f64,
    pub svd_fallbacks: u32,
}

/// What the cell bounds of [`super::prune`] need at a position besides the ratio: the extreme
/// eigenvalues, `A = JᵀJ` (`[xx, yy, xy, xz, yz]`; `zz` is 3), `h_i²` and (unnormalised)
/// eigenvectors of `λmin` (`u`) and `λmax` (`w`); one flat array per quantity, indexed by
/// position, so that the bounds of neighbouring cells read contiguous memory.
#[derive(Debug, Clone, Default)]
pub struct EigenData {
    pub lam_min: Vec<f64>,
    pub lam_max: Vec<f64>,
    pub a: [Vec<f64>; 5],
    pub h_sq: [Vec<f64>; 3],
    pub u: [Vec<f64>; 3],
    pub w: [Vec<f64>; 3],
}

impl EigenData {
    /// Room for `n` positions.
    pub fn resize(&mut self, n: usize) {
        let all = [&mut self.lam_min, &mut self.lam_max]
            .into_iter()
            .chain(self.a.iter_mut())
            .chain(self.h_sq.iter_mut())
            .chain(self.u.iter_mut())
            .chain(self.w.iter_mut());
        for v in all {
            v.resize(n, 0.0);
        }
    }
}

/// One block of [`LANES`] positions: eigenvalue ratio per lane and the repeated-root flag; with
/// `FULL` also the [`EigenData`] from position `offset` on (compiled out otherwise, so the hot
/// path is unchanged).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(super) fn block<const FULL: bool>(
    g: &PairGeometry,
    px: &[f64; LANES],
    py: &[f64; LANES],
    a: &[f64; FAR_TERMS],
    ratio: &mut [f64; LANES],
    flag: &mut [bool; LANES],
    sep: &mut [f64; LANES],
    mut full: Option<(&mut EigenData, usize)>,
) {
    // Three passes over the block with short bodies and no dependence between lanes, so that
    // out-of-order execution overlaps the long square-root/division chains of successive
    // vectors (one pass with everything inside ran 3–4× slower).
    let mut a_xx = [0.0; LANES];
    let mut a_yy = [0.0; LANES];
    let mut a_xy = [0.0; LANES];
    let mut a_xz = [0.0; LANES];
    let mut a_yz = [0.0; LANES];
    let mut mean = [0.0; LANES];
    let mut spread = [0.0; LANES];
    let mut half_det = [0.0; LANES];
    for k in 0..LANES {
        let (x, y) = (px[k], py[k]);
        let dx0 = x - g.axis_x[0];
        let dy0 = y - g.axis_y[0];
        let dx1 = x - g.axis_x[1];
        let dy1 = y - g.axis_y[1];
        let dx2 = x - g.axis_x[2];
        let dy2 = y - g.axis_y[2];
        // e_i = h_i² > 0 (the pair was checked feasible).
        let e0 = g.link_sq - (dx0 * dx0 + dy0 * dy0);
        let e1 = g.link_sq - (dx1 * dx1 + dy1 * dy1);
        let e2 = g.link_sq - (dx2 * dx2 + dy2 * dy2);
        if FULL && let Some((f, off)) = full.as_mut() {
            f.h_sq[0][*off + k] = e0;
            f.h_sq[1][*off + k] = e1;
            f.h_sq[2][*off + k] = e2;
        }
        // One division for the three 1/h_i².
        let inv = 1.0 / (e0 * e1 * e2);
        let w0 = e1 * e2 * inv;
        let w1 = e0 * e2 * inv;
        let w2 = e0 * e1 * inv;
        let r0 = w0.sqrt();
        let r1 = w1.sqrt();
        let r2 = w2.sqrt();
        // A = JᵀJ = [[G, s], [sᵀ, 3]] with G = Σ d dᵀ/h², s = Σ d/h.
        let gxx = dx0 * dx0 * w0 + dx1 * dx1 * w1 + dx2 * dx2 * w2;
        let gyy = dy0 * dy0 * w0 + dy1 * dy1 * w1 + dy2 * dy2 * w2;
        let gxy = dx0 * dy0 * w0 + dx1 * dy1 * w1 + dx2 * dy2 * w2;
        let sx = dx0 * r0 + dx1 * r1 + dx2 * r2;
        let sy = dy0 * r0 + dy1 * r1 + dy2 * r2;
        let m = (gxx + gyy + 3.0) * (1.0 / 3.0);
        let b0 = gxx - m;
        let b1 = gyy - m;
        let b2 = 3.0 - m;
        let p = (b0 * b0 + b1 * b1 + b2 * b2 + 2.0 * (gxy * gxy + sx * sx + sy * sy)) * (1.0 / 6.0);
        let det = b0 * (b1 * b2 - sy * sy) - gxy * (gxy * b2 - sy * sx) + sx * (gxy * sy - b1 * sx);
        a_xx[k] = gxx;
        a_yy[k] = gyy;
        a_xy[k] = gxy;
        a_xz[k] = sx;
        a_yz[k] = sy;
        mean[k] = m;
        spread[k] = p;
        half_det[k] = 0.5 * det;
    }
    let mut far = [0.0; LANES];
    let mut top = [false; LANES];
    let mut one_minus_c = [0.0; LANES];
    for k in 0..LANES {
        let (m, p) = (mean[k], spread[k]);
        let sp = p.sqrt();
        let c = half_det[k] / (p * sp);
        // Rounding can push |c| just past 1; a NaN (A = m I) stays NaN and is flagged below.
        let c = c.clamp(-1.0, 1.0);
        // The root farthest from the other two: λmin if the top pair is the closer one (c < 0,
        // i.e. s < s'), else λmax. Its argument s_far = max(s, s') ≥ 1/√2 is far from the
        // singular end; the other argument is only needed for the diagnostic separation.
        let top_pair = c < 0.0;
        let cabs = if top_pair { -c } else { c };
        let s_far = (0.5 * (1.0 + cabs)).sqrt();
        let t = far_unit_root(s_far, a);
        let sign = if top_pair { -1.0 } else { 1.0 };
        let mu = m + sign * 2.0 * sp * t;
        // Deflation: eigenvector v of μ from the rows of A − μI (largest cross product), then the
        // other two eigenvalues from the 2 × 2 compression of A onto v⊥, whose gap comes from a
        // sum of squares (no cancellation, exact near a repeated pair).
        far[k] = mu;
        top[k] = top_pair;
        one_minus_c[k] = 1.0 - cabs;
    }
    for k in 0..LANES {
        let (gxx, gyy, gxy, sx, sy) = (a_xx[k], a_yy[k], a_xy[k], a_xz[k], a_yz[k]);
        let (m, mu, top_pair) = (mean[k], far[k], top[k]);
        let (a00, a11, a22, a01, a02, a12) = (gxx - mu, gyy - mu, 3.0 - mu, gxy, sx, sy);
        // Rows r0 = (a00, a01, a02), r1 = (a01, a11, a12), r2 = (a02, a12, a22).
        let c01 = (
            a01 * a12 - a02 * a11,
            a02 * a01 - a00 * a12,
            a00 * a11 - a01 * a01,
        );
        let c02 = (
            a01 * a22 - a02 * a12,
            a02 * a02 - a00 * a22,
            a00 * a12 - a01 * a02,
        );
        let c12 = (
            a11 * a22 - a12 * a12,
            a12 * a02 - a01 * a22,
            a01 * a12 - a11 * a02,
        );
        let n01 = c01.0 * c01.0 + c01.1 * c01.1 + c01.2 * c01.2;
        let n02 = c02.0 * c02.0 + c02.1 * c02.1 + c02.2 * c02.2;
        let n12 = c12.0 * c12.0 + c12.1 * c12.1 + c12.2 * c12.2;
        let (v, nv) = if n01 >= n02 && n01 >= n12 {
            (c01, n01)
        } else if n02 >= n12 {
            (c02, n02)
        } else {
            (c12, n12)
        };
        let iv = 1.0 / nv.sqrt();
        let (vx, vy, vz) = (v.0 * iv, v.1 * iv, v.2 * iv);
        // Orthonormal basis of v⊥ without branches on the data (Duff et al. 2017).
        let sg = if vz >= 0.0 { 1.0 } else { -1.0 };
        let ah = -1.0 / (sg + vz);
        let bh = vx * vy * ah;
        let w1 = (1.0 + sg * vx * vx * ah, sg * bh, -sg * vx);
        let w2 = (bh, sg + vy * vy * ah, -vy);
        // A w1, A w2 with the original A.
        let aw1 = (
            gxx * w1.0 + gxy * w1.1 + sx * w1.2,
            gxy * w1.0 + gyy * w1.1 + sy * w1.2,
            sx * w1.0 + sy * w1.1 + 3.0 * w1.2,
        );
        let aw2 = (
            gxx * w2.0 + gxy * w2.1 + sx * w2.2,
            gxy * w2.0 + gyy * w2.1 + sy * w2.2,
            sx * w2.0 + sy * w2.1 + 3.0 * w2.2,
        );
        let k11 = w1.0 * aw1.0 + w1.1 * aw1.1 + w1.2 * aw1.2;
        let k22 = w2.0 * aw2.0 + w2.1 * aw2.1 + w2.2 * aw2.2;
        let k12 = w1.0 * aw2.0 + w1.1 * aw2.1 + w1.2 * aw2.2;
        let mid = 0.5 * (k11 + k22);
        let hd = 0.5 * (k11 - k22);
        let hg = (hd * hd + k12 * k12).sqrt();
        let lam_max = if top_pair { mid + hg } else { mu };
        let lam_min = if top_pair { mu } else { mid - hg };
        if FULL && let Some((f, off)) = full.as_mut() {
            let i = *off + k;
            // Eigenvector of mid + hg in the (w1, w2) basis, the stable one of the two forms;
            // the one of mid − hg is perpendicular to it.
            let (ex, ey) = if hd >= 0.0 {
                (hd + hg, k12)
            } else {
                (k12, hg - hd)
            };
            let near_top = (
                ex * w1.0 + ey * w2.0,
                ex * w1.1 + ey * w2.1,
                ex * w1.2 + ey * w2.2,
            );
            let near_bot = (
                -ey * w1.0 + ex * w2.0,
                -ey * w1.1 + ex * w2.1,
                -ey * w1.2 + ex * w2.2,
            );
            let (u, w) = if top_pair {
                ((vx, vy, vz), near_top)
            } else {
                (near_bot, (vx, vy, vz))
            };
            f.lam_min[i] = lam_min;
            f.lam_max[i] = lam_max;
            f.a[0][i] = gxx;
            f.a[1][i] = gyy;
            f.a[2][i] = gxy;
            f.a[3][i] = sx;
            f.a[4][i] = sy;
            (f.u[0][i], f.u[1][i], f.u[2][i]) = u;
            (f.w[0][i], f.w[1][i], f.w[2][i]) = w;
        }
        let r = lam_min / lam_max;
        ratio[k] = if r > 0.0 { r } else { 0.0 };
        // Degenerate only if A is (numerically) a multiple of I, where v is undefined: then the
        // best cross product vanishes against (tr A)⁴. NaN-safe comparisons.
        let scale = m * m;
        flag[k] = !(nv > 1e-24 * scale * scale && r.is_finite());
        // min(s, s') = sqrt((1 − |c|)/2): how close the nearer pair of roots is.
        sep[k] = one_minus_c[k];
    }
}

/// The closed form at one position without the SVD fallback: `(λmin/λmax, min(s, s'))`.
/// For tests of the repeated-root tolerance.
pub fn closed_form_ratio(g: &PairGeometry, x: f64, y: f64) -> (f64, f64) {
    let mut ratio = [0.0; LANES];
    let mut flag = [false; LANES];
    let mut sep = [0.0; LANES];
    block::<false>(
        g,
        &[x; LANES],
        &[y; LANES],
        far_coefficients(),
        &mut ratio,
        &mut flag,
        &mut sep,
        None,
    );
    (ratio[0], sep[0])
}

/// Extremes of `λmin/λmax` over the positions `(px[k], py[k])`. The slices have equal length, a
/// multiple of [`LANES`] (pad by repeating a position: duplicates do not change an extreme).
/// The pair must have been checked with [`PairGeometry::reaches_all`].
#[inline(always)]
fn extremes_generic(g: &PairGeometry, px: &[f64], py: &[f64]) -> Extremes {
    debug_assert_eq!(px.len(), py.len());
    debug_assert_eq!(px.len() % LANES, 0);
    let a = far_coefficients();
    let mut lo = [f64::INFINITY; LANES];
    let mut hi = [0.0f64; LANES];
    let mut svd_fallbacks = 0;
    for (bx, by) in px.chunks_exact(LANES).zip(py.chunks_exact(LANES)) {
        let bx: &[f64; LANES] = bx.try_into().expect("exact chunk");
        let by: &[f64; LANES] = by.try_into().expect("exact chunk");
        let mut ratio = [0.0; LANES];
        let mut flag = [false; LANES];
        let mut sep = [0.0; LANES];
        block::<false>(g, bx, by, a, &mut ratio, &mut flag, &mut sep, None);
        if flag.iter().any(|&f| f) {
            for k in 0..LANES {
                if flag[k] {
                    let icn = inverse_condition_number(&g.jacobian(bx[k], by[k]));
                    ratio[k] = icn * icn;
                    svd_fallbacks += 1;
                }
            }
        }
        for k in 0..LANES {
            lo[k] = if ratio[k] < lo[k] { ratio[k] } else { lo[k] };
            hi[k] = if ratio[k] > hi[k] { ratio[k] } else { hi[k] };
        }
    }
    Extremes {
        min_ratio: lo.iter().copied().fold(f64::INFINITY, f64::min),
        max_ratio: hi.iter().copied().fold(0.0, f64::max),
        svd_fallbacks,
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512dq,avx2,fma")]
fn extremes_avx512(g: &PairGeometry, px: &[f64], py: &[f64]) -> Extremes {
    extremes_generic(g, px, py)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn extremes_avx2(g: &PairGeometry, px: &[f64], py: &[f64]) -> Extremes {
    extremes_generic(g, px, py)
}

/// Which compiled version of the kernel runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum Simd {
    Avx512,
    Avx2,
    Baseline,
}

impl Simd {
    /// The best version this CPU supports.
    pub fn detect() -> Self {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx512f")
                && std::arch::is_x86_feature_detected!("avx512dq")
                && std::arch::is_x86_feature_detected!("avx2")
                && std::arch::is_x86_feature_detected!("fma")
            {
                return Simd::Avx512;
            }
            if std::arch::is_x86_feature_detected!("avx2")
                && std::arch::is_x86_feature_detected!("fma")
            {
                return Simd::Avx2;
            }
        }
        Simd::Baseline
    }

    /// Extremes of `λmin/λmax` over the positions with this version. A version the CPU does not
    /// support falls back to the baseline.
    pub fn extremes(self, g: &PairGeometry, px: &[f64], py: &[f64]) -> Extremes {
        #[cfg(target_arch = "x86_64")]
        {
            match self {
                Simd::Avx512 if Simd::detect() == Simd::Avx512 => {
                    // SAFETY: the CPU supports every feature the function is compiled for.
                    return unsafe { extremes_avx512(g, px, py) };
                }
                Simd::Avx2 if Simd::detect() != Simd::Baseline => {
                    // SAFETY: AVX2 and FMA are present (Avx512 implies them, see `detect`).
                    return unsafe { extremes_avx2(g, px, py) };
                }
                _ => {}
            }
        }
        extremes_generic(g, px, py)
    }
}
