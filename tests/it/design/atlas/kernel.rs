//! Tests of `src/design/atlas/kernel.rs` (`deltatwin::design::atlas::kernel`).

/// The unit tests of `src/design/atlas/kernel.rs`, moved here so that the crate's tests are one binary
/// (issue 11); they use its public API.
mod unit {
    use deltatwin::design::atlas::kernel::*;

    #[test]
    fn chebyshev_root_matches_trigonometric_form() {
        let mut worst_far: f64 = 0.0;
        for k in 0..=100_000 {
            let s = FAR_LO + (1.0 - FAR_LO) * k as f64 / 100_000.0;
            let exact = (2.0 * s.min(1.0).acos() / 3.0).cos();
            worst_far = worst_far.max((far_root(s) - exact).abs());
            // It is a root of 4t³ − 3t = 2s² − 1.
            let t = far_root(s);
            assert!((4.0 * t * t * t - 3.0 * t - (2.0 * s * s - 1.0)).abs() < 2e-14);
        }
        assert!(worst_far < 2e-15, "worst far {worst_far}");
    }
}
