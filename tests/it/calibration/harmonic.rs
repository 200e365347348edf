//! The harmonic stage of `deltatwin calibrate` (`calibration/harmonic.toml`, on the rapier
//! twin): its curve is the stepped sine's own reading, the same bits on any thread count; its
//! targets file's refusals name the key; its fit is reproducible.

use crate::common::{repo_path, run_deltatwin};
use deltatwin::calibration::harmonic::harmonic_curve;
use deltatwin::calibration::{AnyTargets, HarmonicTargets};
use deltatwin::scenario::run::{self, Results, RunOptions};
use deltatwin::scenario::{Excitation, LoadedScenario};

/// The targets' model, read once (what `calibrate_harmonic` passes to the curve).
fn source(h: &HarmonicTargets) -> deltatwin::model::named::ModelSource {
    deltatwin::model::named::ModelSource::read(&h.model_path).unwrap()
}

fn shipped() -> HarmonicTargets {
    match AnyTargets::load(repo_path("calibration/harmonic.toml")).unwrap() {
        AnyTargets::Harmonic(h) => *h,
        AnyTargets::Modal(_) => panic!("harmonic.toml is the harmonic stage's"),
    }
}

/// The whole stepped sine at `freqs` (one scenario, its steps in order) through the runner.
fn stepped_sine(sc: &LoadedScenario, freqs: [f64; 2], scale: f64) -> Vec<Vec<f64>> {
    let mut sc = sc.clone();
    if let Excitation::SteppedSine(s) = &mut sc.scenario.excitation {
        (s.freq_from_hz, s.freq_to_hz, s.freq_step_hz) = (freqs[0], freqs[1], freqs[1] - freqs[0]);
    }
    let m = deltatwin::job::scenario_machine(&sc).unwrap();
    let mut plant = deltatwin::sim::scenario_plant(&m, &sc).unwrap();
    let opts = RunOptions {
        out_dir: None,
        duration_scale: Some(scale),
    };
    let r = run::run(&sc, plant.as_mut(), None, &opts, &mut |_| {
        std::ops::ControlFlow::Continue(())
    })
    .unwrap();
    let Results::SteppedSine { steps } = r.results else {
        panic!("a stepped sine")
    };
    steps.into_iter().map(|s| s.centre).collect()
}

/// One run per frequency in parallel reads the same bits as the stepped sine's own steps (each
/// step starts from rest at home), with one thread or two.
#[test]
fn the_stage_reads_what_the_stepped_sine_reads() {
    let mut h = shipped();
    h.freqs_hz = vec![9.0, 27.0];
    let two = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let c2 = two.install(|| harmonic_curve(&h, &source(&h), &[]).unwrap());
    let c1 = one.install(|| harmonic_curve(&h, &source(&h), &[]).unwrap());
    assert_eq!(c1, c2, "thread count changed the curve");
    let whole = stepped_sine(&h.scenario, [9.0, 27.0], h.file.duration_scale);
    assert_eq!(c2.ratios, whole, "the stage differs from the stepped sine");
    // And it is a friction reading, not noise: 3X well above the 2X and 4X at 9 Hz.
    println!("centre 1X..4X at 9 / 27 Hz: {:?}", c2.ratios);
    assert!(c2.ratios[0][2] > 10.0 * c2.ratios[0][1].max(c2.ratios[0][3]));
}

/// Values given to the curve are the model's: a friction-free nut and cardans leave (almost)
/// no 3X.
#[test]
fn the_curve_takes_the_parameters_given() {
    let mut h = shipped();
    h.freqs_hz = vec![9.0];
    let none = |key: &str| deltatwin::model::named::NamedValue {
        key: key.into(),
        value: 0.0,
        comment: None,
    };
    let free = harmonic_curve(
        &h,
        &source(&h),
        &[
            none("compliance.cardan.outer_axis_friction_torque_nm"),
            none("compliance.servo.coulomb_friction_n"),
        ],
    )
    .unwrap();
    let shipped = harmonic_curve(&h, &source(&h), &[]).unwrap();
    println!(
        "3X/1X at 9 Hz: shipped {:.4}, friction-free {:.2e}",
        shipped.ratios[0][2], free.ratios[0][2]
    );
    assert!(free.ratios[0][2] < 0.01 * shipped.ratios[0][2]);
}

fn refused(edit: impl Fn(&str) -> String, key: &str) {
    super::refused_edit("harmonic.toml", edit, key);
}

/// Every bad entry of the harmonic targets file exits 2 naming the key, before any run.
#[test]
fn bad_harmonic_targets_are_refused_naming_the_key() {
    // (the text replaced, its replacement, the key the refusal must name). Each pattern is a
    // key's own line, not a word a comment may hold first: an edit that misses the key would
    // leave a valid file, and the test would run the whole fit (13 min) before failing.
    let cases = [
        (
            "duration_scale = 0.25",
            "duration_scale = 0.0",
            "duration_scale",
        ),
        (
            "duration_scale = 0.25",
            "duration_scale = 2.0",
            "duration_scale",
        ),
        ("ratio_rel_sd = 0.1", "ratio_rel_sd = nan", "ratio_rel_sd"),
        ("fd_step = 0.05", "fd_step = 0.0", "fd_step"),
        ("starts = 4", "starts = 0", "starts"),
        ("order = 3", "order = 5", "target[0].order"),
        ("at_hz = 27.0", "at_hz = 28.0", "target[1].at_hz"),
        ("ratio = 0.76", "ratio = -0.76", "target[0].ratio"),
        (
            "lower = 10.0\nupper = 1000.0",
            "lower = 1000.0\nupper = 10.0",
            "parameter[1].upper",
        ),
        (
            "key = \"compliance.servo.coulomb_friction_n\"",
            "key = \"compliance.servo.coulomb_friction\"",
            "compliance.servo.coulomb_friction",
        ),
        (
            "\"harmonic_x_1.toml\"",
            "\"../scenarios/drive_frf.toml\"",
            "expected a stepped sine",
        ),
        (
            "stage = \"harmonic\"",
            "stage = \"harmonic\"\nmax_freq_hz = 3",
            "max_freq_hz",
        ),
    ];
    for (from, to, key) in cases {
        refused(|t| t.replacen(from, to, 1), key);
    }
}

/// The fit is reproducible bit for bit (two runs of one iteration) and moves toward the targets.
#[test]
#[ignore = "long check (~2 min on the 2-core machine): cargo test --release --test it -- --ignored"]
fn the_harmonic_fit_is_reproducible_and_descends() {
    let mut h = shipped();
    h.file.max_iterations = 1;
    h.file.starts = 1;
    let a = deltatwin::calibration::calibrate_harmonic(&h, &|_, _| {}).unwrap();
    let b = deltatwin::calibration::calibrate_harmonic(&h, &|_, _| {}).unwrap();
    let values = |c: &deltatwin::calibration::HarmonicCalibration| {
        c.parameters
            .iter()
            .map(|p| p.value.to_bits())
            .collect::<Vec<_>>()
    };
    assert_eq!(values(&a), values(&b));
    let cost = |rows: &[deltatwin::calibration::harmonic::HarmonicRow], after: bool| {
        rows.iter()
            .map(|r| {
                (if after { r.after } else { r.before } / r.target)
                    .ln()
                    .powi(2)
            })
            .sum::<f64>()
    };
    println!(
        "cost before {:.4}, after one iteration {:.4}",
        cost(&a.targets, false),
        cost(&a.targets, true)
    );
    assert!(cost(&a.targets, true) < cost(&a.targets, false));
}

/// A scenario that cannot measure the fitted friction, or that sets a fitted key itself, is
/// refused naming it before any run; so is a `stage` that is not "harmonic".
#[test]
fn a_scenario_that_cannot_measure_the_friction_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = std::fs::read_to_string(repo_path("calibration/harmonic_x_1.toml")).unwrap();
    let targets = std::fs::read_to_string(repo_path("calibration/harmonic.toml")).unwrap();
    let model = format!("\"{}/", repo_path("models").display());
    let model_line = "model = \"../models/delta_shaker.toml\"\n";
    let rigid = format!("{model_line}\n[machine.overrides]\nrigid = true\n");
    let cases = [
        (
            "[machine]\n",
            "[machine]\nplant = \"linear\"\n",
            "machine.plant",
        ),
        (model_line, rigid.as_str(), "rigid"),
        (
            "[excitation]\n",
            "[machine.parameters]\n\"compliance.servo.coulomb_friction_n\" = 60.0\n\n[excitation]\n",
            "parameter[1] (compliance.servo.coulomb_friction_n)",
        ),
    ];
    for (k, (from, to, key)) in cases.iter().enumerate() {
        let sc = scenario
            .replacen(from, to, 1)
            .replace("\"../models/", &model);
        let sc_path = dir.path().join(format!("sc{k}.toml"));
        std::fs::write(&sc_path, &sc).unwrap();
        let t = targets.replace("\"../models/", &model).replace(
            "\"harmonic_x_1.toml\"",
            &format!("{:?}", sc_path.display().to_string()),
        );
        let t_path = dir.path().join(format!("t{k}.toml"));
        std::fs::write(&t_path, t).unwrap();
        let out = run_deltatwin(&[
            "calibrate",
            t_path.to_str().unwrap(),
            "--out",
            "/nonexistent/x.toml",
        ]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "case {k}: {err}");
        assert!(err.contains(key), "case {k}: {key} not named in: {err}");
    }
    let t_path = dir.path().join("stage.toml");
    std::fs::write(
        &t_path,
        targets.replacen("stage = \"harmonic\"", "stage = \"modal\"", 1),
    )
    .unwrap();
    let out = run_deltatwin(&["calibrate", t_path.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("stage = \"modal\""), "{err}");
}

/// The harmonic stage's file keeps the modal stage's provenance block first, puts its own after
/// it, and replaces its own on a re-run (the same text twice).
#[test]
fn the_harmonic_provenance_follows_the_modal_block_and_replaces_itself() {
    use deltatwin::calibration::harmonic::{HarmonicCalibration, HarmonicCurve, HarmonicRow};
    use deltatwin::calibration::{FittedParameter, harmonic_calibrated_text};
    let dir = tempfile::tempdir().unwrap();
    for f in ["delta_shaker.toml", "delta_shaker.urdf"] {
        std::fs::copy(repo_path("models").join(f), dir.path().join(f)).unwrap();
    }
    let mut h = shipped();
    h.model_path = dir.path().join("delta_shaker.toml");
    let curve = HarmonicCurve {
        freq_hz: vec![27.0],
        ratios: vec![vec![1.0, 0.0, 0.5, 0.0]],
        warnings: vec![],
    };
    let cal = HarmonicCalibration {
        targets_path: h.path.clone(),
        model_path: h.model_path.clone(),
        scenario_path: h.scenario.path.clone(),
        source: "test".into(),
        objective: 0.1,
        best_start: 0,
        starts: vec![],
        iterations: 1,
        evaluations: 3,
        parameters: h
            .file
            .parameters
            .iter()
            .map(|p| FittedParameter {
                key: p.key.clone(),
                before: p.lower,
                value: p.lower * 2.0,
                lower: p.lower,
                upper: p.upper,
                at_bound: None,
                rel_sd: 0.1,
            })
            .collect(),
        targets: vec![HarmonicRow {
            name: "t".into(),
            order: 3,
            at_hz: Some(27.0),
            target: 0.76,
            before: 0.04,
            before_at_hz: 27.0,
            after: 0.5,
            after_at_hz: 27.0,
            residual: (0.5f64 / 0.76).ln(),
        }],
        before: curve.clone(),
        after: curve,
        singular_values: vec![],
        singular_vectors: vec![],
    };
    let first = harmonic_calibrated_text(&h, &cal, "cmd", None).unwrap();
    let modal_end = first
        .find("# --- end of calibration provenance ---")
        .unwrap();
    let harmonic_begin = first
        .find("# --- harmonic calibration provenance ---")
        .unwrap();
    assert!(first.starts_with("# --- calibration provenance ---"));
    assert!(harmonic_begin > modal_end);
    std::fs::write(&h.model_path, &first).unwrap();
    let second = harmonic_calibrated_text(&h, &cal, "cmd", None).unwrap();
    assert_eq!(first, second, "a re-run stacked a second block");
    assert_eq!(
        second
            .matches("# --- harmonic calibration provenance ---")
            .count(),
        1
    );
    // The fitted values are in the text, with their calibration comments, and it still loads.
    assert!(
        second.contains("outer_axis_friction_torque_nm = 0.6 "),
        "{}",
        &second[..2000]
    );
    deltatwin::model::Machine::load(&h.model_path).unwrap();
}
