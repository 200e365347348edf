//! The exposure at the ankle of a foot-ankle payload (`src/scenario/run/exposure.rs`, fed by
//! the rapier plant's `ankle_accel_mps2` channel, `src/sim/plant/channels.rs`), checked against
//! the model's own transmissibility: on a vertical sine the ankle moves as `T5(f)` times the
//! platform (eq 4.16 over eq 4.11), and both are weighted by the same `Wk(f)`, so
//! `a_wz(ankle) = |T5(f)| · a_wz(platform)` (≈ `|T5(f)| · |Wk(f)| · a_z,rms(platform)`).
//!
//! Run: `cargo test --release --test it scenario::exposure -- --nocapture` (prints the numbers).

use crate::common::{repo_path, shortened_scenario, simulate_to_end};
use deltatwin::analysis::exposure::Weighting;
use deltatwin::body::foot_ankle::{FootAnkleFile, ModelOptions};
use deltatwin::job::run_to_dir;
use deltatwin::model::Machine;
use deltatwin::scenario::Scenario;
use deltatwin::scenario::run::{RunOptions, RunReport};
use deltatwin::signal::DriveTrajectory;
use deltatwin::sim::FeetPayload;
use deltatwin::sim::plant::TwinPlant;
use std::ops::ControlFlow;

/// The thesis subject (3.2.1), as `scenarios/pseudo_random_3axis_loaded.toml`.
const BODY_KG: f64 = 62.0;
/// Below the foot-ankle model's ankle resonance (|T5| peaks at 1.25 near 5 Hz; at 1 Hz it is
/// 1.03, the lowest whole-Hz sine the protocol plays) and above it, where the ankle is
/// isolated from the platform (|T5| ≈ 0.47).
const LOW_HZ: f64 = 1.0;
const HIGH_HZ: f64 = 20.0;
/// The lab rate, Hz: half the shipped 1024 Hz halves the twin's steps (1 / 8192 s) and keeps
/// the weightings' band (they need ≥ 250 Hz) — the test's CPU time.
const RATE_HZ: f64 = 512.0;
/// RMS of the sines, m/s²: 18 mm peak at 1 Hz, inside the ±30 mm vertical workspace.
const RMS_MPS2: f64 = 0.5;
/// Tolerance on the ankle's weighted RMS against the FRF oracle `|T5(f)| · a_wz(platform)`,
/// relative. What it covers: the co-simulated feet's transmissibilities match the analytic
/// ones within 2 % (complex error, `sim::feet`), and the whole stage is assessed, including
/// its 1 s fade-in, whose spectrum is ~1 Hz wide around `f`, over which |T5| changes by a few
/// % at 1 Hz. The oracle is the platform's *weighted* RMS times |T5|, not its plain RMS times
/// |Wk(f)|: on a 2 s stage at 1 Hz the weighting's own transient (Wk's 0.4 Hz high-pass) puts
/// the platform's a_wz 3.5 % off |Wk(f)| · a_z, and the ankle's signal goes through the same
/// filter, so that error cancels in the ratio (the |Wk| form is printed).
const TOL: f64 = 0.02;

/// `scenarios/sine_edges_z.toml` with the two feet standing on the platform: [`RMS_MPS2`] at
/// [`LOW_HZ`] and [`HIGH_HZ`], 1 s each after the 1 s fade-in, no recording or figures.
fn feet_on_a_vertical_sine(dir: &std::path::Path) -> RunReport {
    // The rigid machine: the check is of the feet's model, not of the machine under them.
    let path = shortened_scenario("scenarios/sine_edges_z.toml", dir, |s| {
        crate::common::on_the_rigid_machine(s)
            .replace(
                "freq_hz = [5.0, 10.0, 15.0, 20.0]",
                &format!("freq_hz = [{LOW_HZ:?}, {HIGH_HZ:?}]"),
            )
            .replace("duration_s = 10.0", "duration_s = 1.0")
            .replace("rms_mps2 = 1.0", &format!("rms_mps2 = {RMS_MPS2:?}"))
            .replace("rate_hz = 1024.0", &format!("rate_hz = {RATE_HZ:?}"))
            + &format!(
                "\n[payload]\nkind = \"two_feet\"\nmass_kg = {BODY_KG:?}\n\
                 params = \"../models/foot_ankle.toml\"\nset = \"table25\"\n\
                 \n[output]\nrrd = false\nplots = false\n"
            )
    });
    let loaded = Scenario::load(&path).unwrap();
    let machine = Machine::load(loaded.resolve(&loaded.scenario.machine.model)).unwrap();
    let mut plant = TwinPlant::new(&machine, &loaded).unwrap();
    let opts = RunOptions {
        out_dir: Some(dir.join("out")),
        duration_scale: None,
    };
    run_to_dir(&loaded, &mut plant, Some(&machine), &opts, &mut |_| {
        ControlFlow::Continue(())
    })
    .unwrap_or_else(|e| panic!("{e}"))
}

/// |T5(f)| of the model each foot runs on the plant (Table 25, half the body per foot).
fn ankle_transmissibility(freq_hz: f64) -> f64 {
    let file = FootAnkleFile::load(&repo_path("models/foot_ankle.toml")).unwrap();
    let elements = file.set("table25", "models/foot_ankle.toml").unwrap();
    let model =
        FeetPayload::foot_model(&file.config(), &elements, ModelOptions::default(), BODY_KG)
            .unwrap();
    model.frf(freq_hz).unwrap().transmissibility[4].norm()
}

/// Issue 15: with two feet on the platform every stage carries the exposure at the ankle,
/// finite, the horizontal axes the platform's (the sagittal model has no horizontal freedom),
/// and the vertical one what the model's transmissibility predicts: the platform's below the
/// resonances, lower above them.
#[test]
fn ankle_exposure_follows_the_foot_models_transmissibility() {
    let dir = tempfile::tempdir().unwrap();
    let r = feet_on_a_vertical_sine(dir.path());
    assert_eq!(r.exposure.len(), 2, "{:?}", r.warnings);
    for (e, f) in r.exposure.iter().zip([LOW_HZ, HIGH_HZ]) {
        let ankle = e
            .ankle
            .as_ref()
            .unwrap_or_else(|| panic!("stage {}: no ankle exposure", e.stage));
        let (p, a) = (&e.platform.axes, &ankle.axes);
        assert_eq!(a.len(), 3);
        for axis in a {
            assert!(
                axis.weighted_rms_mps2.is_finite() && axis.vdv_mps1_75.is_finite(),
                "{axis:?}"
            );
        }
        let t5 = ankle_transmissibility(f);
        let wk = Weighting::Wk.analogue_gain(f);
        let expected = t5 * wk * p[2].unweighted_rms_mps2;
        let ratio = a[2].weighted_rms_mps2 / p[2].weighted_rms_mps2;
        println!(
            "{f} Hz: platform a_w x/y/z {:.4} / {:.4} / {:.4}, ankle {:.4} / {:.4} / {:.4} m/s²; \
             |T5| {t5:.4}, ankle/platform a_wz {ratio:.4} (error {:+.2} %), \
             |T5|·|Wk|·a_z {expected:.4} (error {:+.2} %)",
            p[0].weighted_rms_mps2,
            p[1].weighted_rms_mps2,
            p[2].weighted_rms_mps2,
            a[0].weighted_rms_mps2,
            a[1].weighted_rms_mps2,
            a[2].weighted_rms_mps2,
            (ratio / t5 - 1.0) * 100.0,
            (a[2].weighted_rms_mps2 / expected - 1.0) * 100.0
        );
        assert!(
            (ratio / t5 - 1.0).abs() < TOL,
            "{f} Hz: ankle / platform a_wz {ratio} vs |T5| {t5}"
        );
        // Horizontally the ankle rides on the platform: the same (tiny) cross-axis motion,
        // up to the rotation terms at the ankle's lever (rotations ~1e-6 rad).
        for k in 0..2 {
            assert!(
                (a[k].weighted_rms_mps2 - p[k].weighted_rms_mps2).abs() < 1e-3,
                "{f} Hz axis {k}: ankle {} vs platform {}",
                a[k].weighted_rms_mps2,
                p[k].weighted_rms_mps2
            );
        }
    }
    // The two frequencies are where the model says: the low one nearly a pass-through (the
    // ankle within a few % of the platform), the high one isolating by far more than the
    // tolerance, so the check above tells the two apart.
    assert!((ankle_transmissibility(LOW_HZ) - 1.0).abs() < 0.05);
    assert!(ankle_transmissibility(HIGH_HZ) < 1.0 - 3.0 * TOL);
    let md = std::fs::read_to_string(dir.path().join("out/comparison.md")).unwrap();
    assert!(md.contains("At the ankle of the foot-ankle model"), "{md}");
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("out/report.json")).unwrap())
            .unwrap();
    assert!(json["exposure"][1]["ankle"]["axes"][2]["weighted_rms_mps2"].is_number());
}

/// Without feet the twin records no ankle channel (and so the runner assesses none: the
/// runner side is checked on the linear test plant in `scenario::run`).
#[test]
fn without_feet_the_twin_records_no_ankle() {
    let loaded = Scenario::load(repo_path("scenarios/sine_edges_z.toml")).unwrap();
    let machine = Machine::load(loaded.resolve(&loaded.scenario.machine.model)).unwrap();
    let mut plant = TwinPlant::new(&machine, &loaded).unwrap();
    let fs = loaded.scenario.sensors.rate_hz;
    let n = (0.25 * fs) as usize;
    let z: Vec<f64> = (0..n)
        .map(|k| (std::f64::consts::TAU * 8.0 * k as f64 / fs).sin())
        .collect();
    let drive = DriveTrajectory::with_lead_in(&[vec![0.0; n], vec![0.0; n], z], fs, n, 1).unwrap();
    let ch = simulate_to_end(&mut plant, "no feet", &drive);
    assert!(ch.samples > 0);
    assert!(ch.ankle_accel_mps2.is_none());
}
