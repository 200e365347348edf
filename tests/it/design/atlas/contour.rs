//! Tests of `src/design/atlas/contour.rs` (`deltatwin::design::atlas::contour`).

/// The unit tests of `src/design/atlas/contour.rs`, moved here so that the crate's tests are one binary
/// (issue 11); they use its public API.
mod unit {
    use deltatwin::design::atlas::contour::*;

    #[test]
    fn crossings_of_a_plane_lie_on_the_level_line() {
        // z = x + 2y on a 5 × 4 grid; the level 3.3 is the line x + 2y = 3.3.
        let xs: Vec<f64> = (0..5).map(|k| k as f64).collect();
        let ys: Vec<f64> = (0..4).map(|k| k as f64 * 0.5).collect();
        let z: Vec<f64> = ys
            .iter()
            .flat_map(|&y| xs.iter().map(move |&x| x + 2.0 * y))
            .collect();
        let g = Grid {
            xs: &xs,
            ys: &ys,
            z: &z,
        };
        let pts = g.crossings(3.3);
        assert_eq!(pts.len(), 4 + 3);
        for (x, y) in pts {
            assert!((x + 2.0 * y - 3.3).abs() < 1e-12);
        }
        assert_eq!(g.segments(3.3).len(), 6);
    }
}
