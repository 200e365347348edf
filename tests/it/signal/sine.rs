//! Tests of `src/signal/sine.rs` (`deltatwin::signal::sine`).

/// The unit tests of `src/signal/sine.rs`, moved here so that the crate's tests are one binary
/// (issue 11); they use its public API.
mod unit {
    use deltatwin::signal::sine::*;

    #[test]
    fn thesis_low_frequency_reductions_are_representable() {
        let plan5 = thesis_stepped_sine_plan(5.0, 4.0);
        let a: Vec<f64> = plan5.iter().take(8).map(|s| s.amplitude_mps2).collect();
        assert_eq!(a, vec![0.5, 1.0, 1.5, 2.0, 2.0, 2.0, 5.0, 5.0]);
        let plan1 = thesis_stepped_sine_plan(1.0, 4.0);
        let a: Vec<f64> = plan1.iter().take(3).map(|s| s.amplitude_mps2).collect();
        assert_eq!(a, vec![0.5, 1.0, 1.0]);
        assert_eq!(plan1.len(), 30);
        assert_eq!(plan1[29].freq_hz, 30.0);
    }

    #[test]
    fn rms_sine_reads_its_rms() {
        let x = sine(5.0, 2f64.sqrt(), 0.3, 10.0, 1024.0).unwrap();
        assert!((deltatwin::signal::rms(&x) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn stepped_sine_steps_and_ramps() {
        let steps = [
            SineStep {
                freq_hz: 2.0,
                amplitude_mps2: 1.0,
                duration_s: 2.0,
            },
            SineStep {
                freq_hz: 5.0,
                amplitude_mps2: 2.0,
                duration_s: 2.0,
            },
        ];
        let s = stepped_sine(&steps, 512.0, 0.25).unwrap();
        assert_eq!(s.accel_mps2.len(), 2048);
        assert_eq!(s.step_start, vec![0, 1024]);
        assert_eq!(s.steady_range(1), 1024 + 128..2048 - 128);
        // Inside the steady part the signal is the plain sine.
        let i = 1024 + 300;
        let t = 300.0 / 512.0;
        let expected = 2.0 * (std::f64::consts::TAU * 5.0 * t).sin();
        assert!((s.accel_mps2[i] - expected).abs() < 1e-12);
        // The ramps start each step from zero.
        assert_eq!(s.accel_mps2[1024], 0.0);
    }

    #[test]
    fn half_sine_pulse_has_its_peak_and_area() {
        let fs = 20480.0;
        let x = half_sine_pulse(100.0, 0.004, 0.01, 1.0, fs).unwrap();
        let area: f64 = x.iter().sum::<f64>() / fs;
        assert!((area - 2.0 * 100.0 * 0.004 / std::f64::consts::PI).abs() < 1e-3 * area);
        let peak = x.iter().cloned().fold(0.0, f64::max);
        // The sample nearest the crest is 0.24 samples off it.
        assert!((peak - 100.0).abs() < 1e-2, "peak {peak}");
        assert_eq!(x[0], 0.0);
    }
}
