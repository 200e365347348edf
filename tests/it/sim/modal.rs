//! Virtual EMA of the compliant twin vs the thesis's experimental modal analysis (thesis 3.1,
//! digest §3 table). Run: `cargo test --release --test it sim::modal -- --nocapture`.
//!
//! Calibration: the link section side (`models/delta_shaker.toml`, `[compliance.link]`) was
//! tuned to the EMA platform rotation about vertical, 43 Hz. Checks on other rows of the table:
//! the structure translation on the supports (EMA 25 and 30 Hz; the feet's 1e6 N/m shear is an
//! uncalibrated assumption) is asserted; the platform pitch is printed and bounded loosely
//! (twin ≈ 41 Hz vs EMA 65 Hz at the magnitude peak, 48 Hz at the −90° phase, FEM 34 Hz).

use crate::common::machine;
use deltatwin::sim::modal::{Hit, ModalOptions, ModalTest, virtual_ema};
use deltatwin::sim::{BaseSupport, DriveMode, ServoParams, TwinConfig};

/// The virtual EMA on the feet, run once for all tests of this file.
fn on_feet() -> &'static ModalTest {
    static EMA: std::sync::OnceLock<ModalTest> = std::sync::OnceLock::new();
    EMA.get_or_init(|| ema(BaseSupport::RubberFeet))
}

fn ema(base: BaseSupport) -> ModalTest {
    let m = machine();
    let mut cfg = TwinConfig::full(deltatwin::sim::RigidPayload::block(0.0, 0.0));
    cfg.payload = None;
    cfg.base = base;
    cfg.drive = DriveMode::Servo(ServoParams {
        coulomb_friction_n: 0.0,
        ..ServoParams::default()
    });
    let opts = ModalOptions {
        record_s: 1.5,
        ..ModalOptions::default()
    };
    let t = virtual_ema(&m, &cfg, &Hit::default_set(&m), &opts).unwrap();
    for md in &t.modes {
        println!(
            "{base:?}: {:6.1} Hz  ζ {:.3}  {}",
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
    // Calibration figure: platform rotation about vertical, EMA 43 Hz, within 3 %.
    let yaw = nearest(&modes(t, "platform rotation about vertical"), 43.0);
    println!("platform rotation about vertical: twin {yaw:.1} Hz vs EMA 43 Hz (calibration)");
    assert!((yaw / 43.0 - 1.0).abs() < 0.03, "yaw {yaw}");
    // Check: structure translation on the supports, EMA 25 and 30 Hz: the twin's first
    // structure mode within 25·0.9 … 30·1.1 Hz.
    let tr = nearest(&modes(t, "structure translation on supports"), 27.5);
    println!("structure translation on supports: twin {tr:.1} Hz vs EMA 25/30 Hz (check)");
    assert!((22.5..=33.0).contains(&tr), "structure translation {tr}");
    // Platform pitch: printed against the three thesis readings; bounded only by the FEM and
    // the EMA peak (the twin puts pitch below yaw like the FEM, the EMA above).
    let pitch = modes(t, "platform pitch");
    let p = nearest(&pitch, 48.0);
    println!(
        "platform pitch: twin {p:.1} Hz vs EMA 65 Hz (peak) / 48 Hz (−90° phase) / FEM 34 Hz: {:+.0} % / {:+.0} % / {:+.0} %",
        (p / 65.0 - 1.0) * 100.0,
        (p / 48.0 - 1.0) * 100.0,
        (p / 34.0 - 1.0) * 100.0
    );
    assert!((34.0..=65.0).contains(&p), "pitch {p}");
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
    let mut cfg = TwinConfig::full(deltatwin::sim::RigidPayload::block(0.0, 0.0));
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
