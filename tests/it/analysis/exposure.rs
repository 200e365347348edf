//! ISO 2631-1 exposure: the digital weightings against their analogue definition, the analogue
//! definition against the standard's tabulated factors, known-signal cases of every metric,
//! invariants (proptest), `deltatwin exposure` end to end with its bad-input exits, and a
//! scipy.signal cross-check of the sections when python3 + scipy are there.
//!
//! Tolerances used beyond the nominal range: ISO 8041's tolerance tables could not be sourced
//! here (the standard is not public and no reproduction was found), so this file states its
//! own bounds: ±0.1 dB from 0.05 to 0.5 Hz, ±1 dB from 80 Hz to 2.5 f2 = 250 Hz, and from there
//! to 0.45 fs the digital gain never more than 2 dB above the analogue (it may fall below: an
//! instrument may attenuate more out of band). The 2 dB is the +26 % / −21 % that ISO
//! 8041:2005 is recalled (not verified) to allow outside the nominal frequency range.

use crate::common::python_or_skip;
use deltatwin::analysis::exposure::{
    self, AxisExposure, DailyExposure, DigitalWeighting, ExposureError, Weighting, assess_standing,
    min_sample_rate_hz,
};
use proptest::prelude::*;
use std::f64::consts::{PI, SQRT_2, TAU};
use std::path::Path;
use std::process::{Command, Output};

const FS_HZ: f64 = 1024.0;
const BAND_LIMITED: [Weighting; 5] = [
    Weighting::Wk,
    Weighting::Wd,
    Weighting::Wc,
    Weighting::We,
    Weighting::Wj,
];

fn db(x: f64) -> f64 {
    20.0 * x.log10()
}

fn log_grid(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|k| lo * (hi / lo).powf(k as f64 / (n - 1) as f64))
        .collect()
}

/// Max |digital/analogue| in dB over `freqs`, and where.
fn worst_db(w: Weighting, fs_hz: f64, freqs: &[f64]) -> (f64, f64) {
    let d = DigitalWeighting::design(w, fs_hz).unwrap();
    freqs
        .iter()
        .map(|&f| (db(d.gain(f) / w.analogue_gain(f)), f))
        .fold((0.0, 0.0), |m, c| if c.0.abs() > m.0.abs() { c } else { m })
}

fn sine(rms_mps2: f64, freq_hz: f64, fs_hz: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|k| SQRT_2 * rms_mps2 * (TAU * freq_hz * k as f64 / fs_hz).sin())
        .collect()
}

// ---------------------------------------------------------------------------------------------
// Digital vs analogue
// ---------------------------------------------------------------------------------------------

#[test]
fn digital_weightings_match_the_analogue_within_0_1_db_over_0_5_to_80_hz_at_1024_hz() {
    let freqs = log_grid(0.5, 80.0, 800);
    for w in BAND_LIMITED {
        let (e, f) = worst_db(w, FS_HZ, &freqs);
        eprintln!("{w:?} at 1024 Hz: worst {e:+.5} dB at {f:.2} Hz (0.5–80 Hz)");
        assert!(e.abs() <= 0.1, "{w:?}: {e} dB at {f} Hz");
    }
    // Wf over its own nominal range 0.1–0.5 Hz.
    let (e, f) = worst_db(Weighting::Wf, FS_HZ, &log_grid(0.1, 0.5, 200));
    eprintln!("Wf at 1024 Hz: worst {e:+.5} dB at {f:.3} Hz (0.1–0.5 Hz)");
    assert!(e.abs() <= 0.1);
}

#[test]
fn digital_weightings_stay_within_the_stated_tolerance_beyond_the_nominal_range() {
    for w in BAND_LIMITED {
        let d = DigitalWeighting::design(w, FS_HZ).unwrap();
        // Below the range: 0.05–0.5 Hz.
        let (lo, flo) = worst_db(w, FS_HZ, &log_grid(0.05, 0.5, 200));
        // Above: 80 Hz to 2.5 f2 = 250 Hz within ±1 dB.
        let (hi, fhi) = worst_db(w, FS_HZ, &log_grid(80.0, 250.0, 200));
        // Up to 0.45 fs: the digital weighting never passes more than the analogue + 2 dB.
        let over = log_grid(250.0, 0.45 * FS_HZ, 100)
            .iter()
            .map(|&f| db(d.gain(f) / w.analogue_gain(f)))
            .fold(f64::NEG_INFINITY, f64::max);
        eprintln!(
            "{w:?} at 1024 Hz: 0.05–0.5 Hz {lo:+.4} dB at {flo:.3} Hz; 80–250 Hz {hi:+.4} dB at \
             {fhi:.1} Hz; 250–461 Hz at most {over:+.3} dB"
        );
        assert!(lo.abs() <= 0.1, "{w:?} low: {lo} dB");
        assert!(hi.abs() <= 1.0, "{w:?} high: {hi} dB");
        assert!(over <= 2.0, "{w:?} near Nyquist: {over} dB");
    }
}

#[test]
fn lower_and_higher_sampling_rates_keep_the_design_close() {
    // (rate, bound in dB over each weighting's nominal range): the lowest accepted rate
    // (2.5 × 100 Hz) and above, up to rates where the poles crowd z = 1.
    let cases = [
        (250.0, 0.5),
        (256.0, 0.5),
        (400.0, 0.05),
        (500.0, 0.05),
        (2000.0, 0.001),
        (10_000.0, 0.001),
        (48_000.0, 0.001),
        (96_000.0, 0.001),
    ];
    for (fs, bound) in cases {
        for w in Weighting::ALL {
            let (lo, hi) = w.nominal_range_hz();
            let (e, f) = worst_db(w, fs, &log_grid(lo, hi, 400));
            eprintln!("{w:?} at {fs} Hz: worst {e:+.4} dB at {f:.2} Hz");
            assert!(e.abs() <= bound, "{w:?} at {fs} Hz: {e} dB at {f} Hz");
        }
    }
}

/// Best-fit constant time shift (samples, positive = the digital output lags) between the
/// digital and analogue phase over `freqs`, and the largest residual phase after removing it.
fn delay_and_residual_deg(w: Weighting, fs_hz: f64, freqs: &[f64]) -> (f64, f64) {
    let d = DigitalWeighting::design(w, fs_hz).unwrap();
    // Unwrapped phase difference on the (dense, increasing) grid.
    let mut phi = Vec::with_capacity(freqs.len());
    let mut prev: f64 = 0.0;
    for &f in freqs {
        let mut p = (d.response(f) / w.analogue_response(f)).arg();
        while p - prev > PI {
            p -= TAU;
        }
        while p - prev < -PI {
            p += TAU;
        }
        phi.push(p);
        prev = p;
    }
    // phi ≈ −ω τ: least squares for τ.
    let om: Vec<f64> = freqs.iter().map(|f| TAU * f).collect();
    let tau_s = -phi.iter().zip(&om).map(|(p, o)| p * o).sum::<f64>()
        / om.iter().map(|o| o * o).sum::<f64>();
    let residual = phi
        .iter()
        .zip(&om)
        .map(|(p, o)| (p + o * tau_s).to_degrees().abs())
        .fold(0.0, f64::max);
    (tau_s * fs_hz, residual)
}

#[test]
fn digital_phase_is_the_analogue_phase_shifted_by_a_constant_time() {
    // Exact poles with magnitude-matched numerators lead the analogue by about one sample;
    // a constant shift leaves RMS, VDV, MTVV and crest factor unchanged, so what must be
    // small is the phase left after removing it.
    let freqs = log_grid(0.5, 80.0, 800);
    for (fs, bound_deg) in [(250.0, 3.0), (400.0, 1.0), (1024.0, 0.1), (2000.0, 0.02)] {
        for w in BAND_LIMITED {
            let (shift, res) = delay_and_residual_deg(w, fs, &freqs);
            eprintln!(
                "{w:?} at {fs} Hz: shift {shift:+.3} samples, residual phase {res:.3}° (0.5–80 Hz)"
            );
            assert!(shift.abs() < 1.5, "{w:?} at {fs} Hz: shift {shift}");
            assert!(res < bound_deg, "{w:?} at {fs} Hz: {res}°");
        }
    }
}

#[test]
fn a_rate_below_2_5_times_the_band_limit_is_refused() {
    for w in Weighting::ALL {
        let min = min_sample_rate_hz(w);
        assert!(DigitalWeighting::design(w, min).is_ok());
        let e = DigitalWeighting::design(w, 0.99 * min).unwrap_err();
        assert!(matches!(e, ExposureError::SampleRateTooLow { .. }), "{e}");
    }
    assert_eq!(min_sample_rate_hz(Weighting::Wk), 250.0);
    assert!(DigitalWeighting::design(Weighting::Wk, f64::NAN).is_err());
}

// ---------------------------------------------------------------------------------------------
// Analogue definition vs tabulated weighting factors
// ---------------------------------------------------------------------------------------------

/// ISO 2631-1:1997 Table 3 (Wk, Wd, Wf) and Table 4 (Wc, We, Wj): weighting factors × 1000 at
/// the nominal one-third-octave frequencies, as strings so the printed precision sets the
/// rounding tolerance. Transcribed from public reproductions of the two tables (a Python ISO
/// 2631-1 analyser stating "Exact frequency weightings from ISO 2631-1 Tables 3 and 4", and a
/// C# whole-body-vibration module whose Wk, Wd and Wc arrays agree with it digit for digit);
/// the standard itself is not public. Two entries are left out as transcription errors, shown
/// by the analogue definition and by the smoothness of their neighbours: Wd at 10 Hz is
/// printed 212 (analogue 201.7; 253 → 212 → 161 breaks the −2 dB/band slope that 253 → 201 →
/// 161 keeps), Wj at 4 Hz is printed 528 (analogue 628.1, a one-digit slip between 524 and 793).
const TABLE: [(Weighting, &[(f64, &str)]); 6] = [
    (
        Weighting::Wk,
        &[
            (0.1, "31.2"),
            (0.125, "48.6"),
            (0.16, "79.0"),
            (0.2, "121"),
            (0.25, "182"),
            (0.315, "263"),
            (0.4, "352"),
            (0.5, "418"),
            (0.63, "459"),
            (0.8, "477"),
            (1.0, "482"),
            (1.25, "484"),
            (1.6, "494"),
            (2.0, "531"),
            (2.5, "631"),
            (3.15, "804"),
            (4.0, "967"),
            (5.0, "1039"),
            (6.3, "1054"),
            (8.0, "1036"),
            (10.0, "988"),
            (12.5, "902"),
            (16.0, "768"),
            (20.0, "636"),
            (25.0, "513"),
            (31.5, "405"),
            (40.0, "314"),
            (50.0, "246"),
            (63.0, "186"),
            (80.0, "132"),
        ],
    ),
    (
        Weighting::Wd,
        &[
            (0.1, "62.4"),
            (0.125, "97.3"),
            (0.16, "158"),
            (0.2, "243"),
            (0.25, "365"),
            (0.315, "530"),
            (0.4, "713"),
            (0.5, "853"),
            (0.63, "944"),
            (0.8, "992"),
            (1.0, "1011"),
            (1.25, "1008"),
            (1.6, "968"),
            (2.0, "890"),
            (2.5, "776"),
            (3.15, "642"),
            (4.0, "512"),
            (5.0, "409"),
            (6.3, "323"),
            (8.0, "253"),
            (12.5, "161"),
            (16.0, "125"),
            (20.0, "100"),
            (25.0, "80.0"),
            (31.5, "63.2"),
            (40.0, "49.4"),
            (50.0, "38.8"),
            (63.0, "29.5"),
            (80.0, "21.1"),
        ],
    ),
    (
        Weighting::Wf,
        &[
            (0.02, "24.2"),
            (0.025, "37.7"),
            (0.0315, "59.7"),
            (0.04, "97.1"),
            (0.05, "157"),
            (0.063, "267"),
            (0.08, "461"),
            (0.1, "695"),
            (0.125, "895"),
            (0.16, "1006"),
            (0.2, "992"),
            (0.25, "854"),
            (0.315, "619"),
            (0.4, "384"),
            (0.5, "224"),
            (0.63, "116"),
            (0.8, "53.0"),
            (1.0, "23.5"),
            (1.25, "9.98"),
            (1.6, "3.77"),
            (2.0, "1.55"),
            (2.5, "0.64"),
            (3.15, "0.25"),
            (4.0, "0.097"),
        ],
    ),
    (
        Weighting::Wc,
        &[
            (0.1, "62.4"),
            (0.125, "97.2"),
            (0.16, "158"),
            (0.2, "243"),
            (0.25, "364"),
            (0.315, "527"),
            (0.4, "708"),
            (0.5, "843"),
            (0.63, "929"),
            (0.8, "972"),
            (1.0, "991"),
            (1.25, "1000"),
            (1.6, "1007"),
            (2.0, "1012"),
            (2.5, "1017"),
            (3.15, "1022"),
            (4.0, "1024"),
            (5.0, "1013"),
            (6.3, "974"),
            (8.0, "891"),
            (10.0, "776"),
            (12.5, "647"),
            (16.0, "512"),
            (20.0, "409"),
            (25.0, "325"),
            (31.5, "256"),
            (40.0, "199"),
            (50.0, "156"),
            (63.0, "118"),
            (80.0, "84.4"),
        ],
    ),
    (
        Weighting::We,
        &[
            (0.1, "62.5"),
            (0.125, "97.5"),
            (0.16, "159"),
            (0.2, "245"),
            (0.25, "368"),
            (0.315, "536"),
            (0.4, "723"),
            (0.5, "862"),
            (0.63, "939"),
            (0.8, "941"),
            (1.0, "880"),
            (1.25, "772"),
            (1.6, "632"),
            (2.0, "512"),
            (2.5, "409"),
            (3.15, "323"),
            (4.0, "253"),
            (5.0, "202"),
            (6.3, "160"),
            (8.0, "125"),
            (10.0, "100"),
            (12.5, "80.1"),
            (16.0, "62.5"),
            (20.0, "50.0"),
            (25.0, "39.9"),
            (31.5, "31.6"),
            (40.0, "24.7"),
            (50.0, "19.4"),
            (63.0, "14.8"),
            (80.0, "10.5"),
        ],
    ),
    (
        Weighting::Wj,
        &[
            (0.1, "31.0"),
            (0.125, "48.3"),
            (0.16, "78.5"),
            (0.2, "120"),
            (0.25, "181"),
            (0.315, "262"),
            (0.4, "351"),
            (0.5, "417"),
            (0.63, "458"),
            (0.8, "478"),
            (1.0, "484"),
            (1.25, "485"),
            (1.6, "483"),
            (2.0, "482"),
            (2.5, "489"),
            (3.15, "524"),
            (5.0, "793"),
            (6.3, "946"),
            (8.0, "1017"),
            (10.0, "1030"),
            (12.5, "1026"),
            (16.0, "1018"),
            (20.0, "1012"),
            (25.0, "1007"),
            (31.5, "1001"),
            (40.0, "991"),
            (50.0, "972"),
            (63.0, "931"),
            (80.0, "843"),
        ],
    ),
];

/// One unit in the last printed digit of `s`.
fn unit_in_last_digit(s: &str) -> f64 {
    let decimals = s.split_once('.').map_or(0, |(_, d)| d.len());
    10f64.powi(-(decimals as i32))
}

#[test]
fn analogue_definition_reproduces_the_tabulated_factors_to_their_printed_precision() {
    // Evaluated at the nominal band frequencies (at the exact 10^(n/10) ones the table is up to
    // 28 units off: it was computed at the nominal ones). Tolerance: one unit in the last
    // printed digit (the rounding is half of it; a few Wk entries sit at 0.7 unit, as if the
    // table had been computed with slightly rounded parameters).
    for (w, rows) in TABLE {
        let (mut worst_units, mut worst_rel): (f64, f64) = (0.0, 0.0);
        for &(f, s) in rows {
            let table: f64 = s.parse().unwrap();
            let exact = 1000.0 * w.analogue_gain(f);
            let unit = unit_in_last_digit(s);
            assert!(
                (exact - table).abs() <= unit,
                "{w:?} at {f} Hz: analogue {exact:.4}, table {s}"
            );
            worst_units = worst_units.max((exact - table).abs() / unit);
            worst_rel = worst_rel.max((exact - table).abs() / table);
        }
        eprintln!(
            "{w:?}: {} tabulated factors, worst {worst_units:.2} unit in the last digit, {:.3} %",
            rows.len(),
            100.0 * worst_rel
        );
    }
    // The two left-out entries really are off (not silently within tolerance).
    assert!((1000.0 * Weighting::Wd.analogue_gain(10.0) - 201.7).abs() < 0.1);
    assert!((1000.0 * Weighting::Wj.analogue_gain(4.0) - 628.1).abs() < 0.1);
}

// ---------------------------------------------------------------------------------------------
// Known signals
// ---------------------------------------------------------------------------------------------

#[test]
fn a_1_mps2_rms_sine_reads_the_weighting_factor_within_half_a_percent() {
    let settle_s = 20.0;
    for w in [Weighting::Wk, Weighting::Wd] {
        let d = DigitalWeighting::design(w, FS_HZ).unwrap();
        for f in [
            0.5f64, 1.0, 2.0, 4.0, 6.3, 8.0, 12.5, 16.0, 31.5, 63.0, 80.0,
        ] {
            // Settle 20 s (the 0.4 Hz high-pass decays with 0.56 s), then a whole number of
            // periods spanning at least 20 s.
            let periods = (20.0 * f).ceil();
            let n_meas = (periods * FS_HZ / f).round() as usize;
            let n_settle = (settle_s * FS_HZ) as usize;
            let y = d.filter(&sine(1.0, f, FS_HZ, n_settle + n_meas));
            let aw = exposure::rms(&y[n_settle..]);
            let expect = w.analogue_gain(f);
            let rel = aw / expect - 1.0;
            eprintln!("{w:?} {f:>5} Hz: a_w {aw:.5} m/s², |W| {expect:.5}, {rel:+.2e}");
            assert!(rel.abs() < 0.005, "{w:?} at {f} Hz: {rel}");
        }
    }
}

#[test]
fn the_whole_record_assessment_of_a_vertical_sine_reads_wk() {
    // 120 s of 1 m/s² RMS at 8 Hz on z only: the start transient is a small part of the record.
    let n = (120.0 * FS_HZ) as usize;
    let z = sine(1.0, 8.0, FS_HZ, n);
    let zero = vec![0.0; n];
    let (e, hist) = assess_standing(&zero, &zero, &z, FS_HZ, 8.0).unwrap();
    let az = &e.axes[2];
    let expect = Weighting::Wk.analogue_gain(8.0);
    eprintln!(
        "z at 8 Hz, 120 s: a_w {:.5} (|Wk| {expect:.5}), crest {:.4}, MTVV {:.5}, VDV {:.4}",
        az.weighted_rms_mps2, az.crest_factor, az.mtvv_mps2, az.vdv_mps1_75
    );
    assert!((az.weighted_rms_mps2 / expect - 1.0).abs() < 0.005);
    assert_eq!(az.weighting, Weighting::Wk);
    assert_eq!(e.axes[0].weighting, Weighting::Wd);
    // The record starts from rest, so the first second holds the filter's start transient:
    // the whole-record peak, crest factor and MTVV read it (as an instrument switched on into
    // running vibration would); after 20 s they are the sine's.
    assert!(az.crest_factor >= SQRT_2 - 1e-3 && az.crest_factor < 1.6);
    assert!((az.mtvv_mps2 / expect - 1.0).abs() < 0.01);
    let settled = &hist.z_mps2[(20.0 * FS_HZ) as usize..];
    assert!((exposure::crest_factor(settled) - SQRT_2).abs() < 1e-3);
    assert!((exposure::mtvv(settled, FS_HZ, 1.0) / expect - 1.0).abs() < 0.005);
    assert_eq!(e.axes[0].weighted_rms_mps2, 0.0);
    assert_eq!(e.daily.governing_axis, "z");
    assert!((e.daily.a8_mps2 - az.weighted_rms_mps2).abs() < 1e-12);
    assert!((e.vector_sum_health_mps2 - az.weighted_rms_mps2).abs() < 1e-12);
    assert_eq!(hist.z_mps2.len(), n);
    // VDV over T of the weighted sine: √2 a_w (3T/8)^¼ (∫ A⁴ sin⁴ = 3A⁴T/8, A = √2 a_w).
    let t_s: f64 = 120.0;
    let vdv_sine = SQRT_2 * az.weighted_rms_mps2 * (3.0 * t_s / 8.0).powf(0.25);
    assert!((az.vdv_mps1_75 / vdv_sine - 1.0).abs() < 0.005);
}

#[test]
fn vdv_of_a_sine_is_root_two_a_w_times_three_t_over_eight_to_the_quarter() {
    for (aw, f, t_s) in [(1.0, 8.0, 10.0), (0.37, 4.0, 60.0), (2.5, 50.0, 1.0)] {
        let n = (t_s * FS_HZ) as usize;
        let x = sine(aw, f, FS_HZ, n);
        let v = exposure::vdv(&x, FS_HZ);
        let expect = SQRT_2 * aw * (3.0 * t_s / 8.0).powf(0.25);
        eprintln!("VDV sine a_w {aw} f {f} T {t_s}: {v:.6} vs {expect:.6}");
        assert!((v / expect - 1.0).abs() < 1e-9, "{v} vs {expect}");
    }
}

#[test]
fn a8_scales_with_the_root_of_the_exposure_time_over_8_hours() {
    let aw = 0.8;
    for h in [0.25, 1.0, 2.0, 4.0, 8.0, 12.0] {
        let a8 = exposure::a8_mps2(aw, h).unwrap();
        assert!((a8 - aw * (h / 8.0f64).sqrt()).abs() < 1e-15);
    }
    assert_eq!(exposure::a8_mps2(aw, 8.0).unwrap(), aw);
    assert!(matches!(
        exposure::a8_mps2(aw, 0.0),
        Err(ExposureError::BadExposureTime { .. })
    ));
    assert!(exposure::a8_mps2(aw, f64::NAN).is_err());
}

fn axis(name: &'static str, k: f64, aw: f64, vdv: f64) -> AxisExposure {
    AxisExposure {
        axis: name,
        weighting: if name == "z" {
            Weighting::Wk
        } else {
            Weighting::Wd
        },
        k_health: k,
        unweighted_rms_mps2: aw,
        weighted_rms_mps2: aw,
        weighted_peak_mps2: SQRT_2 * aw,
        crest_factor: SQRT_2,
        mtvv_mps2: aw,
        vdv_mps1_75: vdv,
    }
}

#[test]
fn the_directive_takes_the_highest_of_1_4_awx_1_4_awy_awz() {
    // z is the largest a_w, but 1.4 × 0.4 = 0.56 > 0.5: x governs.
    let axes = [
        axis("x", 1.4, 0.4, 5.0),
        axis("y", 1.4, 0.1, 1.0),
        axis("z", 1.0, 0.5, 8.0),
    ];
    let d = DailyExposure::from_axes(&axes, 3600.0, 8.0).unwrap();
    assert_eq!(d.governing_axis, "x");
    assert!((d.governing_weighted_rms_mps2 - 0.56).abs() < 1e-12);
    assert!((d.a8_mps2 - 0.56).abs() < 1e-12);
    assert!(d.a8_above_action && !d.a8_above_limit);
    assert_eq!((d.action_value_a8_mps2, d.limit_value_a8_mps2), (0.5, 1.15));
    // VDV: 1.4 × 5 = 7 < 8: z governs; over 8 h from 1 h measured: × 8^¼.
    assert_eq!(d.vdv_governing_axis, "z");
    assert!((d.vdv_daily_mps1_75 - 8.0 * 8f64.powf(0.25)).abs() < 1e-12);
    assert!(d.vdv_above_action && !d.vdv_above_limit);
    assert_eq!(
        (d.action_value_vdv_mps1_75, d.limit_value_vdv_mps1_75),
        (9.1, 21.0)
    );
    // Half the time: A(8) × √(4/8).
    let h = DailyExposure::from_axes(&axes, 3600.0, 4.0).unwrap();
    assert!((h.a8_mps2 - 0.56 * 0.5f64.sqrt()).abs() < 1e-12);
    assert!(!h.a8_above_action);
    assert!(matches!(
        DailyExposure::from_axes(&axes, 0.0, 8.0),
        Err(ExposureError::BadMeasuredDuration { .. })
    ));
}

#[test]
fn vector_sums_use_the_health_and_the_comfort_factors() {
    let n = (10.0 * FS_HZ) as usize;
    let x = sine(1.0, 1.0, FS_HZ, n);
    let y = sine(0.5, 2.0, FS_HZ, n);
    let z = sine(1.0, 6.3, FS_HZ, n);
    let (e, _) = assess_standing(&x, &y, &z, FS_HZ, 8.0).unwrap();
    let a: Vec<f64> = e.axes.iter().map(|a| a.weighted_rms_mps2).collect();
    let health = ((1.4 * a[0]).powi(2) + (1.4 * a[1]).powi(2) + a[2].powi(2)).sqrt();
    let comfort = (a[0].powi(2) + a[1].powi(2) + a[2].powi(2)).sqrt();
    assert!((e.vector_sum_health_mps2 - health).abs() < 1e-12);
    assert!((e.vector_sum_comfort_mps2 - comfort).abs() < 1e-12);
}

#[test]
fn running_rms_is_linear_integration_over_one_second_and_mtvv_finds_a_burst() {
    let fs = 1000.0;
    // A unit step: the running RMS over the first full window after the step grows as √(k/N).
    let mut x = vec![0.0; 2000];
    x[1000..].iter_mut().for_each(|v| *v = 1.0);
    let r = exposure::running_rms(&x, fs, 1.0);
    assert_eq!(r.len(), 1001);
    assert_eq!(r[0], 0.0);
    assert!((r[500] - (500.0f64 / 1000.0).sqrt()).abs() < 1e-12); // window 500..=1499
    assert!((r[1000] - 1.0).abs() < 1e-12);
    // A 1 s, 2 m/s² RMS burst inside 10 s of silence: MTVV = 2, overall RMS = 2/√10.
    let mut b = vec![0.0; 10_000];
    let burst = sine(2.0, 10.0, fs, 1000);
    b[4000..5000].copy_from_slice(&burst);
    assert!((exposure::mtvv(&b, fs, 1.0) - 2.0).abs() < 1e-9);
    assert!((exposure::rms(&b) - 2.0 / 10f64.sqrt()).abs() < 1e-9);
    assert!(exposure::crest_factor(&b) > 4.0);
}

#[test]
fn bad_samples_and_lengths_are_typed_errors() {
    let n = 2000;
    let ok = vec![0.1; n];
    let mut bad = ok.clone();
    bad[17] = f64::NAN;
    let e = assess_standing(&ok, &bad, &ok, FS_HZ, 8.0).unwrap_err();
    assert!(
        matches!(
            e,
            ExposureError::NonFiniteSample {
                axis: "y",
                index: 17,
                ..
            }
        ),
        "{e}"
    );
    assert!(matches!(
        assess_standing(&ok, &ok[..10], &ok, FS_HZ, 8.0),
        Err(ExposureError::LengthMismatch { .. })
    ));
    assert!(matches!(
        assess_standing(&ok[..500], &ok[..500], &ok[..500], FS_HZ, 8.0),
        Err(ExposureError::TooShort { .. })
    ));
    assert!(matches!(
        assess_standing(&ok, &ok, &ok, 200.0, 8.0),
        Err(ExposureError::SampleRateTooLow { .. })
    ));
    assert!(matches!(
        assess_standing(&ok, &ok, &ok, FS_HZ, -1.0),
        Err(ExposureError::BadExposureTime { .. })
    ));
}

// ---------------------------------------------------------------------------------------------
// Invariants
// ---------------------------------------------------------------------------------------------

fn noise(seed: u64, n: usize) -> Vec<f64> {
    // A small LCG: deterministic broadband test data without a dependency.
    let mut s = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    (0..n)
        .map(|_| {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        })
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    #[test]
    fn weighted_rms_vdv_and_mtvv_are_linear_in_amplitude(
        seed in 0u64..1000, c in -20.0f64..20.0, fs in 250.0f64..3000.0,
    ) {
        let n = (1.5 * fs) as usize;
        let x = noise(seed, n);
        let cx: Vec<f64> = x.iter().map(|v| c * v).collect();
        let (a, _) = AxisExposure::compute("z", Weighting::Wk, 1.0, &x, fs).unwrap();
        let (b, _) = AxisExposure::compute("z", Weighting::Wk, 1.0, &cx, fs).unwrap();
        let tol = 1e-9 * (1.0 + c.abs());
        prop_assert!((b.weighted_rms_mps2 - c.abs() * a.weighted_rms_mps2).abs() < tol);
        prop_assert!((b.vdv_mps1_75 - c.abs() * a.vdv_mps1_75).abs() < tol);
        prop_assert!((b.mtvv_mps2 - c.abs() * a.mtvv_mps2).abs() < tol);
        if c.abs() > 1e-6 {
            prop_assert!((b.crest_factor - a.crest_factor).abs() < 1e-9);
        }
    }

    #[test]
    fn the_filter_is_linear_and_time_invariant(
        s1 in 0u64..1000, s2 in 0u64..1000, alpha in -5.0f64..5.0, beta in -5.0f64..5.0,
        delay in 1usize..300,
    ) {
        let d = DigitalWeighting::design(Weighting::Wd, FS_HZ).unwrap();
        let (x, y) = (noise(s1, 3000), noise(s2, 3000));
        let mix: Vec<f64> = x.iter().zip(&y).map(|(a, b)| alpha * a + beta * b).collect();
        let (fx, fy, fm) = (d.filter(&x), d.filter(&y), d.filter(&mix));
        for k in 0..3000 {
            prop_assert!((fm[k] - alpha * fx[k] - beta * fy[k]).abs() < 1e-9);
        }
        let mut shifted = vec![0.0; delay];
        shifted.extend_from_slice(&x);
        let fs_ = d.filter(&shifted);
        for k in 0..3000 {
            prop_assert!((fs_[k + delay] - fx[k]).abs() < 1e-12);
        }
    }

    #[test]
    fn a8_is_monotonic_in_time_and_the_running_rms_never_exceeds_the_peak(
        aw in 0.0f64..5.0, h1 in 0.01f64..24.0, h2 in 0.01f64..24.0, seed in 0u64..1000,
    ) {
        let (a1, a2) = (exposure::a8_mps2(aw, h1).unwrap(), exposure::a8_mps2(aw, h2).unwrap());
        prop_assert_eq!(h1 <= h2, a1 <= a2 || (a1 - a2).abs() < 1e-15);
        let x = noise(seed, 3000);
        let peak = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let m = exposure::mtvv(&x, 1000.0, 1.0);
        // Three 1 s windows tile the 3 s record, so the largest holds at least the mean power.
        prop_assert!(m <= peak + 1e-12 && m >= exposure::rms(&x) - 1e-12);
    }
}

// ---------------------------------------------------------------------------------------------
// CLI
// ---------------------------------------------------------------------------------------------

fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_deltatwin"))
        .args(args)
        .output()
        .expect("binary runs")
}

/// Writes `time_s,x_mps2,y_mps2,z_mps2` rows of a 1 m/s² RMS z sine at `f` Hz, `t_s` long.
fn write_sine_csv(path: &Path, fs: f64, f: f64, t_s: f64, scale: f64, header: &str) {
    let n = (t_s * fs) as usize;
    let z = sine(1.0, f, fs, n);
    let mut s = format!("{header}\n");
    for (k, v) in z.iter().enumerate() {
        s.push_str(&format!(
            "{:?},{:?},{:?},{:?}\n",
            k as f64 / fs,
            0.2 * scale * v,
            0.0,
            scale * v
        ));
    }
    std::fs::write(path, s).unwrap();
}

const HEADER: &str = "time_s,x_mps2,y_mps2,z_mps2";

#[test]
fn cli_exposure_json_names_every_metric_and_the_directive_values() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("a.csv");
    write_sine_csv(&p, FS_HZ, 8.0, 30.0, 1.0, HEADER);
    let out = run(&["exposure", p.to_str().unwrap(), "--json", "--hours", "2"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let e = &v["exposure"];
    assert!((e["fs_hz"].as_f64().unwrap() - FS_HZ).abs() < 1e-6);
    let axes = e["axes"].as_array().unwrap();
    assert_eq!(axes.len(), 3);
    for a in axes {
        for key in [
            "weighted_rms_mps2",
            "vdv_mps1_75",
            "mtvv_mps2",
            "crest_factor",
            "k_health",
        ] {
            assert!(a[key].is_number(), "{key} missing: {a}");
        }
    }
    let az = axes[2]["weighted_rms_mps2"].as_f64().unwrap();
    assert!((az / Weighting::Wk.analogue_gain(8.0) - 1.0).abs() < 0.005);
    let d = &e["daily"];
    assert_eq!(d["exposure_h"], 2.0);
    assert_eq!(d["action_value_a8_mps2"], 0.5);
    assert_eq!(d["limit_value_a8_mps2"], 1.15);
    assert_eq!(d["action_value_vdv_mps1_75"], 9.1);
    assert_eq!(d["limit_value_vdv_mps1_75"], 21.0);
    // z governs (1.4 × 0.2 × |Wd(8)| ≪ |Wk(8)|); A(8) = a_wz √(2/8).
    assert_eq!(d["governing_axis"], "z");
    assert!((d["a8_mps2"].as_f64().unwrap() - az * 0.5).abs() < 1e-9);
    // Human table.
    let out = run(&["exposure", p.to_str().unwrap()]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success());
    assert!(text.contains("A(8) = "), "{text}");
    assert!(text.contains("action value 0.5 m/s²"), "{text}");
    assert!(text.contains("Wk"), "{text}");
}

#[test]
fn cli_exposure_reads_g_units_by_the_flag() {
    let dir = tempfile::tempdir().unwrap();
    let (pm, pg) = (dir.path().join("m.csv"), dir.path().join("g.csv"));
    write_sine_csv(&pm, FS_HZ, 16.0, 5.0, 1.0, HEADER);
    write_sine_csv(&pg, FS_HZ, 16.0, 5.0, 1.0 / 9.80665, "time_s,x_g,y_g,z_g");
    let read = |p: &Path, extra: &[&str]| {
        let mut args = vec!["exposure", p.to_str().unwrap(), "--json"];
        args.extend_from_slice(extra);
        let out = run(&args);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        v["exposure"]["axes"][2]["weighted_rms_mps2"]
            .as_f64()
            .unwrap()
    };
    let (m, g) = (read(&pm, &[]), read(&pg, &["--units", "g"]));
    assert!((m - g).abs() < 1e-9 * m, "{m} vs {g}");
    // A g file without the flag has the wrong header: exit 2.
    let out = run(&["exposure", pg.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
}

/// Runs the command on `body` and asserts exit 2 with every `needles` in stderr.
fn assert_bad_input(body: &str, extra: &[&str], needles: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("bad.csv");
    std::fs::write(&p, body).unwrap();
    let mut args = vec!["exposure", p.to_str().unwrap()];
    args.extend_from_slice(extra);
    let out = run(&args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "stderr: {err}");
    for n in needles {
        assert!(err.contains(n), "`{n}` not in: {err}");
    }
}

fn rows(fs: f64, n: usize) -> String {
    let mut s = format!("{HEADER}\n");
    for k in 0..n {
        s.push_str(&format!("{:?},0.1,0.2,0.3\n", k as f64 / fs));
    }
    s
}

#[test]
fn cli_exposure_bad_input_exits_2_naming_the_line_or_value() {
    assert_bad_input("", &[], &["empty", "time_s,x_mps2,y_mps2,z_mps2"]);
    assert_bad_input(
        "time,x,y,z\n0,1,2,3\n",
        &[],
        &["line 1", "header `time,x,y,z`"],
    );
    let mut s = rows(1024.0, 2000);
    s = s.replacen("0.0009765625,0.1,0.2,0.3", "0.0009765625,0.1,abc,0.3", 1);
    assert_bad_input(&s, &[], &["line 3", "y_mps2", "`abc` is not a number"]);
    let s = rows(1024.0, 2000).replacen("0.001953125,0.1,0.2,0.3", "0.001953125,0.1,0.2,NaN", 1);
    assert_bad_input(&s, &[], &["line 4", "z_mps2", "NaN"]);
    let s = rows(1024.0, 2000).replacen("0.001953125,", "0.0009765625,", 1);
    assert_bad_input(&s, &[], &["line 4", "does not increase"]);
    let s = rows(1024.0, 2000).replacen("0.001953125,", "0.0025,", 1);
    assert_bad_input(&s, &[], &["line 4", "uniformly spaced"]);
    assert_bad_input(&rows(200.0, 400), &[], &["200", "250 Hz"]);
    assert_bad_input(&rows(1024.0, 500), &[], &["shorter than", "running-RMS"]);
    assert_bad_input(&rows(1024.0, 1), &[], &["1 data row"]);
    assert_bad_input(&format!("{HEADER}\n0,1,2\n"), &[], &["line 2", "3 fields"]);
    assert_bad_input(&rows(1024.0, 2000), &["--hours", "-3"], &["-3"]);
}

#[test]
fn cli_exposure_refuses_a_file_over_1_gib_without_reading_it() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("huge.csv");
    let f = std::fs::File::create(&p).unwrap();
    // Sparse: the size is set, no data is written.
    f.set_len((1u64 << 30) + 1).unwrap();
    drop(f);
    let out = run(&["exposure", p.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("1073741825 bytes") && err.contains("1073741824-byte limit"),
        "{err}"
    );
}

// ---------------------------------------------------------------------------------------------
// scipy.signal cross-check
// ---------------------------------------------------------------------------------------------

#[test]
fn sections_match_scipy_sosfreqz_sosfilt_and_beat_the_prewarped_bilinear_design() {
    if !python_or_skip(
        "import numpy, scipy.signal",
        "the exposure scipy cross-check",
        "python3 -m pip install numpy scipy",
    ) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let x = noise(5, 4096);
    let cases: Vec<serde_json::Value> = Weighting::ALL
        .iter()
        .flat_map(|&w| [(w, 1024.0), (w, 300.0)])
        .map(|(w, fs)| {
            let d = DigitalWeighting::design(w, fs).unwrap();
            let (lo, hi) = w.nominal_range_hz();
            let f = log_grid(lo, hi, 200);
            serde_json::json!({
                "name": format!("{w:?}@{fs}"),
                "fs": fs,
                "params": w.params(),
                "sos": d.sections.iter().map(|b| [b.b[0], b.b[1], b.b[2], 1.0, b.a[0], b.a[1]])
                    .collect::<Vec<_>>(),
                "freqs": f,
                "h_re": f.iter().map(|&q| d.response(q).re).collect::<Vec<_>>(),
                "h_im": f.iter().map(|&q| d.response(q).im).collect::<Vec<_>>(),
                "analogue_re": f.iter().map(|&q| w.analogue_response(q).re).collect::<Vec<_>>(),
                "analogue_im": f.iter().map(|&q| w.analogue_response(q).im).collect::<Vec<_>>(),
                "y": d.filter(&x),
            })
        })
        .collect();
    std::fs::write(
        dir.path().join("cases.json"),
        serde_json::to_string(&serde_json::json!({"x": x, "cases": cases})).unwrap(),
    )
    .unwrap();
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/py/exposure_crosscheck.py");
    let out = Command::new("python3")
        .arg(&script)
        .arg(dir.path())
        .output()
        .expect("run python3");
    assert!(
        out.status.success(),
        "{} failed ({}): {}",
        script.display(),
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    let r: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("result.json")).unwrap()).unwrap();
    eprintln!("scipy {}", r["scipy_version"]);
    for c in r["cases"].as_array().unwrap() {
        let name = c["name"].as_str().unwrap();
        let f = |k: &str| c[k].as_f64().unwrap();
        eprintln!(
            "{name}: sosfreqz {:.1e}, sosfilt {:.1e}, analogue {:.1e}; worst in range: this \
             design {:.4} dB, pre-warped bilinear_zpk {:.4} dB",
            f("sosfreqz_rel"),
            f("sosfilt_rel"),
            f("analogue_rel"),
            f("design_db"),
            f("bilinear_db")
        );
        // Wf's poles sit within 5e-4 of z = 1 at 1024 Hz: both evaluations lose digits there.
        assert!(f("sosfreqz_rel") < 1e-8, "{name}");
        assert!(f("sosfilt_rel") < 1e-9, "{name}");
        assert!(f("analogue_rel") < 1e-9, "{name}");
        // The band-limited weightings: the design beats the pre-warped bilinear transform. (Wf's
        // whole range, 0.1–0.5 Hz, lies 2000 times below Nyquist: both are exact to 0.001 dB.)
        if name.starts_with("Wf") {
            assert!(f("design_db") < 0.001 && f("bilinear_db") < 0.001, "{name}");
        } else {
            assert!(f("design_db") < f("bilinear_db"), "{name}");
        }
    }
}

/// The unit tests of `src/analysis/exposure/mod.rs`, moved here so that the crate's tests are one binary
/// (issue 11); they use its public API.
mod unit {
    use deltatwin::analysis::exposure::*;

    #[test]
    fn every_weighting_designs_at_the_lowest_rate_and_far_above() {
        for w in Weighting::ALL {
            for fs in [min_sample_rate_hz(w), 1024.0, 48_000.0] {
                let d = DigitalWeighting::design(w, fs).unwrap();
                let (lo, hi) = w.nominal_range_hz();
                let f = (lo * hi).sqrt();
                let db = 20.0 * (d.gain(f) / w.analogue_gain(f)).log10();
                assert!(db.abs() < 0.5, "{w:?} at {fs} Hz: {db} dB at {f} Hz");
            }
        }
    }

    #[test]
    fn too_low_a_rate_is_refused() {
        let e = DigitalWeighting::design(Weighting::Wk, 200.0).unwrap_err();
        assert!(matches!(e, ExposureError::SampleRateTooLow { min_hz, .. } if min_hz == 250.0));
    }
}
