//! Tests of `src/signal/noise.rs` (`deltatwin::signal::noise`).

/// The unit tests of `src/signal/noise.rs`, moved here so that the crate's tests are one binary
/// (issue 11); they use its public API.
mod unit {
    use deltatwin::signal::noise::*;
    use deltatwin::signal::rng::seeded_rng;
    use rustfft::FftPlanner;
    use rustfft::num_complex::Complex64;

    fn spec() -> WhiteNoiseSpec {
        WhiteNoiseSpec {
            f_lo_hz: 0.5,
            f_hi_hz: 50.0,
            duration_s: 10.0,
            fs_hz: 256.0,
            rms_mps2: 1.0,
        }
    }

    #[test]
    fn noise_has_the_target_rms_and_no_energy_outside_the_band() {
        let x = band_limited_white_noise(&spec(), &mut seeded_rng(5, 0)).unwrap();
        assert!((deltatwin::signal::rms(&x) - 1.0).abs() < 1e-12);
        let n = x.len();
        let mut buf: Vec<Complex64> = x.iter().map(|&v| Complex64::new(v, 0.0)).collect();
        FftPlanner::new().plan_fft_forward(n).process(&mut buf);
        let peak = buf.iter().map(|c| c.norm()).fold(0.0, f64::max);
        for (k, c) in buf.iter().enumerate().take(n / 2 + 1) {
            let f = k as f64 / 10.0;
            if !(0.5..=50.0).contains(&f) {
                assert!(
                    c.norm() < 1e-12 * peak,
                    "bin {k} ({f} Hz) holds {}",
                    c.norm()
                );
            }
        }
    }

    #[test]
    fn noise_is_gaussian_enough_and_seed_dependent() {
        let mut s = spec();
        s.duration_s = 200.0;
        let x = band_limited_white_noise(&s, &mut seeded_rng(6, 0)).unwrap();
        let n = x.len() as f64;
        let m4 = x.iter().map(|v| v.powi(4)).sum::<f64>() / n;
        // Kurtosis of a Gaussian is 3 (rms is exactly 1 here).
        assert!((m4 - 3.0).abs() < 0.15, "kurtosis {m4}");
        let y = band_limited_white_noise(&s, &mut seeded_rng(7, 0)).unwrap();
        assert_ne!(x, y);
    }
}
