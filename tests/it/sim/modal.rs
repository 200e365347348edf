//! Virtual EMA of the compliant twin vs the thesis's experimental modal analysis (thesis 3.1,
//! digest §3 table). Run: `cargo test --release --test it sim::modal -- --nocapture`.
//!
//! Calibration: `deltatwin calibrate calibration/targets.toml` fitted the link twist path, the
//! feet and the cardans' pre-sliding stiffness and damping (`models/delta_shaker.toml`) to six EMA modes on
//! the linear model, where the cardans' Dahl friction is its tangent spring; here the rapier
//! twin's own virtual EMA, with the Dahl elements as they are (nonlinear), is checked on the yaw
//! (43 Hz), the structure translation (25 / 30 Hz) and the pitch's damping (ζ 0.48 calibrated:
//! no lightly damped pitch pole left).

use crate::common::machine;
use deltatwin::sim::modal::{Hit, ModalOptions, ModalTest, virtual_ema};
use deltatwin::sim::{BaseSupport, DriveMode};

/// The virtual EMA on the feet, run once for all tests of this file.
fn on_feet() -> &'static ModalTest {
    static EMA: std::sync::OnceLock<ModalTest> = std::sync::OnceLock::new();
    EMA.get_or_init(|| ema(BaseSupport::RubberFeet))
}

fn ema(base: BaseSupport) -> ModalTest {
    ema_at(base, ModalOptions::default().peak_force_n)
}

fn ema_at(base: BaseSupport, peak_force_n: f64) -> ModalTest {
    let m = machine();
    let mut cfg = crate::common::full_twin(deltatwin::sim::RigidPayload::block(0.0, 0.0));
    cfg.payload = None;
    cfg.base = base;
    // The shipped servo: its nut friction is a Dahl element, whose pre-sliding stiffness the
    // hammer sees and the linear model has (a pure Coulomb friction would be dropped here).
    assert!(matches!(cfg.drive, DriveMode::Servo(sp) if sp.nut_dahl().is_some()));
    let opts = ModalOptions {
        record_s: 1.5,
        peak_force_n,
        ..ModalOptions::default()
    };
    let t = virtual_ema(&m, &cfg, &Hit::default_set(&m), &opts).unwrap();
    for md in &t.modes {
        println!(
            "{base:?}, {peak_force_n} N: {:6.1} Hz  ζ {:.3}  {}",
            md.freq_hz, md.damping_ratio, md.label
        );
    }
    t
}

fn modes(t: &ModalTest, label: &str) -> Vec<f64> {
    t.modes
        .iter()
        .filter(|m| m.label == label)
        .map(|m| m.freq_hz)
        .collect()
}

fn nearest(v: &[f64], target: f64) -> f64 {
    v.iter()
        .cloned()
        .min_by(|a, b| (a - target).abs().total_cmp(&(b - target).abs()))
        .unwrap_or(f64::NAN)
}

#[test]
#[ignore = "long check (~30 s on the 2-core machine): cargo test --release --test it -- --ignored"]
fn virtual_ema_on_feet_matches_the_thesis_table() {
    let t = on_feet();
    // Calibration figure: platform rotation about vertical, EMA 43 Hz. The linear model's yaw
    // is 43.2 Hz (+0.5 %); on the calibrated feet it mixes with the 40.2 Hz pitch and the
    // 37.4 Hz structure rotation, and this virtual EMA's peak picking on summed |H| reads it at
    // 41.4 Hz (−3.7 %; 42.6 Hz with the 2 s records of `sim::linear`): within 5 %.
    let yaw = nearest(&modes(t, "platform rotation about vertical"), 43.0);
    println!("platform rotation about vertical: twin {yaw:.1} Hz vs EMA 43 Hz (calibration)");
    assert!((yaw / 43.0 - 1.0).abs() < 0.05, "yaw {yaw}");
    // Structure translation on the supports, EMA 25 and 30 Hz (calibration targets): a twin
    // mode within 5 % of each, whatever its label (this virtual EMA names a peak by the curve
    // that peaks most; on the calibrated feet the translations mix with the platform's
    // rotations: measured 25.0 Hz "platform pitch", 30.2 Hz "structure vertical translation").
    let tr: Vec<f64> = t.modes.iter().map(|m| m.freq_hz).collect();
    for target in [25.0, 30.0] {
        let f = nearest(&tr, target);
        println!("structure translation on supports: twin {f:.1} Hz vs EMA {target} Hz");
        assert!(
            (f / target - 1.0).abs() < 0.05,
            "structure translation {f} vs {target}"
        );
    }
    // Platform pitch: calibrated on the linear model to the EMA's reading, f_n 48 Hz (−90°
    // phase) and ζ 0.48 (its accelerance peaks at 65 Hz), held by the cardans' Dahl pre-sliding
    // stiffness and damped by their viscous part. The scalar LSCF found no stable pole that
    // damped (the thesis's EMA read only the 65 Hz peak); the poly-reference fit (this EMA's
    // default) finds the pair: a pole within 2 % of 48 Hz with ζ within 10 % of 0.48 (measured
    // 47.83 / 47.89 Hz, ζ 0.476 / 0.483). And the damping acts: no lightly damped pole between
    // 40 and 60 Hz but the yaw (before the damping was calibrated this EMA found the pitch at
    // 48.07 Hz, ζ 0.0079).
    let light: Vec<(f64, f64, &str)> = t
        .modes
        .iter()
        .filter(|m| (40.0..60.0).contains(&m.freq_hz) && m.damping_ratio < 0.1)
        .map(|m| (m.freq_hz, m.damping_ratio, m.label.as_str()))
        .collect();
    println!("lightly damped poles 40–60 Hz: {light:?}");
    let pitch: Vec<(f64, f64)> = t
        .modes
        .iter()
        .filter(|m| {
            (m.freq_hz / 48.0 - 1.0).abs() < 0.02 && (m.damping_ratio / 0.48 - 1.0).abs() < 0.1
        })
        .map(|m| (m.freq_hz, m.damping_ratio))
        .collect();
    println!("platform pitch (EMA reading f_n 48 Hz, ζ 0.48): {pitch:?}");
    assert!(!pitch.is_empty(), "{:?}", t.modes);
    assert!(
        light
            .iter()
            .all(|(_, _, l)| *l == "platform rotation about vertical"),
        "{light:?}"
    );
}

/// The pitch pair's poles: near 48 Hz, heavily damped (ζ 0.3–0.7).
fn pitch_pair(t: &ModalTest) -> Vec<f64> {
    let mut f: Vec<f64> = t
        .modes
        .iter()
        .filter(|m| (40.0..55.0).contains(&m.freq_hz) && (0.3..0.7).contains(&m.damping_ratio))
        .map(|m| m.freq_hz)
        .collect();
    f.sort_by(f64::total_cmp);
    f
}

/// The pitch is held by the cardans' Dahl elements, whose secant stiffness falls as a hit
/// reaches into their pre-sliding range (Tc / σ0 ≈ 0.5 mrad): the harder the hammer, the lower
/// the pitch, as a preloaded bearing's friction-held mode does. Measured (record 2 s, `deltatwin
/// simulate ema --peak-force-n F`): 5 N 47.66 / 48.00 Hz, 20 N 47.63 / 48.01, 200 N 47.36 /
/// 47.75, 600 N 46.03 / 46.75; the linear model (the tangent at rest) 47.96 / 48.00. This is
/// half of the 200 N hits' offset from the linear model; the other half, −0.6 % on the lower
/// pole even at 5 N, is not amplitude (README, "The cardans' damping law").
#[test]
#[ignore = "long check (~40 s on the 2-core machine): cargo test --release --test it -- --ignored"]
fn the_pitch_softens_as_the_hammer_reaches_into_the_dahl_range() {
    let soft = pitch_pair(&ema_at(BaseSupport::RubberFeet, 5.0));
    let mid = pitch_pair(on_feet());
    let hard = pitch_pair(&ema_at(BaseSupport::RubberFeet, 600.0));
    println!("pitch pair: 5 N {soft:?}, 200 N {mid:?}, 600 N {hard:?}");
    assert!(soft.len() == 2 && mid.len() == 2 && hard.len() == 2);
    for k in 0..2 {
        assert!(hard[k] < mid[k] && mid[k] < soft[k], "pole {k}");
    }
    // At 5 N the Dahl elements stay at their tangent: within 1 % of the linear model's pair.
    for (f, lin) in soft.iter().zip([47.96, 48.00]) {
        assert!((f / lin - 1.0).abs() < 0.01, "{f} vs {lin}");
    }
}

/// Regression: the servo nuts' reflected mass (298 kg each) once hung on the base laterally,
/// which put the structure's modes on the feet at 11–13 Hz. It must act along the screw only.
#[test]
#[ignore = "long check (~35 s on the 2-core machine): cargo test --release --test it -- --ignored"]
fn reflected_mass_does_not_load_the_structure_laterally() {
    let t = on_feet();
    let first = t
        .modes
        .iter()
        .filter(|m| m.label.starts_with("structure"))
        .map(|m| m.freq_hz)
        .fold(f64::INFINITY, f64::min);
    assert!(first > 20.0, "first structure mode {first} Hz");
}

/// Determinism: the virtual EMA's FRF curves are bit-identical with one and two threads (the
/// hit runs are independent twins, merged in order).
#[test]
fn virtual_ema_is_bit_identical_across_thread_counts() {
    let m = machine();
    let mut cfg = crate::common::full_twin(deltatwin::sim::RigidPayload::block(0.0, 0.0));
    cfg.payload = None;
    let opts = ModalOptions {
        settle_s: 0.02,
        record_s: 0.1,
        band_hz: [10.0, 200.0],
        ..ModalOptions::default()
    };
    let hits = Hit::default_set(&m);
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| virtual_ema(&m, &cfg, &hits, &opts).unwrap())
    };
    let (a, b) = (run(1), run(2));
    let bits = |t: &ModalTest| t.summed_frf.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&a), bits(&b));
    assert!(a.summed_frf.iter().any(|v| *v > 0.0));
}
