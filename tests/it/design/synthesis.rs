//! Tests of `src/design/synthesis.rs` (`deltatwin::design::synthesis`).

/// The unit tests of `src/design/synthesis.rs`, moved here so that the crate's tests are one binary
/// (issue 11); they use its public API.
mod unit {
    use deltatwin::design::DesignError;
    use deltatwin::design::synthesis::*;

    #[test]
    fn thesis_grid_search_chooses_215_420() {
        let r = synthesize(&SynthesisSpec::thesis()).unwrap();
        let c = r.choice.expect("a feasible pair");
        assert!((c.link_length_m - 0.215).abs() < 1e-12);
        assert!((c.base_radius_m - 0.420).abs() < 1e-12);
        assert!((c.cmin - 0.55).abs() < 0.005 && (c.cmax - 0.91).abs() < 0.005);
        assert_eq!(r.pairs_total, 21 * 26);
        // Every feasible pair really meets the thresholds.
        assert!(r.feasible.iter().all(|p| p.cmin > 0.55 && p.cmax > 0.9));
    }

    #[test]
    fn stricter_threshold_moves_the_choice_to_larger_dimensions() {
        let mut spec = SynthesisSpec::thesis();
        spec.cmin_min = 0.59;
        let c = synthesize(&spec).unwrap().choice.unwrap();
        assert!(c.link_length_m + c.base_radius_m > 0.215 + 0.420);
        assert!(c.cmin > 0.59);
    }

    #[test]
    fn malformed_range_is_a_typed_error() {
        let mut spec = SynthesisSpec::thesis();
        spec.link_step_m = 0.0;
        assert!(matches!(
            synthesize(&spec),
            Err(DesignError::BadRange { name: "link", .. })
        ));
    }
}
