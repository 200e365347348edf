//! Tests of `src/signal/drive.rs` (`deltatwin::signal::drive`).

/// The unit tests of `src/signal/drive.rs`, moved here so that the crate's tests are one binary
/// (issue 11); they use its public API.
mod unit {
    use deltatwin::signal::drive::*;

    fn sine_period(fs: f64, f: f64, n: usize) -> Vec<f64> {
        (0..n)
            .map(|k| (std::f64::consts::TAU * f * k as f64 / fs).sin())
            .collect()
    }

    #[test]
    fn starts_at_rest_and_equals_the_target_after_the_lead_in() {
        let fs = 1024.0;
        let p = sine_period(fs, 5.0, 1024);
        let d =
            DriveTrajectory::from_periodic(&[p.clone(), p.clone(), p.clone()], fs, 1, 2).unwrap();
        assert_eq!(d.len(), 3 * 1024);
        for axis in 0..3 {
            assert_eq!(d.position_m[axis][0], 0.0);
            assert_eq!(d.velocity_mps[axis][0], 0.0);
            assert_eq!(d.accel_mps2[axis][0], 0.0);
            for k in 1024..3 * 1024 {
                assert!((d.accel_mps2[axis][k] - p[k % 1024]).abs() < 1e-12);
            }
        }
        // Position of a 1 m/s² sine at 5 Hz: amplitude 1/ω².
        let w = std::f64::consts::TAU * 5.0;
        let peak = d.peak_position_m()[0];
        assert!((peak - 1.0 / (w * w)).abs() < 1e-6, "{peak}");
    }

    #[test]
    fn a_short_lead_in_ends_on_the_period_start() {
        let fs = 1024.0;
        let p = sine_period(fs, 5.0, 4096);
        let d =
            DriveTrajectory::with_lead_in(&[p.clone(), p.clone(), p.clone()], fs, 300, 1).unwrap();
        assert_eq!(d.len(), 300 + 4096);
        assert_eq!(d.accel_mps2[0][0], 0.0);
        for (k, pk) in p.iter().enumerate() {
            assert!((d.accel_mps2[0][300 + k] - pk).abs() < 1e-12);
        }
    }

    #[test]
    fn the_fade_in_is_consistent_with_its_derivatives() {
        // Finite differences of position give velocity, of velocity give acceleration.
        let fs = 4096.0;
        let p = sine_period(fs, 3.0, 4096);
        let d = DriveTrajectory::from_periodic(&[p.clone(), p.clone(), p], fs, 1, 1).unwrap();
        let h = 1.0 / fs;
        for k in (10..4000).step_by(97) {
            let v_fd = (d.position_m[0][k + 1] - d.position_m[0][k - 1]) / (2.0 * h);
            let a_fd = (d.velocity_mps[0][k + 1] - d.velocity_mps[0][k - 1]) / (2.0 * h);
            assert!((v_fd - d.velocity_mps[0][k]).abs() < 1e-6, "v at {k}");
            assert!((a_fd - d.accel_mps2[0][k]).abs() < 1e-4, "a at {k}");
        }
    }
}
