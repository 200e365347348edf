//! Tests of `src/signal/analytic.rs` (`deltatwin::signal::analytic`).

/// The unit tests of `src/signal/analytic.rs`, moved here so that the crate's tests are one binary
/// (issue 11); they use its public API.
mod unit {
    use deltatwin::signal::analytic::*;
    use deltatwin::signal::rng::{seeded_rng, uniform01};

    /// The Schroeder multisine has the stated RMS over its period and repeats with it.
    #[test]
    fn schroeder_multisine_rms_and_period() {
        let m = Multisine::schroeder(1, 2.0, 25, 1.5);
        let n = 20_000;
        let period = 0.5;
        let rms = ((0..n)
            .map(|k| m.accel_mps2(k as f64 * period / n as f64).y.powi(2))
            .sum::<f64>()
            / n as f64)
            .sqrt();
        assert!((rms - 1.5).abs() < 1e-9, "{rms}");
        let a = m.accel_mps2(0.123);
        let b = m.accel_mps2(0.123 + period);
        assert!((a - b).norm() < 1e-9 && a.x == 0.0 && a.z == 0.0);
    }

    #[test]
    fn design_signal_has_the_thesis_harmonics() {
        let s = Multisine::design_2_2(7, 2.0, 0.5, 30.0);
        assert_eq!(s.axes[0].len(), 60);
        assert!((s.axes[0][0].freq_hz - 0.5).abs() < 1e-12);
        assert!((s.axes[0][59].freq_hz - 30.0).abs() < 1e-12);
        assert!((s.axes[0][0].amp_mps2 - 10.0 / 60.0).abs() < 1e-12);
        assert!((s.axes[2][0].amp_mps2 - 1.5 * 10.0 / 60.0).abs() < 1e-12);
        // Integer periods: displacement and velocity return to their start after T.
        let d0 = s.displacement_m(0.0);
        let d1 = s.displacement_m(2.0);
        assert!((d0 - d1).norm() < 1e-12);
        // The double integral's second derivative is the acceleration (central differences).
        let h = 1e-4;
        let t = 0.37;
        let dd = (s.displacement_m(t + h) - s.displacement_m(t) * 2.0 + s.displacement_m(t - h))
            / (h * h);
        assert!((dd - s.accel_mps2(t)).norm() < 1e-4);
    }

    /// The phases are the first draws of `ChaCha8Rng::seed_from_u64(seed)` in the order x, y, z
    /// (the twin's design-force report depends on this exact stream).
    #[test]
    fn design_phases_are_the_seeded_stream_in_axis_order() {
        let s = Multisine::design_2_2(22, 2.0, 0.5, 30.0);
        let mut rng = seeded_rng(22, 0);
        for axis in &s.axes {
            for h in axis {
                let p = uniform01(&mut rng) * std::f64::consts::TAU;
                assert_eq!(h.phase_rad.to_bits(), p.to_bits());
            }
        }
    }
}
