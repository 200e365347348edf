//! Eq 2.37 and the parameter laws of thesis 2.1.2 from our surfaces.
//!
//! The full thesis grid (991 × 991 pairs × 10201 positions, 2.5e9 ICN evaluations after the
//! shortcuts) takes about 20 s in release on two free cores (33 s measured with other builds
//! running): under a minute, so CI runs it, beside the faster sub-grid check below.

use deltatwin::design::atlas::laws::{self, AnalysisSpec, THESIS_EQ_2_37};
use deltatwin::design::atlas::{self, AtlasSpec, GridRange, Method};

#[test]
#[ignore = "long check (~41 s on the 2-core machine): cargo test --release --test it -- --ignored"]
fn full_thesis_grid_refits_eq_2_37_and_the_s_max_laws() {
    let at = atlas::compute(&AtlasSpec::thesis(), Method::Fast).unwrap();
    let an = laws::analyse(&at, &AnalysisSpec::default()).unwrap();
    let f = an.eq_2_37.unwrap();
    let (a, b, rmse) = THESIS_EQ_2_37;
    eprintln!(
        "eq 2.37: L = {} D + {}, RMSE {}",
        f.slope, f.intercept, f.rmse
    );
    assert_eq!(f.points, 66);
    assert!((f.slope - a).abs() <= 0.01 * a, "slope {}", f.slope);
    assert!(
        (f.intercept - b).abs() <= 0.01 * b,
        "intercept {}",
        f.intercept
    );
    assert!((f.rmse - rmse).abs() <= 0.02, "rmse {}", f.rmse);
    // The S_max laws (eqs 2.38–2.41) refit within the thesis's acceptance RMSE.
    for law in an.laws.iter().take(4) {
        assert!(law.rmse < 0.05, "{}: rmse {}", law.name, law.rmse);
    }
}

#[test]
fn closest_s_min_points_follow_eq_2_37_on_a_sub_grid() {
    // L, D ∈ 1..25 hold the S_min contour vertices up to level 0.85 (the 0.90–0.95 vertices lie
    // at D ≈ 23–47). Those 56 points must lie on the thesis's line within its RMSE + 0.02.
    let spec = AtlasSpec {
        link: GridRange::new(1.0, 25.0, 0.1),
        offset: GridRange::new(1.0, 25.0, 0.1),
        ..AtlasSpec::thesis()
    };
    let at = atlas::compute(&spec, Method::Fast).unwrap();
    let an = laws::analyse(
        &at,
        &AnalysisSpec {
            levels: GridRange::new(0.30, 0.85, 0.01),
            ..AnalysisSpec::default()
        },
    )
    .unwrap();
    let (a, b, rmse) = THESIS_EQ_2_37;
    let pts: Vec<(f64, f64)> = an.levels.iter().filter_map(|l| l.s_min_closest).collect();
    assert_eq!(pts.len(), 56);
    let sse: f64 = pts.iter().map(|&(d, l)| (l - (a * d + b)).powi(2)).sum();
    let on_thesis_line = (sse / pts.len() as f64).sqrt();
    eprintln!("RMSE of the sub-grid closest points about eq 2.37: {on_thesis_line}");
    assert!(on_thesis_line <= rmse + 0.02, "{on_thesis_line}");
    // The vertices move away from the origin as the level rises (2.1.2.1).
    for w in pts.windows(2) {
        assert!(w[1].0.hypot(w[1].1) > w[0].0.hypot(w[0].1));
    }
}
