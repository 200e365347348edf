//! The design-force study of 2.2 on a fast subset (2 of the 25 sets) and the determinism checks.
//! The full study: `deltatwin simulate design-forces --sets 25` (see the report in the README /
//! the helper's note).
//!
//! Run: `cargo test --release --test it sim::design_forces -- --nocapture`.

use crate::common::{machine, run_deltatwin};
use deltatwin::sim::{DesignForceOptions, RigidPayload as Payload, design_force_study};

fn subset(h: f64) -> DesignForceOptions {
    let mut o = DesignForceOptions::thesis();
    o.sets = 2;
    o.twin.payload = Some(Payload::block(200.0, h));
    o
}

/// The twin agrees with the independent inverse dynamics on the study's own samples, and the
/// payload's CoM height changes neither the RMS actuator forces nor the link axial forces
/// (digest claim, verified): tolerances 1 % (twin vs ID) and 0.2 % (height invariance).
#[test]
fn subset_agrees_with_inverse_dynamics_and_ignores_com_height() {
    let m = machine();
    let low = design_force_study(&m, &subset(0.0)).unwrap();
    let high = design_force_study(&m, &subset(1.0)).unwrap();
    for r in [&low, &high] {
        println!(
            "CoM {:.1} m: max RMS actuator {:.2} N, max link axial {:.2} N, Table-3 maxima (actuator frame) {:.1?}, ID difference {:.2e}",
            r.options.twin.payload.unwrap().com_height_m,
            r.max_rms_actuator_force_n,
            r.max_link_axial_force_n,
            r.table3_twin,
            r.max_id_relative_rms_error
        );
        assert!(r.max_id_relative_rms_error < 0.01);
        // The peak design signals stay inside stroke and swing (digest: ~16° of 22.5°).
        assert!(
            r.sets
                .iter()
                .all(|s| s.peak_swing_deg.iter().all(|d| *d < 22.5))
        );
    }
    let d_rms = (high.max_rms_actuator_force_n / low.max_rms_actuator_force_n - 1.0).abs();
    let d_link = (high.max_link_axial_force_n / low.max_link_axial_force_n - 1.0).abs();
    println!(
        "CoM 0 → 1 m: RMS actuator force changes {d_rms:.2e}, link axial {d_link:.2e}; cardan moment maxima {:.1?} → {:.1?}",
        &low.table3_twin[3..],
        &high.table3_twin[3..]
    );
    assert!(d_rms < 2e-3 && d_link < 2e-3);
}

/// Same inputs, different thread counts and a second run: bit-identical reports.
#[test]
fn design_force_study_is_bit_identical_with_one_and_two_threads() {
    let m = machine();
    let o = subset(0.5);
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let two = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let a = one.install(|| design_force_study(&m, &o)).unwrap();
    let b = two.install(|| design_force_study(&m, &o)).unwrap();
    let ja = serde_json::to_string(&a).unwrap();
    let jb = serde_json::to_string(&b).unwrap();
    assert_eq!(ja, jb, "1 vs 2 threads differ");
}

/// Across processes: the CLI twice, byte-identical JSON.
#[test]
fn simulate_sine_json_is_byte_identical_across_processes() {
    let run = || {
        let out = run_deltatwin(&[
            "simulate",
            "sine",
            "--axis",
            "y",
            "--freq-hz",
            "20",
            "--json",
        ]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        out.stdout
    };
    let a = run();
    let b = run();
    println!("{}", String::from_utf8_lossy(&a));
    assert_eq!(a, b);
}
