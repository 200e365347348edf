//! The fast atlas (analytic feasibility, mirror symmetry, closed-form kernel) against the
//! exhaustive SVD evaluation of every position, thesis 2.1.2.

use deltatwin::design::atlas::{self, AtlasSpec, GridRange, Method, Shape};

fn max_error(spec: &AtlasSpec) -> (f64, u64, u64) {
    let fast = atlas::compute(spec, Method::Fast).unwrap();
    let slow = atlas::compute(spec, Method::Exhaustive).unwrap();
    assert_eq!(fast.s_min.len(), slow.s_min.len());
    let mut worst: f64 = 0.0;
    for k in 0..fast.s_min.len() {
        // Feasibility must agree exactly (0 versus a positive value is a wrong answer).
        assert_eq!(
            fast.s_max[k] == 0.0,
            slow.s_max[k] == 0.0,
            "feasibility differs at {k}"
        );
        worst = worst
            .max((fast.s_min[k] - slow.s_min[k]).abs())
            .max((fast.s_max[k] - slow.s_max[k]).abs());
    }
    (worst, fast.stats.feasible_pairs, fast.stats.pairs)
}

#[test]
fn fast_atlas_equals_exhaustive_svd_on_thesis_sample() {
    // The thesis's working square (101 × 101 positions) on a coarse (L, D) grid spanning 1..100.
    let spec = AtlasSpec {
        link: GridRange::new(1.0, 100.0, 4.3),
        offset: GridRange::new(1.0, 100.0, 4.7),
        ..AtlasSpec::thesis()
    };
    let (worst, feasible, pairs) = max_error(&spec);
    eprintln!(
        "thesis sample: max |fast − SVD| = {worst:.3e} over {feasible}/{pairs} feasible pairs"
    );
    assert!(feasible > 100 && feasible < pairs);
    assert!(worst < 1e-9, "max error {worst}");
}

#[test]
fn fast_atlas_equals_exhaustive_svd_near_feasibility_edge_and_small_sizes() {
    // Small robots (sizes comparable with the square) and the L ≈ D + 0.7 edge, where h → 0.
    for shape in [Shape::Square, Shape::Disc] {
        let spec = AtlasSpec {
            link: GridRange::new(1.0, 8.0, 0.1),
            offset: GridRange::new(1.0, 7.0, 0.1),
            side: 1.0,
            step: 0.05,
            shape,
        };
        let (worst, feasible, pairs) = max_error(&spec);
        eprintln!(
            "{shape:?}: max |fast − SVD| = {worst:.3e} over {feasible}/{pairs} feasible pairs"
        );
        assert!(feasible > 100 && feasible < pairs);
        assert!(worst < 1e-9, "{shape:?}: max error {worst}");
    }
}

#[test]
fn atlas_is_identical_whatever_the_thread_count() {
    let spec = AtlasSpec {
        link: GridRange::new(1.0, 30.0, 0.7),
        offset: GridRange::new(1.0, 30.0, 0.9),
        ..AtlasSpec::thesis()
    };
    let run = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| atlas::compute(&spec, Method::Fast).unwrap())
    };
    let (one, three) = (run(1), run(3));
    assert_eq!(one.s_min, three.s_min);
    assert_eq!(one.s_max, three.s_max);
    assert_eq!(one.stats, three.stats);
}

#[test]
fn pruned_search_gives_the_same_bits_as_every_position() {
    // The thesis's square over the whole (L, D) range, then small robots near the feasibility
    // edge on a coarser square: the skipped cells never held an extreme.
    let specs = [
        AtlasSpec {
            link: GridRange::new(1.0, 100.0, 1.3),
            offset: GridRange::new(1.0, 100.0, 1.1),
            ..AtlasSpec::thesis()
        },
        AtlasSpec {
            link: GridRange::new(1.0, 8.0, 0.05),
            offset: GridRange::new(1.0, 7.0, 0.05),
            step: 0.05,
            ..AtlasSpec::thesis()
        },
    ];
    for (k, spec) in specs.into_iter().enumerate() {
        let pruned = atlas::compute(&spec, Method::Fast).unwrap();
        let dense = atlas::compute(&spec, Method::Dense).unwrap();
        assert_eq!(pruned.s_min, dense.s_min);
        assert_eq!(pruned.s_max, dense.s_max);
        assert_eq!(pruned.stats.feasible_pairs, dense.stats.feasible_pairs);
        eprintln!(
            "step {}: {} of {} evaluations",
            spec.step, pruned.stats.evaluations, dense.stats.evaluations
        );
        // On the thesis's square most cells are skipped (on a 21 × 21 square the corners and
        // the padding of the few cells cost about what they save).
        if k == 0 {
            assert!(pruned.stats.evaluations * 3 < dense.stats.evaluations);
        }
    }
}
mod contour;
mod fit;
mod kernel;
