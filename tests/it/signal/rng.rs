//! Tests of `src/signal/rng.rs` (`deltatwin::signal::rng`).

/// The unit tests of `src/signal/rng.rs`, moved here so that the crate's tests are one binary
/// (issue 11); they use its public API.
mod unit {
    use deltatwin::signal::rng::*;
    use rand_chacha::rand_core::Rng;

    #[test]
    fn same_seed_and_stream_give_the_same_sequence() {
        let mut a = seeded_rng(7, 3);
        let mut b = seeded_rng(7, 3);
        for _ in 0..100 {
            assert_eq!(uniform01(&mut a).to_bits(), uniform01(&mut b).to_bits());
        }
    }

    #[test]
    fn streams_differ() {
        let mut a = seeded_rng(7, 0);
        let mut b = seeded_rng(7, 1);
        let va: Vec<u64> = (0..4).map(|_| a.next_u64()).collect();
        let vb: Vec<u64> = (0..4).map(|_| b.next_u64()).collect();
        assert_ne!(va, vb);
    }

    #[test]
    fn uniform_stays_in_unit_interval_and_normal_has_unit_variance() {
        let mut rng = seeded_rng(1, 0);
        let n = 200_000;
        let mut s = 0.0;
        let mut s2 = 0.0;
        for _ in 0..n {
            let u = uniform01(&mut rng);
            assert!((0.0..1.0).contains(&u));
            let g = standard_normal(&mut rng);
            s += g;
            s2 += g * g;
        }
        let mean = s / n as f64;
        let var = s2 / n as f64 - mean * mean;
        // 5 standard errors: sd(mean) = 1/sqrt(n) ≈ 0.0022, sd(var) ≈ sqrt(2/n) ≈ 0.0032.
        assert!(mean.abs() < 0.012, "mean {mean}");
        assert!((var - 1.0).abs() < 0.016, "var {var}");
    }
}
