//! Property and oracle tests of `deltatwin::signal`: the thesis multisine has zero mean, exact
//! integer periods and a flat spectrum; its double integral is the analytic displacement; the
//! random stream is stable; the recipes match the thesis numbers.

use deltatwin::analysis::{Averaging, SpectrumAverage, Window, linear_spectrum};
use deltatwin::signal::{
    self, DesignSignalSpec, MultisineSpec, PhaseKind, SignalError, ThreeAxisSignal, WhiteNoiseSpec,
    band_limited_white_noise, design_signal_sets, integrate_periodic, multisine, seeded_rng,
    uniform01,
};
use proptest::prelude::*;
use rustfft::{FftPlanner, num_complex::Complex64};

fn dft(x: &[f64]) -> Vec<Complex64> {
    let mut b: Vec<Complex64> = x.iter().map(|&v| Complex64::new(v, 0.0)).collect();
    FftPlanner::new().plan_fft_forward(x.len()).process(&mut b);
    b
}

fn thesis_performance_spec() -> MultisineSpec {
    // 3.2.1: 1–100 Hz, 120 s, 1 m/s² RMS, at the 1024 Hz of the platform accelerometer.
    MultisineSpec {
        f_lo_hz: 1.0,
        f_hi_hz: 100.0,
        duration_s: 120.0,
        fs_hz: 1024.0,
        amplitude_mps2: 1.0,
        phases: PhaseKind::Random,
        target_rms_mps2: Some(1.0),
    }
}

#[test]
fn multisine_has_zero_mean_integer_periods_and_a_flat_spectrum() {
    let spec = thesis_performance_spec();
    let ms = multisine(&spec, &mut seeded_rng(2024, 0)).unwrap();
    let n = ms.accel_mps2.len();
    assert_eq!(n, 122_880);
    assert_eq!(ms.harmonics.len(), 99 * 120 + 1); // 1 Hz .. 100 Hz in steps of 1/120 Hz
    let mean = ms.accel_mps2.iter().sum::<f64>() / n as f64;
    assert!(mean.abs() < 1e-14, "mean {mean}");
    assert!((signal::rms(&ms.accel_mps2) - 1.0).abs() < 1e-12);
    // DFT over the record: every line on its bin with amplitude A/N (flat), nothing between
    // bins or outside the band: the record holds an integer number of periods of each line.
    let x = dft(&ms.accel_mps2);
    let line_amp = ms.harmonics[0].amplitude_mps2;
    let mut in_band = 0;
    for (k, c) in x.iter().enumerate().take(n / 2 + 1) {
        let amp = 2.0 * c.norm() / n as f64;
        let f = k as f64 / 120.0;
        if (1.0..=100.0).contains(&f) {
            in_band += 1;
            assert!(
                (amp - line_amp).abs() < 1e-12 * line_amp * 1e3,
                "bin {k}: {amp} vs {line_amp}"
            );
        } else {
            assert!(amp < 1e-12 * line_amp * 1e3, "bin {k} ({f} Hz) holds {amp}");
        }
    }
    assert_eq!(in_band, ms.harmonics.len());
    for h in &ms.harmonics {
        assert_eq!(h.amplitude_mps2, line_amp);
    }
}

#[test]
fn multisine_spectrum_through_the_analysis_reads_the_line_rms() {
    // Ties the two modules' contracts: a rectangular window over the whole record reads each
    // line's RMS, A/N/√2, in its bin.
    let spec = MultisineSpec {
        f_lo_hz: 0.5,
        f_hi_hz: 30.0,
        duration_s: 2.0,
        fs_hz: 256.0,
        amplitude_mps2: 10.0,
        phases: PhaseKind::Random,
        target_rms_mps2: None,
    };
    let ms = multisine(&spec, &mut seeded_rng(8, 0)).unwrap();
    let s = linear_spectrum(
        &ms.accel_mps2,
        256.0,
        &Averaging::new(512, Window::Rectangular),
        SpectrumAverage::Power,
    )
    .unwrap();
    let line_rms = 10.0 / 60.0 / 2f64.sqrt();
    for h in &ms.harmonics {
        assert!((s.rms[h.bin] - line_rms).abs() < 1e-13);
    }
    assert!(s.rms[0].abs() < 1e-14 && s.rms[61].abs() < 1e-14);
}

#[test]
fn double_integration_of_a_multisine_returns_the_analytic_displacement() {
    let sets = design_signal_sets(&DesignSignalSpec::thesis(1000.0, 7)).unwrap();
    for set in sets.iter().take(5) {
        for ms in set {
            let r = integrate_periodic(&ms.accel_mps2, ms.fs_hz).unwrap();
            let mut max_x: f64 = 0.0;
            let mut err_x: f64 = 0.0;
            let mut err_v: f64 = 0.0;
            let mut max_v: f64 = 0.0;
            for (i, (x, v)) in r.position_m.iter().zip(&r.velocity_mps).enumerate() {
                let t = i as f64 / ms.fs_hz;
                let (xa, va) = (ms.position_at(t), ms.velocity_at(t));
                max_x = max_x.max(xa.abs());
                max_v = max_v.max(va.abs());
                err_x = err_x.max((x - xa).abs());
                err_v = err_v.max((v - va).abs());
            }
            assert!(
                err_x < 1e-12 * max_x,
                "position error {err_x:e} of {max_x:e}"
            );
            assert!(
                err_v < 1e-12 * max_v,
                "velocity error {err_v:e} of {max_v:e}"
            );
            // No drift: zero mean position and velocity, and the record closes on itself.
            let n = r.position_m.len();
            assert!(r.position_m.iter().sum::<f64>().abs() / (n as f64) < 1e-15);
            let closing = (ms.position_at(ms.duration_s) - ms.position_at(0.0)).abs();
            assert!(closing < 1e-12 * max_x);
        }
    }
}

#[test]
fn design_signal_peaks_are_in_the_range_the_digest_reports() {
    // Digest 2.2: random-phase design signals reach about 24 / 23 / 38 mm (x / y / z) in most
    // sets. A loose band guards the recipe (amplitude 10/N per line, Z × 1.5) against a factor
    // error, not the exact draw.
    let sets = design_signal_sets(&DesignSignalSpec::thesis(1000.0, 1)).unwrap();
    let mut peaks = [Vec::new(), Vec::new(), Vec::new()];
    for set in &sets {
        let three = ThreeAxisSignal::from_multisines(set).unwrap();
        for (j, r) in three.integrate_periodic().unwrap().iter().enumerate() {
            peaks[j].push(r.position_m.iter().fold(0.0f64, |m, v| m.max(v.abs())) * 1e3);
        }
    }
    for (j, p) in peaks.iter_mut().enumerate() {
        p.sort_by(f64::total_cmp);
        let median = p[p.len() / 2];
        eprintln!(
            "design sets, axis {j}: peak position min {:.1} / median {median:.1} / max {:.1} mm",
            p[0],
            p[p.len() - 1]
        );
        let (lo, hi) = if j == 2 { (20.0, 60.0) } else { (12.0, 40.0) };
        assert!(
            (lo..hi).contains(&median),
            "axis {j}: median peak {median:.1} mm"
        );
    }
}

#[test]
fn regression_chacha8_first_uniform_of_seed_0_never_changes() {
    // Guards portability and version drift of the random source: if rand_chacha or our
    // deviate formula changes, every stored scenario result would silently change.
    // This is a snapshot, not an independent oracle: the first uniform of seed 0, stream 0,
    // recorded when the generator was introduced (0.7090754154265618); it must never change.
    let mut rng = seeded_rng(0, 0);
    let u = uniform01(&mut rng);
    assert_eq!(u.to_bits(), 0x3fe6_b0be_ecf4_f347, "first uniform {u}");
    // And streams of one seed are distinct sequences.
    assert_ne!(
        uniform01(&mut seeded_rng(0, 1)).to_bits(),
        0x3fe6_b0be_ecf4_f347
    );
}

#[test]
fn errors_name_the_offending_values() {
    let mut s = thesis_performance_spec();
    s.duration_s = 1.0001;
    assert!(matches!(
        multisine(&s, &mut seeded_rng(0, 0)),
        Err(SignalError::NonIntegerSampleCount { duration_s, .. }) if duration_s == 1.0001
    ));
    let mut s = thesis_performance_spec();
    s.f_hi_hz = 600.0;
    assert_eq!(
        multisine(&s, &mut seeded_rng(0, 0)).unwrap_err(),
        SignalError::BandAboveNyquist {
            f_hi_hz: 600.0,
            nyquist_hz: 512.0
        }
    );
    let mut s = thesis_performance_spec();
    s.duration_s = -2.0;
    assert_eq!(
        multisine(&s, &mut seeded_rng(0, 0)).unwrap_err(),
        SignalError::NotPositive {
            name: "duration_s",
            value: -2.0
        }
    );
    let mut s = thesis_performance_spec();
    s.f_lo_hz = 10.2;
    s.f_hi_hz = 10.25;
    s.duration_s = 1.0;
    assert!(matches!(
        multisine(&s, &mut seeded_rng(0, 0)),
        Err(SignalError::NoHarmonicInBand { .. })
    ));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// For any band, duration, seed and phase kind: zero mean, the requested RMS, periodic
    /// integration consistent with differentiation (a = −ω² x line by line, checked by
    /// re-integrating), and bit-identical regeneration from the same seed.
    #[test]
    fn multisine_invariants_hold_for_any_band_seed_and_phase_kind(
        duration_s in prop::sample::select(vec![1.0, 2.0, 2.5, 4.0]),
        f_lo_hz in 0.0f64..20.0,
        width_hz in 1.0f64..40.0,
        seed in any::<u64>(),
        schroeder in any::<bool>(),
        target in 0.1f64..10.0,
    ) {
        let spec = MultisineSpec {
            f_lo_hz,
            f_hi_hz: f_lo_hz + width_hz,
            duration_s,
            fs_hz: 128.0,
            amplitude_mps2: 3.0,
            phases: if schroeder { PhaseKind::Schroeder } else { PhaseKind::Random },
            target_rms_mps2: Some(target),
        };
        let a = multisine(&spec, &mut seeded_rng(seed, 0)).unwrap();
        let b = multisine(&spec, &mut seeded_rng(seed, 0)).unwrap();
        prop_assert_eq!(&a, &b);
        let n = a.accel_mps2.len() as f64;
        prop_assert!((a.accel_mps2.iter().sum::<f64>() / n).abs() < 1e-12 * target);
        prop_assert!((signal::rms(&a.accel_mps2) - target).abs() < 1e-12 * target);
        for h in &a.harmonics {
            prop_assert!(h.freq_hz >= f_lo_hz - 1e-9 && h.freq_hz <= f_lo_hz + width_hz + 1e-9);
        }
        let r = integrate_periodic(&a.accel_mps2, 128.0).unwrap();
        for i in (0..a.accel_mps2.len()).step_by(17) {
            let t = i as f64 / 128.0;
            let xa = a.position_at(t);
            prop_assert!((r.position_m[i] - xa).abs() < 1e-10 * target);
        }
    }
}

#[test]
fn white_noise_is_deterministic_band_limited_and_scaled() {
    let spec = WhiteNoiseSpec {
        f_lo_hz: 0.5,
        f_hi_hz: 50.0,
        duration_s: 120.0,
        fs_hz: 1024.0,
        rms_mps2: 1.0,
    };
    let a = band_limited_white_noise(&spec, &mut seeded_rng(3, 0)).unwrap();
    let b = band_limited_white_noise(&spec, &mut seeded_rng(3, 0)).unwrap();
    assert_eq!(a, b);
    assert!((signal::rms(&a) - 1.0).abs() < 1e-12);
    let x = dft(&a);
    let n = a.len();
    let total: f64 = x.iter().map(|c| c.norm_sqr()).sum();
    let outside: f64 = x
        .iter()
        .enumerate()
        .filter(|(k, _)| {
            let kk = (*k).min(n - *k) as f64 / 120.0;
            !(0.5..=50.0).contains(&kk)
        })
        .map(|(_, c)| c.norm_sqr())
        .sum();
    assert!(
        outside < 1e-24 * total,
        "energy outside the band {outside:e} of {total:e}"
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]
    /// The streaming decimator (contiguous fast path inside the record, edge extension near the
    /// ends, batched compaction) equals the batch filter bit for bit, at any length and factor.
    #[test]
    fn streaming_decimator_is_bit_identical_to_the_batch_filter(
        factor in 1usize..20,
        len in 1usize..12000,
        seed in 0u64..1000,
    ) {
        use deltatwin::signal::resample::{Decimator, StreamingDecimator};
        let d = Decimator::new(factor).unwrap();
        let x: Vec<f64> = (0..len)
            .map(|i| ((i as u64 * 2654435761 + seed) % 1000) as f64 * 1e-3 - 0.5)
            .collect();
        let mut s = StreamingDecimator::new(&d);
        x.iter().for_each(|&v| s.push(v));
        let (a, b) = (d.apply(&x), s.finish());
        prop_assert_eq!(a.len(), b.len());
        for (u, v) in a.iter().zip(&b) {
            prop_assert_eq!(u.to_bits(), v.to_bits());
        }
    }
}
