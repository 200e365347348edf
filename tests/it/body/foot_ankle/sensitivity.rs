//! Tests of `src/body/foot_ankle/sensitivity.rs` (`deltatwin::body::foot_ankle::sensitivity`).

/// The unit tests of `src/body/foot_ankle/sensitivity.rs`, moved here so that the crate's tests are one binary
/// (issue 11); they use its public API.
mod unit {
    use deltatwin::body::foot_ankle::sensitivity::*;

    use deltatwin::body::foot_ankle::FootAnkleFile;

    #[test]
    fn draws_are_seeded_and_have_the_requested_spread() {
        let f = FootAnkleFile::builtin();
        let base = f.set("table25", "t").unwrap();
        let s = MonteCarloSettings {
            sets: 2000,
            relative_sd: 0.2,
            seed: 7,
        };
        let a = perturbed_sets(&base, &s);
        let b = perturbed_sets(&base, &s);
        assert_eq!(a, b);
        let ka: Vec<f64> = a.iter().map(|p| p.k_a / base.k_a).collect();
        let st = MeanSd::of(&ka);
        // 2000 draws: mean within 3 σ/√n = 0.013, sd within ~5 %.
        assert!((st.mean - 1.0).abs() < 0.015, "{st:?}");
        assert!((st.sd - 0.2).abs() < 0.012, "{st:?}");
        let other = perturbed_sets(&base, &MonteCarloSettings { seed: 8, ..s });
        assert_ne!(a, other);
    }

    #[test]
    fn mean_sd_matches_hand_computation() {
        let m = MeanSd::of(&[1.0, 2.0, 3.0, 4.0]);
        assert_eq!(m.mean, 2.5);
        assert!((m.sd - (5.0f64 / 3.0).sqrt()).abs() < 1e-15);
    }
}
