//! Tests of `src/analysis/spectrum.rs` (`deltatwin::analysis::spectrum`).

/// The unit tests of `src/analysis/spectrum.rs`, moved here so that the crate's tests are one binary
/// (issue 11); they use its public API.
mod unit {
    use deltatwin::analysis::AnalysisError;
    use deltatwin::analysis::spectrum::*;
    use deltatwin::analysis::window::Window;
    use rustfft::num_complex::Complex64;

    fn tone(f: f64, peak: f64, fs: f64, n: usize) -> Vec<f64> {
        (0..n)
            .map(|i| peak * (std::f64::consts::TAU * f * i as f64 / fs + 0.7).cos())
            .collect()
    }

    #[test]
    fn one_rms_sine_reads_one_rms_in_its_bin_with_hann() {
        let fs = 1024.0;
        let x = tone(20.0, 2f64.sqrt(), fs, 10 * 1024);
        for mode in [SpectrumAverage::Power, SpectrumAverage::Complex] {
            let s = linear_spectrum(&x, fs, &Averaging::new(1024, Window::Hann), mode).unwrap();
            assert_eq!(s.segments, 10);
            assert!((s.rms[20] - 1.0).abs() < 1e-12, "{mode:?}: {}", s.rms[20]);
        }
    }

    #[test]
    fn constant_reads_itself_at_dc() {
        let x = vec![0.3; 256];
        let s = linear_spectrum(
            &x,
            100.0,
            &Averaging::new(64, Window::Hann),
            SpectrumAverage::Power,
        )
        .unwrap();
        assert!((s.rms[0] - 0.3).abs() < 1e-14);
    }

    #[test]
    fn averaging_from_seconds_converts_and_refuses_fractional_samples() {
        assert_eq!(
            Averaging::from_seconds(1.0, 1024.0, Window::Hann)
                .unwrap()
                .segment_len,
            1024
        );
        assert!(matches!(
            Averaging::from_seconds(0.1, 1000.5, Window::Hann),
            Err(AnalysisError::NonIntegerSegment { fs_hz, .. }) if fs_hz == 1000.5
        ));
    }

    #[test]
    fn segments_with_overlap_are_counted_like_scipy() {
        let a = Averaging::new(256, Window::Hann).with_overlap(128);
        assert_eq!(a.segment_count(1024).unwrap(), 7);
        assert_eq!(a.segment_count(1100).unwrap(), 7);
        assert_eq!(
            Averaging::new(256, Window::Hann)
                .segment_count(1023)
                .unwrap(),
            3
        );
    }

    #[test]
    fn segment_longer_than_signal_names_both_lengths() {
        let e = psd_welch(&[0.0; 100], 10.0, &Averaging::new(128, Window::Hann)).unwrap_err();
        assert_eq!(
            e,
            AnalysisError::SegmentLongerThanSignal {
                segment_len: 128,
                signal_len: 100
            }
        );
        let e = psd_welch(
            &[0.0; 100],
            10.0,
            &Averaging::new(50, Window::Hann).with_overlap(50),
        )
        .unwrap_err();
        assert_eq!(
            e,
            AnalysisError::OverlapTooLarge {
                overlap_len: 50,
                segment_len: 50
            }
        );
    }

    #[test]
    fn h1_of_a_pure_gain_is_the_gain_with_unit_coherence() {
        let x: Vec<f64> = (0..4096)
            .map(|i| ((i * 7919) % 1000) as f64 / 1000.0 - 0.5)
            .collect();
        let y: Vec<f64> = x.iter().map(|v| -2.5 * v).collect();
        let f = frf_h1(&x, &y, 100.0, &Averaging::new(512, Window::Hann)).unwrap();
        for k in 1..f.freq_hz.len() - 1 {
            assert!((f.h1[k] - Complex64::new(-2.5, 0.0)).norm() < 1e-10);
            assert!((f.h2[k] - Complex64::new(-2.5, 0.0)).norm() < 1e-10);
            assert!((f.coherence[k] - 1.0).abs() < 1e-10);
        }
    }
}
