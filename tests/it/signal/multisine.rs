//! Tests of `src/signal/multisine.rs` (`deltatwin::signal::multisine`).

/// The unit tests of `src/signal/multisine.rs`, moved here so that the crate's tests are one binary
/// (issue 11); they use its public API.
mod unit {
    use deltatwin::signal::SignalError;
    use deltatwin::signal::analytic::{self, DesignSignalSpec};
    use deltatwin::signal::multisine::*;
    use deltatwin::signal::rng::seeded_rng;

    fn spec() -> MultisineSpec {
        MultisineSpec {
            f_lo_hz: 0.5,
            f_hi_hz: 30.0,
            duration_s: 2.0,
            fs_hz: 256.0,
            amplitude_mps2: 10.0,
            phases: PhaseKind::Random,
            target_rms_mps2: None,
        }
    }

    #[test]
    fn thesis_band_has_sixty_harmonics_of_a_sixtieth() {
        let ms = multisine(&spec(), &mut seeded_rng(1, 0)).unwrap();
        assert_eq!(ms.harmonics.len(), 60);
        assert_eq!(ms.harmonics[0].bin, 1);
        assert_eq!(ms.harmonics[59].freq_hz, 30.0);
        for h in &ms.harmonics {
            assert!((h.amplitude_mps2 - 10.0 / 60.0).abs() < 1e-15);
        }
    }

    #[test]
    fn ifft_synthesis_equals_direct_cosine_sum() {
        let ms = multisine(&spec(), &mut seeded_rng(2, 0)).unwrap();
        for (i, &a) in ms.accel_mps2.iter().enumerate().step_by(7) {
            let direct = ms.accel_at(i as f64 / ms.fs_hz);
            assert!((a - direct).abs() < 1e-12, "sample {i}: {a} vs {direct}");
        }
    }

    #[test]
    fn rms_scaling_hits_the_target_and_scales_the_lines() {
        let mut s = spec();
        s.target_rms_mps2 = Some(1.0);
        let ms = multisine(&s, &mut seeded_rng(3, 0)).unwrap();
        assert!((deltatwin::signal::rms(&ms.accel_mps2) - 1.0).abs() < 1e-12);
        // Parseval on the lines: rms² = Σ A²/2.
        let p: f64 = ms
            .harmonics
            .iter()
            .map(|h| h.amplitude_mps2.powi(2) / 2.0)
            .sum();
        assert!((p - 1.0).abs() < 1e-12);
    }

    #[test]
    fn schroeder_phases_follow_the_formula_and_use_no_randomness() {
        let mut s = spec();
        s.phases = PhaseKind::Schroeder;
        let a = multisine(&s, &mut seeded_rng(1, 0)).unwrap();
        let b = multisine(&s, &mut seeded_rng(99, 5)).unwrap();
        assert_eq!(a, b);
        let n = a.harmonics.len() as f64;
        let k = 3.0;
        let expected = -std::f64::consts::PI * k * (k - 1.0) / n;
        assert!((a.harmonics[2].phase_rad - expected).abs() < 1e-15);
        // Schroeder's point: a lower crest factor than typical random phases.
        let crest =
            |x: &[f64]| x.iter().fold(0.0f64, |m, v| m.max(v.abs())) / deltatwin::signal::rms(x);
        assert!(crest(&a.accel_mps2) < 2.0, "crest {}", crest(&a.accel_mps2));
    }

    #[test]
    fn band_above_nyquist_is_refused_naming_the_edge() {
        let mut s = spec();
        s.f_hi_hz = 128.0;
        let err = multisine(&s, &mut seeded_rng(1, 0)).unwrap_err();
        assert_eq!(
            err,
            SignalError::BandAboveNyquist {
                f_hi_hz: 128.0,
                nyquist_hz: 128.0
            }
        );
    }

    #[test]
    fn design_sets_follow_the_recipe() {
        let sets = design_signal_sets(&DesignSignalSpec::thesis(256.0, 11)).unwrap();
        assert_eq!(sets.len(), 25);
        for set in &sets {
            assert_eq!(set[0].harmonics.len(), 60);
            assert!((set[0].harmonics[0].amplitude_mps2 - 10.0 / 60.0).abs() < 1e-15);
            assert!((set[2].harmonics[0].amplitude_mps2 - 1.5 * 10.0 / 60.0).abs() < 1e-15);
            assert_eq!(set[0].accel_mps2.len(), 512);
        }
        // Every set and axis is a different draw.
        assert_ne!(
            sets[0][0].harmonics[0].phase_rad,
            sets[0][1].harmonics[0].phase_rad
        );
        assert_ne!(
            sets[0][0].harmonics[0].phase_rad,
            sets[1][0].harmonics[0].phase_rad
        );
        // A set is the analytic recipe's set, sampled.
        let alone = analytic::Multisine::design_set(&DesignSignalSpec::thesis(256.0, 11), 4);
        for (h, line) in sets[4][1].harmonics.iter().zip(&alone.axes[1]) {
            assert_eq!(h.phase_rad, line.phase_rad);
        }
        let t = 17.0 / 256.0;
        assert!((sets[4][1].accel_mps2[17] - alone.accel_mps2(t).y).abs() < 1e-12);
    }
}
