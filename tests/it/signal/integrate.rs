//! Tests of `src/signal/integrate.rs` (`deltatwin::signal::integrate`).

/// The unit tests of `src/signal/integrate.rs`, moved here so that the crate's tests are one binary
/// (issue 11); they use its public API.
mod unit {
    use deltatwin::signal::integrate::*;

    #[test]
    fn periodic_integration_of_a_cosine_is_exact() {
        // a = A cos(ωt) with 3 periods in the record → x = −A/ω² cos(ωt), v = A/ω sin(ωt).
        let fs = 100.0;
        let n = 200;
        let f = 1.5;
        let w = std::f64::consts::TAU * f;
        let a: Vec<f64> = (0..n).map(|i| 2.0 * (w * i as f64 / fs).cos()).collect();
        let r = integrate_periodic(&a, fs).unwrap();
        for i in 0..n {
            let t = i as f64 / fs;
            assert!((r.velocity_mps[i] - 2.0 / w * (w * t).sin()).abs() < 1e-13);
            assert!((r.position_m[i] + 2.0 / (w * w) * (w * t).cos()).abs() < 1e-13);
        }
    }

    #[test]
    fn detrended_integration_recovers_the_motion_up_to_its_linear_trend() {
        // 10.3 periods: not periodic in the record. The record cannot know the initial
        // conditions, so the oracle is the exact motion minus its own least-squares line
        // (x0 + v0 t); what remains is the trapezoid error, O((ω dt)²/12).
        let fs = 1000.0;
        let f = 10.3;
        let w = std::f64::consts::TAU * f;
        let amp_m = 1e-3;
        let n = 1000;
        let a: Vec<f64> = (0..n)
            .map(|i| -amp_m * w * w * (w * i as f64 / fs).sin())
            .collect();
        let r = integrate_detrended(&a, fs).unwrap();
        let mut x_exact: Vec<f64> = (0..n).map(|i| amp_m * (w * i as f64 / fs).sin()).collect();
        let slope = remove_linear_trend(&mut x_exact) * fs;
        let err = r
            .position_m
            .iter()
            .zip(&x_exact)
            .map(|(x, e)| (x - e).abs())
            .fold(0.0, f64::max);
        assert!(err < 1e-3 * amp_m, "max position error {err}");
        let v_amp = amp_m * w;
        let v_err = (0..n)
            .map(|i| (r.velocity_mps[i] - (v_amp * (w * i as f64 / fs).cos() - slope)).abs())
            .fold(0.0, f64::max);
        assert!(v_err < 1e-3 * v_amp, "max velocity error {v_err}");
        let mean = r.position_m.iter().sum::<f64>() / n as f64;
        assert!(mean.abs() < 1e-15);
    }
}
