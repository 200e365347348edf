//! The normalised design atlas of thesis 2.1.2: surfaces `S_min(L, D)` and `S_max(L, D)` of the
//! minimum and maximum inverse condition number (ICN, eq 2.23) over a horizontal working square
//! of side 1, their contour lines, the fitted families of curves and the parameter laws.
//!
//! Owns: the atlas grid and its fast exact evaluation ([`kernel`], and the exact skipping of cells
//! that hold no extreme, [`prune`]), the exhaustive reference it is
//! tested against ([`reference`]), contour extraction ([`contour`]), the fits of eqs 2.31–2.46
//! ([`fit`], [`laws`]), the proportions tool ([`proportions`]), the `.npy`/JSON output ([`io`])
//! and the colour map ([`plot`]).
//!
//! May use: [`crate::kinematics`] (Jacobian, SVD-based ICN, actuator directions),
//! [`crate::design::inclusive_range`], rayon, nalgebra, npyz (files), plotters (PNG).
//!
//! Thesis: 2.1.2 (Method, Results, Discussion), eqs 2.22–2.46, Figs. 13–20, Annexes 2–3.
//!
//! ## Conventions
//! - Everything is normalised by the side of the working square: `L` (link length), `D = s − b`
//!   (actuator radius minus platform joint radius) and the positions `(x, y)` are pure numbers.
//!   A real machine with square side `a` (m) has `l = L·a`, `s = D·a + b`.
//! - The working area is sampled at `k·step`, `k = −n..=n`, `n = side/(2 step)` (thesis: side 1,
//!   step 0.01, 101 × 101 positions); a disc of the same diameter is available too.
//! - Grids: `L` and `D` are inclusive ranges (thesis: 1..100 step 0.1, 991 values each).
//!   Surfaces are stored row-major, `s[i_L · n_D + j_D]`.
//! - A pair with any unreachable position (`|p − D u_i| ≥ L`, an "imaginary" ICN) gets 0.
//!
//! ## Shortcuts, each proven against [`reference::exhaustive_extremes`] by tests
//! 1. Feasibility is decided analytically: `|p − D u_i|²` is convex in `p`, so the pair is
//!    feasible iff every vertex of the sample's convex hull (the farthest corner) is within reach.
//! 2. Mirror symmetry in `y`: the actuators sit at 0°, ±120°, so `y → −y` swaps rows 2 and 3 of
//!    `J` and flips the sign of its second column, leaving the singular values unchanged. Only
//!    positions with `y ≥ 0` are evaluated (the sample is symmetric by construction).
//! 3. The ICN comes from `JᵀJ` in closed form ([`kernel`]): the root of the trigonometric cubic
//!    farthest from the other two, the other two by deflation to a 2 × 2 problem (exact near
//!    repeated roots), the SVD only where `JᵀJ` is numerically a multiple of `I`.
//! 4. On the square, cells of positions whose bounds (from their four corners, second order in
//!    the cell size) prove they hold neither extreme are skipped ([`prune`]); the result is the
//!    same bits as evaluating every position ([`Method::Dense`]).
//!
//! The delta's three-fold rotational symmetry is not used: a rotation by 120° maps no lattice
//! position but the centre onto another one, so it cannot remove positions of the sample.
//!
//! Tests (`tests/design_atlas.rs`): max |fast − exhaustive SVD| ≈ 2e-15 on the check grids.

pub mod contour;
pub mod fit;
pub mod io;
pub mod kernel;
pub mod laws;
pub mod plot;
pub mod proportions;
pub mod prune;
pub mod reference;

use super::{DesignError, inclusive_range};
use crate::kinematics::Geometry;
use kernel::{LANES, PairGeometry, Simd};
use rayon::prelude::*;
use thiserror::Error;

/// Errors of the atlas: bad grids, bad levels, fits that cannot run, files.
#[derive(Debug, Error)]
pub enum AtlasError {
    #[error(transparent)]
    Design(#[from] DesignError),
    #[error("working area side {side} with step {step}: {reason}")]
    BadSample {
        side: f64,
        step: f64,
        reason: &'static str,
    },
    #[error("contour levels {from}:{to}:{step} are invalid: {reason}")]
    BadLevels {
        from: f64,
        to: f64,
        step: f64,
        reason: &'static str,
    },
    #[error("{what}: {reason}")]
    Fit { what: String, reason: String },
    #[error("cannot write {path}: {source}")]
    Io {
        path: std::path::PathBuf,
        source: std::io::Error,
    },
    #[error("cannot draw {path}: {reason}")]
    Plot {
        path: std::path::PathBuf,
        reason: String,
    },
}

/// Shape of the horizontal section of the working volume.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Shape {
    /// The thesis's square of side `side`.
    Square,
    /// The disc of diameter `side` (grid positions with `x² + y² ≤ (side/2)²`).
    Disc,
}

/// An inclusive range `from:to:step`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GridRange {
    pub from: f64,
    pub to: f64,
    pub step: f64,
}

impl GridRange {
    pub const fn new(from: f64, to: f64, step: f64) -> Self {
        Self { from, to, step }
    }
    pub fn values(&self, name: &'static str) -> Result<Vec<f64>, DesignError> {
        inclusive_range(name, self.from, self.to, self.step)
    }
}

/// What to compute.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct AtlasSpec {
    /// Normalised link lengths `L` (thesis 1:100:0.1).
    pub link: GridRange,
    /// Normalised offsets `D = s − b` (thesis 1:100:0.1).
    pub offset: GridRange,
    /// Side of the working area (thesis 1; the normalisation length).
    pub side: f64,
    /// Sampling step of the working area (thesis 0.01).
    pub step: f64,
    pub shape: Shape,
}

impl AtlasSpec {
    /// The grid of thesis 2.1.2.
    pub fn thesis() -> Self {
        Self {
            link: GridRange::new(1.0, 100.0, 0.1),
            offset: GridRange::new(1.0, 100.0, 0.1),
            side: 1.0,
            step: 0.01,
            shape: Shape::Square,
        }
    }
}

/// The sampled working area.
#[derive(Debug, Clone)]
pub struct Sample {
    /// Every position `(x, y)`.
    pub points: Vec<(f64, f64)>,
    /// Positions with `y ≥ 0` (x then y), padded to a multiple of [`LANES`] by repeating the
    /// first one.
    pub half_x: Vec<f64>,
    pub half_y: Vec<f64>,
    /// Number of distinct positions in `half_x/half_y`.
    pub half_len: usize,
    /// Vertices of the convex hull of `points`.
    pub hull: Vec<(f64, f64)>,
    /// The half square cut into cells for the pruned search (`None` for the disc).
    pub cells: Option<prune::Cells>,
}

impl Sample {
    pub fn new(shape: Shape, side: f64, step: f64) -> Result<Self, AtlasError> {
        let bad = |reason| AtlasError::BadSample { side, step, reason };
        if !(side.is_finite() && step.is_finite() && side > 0.0 && step > 0.0) {
            return Err(bad("side and step must be finite and > 0"));
        }
        let n_real = 0.5 * side / step;
        let n = n_real.round();
        if (n - n_real).abs() > 1e-6 || !(1.0..=10_000.0).contains(&n) {
            return Err(bad(
                "half the side must be a whole number (1..10000) of steps",
            ));
        }
        let n = n as i64;
        let inside = |kx: i64, ky: i64| match shape {
            Shape::Square => true,
            Shape::Disc => kx * kx + ky * ky <= n * n,
        };
        let mut lattice = Vec::new();
        for kx in -n..=n {
            for ky in -n..=n {
                if inside(kx, ky) {
                    lattice.push((kx, ky));
                }
            }
        }
        let at = |(kx, ky): (i64, i64)| (kx as f64 * step, ky as f64 * step);
        let points: Vec<(f64, f64)> = lattice.iter().copied().map(at).collect();
        let mut half_x = Vec::new();
        let mut half_y = Vec::new();
        for &(kx, ky) in &lattice {
            if ky >= 0 {
                let (x, y) = at((kx, ky));
                half_x.push(x);
                half_y.push(y);
            }
        }
        let half_len = half_x.len();
        while half_x.len() % LANES != 0 {
            half_x.push(half_x[0]);
            half_y.push(half_y[0]);
        }
        let hull = convex_hull(&lattice).into_iter().map(at).collect();
        let cells = (shape == Shape::Square).then(|| prune::Cells::square(n, step));
        Ok(Self {
            points,
            half_x,
            half_y,
            half_len,
            hull,
            cells,
        })
    }
}

/// Vertices of the convex hull of lattice points (Andrew's monotone chain, exact integers).
fn convex_hull(points: &[(i64, i64)]) -> Vec<(i64, i64)> {
    let mut p = points.to_vec();
    p.sort_unstable();
    p.dedup();
    if p.len() <= 2 {
        return p;
    }
    let cross = |o: (i64, i64), a: (i64, i64), b: (i64, i64)| {
        (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0)
    };
    let mut hull: Vec<(i64, i64)> = Vec::with_capacity(2 * p.len());
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &(i64, i64)>> = if pass == 0 {
            Box::new(p.iter())
        } else {
            Box::new(p.iter().rev())
        };
        for &q in iter {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], q) <= 0
            {
                hull.pop();
            }
            hull.push(q);
        }
        hull.pop();
    }
    hull
}

/// How the surfaces were evaluated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// Analytic feasibility, mirror symmetry, closed-form kernel, and on the square the exact
    /// pruning of [`prune`] (the default).
    Fast,
    /// As `Fast` without the pruning: the kernel at every position of the half sample (what the
    /// pruning is tested against, bit for bit).
    Dense,
    /// Every position, SVD of every Jacobian ([`reference::exhaustive_extremes`]).
    Exhaustive,
}

/// Counters of one atlas computation.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct AtlasStats {
    pub pairs: u64,
    pub feasible_pairs: u64,
    /// ICN evaluations actually performed (padding included for the fast method).
    pub evaluations: u64,
    /// Positions recomputed by SVD (`JᵀJ` numerically isotropic).
    pub svd_fallbacks: u64,
}

/// The surfaces `S_min`, `S_max` on the `(L, D)` grid.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Atlas {
    pub spec: AtlasSpec,
    /// `L` values (rows).
    pub link: Vec<f64>,
    /// `D` values (columns).
    pub offset: Vec<f64>,
    /// `S_min[i_L · n_D + j_D]`.
    #[serde(skip)]
    pub s_min: Vec<f64>,
    /// `S_max[i_L · n_D + j_D]`.
    #[serde(skip)]
    pub s_max: Vec<f64>,
    pub stats: AtlasStats,
    pub positions_per_pair: usize,
    pub method: Method,
    pub simd: Simd,
}

impl Atlas {
    pub fn rows(&self) -> usize {
        self.link.len()
    }
    pub fn cols(&self) -> usize {
        self.offset.len()
    }
    pub fn at(&self, i_link: usize, j_offset: usize) -> (f64, f64) {
        let k = i_link * self.cols() + j_offset;
        (self.s_min[k], self.s_max[k])
    }
}

/// The radial unit vectors of the thesis's actuators, as the kinematics module computes them.
pub fn actuator_directions() -> [(f64, f64); 3] {
    // Any valid geometry: only the angles matter.
    let g = Geometry::thesis();
    let r = |i| {
        let v = g.radial(i);
        (v.x, v.y)
    };
    [r(0), r(1), r(2)]
}

/// Compute the atlas. Rows of `L` run in parallel; every pair writes only its own cells, so the
/// result does not depend on the number of threads.
pub fn compute(spec: &AtlasSpec, method: Method) -> Result<Atlas, AtlasError> {
    compute_observed(spec, method, &|_, _| {})
}

/// [`compute`], calling `row_done(rows_done, rows)` as each row of `L` ends (from the worker
/// threads, in no particular order): the CLI's progress bar.
pub fn compute_observed(
    spec: &AtlasSpec,
    method: Method,
    row_done: &(dyn Fn(usize, usize) + Sync),
) -> Result<Atlas, AtlasError> {
    let link = spec.link.values("L")?;
    let offset = spec.offset.values("D")?;
    // Count the work before sampling the area: a fine step times a fine grid runs for days.
    let side_points = (spec.side / spec.step + 1.0).powi(2);
    super::check_evaluations(
        "L × D × area",
        format!("{} × {} × {side_points:.0}", link.len(), offset.len()),
        (link.len() * offset.len()) as f64 * side_points,
    )?;
    let sample = Sample::new(spec.shape, spec.side, spec.step)?;
    let radial = actuator_directions();
    let simd = Simd::detect();
    let nd = offset.len();
    let mut s_min = vec![0.0; link.len() * nd];
    let mut s_max = vec![0.0; link.len() * nd];
    let rows_done = std::sync::atomic::AtomicUsize::new(0);
    let stats = s_min
        .par_chunks_mut(nd)
        .zip(s_max.par_chunks_mut(nd))
        .zip(link.par_iter())
        .map(|((row_min, row_max), &l)| {
            let mut st = AtlasStats::default();
            let mut scratch = prune::Scratch::default();
            for (j, &d) in offset.iter().enumerate() {
                st.pairs += 1;
                let (lo, hi) = match method {
                    Method::Exhaustive => {
                        st.evaluations += sample.points.len() as u64;
                        reference::exhaustive_extremes(l, d, &sample)
                    }
                    Method::Fast | Method::Dense => {
                        let g = PairGeometry::new(l, d, &radial);
                        if !g.reaches_all(&sample.hull) {
                            (0.0, 0.0)
                        } else {
                            let e = match (&sample.cells, method) {
                                (Some(cells), Method::Fast) => {
                                    let (e, n) = cells.extremes(simd, &g, &mut scratch);
                                    st.evaluations += n;
                                    e
                                }
                                _ => {
                                    st.evaluations += sample.half_x.len() as u64;
                                    simd.extremes(&g, &sample.half_x, &sample.half_y)
                                }
                            };
                            st.svd_fallbacks += e.svd_fallbacks as u64;
                            (e.min_ratio.sqrt(), e.max_ratio.sqrt())
                        }
                    }
                };
                if hi > 0.0 {
                    st.feasible_pairs += 1;
                }
                row_min[j] = lo;
                row_max[j] = hi;
            }
            let done = rows_done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            row_done(done, link.len());
            st
        })
        .reduce(AtlasStats::default, |a, b| AtlasStats {
            pairs: a.pairs + b.pairs,
            feasible_pairs: a.feasible_pairs + b.feasible_pairs,
            evaluations: a.evaluations + b.evaluations,
            svd_fallbacks: a.svd_fallbacks + b.svd_fallbacks,
        });
    Ok(Atlas {
        spec: *spec,
        link,
        offset,
        s_min,
        s_max,
        stats,
        positions_per_pair: sample.points.len(),
        method,
        simd,
    })
}
