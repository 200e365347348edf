//! Tests of `src/analysis/window.rs` (`deltatwin::analysis::window`).

/// The unit tests of `src/analysis/window.rs`, moved here so that the crate's tests are one binary
/// (issue 11); they use its public API.
mod unit {
    use deltatwin::analysis::AnalysisError;
    use deltatwin::analysis::window::*;

    #[test]
    fn documented_gains_hold() {
        let g = Window::Hann.gains(1024, 1024.0).unwrap();
        assert!((g.coherent - 0.5).abs() < 1e-12);
        assert!((g.energy - 0.375).abs() < 1e-12);
        assert!((g.enbw_bins - 1.5).abs() < 1e-12);
        let r = Window::Rectangular.gains(100, 1.0).unwrap();
        assert_eq!((r.coherent, r.energy, r.enbw_bins), (1.0, 1.0, 1.0));
        let f = Window::Force { width_s: 0.1 }.gains(1000, 1000.0).unwrap();
        assert!((f.coherent - 0.101).abs() < 1e-12); // samples 0..=100
        let e = Window::Exponential { tau_s: 0.25 }
            .samples(1000, 1000.0)
            .unwrap();
        assert!((e[250] - (-1.0f64).exp()).abs() < 1e-15);
    }

    #[test]
    fn hann_is_periodic_form() {
        let w = Window::Hann.samples(8, 1.0).unwrap();
        assert_eq!(w[0], 0.0);
        assert!((w[4] - 1.0).abs() < 1e-15);
        assert!((w[1] - w[7]).abs() < 1e-15);
    }

    #[test]
    fn bad_window_parameters_are_named() {
        assert_eq!(
            Window::Exponential { tau_s: -1.0 }.samples(4, 1.0),
            Err(AnalysisError::NotPositive {
                name: "tau_s",
                value: -1.0
            })
        );
    }
}
