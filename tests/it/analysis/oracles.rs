//! Oracle tests of `deltatwin::analysis` (RustFFT style: fixed seeds, explicit normalisation).
//!
//! - naive `O(N²)` DFT oracle for linear spectrum, PSD and cross spectrum;
//! - Parseval (property test over random signals, lengths, windows and overlaps);
//! - H1 of a 1-DOF oscillator simulated by an exact discretisation equals its analytic FRF;
//! - harmonics of a known distorted sine recovered exactly;
//! - the thesis metrics on signals whose answers are known analytically.

use deltatwin::analysis::{
    self, Averaging, Detrend, SpectrumAverage, Window, band_rms, crosstalk_row, frf_h1, harmonics,
    linear_spectrum, mean_quadratic_error, phase_difference, psd_welch, rms_above,
    rms_differences_pct, summarise_phase_differences, tolerance_check,
};
use deltatwin::signal::{Axis, ThreeAxisSignal, seeded_rng, standard_normal};
use nalgebra::{Matrix4, Vector2};
use proptest::prelude::*;
use rustfft::num_complex::Complex64;
use std::f64::consts::{PI, TAU};

fn gaussian(seed: u64, n: usize) -> Vec<f64> {
    let mut rng = seeded_rng(seed, 0);
    (0..n).map(|_| standard_normal(&mut rng)).collect()
}

/// The oracle: `X_k = Σ x[n] e^{−2πikn/N}`, computed term by term.
fn naive_dft(x: &[f64]) -> Vec<Complex64> {
    let n = x.len();
    (0..n)
        .map(|k| {
            x.iter()
                .enumerate()
                .map(|(i, &v)| {
                    // Reduce k·i mod n first so the angle stays accurate.
                    let ang = -TAU * ((k * i) % n) as f64 / n as f64;
                    Complex64::from_polar(v, ang)
                })
                .sum()
        })
        .collect()
}

fn max_rel(a: &[f64], b: &[f64]) -> f64 {
    let scale = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs() / scale)
        .fold(0.0, f64::max)
}

#[test]
fn spectra_match_a_naive_dft_oracle() {
    let fs = 200.0;
    let x = gaussian(1, 700);
    let y: Vec<f64> = gaussian(2, 700)
        .iter()
        .zip(&x)
        .map(|(a, b)| a + 0.5 * b)
        .collect();
    for (seg, overlap, window) in [
        (256, 0, Window::Rectangular),
        (200, 100, Window::Hann),
        (129, 40, Window::Hann),
    ] {
        let avg = Averaging::new(seg, window).with_overlap(overlap);
        let w = window.samples(seg, fs).unwrap();
        let (sw, sw2) = (w.iter().sum::<f64>(), w.iter().map(|v| v * v).sum::<f64>());
        let step = seg - overlap;
        let count = 1 + (x.len() - seg) / step;
        let bins = seg / 2 + 1;
        let fold = |k: usize| if k == 0 || 2 * k == seg { 1.0 } else { 2.0 };
        let mut pxx = vec![0.0; bins];
        let mut pxy = vec![Complex64::new(0.0, 0.0); bins];
        for s in 0..count {
            let xs: Vec<f64> = (0..seg).map(|i| x[s * step + i] * w[i]).collect();
            let ys: Vec<f64> = (0..seg).map(|i| y[s * step + i] * w[i]).collect();
            let (fx, fy) = (naive_dft(&xs), naive_dft(&ys));
            for k in 0..bins {
                pxx[k] += fx[k].norm_sqr();
                pxy[k] += fx[k].conj() * fy[k];
            }
        }
        let m = count as f64;
        let psd_oracle: Vec<f64> = (0..bins)
            .map(|k| fold(k) * pxx[k] / (m * fs * sw2))
            .collect();
        let lin_oracle: Vec<f64> = (0..bins)
            .map(|k| fold(k).sqrt() * (pxx[k] / m).sqrt() / sw)
            .collect();
        let psd = psd_welch(&x, fs, &avg).unwrap();
        assert_eq!(psd.segments, count);
        let e = max_rel(&psd.density, &psd_oracle);
        assert!(e < 1e-12, "PSD vs naive DFT, seg {seg}: {e:e}");
        let lin = linear_spectrum(&x, fs, &avg, SpectrumAverage::Power).unwrap();
        let e = max_rel(&lin.rms, &lin_oracle);
        assert!(e < 1e-12, "linear spectrum vs naive DFT, seg {seg}: {e:e}");
        let cs = analysis::csd(&x, &y, fs, &avg).unwrap();
        let scale = pxy.iter().map(|c| c.norm()).fold(0.0, f64::max) * fold(1) / (m * fs * sw2);
        for (k, (got, sum)) in cs.pxy.iter().zip(&pxy).enumerate() {
            let o = sum * (fold(k) / (m * fs * sw2));
            assert!((got - o).norm() < 1e-12 * scale, "CSD bin {k}, seg {seg}");
        }
        for (k, f) in psd.freq_hz.iter().enumerate() {
            assert!((f - k as f64 * fs / seg as f64).abs() < 1e-12);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Energy conservation: with the density scaling, `Σ P_k Δf` equals the mean over segments
    /// of `Σ (w x)² / Σ w²`: the mean square for the rectangular window, for any window
    /// and overlap; and the whole-record band RMS over `[0, Nyquist]` is the RMS.
    #[test]
    fn parseval_holds_for_psd_and_band_rms(
        x in prop::collection::vec(-1e3f64..1e3, 2..600),
        seg_frac in 0.1f64..1.0,
        overlap_frac in 0.0f64..0.9,
        hann in any::<bool>(),
        fs in 1.0f64..5000.0,
    ) {
        let n = x.len();
        let seg = ((n as f64 * seg_frac) as usize).clamp(2, n);
        let overlap = ((seg as f64 * overlap_frac) as usize).min(seg - 1);
        let window = if hann { Window::Hann } else { Window::Rectangular };
        let avg = Averaging::new(seg, window).with_overlap(overlap);
        let psd = psd_welch(&x, fs, &avg).unwrap();
        let energy: f64 = psd.density.iter().sum::<f64>() * psd.resolution_hz;
        let w = window.samples(seg, fs).unwrap();
        let sw2: f64 = w.iter().map(|v| v * v).sum();
        let step = seg - overlap;
        let count = 1 + (n - seg) / step;
        let expected: f64 = (0..count)
            .map(|s| (0..seg).map(|i| (x[s * step + i] * w[i]).powi(2)).sum::<f64>() / sw2)
            .sum::<f64>() / count as f64;
        prop_assert!((energy - expected).abs() <= 1e-10 * expected.max(1e-300),
            "Σ P Δf = {energy}, expected {expected}");
        if !hann && seg == n {
            let ms = x.iter().map(|v| v * v).sum::<f64>() / n as f64;
            prop_assert!((energy - ms).abs() <= 1e-10 * ms.max(1e-300));
        }
        let total = band_rms(&x, fs, 0.0, fs / 2.0).unwrap();
        let r = analysis::rms(&x);
        prop_assert!((total - r).abs() <= 1e-10 * r.max(1e-300), "band RMS {total} vs RMS {r}");
    }
}

/// Exact discretisation of `m ẍ + c ẋ + k x = u(t)` for a `u` linear between samples
/// (first-order hold): the augmented matrix `[[A, B, 0], [0, 0, 1], [0, 0, 0]]` carries the
/// input and its slope, and its exponential over one step is the exact transition.
/// Returns the displacement at the sample times.
fn simulate_oscillator_foh(u: &[f64], fs: f64, m: f64, c: f64, k: f64) -> Vec<f64> {
    let dt = 1.0 / fs;
    let mut a = Matrix4::zeros();
    a[(0, 1)] = 1.0;
    a[(1, 0)] = -k / m;
    a[(1, 1)] = -c / m;
    a[(1, 2)] = 1.0 / m;
    a[(2, 3)] = 1.0;
    let e = (a * dt).exp();
    let mut z = Vector2::new(0.0, 0.0);
    let mut out = Vec::with_capacity(u.len());
    for i in 0..u.len() {
        out.push(z[0]);
        if i + 1 < u.len() {
            let slope = (u[i + 1] - u[i]) / dt;
            let z0 = z;
            for r in 0..2 {
                z[r] = e[(r, 0)] * z0[0] + e[(r, 1)] * z0[1] + e[(r, 2)] * u[i] + e[(r, 3)] * slope;
            }
        }
    }
    out
}

#[test]
fn h1_equals_the_analytic_frf_of_a_one_dof_oscillator() {
    // Force-driven oscillator, receptance output: H(ω) = 1 / (k − m ω² + i c ω). (Receptance
    // rather than accelerance: windowing a double differentiator's output biases its
    // low-frequency H1 by about 1/(2π f T_segment), which is the estimator's property, not an
    // error of the code; the receptance has no such corner inside the band.)
    let (m, fn_hz, zeta) = (2.0, 20.0, 0.1);
    let wn = TAU * fn_hz;
    let (k, c) = (m * wn * wn, 2.0 * zeta * m * wn);
    let fs = 4096.0;
    // 16 s Hann segments, 50 % overlap, 39 averages: the leakage bias at the resonance
    // (decay time 1/(ζ ω_n) = 0.08 s) scales like decay time / segment length; 4 s segments
    // give 2 % there, 16 s give 0.6 %.
    let seg_s: usize = 16;
    let n = (fs as usize) * (1 + 20 * seg_s);
    let u = gaussian(42, n);
    let y = simulate_oscillator_foh(&u, fs, m, c, k);
    // Drop the first second: the start from rest is a transient.
    let skip = fs as usize;
    let avg = Averaging::new(seg_s * 4096, Window::Hann).with_overlap(seg_s * 2048);
    let frf = frf_h1(&u[skip..], &y[skip..], fs, &avg).unwrap();
    let mut checked = 0;
    let mut in_band = 0;
    let mut max_err: f64 = 0.0;
    for (i, &f) in frf.freq_hz.iter().enumerate() {
        if !(1.0..=100.0).contains(&f) {
            continue;
        }
        in_band += 1;
        if frf.coherence[i] <= 0.99 {
            continue;
        }
        let w = TAU * f;
        // The FOH input is the linear interpolation of the samples: its kernel multiplies the
        // sampled FRF by sinc²(ω dt / 2) (≤ 0.2 % below 100 Hz); aliases are < 1e-6 here.
        // The test compares with the plain analytic FRF, so this is part of the error budget.
        let h = Complex64::new(1.0, 0.0) / Complex64::new(k - m * w * w, c * w);
        let err = (frf.h1[i] - h).norm() / h.norm();
        max_err = max_err.max(err);
        checked += 1;
    }
    eprintln!(
        "H1 vs analytic 1-DOF FRF: max relative error {max_err:.3e} over {checked}/{in_band} bins (coherence > 0.99)"
    );
    assert!(
        checked as f64 >= 0.95 * in_band as f64,
        "only {checked}/{in_band} bins coherent"
    );
    assert!(max_err < 0.01, "max relative error {max_err}");
    // H2 = H1 / γ²: equal here, as the simulation is noise-free.
    let i20 = frf.freq_hz.iter().position(|&f| f == 20.0).unwrap();
    assert!((frf.h2[i20] / frf.h1[i20] - 1.0).norm() < 0.01);
}

#[test]
fn h1_rejects_output_noise_while_coherence_reports_it() {
    let fs = 512.0;
    let x = gaussian(3, 64 * 512);
    let noise = gaussian(4, 64 * 512);
    let y: Vec<f64> = x.iter().zip(&noise).map(|(a, e)| 3.0 * a + e).collect();
    let frf = frf_h1(&x, &y, fs, &Averaging::new(512, Window::Hann)).unwrap();
    // Expected coherence 9 / (9 + 1) = 0.9; H1 unbiased → 3; H2 biased → 3 / 0.9.
    let mean = |v: Vec<f64>| v.iter().sum::<f64>() / v.len() as f64;
    let inner = 1..frf.freq_hz.len() - 1;
    let g = mean(frf.coherence[inner.clone()].to_vec());
    let h1 = mean(inner.clone().map(|k| frf.h1[k].re).collect());
    let h2 = mean(inner.map(|k| frf.h2[k].re).collect());
    assert!((g - 0.9).abs() < 0.01, "coherence {g}");
    assert!((h1 - 3.0).abs() < 0.02, "H1 {h1}");
    assert!((h2 - 3.0 / 0.9).abs() < 0.05, "H2 {h2}");
}

#[test]
fn harmonics_of_a_known_distorted_sine_are_recovered_exactly() {
    let (fs, f0) = (1024.0, 7.0);
    let lines = [
        (1, 1.0, 0.3),
        (2, 0.2, -1.1),
        (3, 0.45, 2.0),
        (4, 0.05, -2.9),
        (5, 0.3, 0.0),
    ];
    let x: Vec<f64> = (0..4 * 1024)
        .map(|i| {
            let t = i as f64 / fs;
            0.02 + lines
                .iter()
                .map(|&(o, a, p)| a * (TAU * o as f64 * f0 * t + p).cos())
                .sum::<f64>()
        })
        .collect();
    let h = harmonics(&x, fs, f0, 1024, 4).unwrap();
    assert_eq!(h.segments, 4);
    for (line, &(o, a, p)) in h.lines.iter().zip(&lines) {
        assert_eq!(line.order, o);
        assert!((line.freq_hz - o as f64 * f0).abs() < 1e-12);
        assert!(
            (line.amplitude - a).abs() < 1e-12,
            "{o}X amplitude {}",
            line.amplitude
        );
        assert!(
            (line.phase_rad - p).abs() < 1e-10,
            "{o}X phase {}",
            line.phase_rad
        );
    }
    // Normalised by a "centre" channel of half the amplitude: ratios double.
    let centre: Vec<f64> = x.iter().map(|v| 0.5 * v).collect();
    let hc = harmonics(&centre, fs, f0, 1024, 4).unwrap();
    let r = h.normalised_by(&hc).unwrap();
    assert!((r[0] - 2.0).abs() < 1e-12 && (r[2] - 0.9).abs() < 1e-12);
}

#[test]
fn complex_averaging_suppresses_unsynchronised_noise() {
    let (fs, f0) = (1024.0, 10.0);
    let noise = gaussian(9, 16 * 1024);
    let x: Vec<f64> = (0..16 * 1024)
        .map(|i| (TAU * f0 * i as f64 / fs).cos() + 0.5 * noise[i])
        .collect();
    let h = harmonics(&x, fs, f0, 1024, 4).unwrap();
    // Noise per bin after averaging 16 segments: peak-amplitude sd ≈ 0.5·2/sqrt(1024·16) ≈ 0.008.
    assert!((h.lines[0].amplitude - 1.0).abs() < 0.04);
    for l in &h.lines[1..] {
        assert!(l.amplitude < 0.04, "{}X = {}", l.order, l.amplitude);
    }
}

#[test]
fn harmonics_refuse_a_non_integer_number_of_periods() {
    let x = vec![0.0; 4096];
    let e = harmonics(&x, 1024.0, 7.5, 1024, 4).unwrap_err();
    assert_eq!(
        e,
        analysis::AnalysisError::NotIntegerPeriods {
            freq_hz: 7.5,
            segment_s: 1.0,
            periods: 7.5
        }
    );
    let e = harmonics(&x, 1024.0, 200.0, 1024, 4).unwrap_err();
    assert!(matches!(e, analysis::AnalysisError::AboveNyquist { freq_hz, .. } if freq_hz == 800.0));
}

#[test]
fn band_rms_and_rms_above_split_a_sum_of_tones() {
    // Tones of RMS 1 at 10 Hz, 0.5 at 90 Hz, 0.2 at 120 Hz: above 100 Hz only 0.2.
    let fs = 1024.0;
    let x: Vec<f64> = (0..8192)
        .map(|i| {
            let t = i as f64 / fs;
            2f64.sqrt()
                * ((TAU * 10.0 * t).sin()
                    + 0.5 * (TAU * 90.0 * t).cos()
                    + 0.2 * (TAU * 120.0 * t).sin())
        })
        .collect();
    assert!((band_rms(&x, fs, 1.0, 100.0).unwrap() - (1.25f64).sqrt()).abs() < 1e-12);
    assert!((rms_above(&x, fs, 100.0).unwrap() - 0.2).abs() < 1e-12);
    // Edges are inclusive for the band, exclusive for "above".
    assert!((band_rms(&x, fs, 90.0, 90.0).unwrap() - 0.5).abs() < 1e-12);
    assert!((rms_above(&x, fs, 90.0).unwrap() - 0.2).abs() < 1e-12);
    assert_eq!(
        band_rms(&x, fs, 1.0, 600.0).unwrap_err(),
        analysis::AnalysisError::AboveNyquist {
            freq_hz: 600.0,
            nyquist_hz: 512.0
        }
    );
}

#[test]
fn mean_quadratic_error_and_tolerance_check_on_a_perturbed_reference() {
    let fs = 256.0;
    let reference: Vec<f64> = gaussian(11, 256 * 32);
    let avg = Averaging::new(256, Window::Hann);
    let r = linear_spectrum(&reference, fs, &avg, SpectrumAverage::Power).unwrap();
    // Perturb the modulus directly: +4 dB at 10 Hz, −5 dB at 40 Hz, +1 dB elsewhere.
    let mut m = r.clone();
    for (k, f) in r.freq_hz.iter().enumerate() {
        let db = if *f == 10.0 {
            4.0
        } else if *f == 40.0 {
            -5.0
        } else {
            1.0
        };
        m.rms[k] = r.rms[k] * 10f64.powf(db / 20.0);
    }
    let check = tolerance_check(&m, &r, 1.0, 100.0, 3.0).unwrap();
    let freqs: Vec<f64> = check.out_of_tolerance.iter().map(|o| o.freq_hz).collect();
    assert_eq!(freqs, vec![10.0, 40.0]);
    assert!((check.out_of_tolerance[1].deviation_db + 5.0).abs() < 1e-12);
    assert_eq!(check.bins_checked, 100);
    assert!(!check.all_within());
    // MQE = RMS over the band of |m| − |r|, by hand.
    let band: Vec<usize> = (1..=100).collect();
    let by_hand = (band
        .iter()
        .map(|&k| (m.rms[k] - r.rms[k]).powi(2))
        .sum::<f64>()
        / 100.0)
        .sqrt();
    let mqe = mean_quadratic_error(&m, &r, 1.0, 100.0).unwrap();
    assert!((mqe - by_hand).abs() < 1e-15 && mqe > 0.0);
    assert_eq!(mean_quadratic_error(&r, &r, 1.0, 100.0).unwrap(), 0.0);
    let coarse = linear_spectrum(
        &reference,
        fs,
        &Averaging::new(128, Window::Hann),
        SpectrumAverage::Power,
    )
    .unwrap();
    assert!(matches!(
        mean_quadratic_error(&coarse, &r, 1.0, 100.0),
        Err(analysis::AnalysisError::GridMismatch { .. })
    ));
}

#[test]
fn crosstalk_row_edge_differences_and_rocking_phase_read_known_signals() {
    let fs = 1024.0;
    let n = 10 * 1024;
    let sine = |f: f64, a: f64, p: f64| -> Vec<f64> {
        (0..n)
            .map(|i| a * (TAU * f * i as f64 / fs + p).sin())
            .collect()
    };
    let measured = ThreeAxisSignal::new(
        fs,
        sine(5.0, 2f64.sqrt() * 0.93, 0.0),
        sine(5.0, 2f64.sqrt() * 0.12, 1.0),
        sine(5.0, 2f64.sqrt() * 0.37, 2.0),
    )
    .unwrap();
    let row = crosstalk_row(Axis::X, 1.0, &measured, None).unwrap();
    for (got, want) in row.measured_rms_mps2.iter().zip([0.93, 0.12, 0.37]) {
        assert!((got - want).abs() < 1e-12);
    }
    let reference = sine(10.0, 1.0, 0.0);
    let plus = sine(10.0, 1.09, 0.0);
    let minus = sine(10.0, 0.97, 0.0);
    let d = rms_differences_pct(&reference, &[("X_y+", &plus), ("X_y-", &minus)]).unwrap();
    assert!((d[0].difference_pct - 9.0).abs() < 1e-9 && (d[1].difference_pct + 3.0).abs() < 1e-9);
    // Rocking: opposite edges in antiphase; translation: in phase. 10.3 s is not an integer
    // number of periods of 7.3 Hz: the least-squares tone fit does not need one.
    let m = 10_547;
    let tone = |p: f64, a: f64| -> Vec<f64> {
        (0..m)
            .map(|i| {
                a * (TAU * 7.3 * i as f64 / fs + p).cos() + 0.3 * (TAU * 21.9 * i as f64 / fs).cos()
            })
            .collect()
    };
    let rock = phase_difference(&tone(0.2, 0.5), &tone(0.2 + PI * 0.9, 0.4), fs, 7.3).unwrap();
    // The 3X tone leaks into the fit a little over a non-integer number of periods.
    assert!(
        (rock.difference_deg - 162.0).abs() < 0.2,
        "{}",
        rock.difference_deg
    );
    assert!((rock.amplitude_b - 0.4).abs() < 1e-3);
    let wrap = phase_difference(&tone(3.0, 0.5), &tone(-3.0, 0.5), fs, 7.3).unwrap();
    assert!((wrap.difference_deg - (-6.0f64).to_degrees().rem_euclid(360.0)).abs() < 0.01);
    let s = summarise_phase_differences(&[rock, wrap], 0.01).unwrap();
    assert_eq!(s.count, 2);
    assert!(summarise_phase_differences(&[rock], 0.45).is_none());
}

#[test]
fn detrend_mean_removes_an_offset_from_the_psd() {
    let fs = 100.0;
    let x: Vec<f64> = gaussian(5, 4000).iter().map(|v| v + 10.0).collect();
    let avg = Averaging::new(400, Window::Hann);
    let raw = psd_welch(&x, fs, &avg).unwrap();
    let det = psd_welch(&x, fs, &avg.with_detrend(Detrend::Mean)).unwrap();
    assert!(raw.density[0] > 1e4 * det.density[0]);
}

#[test]
fn impact_frf_with_exponential_window_is_the_frf_with_shifted_poles() {
    // Hammer hits (half-sine pulses, 3 ms, three strengths, plus noise after the pulse that the
    // force window removes) on the FOH-exact 1-DOF oscillator; the exponential window on both
    // channels makes the estimate H(iω + 1/τ).
    let (m, fn_hz, zeta) = (2.0, 20.0, 0.05);
    let wn = TAU * fn_hz;
    let (k, c) = (m * wn * wn, 2.0 * zeta * m * wn);
    let fs = 4096.0;
    let n = 2 * 4096;
    let tau = 0.5;
    let noise = gaussian(21, n);
    let mut forces = Vec::new();
    let mut responses = Vec::new();
    for (h, peak) in [40.0, 100.0, 70.0].into_iter().enumerate() {
        let pulse = deltatwin::signal::half_sine_pulse(peak, 0.003, 0.01, 2.0, fs).unwrap();
        let y = simulate_oscillator_foh(&pulse, fs, m, c, k);
        let measured: Vec<f64> = pulse
            .iter()
            .enumerate()
            .map(|(i, p)| {
                p + if i as f64 / fs > 0.02 {
                    0.5 * noise[(i + 977 * h) % n]
                } else {
                    0.0
                }
            })
            .collect();
        forces.push(measured);
        responses.push(y);
    }
    let hits: Vec<(&[f64], &[f64])> = forces
        .iter()
        .zip(&responses)
        .map(|(f, y)| (f.as_slice(), y.as_slice()))
        .collect();
    let w = analysis::ImpactWindows {
        force_width_s: Some(0.015),
        exp_tau_s: Some(tau),
    };
    let frf = analysis::frf_impact(&hits, fs, &w).unwrap();
    assert_eq!(frf.segments, 3);
    let mut max_err: f64 = 0.0;
    for (i, &f) in frf.freq_hz.iter().enumerate() {
        if !(1.0..=100.0).contains(&f) {
            continue;
        }
        let s = Complex64::new(1.0 / tau, TAU * f);
        let h = Complex64::new(1.0, 0.0) / (s * s * m + s * c + k);
        max_err = max_err.max((frf.h1[i] - h).norm() / h.norm());
        assert!(
            frf.coherence[i] > 0.999,
            "coherence {} at {f} Hz",
            frf.coherence[i]
        );
    }
    eprintln!("impact H1 vs H(iω + 1/τ): max relative error {max_err:.3e}");
    assert!(max_err < 0.01, "max relative error {max_err}");
}
