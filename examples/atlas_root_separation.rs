//! Diagnostic of the atlas kernel's closed form (thesis 2.1.2, eqs 2.24–2.30): the error of the
//! closed-form ICN against the SVD, binned by how close the two nearer roots of the cubic are
//! (`1 − |c|`, the separation [`closed_form_ratio`] returns). Taking both extremes from the cubic
//! would err by ~1e-14/s near a repeated root (see the module doc of
//! `deltatwin::design::atlas::kernel`); the kernel deflates the two near roots instead, and this
//! table shows the error staying at a few ulp however close they are (measured: worst
//! 6.5e-15, in the closest bin).
//!
//! Prints a table, asserts nothing (the kernel's tolerance is pinned by the atlas tests, fast
//! against exhaustive SVD, in `tests/it/design/atlas.rs`). Sweeps 60 × 60 (L, D) pairs over
//! 1..~100 and the half square y ≥ 0 (by mirror symmetry) of the thesis's unit working square,
//! step 0.01: 9.3 million positions, about 20 s of CPU in release.
//!
//! Run: `cargo run --release --example atlas_root_separation`.

use deltatwin::design::atlas::actuator_directions;
use deltatwin::design::atlas::kernel::{PairGeometry, closed_form_ratio};
use deltatwin::kinematics::inverse_condition_number;

/// Separation bins: bin `b` holds `1 − |c|` in `[1e-(b+1), 1e-b)`; the last one everything
/// closer.
const BINS: usize = 12;

/// Worst |closed-form ICN − SVD ICN| and the number of positions, per separation bin.
struct Histogram {
    worst: [f64; BINS],
    count: [u64; BINS],
}

impl Histogram {
    fn add(&mut self, separation: f64, err: f64) {
        let b = ((-separation.log10()).floor().max(0.0) as usize).min(BINS - 1);
        self.worst[b] = self.worst[b].max(err);
        self.count[b] += 1;
    }
}

/// Every reachable position of one (L, D) pair on the half square, into `h`.
fn sweep_pair(g: &PairGeometry, h: &mut Histogram) {
    for kx in -50..=50 {
        for ky in 0..=50 {
            let (x, y) = (kx as f64 * 0.01, ky as f64 * 0.01);
            if (0..3).any(|i| g.reach_sq(x, y, i) >= g.link_sq) {
                continue;
            }
            let (ratio, separation) = closed_form_ratio(g, x, y);
            let icn = inverse_condition_number(&g.jacobian(x, y));
            h.add(separation, (ratio.sqrt() - icn).abs());
        }
    }
}

fn main() {
    let radial = actuator_directions();
    let mut h = Histogram {
        worst: [0.0; BINS],
        count: [0; BINS],
    };
    for il in 0..60 {
        for jd in 0..60 {
            let link = 1.0 + il as f64 * 1.65;
            let offset = 1.0 + jd as f64 * 1.63;
            sweep_pair(&PairGeometry::new(link, offset, &radial), &mut h);
        }
    }
    for b in 0..BINS {
        println!(
            "1 − |c| in [1e-{}, 1e-{}): n = {:10}, worst |ICN − SVD| = {:.2e}",
            b + 1,
            b,
            h.count[b],
            h.worst[b]
        );
    }
}
