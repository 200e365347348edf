//! Hostile input (issue 16): each root cause of the hostile-input survey, as a regression test
//! named after what it guards. Every case must exit 2, print nothing on stdout, and name the
//! file, key or flag and the value in its message — before any long computation.

use super::foundation::broken_model;
use crate::common::{repo_path, run_deltatwin as run};
use std::path::Path;

/// `deltatwin <args>` must be refused as bad input, naming each of `words`.
fn refused(args: &[&str], words: &[&str]) {
    let out = run(args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: stderr {err}");
    assert!(out.stdout.is_empty(), "{args:?}: nothing on stdout");
    for w in words {
        assert!(err.contains(w), "{args:?}: `{w}` not in: {err}");
    }
}

/// A scenario file in a temporary folder: `scenarios/<base>` with `edit` applied, its model
/// path made absolute.
fn scenario(base: &str, edit: impl Fn(String) -> String) -> (tempfile::TempDir, String) {
    let text = std::fs::read_to_string(repo_path("scenarios").join(base)).unwrap();
    let model = repo_path("models/delta_shaker.toml");
    let text = text.replace(
        "\"../models/delta_shaker.toml\"",
        &format!("{:?}", model.display().to_string()),
    );
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join(base);
    std::fs::write(&p, edit(text)).unwrap();
    (dir, p.display().to_string())
}

fn check_refuses(base: &str, edit: impl Fn(String) -> String, words: &[&str]) {
    let (_d, p) = scenario(base, edit);
    refused(&["check", &p], words);
}

#[test]
fn regression_tiny_range_step_is_refused_not_a_capacity_overflow() {
    refused(
        &["design", "--link-mm", "150:250:1e-300"],
        &["link", "limit"],
    );
    refused(
        &["design", "atlas", "--l-range", "1:100:1e-300"],
        &["L", "limit"],
    );
}

#[test]
fn regression_design_grids_beyond_the_evaluation_limit_are_refused_up_front() {
    refused(&["design", "--grid-mm", "1e-4"], &["link × base × area"]);
    refused(&["design", "--base-mm", "250:500:1e-4"], &["limit"]);
    refused(&["design", "--half-side-mm", "1e9"], &["area"]);
    refused(&["design", "atlas", "--grid", "1e-4"], &["L × D × area"]);
}

#[test]
fn regression_design_thresholds_and_sizes_must_be_physical() {
    refused(&["design", "--half-side-mm", "nan"], &["area.half_x"]);
    refused(&["design", "--cmax", "2"], &["cmax", "[0, 1)"]);
    refused(&["design", "--cmin", "nan"], &["cmin"]);
    // A negative value is a value, not an unknown argument.
    refused(&["design", "--grid-mm", "-1"], &["area.step", "-0.001"]);
    refused(
        &["design", "atlas", "--n-far", "0", "--n-near", "0"],
        &["--n-far"],
    );
}

#[test]
fn regression_deeply_nested_urdf_is_refused_not_a_stack_overflow() {
    let (_d, p) = broken_model(
        |u| {
            let deep = "<a>".repeat(100_000) + &"</a>".repeat(100_000);
            u.replacen(
                "<link name=\"base\">",
                &format!("{deep}<link name=\"base\">"),
                1,
            )
        },
        |t| t,
    );
    refused(&["model", "check", p.to_str().unwrap()], &["nested deeper"]);
}

#[test]
fn regression_device_and_fifo_paths_are_refused_without_reading() {
    refused(&["model", "check", "/dev/zero"], &["/dev/zero", "a device"]);
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("model.toml");
    let made = std::process::Command::new("mkfifo").arg(&fifo).status();
    if made.is_ok_and(|s| s.success()) {
        // Opening a FIFO for reading blocks until a writer appears: must be refused first.
        refused(&["model", "check", fifo.to_str().unwrap()], &["a FIFO"]);
        refused(&["check", fifo.to_str().unwrap()], &["a FIFO"]);
    }
    refused(&["check", dir.path().to_str().unwrap()], &["a directory"]);
}

#[test]
fn regression_oversized_scenario_file_is_refused_before_parsing() {
    let (_d, p) = scenario("sine_edges_x.toml", |t| {
        t + "\n# " + &"x".repeat(5 * 1024 * 1024) + "\n"
    });
    refused(&["check", &p], &["bytes", "limit"]);
}

#[test]
fn regression_huge_durations_and_rates_are_refused_by_check() {
    let dur = |v: &'static str| move |t: String| t.replace("duration_s = 10.0", v);
    check_refuses(
        "sine_edges_x.toml",
        dur("duration_s = 1e12"),
        &["lab-rate samples"],
    );
    for (rate, _) in [("1e9", ()), ("3.0", ())] {
        let edit = move |t: String| t.replace("rate_hz = 1024.0", &format!("rate_hz = {rate}"));
        check_refuses("sine_edges_x.toml", edit, &["sensors.rate_hz"]);
    }
}

#[test]
fn regression_endless_iterations_and_sets_are_refused() {
    let iters = |t: String| t.replace("iterations = 2", "iterations = 1000000000");
    check_refuses("crosstalk_x_1.toml", iters, &["compensation.iterations"]);
    let sets = |t: String| t.replace("sets = 25", "sets = 1000000000000000");
    check_refuses("design_forces.toml", sets, &["excitation.sets"]);
    refused(
        &["simulate", "design-forces", "--sets", "1000000000000000"],
        &["--sets"],
    );
}

#[test]
fn regression_durations_are_not_rounded_silently() {
    let sine = |t: String| t.replace("duration_s = 10.0", "duration_s = 1.5");
    check_refuses(
        "sine_edges_x.toml",
        sine,
        &["excitation.duration_s", "whole"],
    );
    let noise = |t: String| t.replace("duration_s = 120.0", "duration_s = 2.0");
    check_refuses(
        "drive_frf.toml",
        noise,
        &["excitation.duration_s", "segment"],
    );
}

#[test]
fn regression_compensation_on_a_sine_test_is_refused_not_ignored() {
    let edit = |t: String| t + "\n[compensation]\nmode = \"per_axis\"\n";
    check_refuses(
        "sine_edges_x.toml",
        edit,
        &["compensation.mode", "only multisine"],
    );
}

#[test]
fn regression_implausible_models_are_refused_by_model_check() {
    let urdf_cases: [(&str, &str, &str); 6] = [
        ("<mass value=\"4.2\"/>", "<mass value=\"1e300\"/>", "mass"),
        (
            "<inertia ixx=\"0.01008\" ixy=\"0\" ixz=\"0\" iyy=\"0.007875\" iyz=\"0\" izz=\"0.007875\"/>",
            "<inertia ixx=\"0\" ixy=\"0\" ixz=\"0\" iyy=\"0\" iyz=\"0\" izz=\"0\"/>",
            "zero tensor",
        ),
        (
            "<origin xyz=\"0.51 0.0 0.03\" rpy=\"0 0 0\"/>",
            "<origin xyz=\"1e308 0.0 0.03\" rpy=\"0 0 0\"/>",
            "origin xyz",
        ),
        ("effort=\"14058.6271\"", "effort=\"NaN\"", "limit effort"),
        // A principal moment above the sum of the other two (moved from the model's unit test
        // of the inertia check).
        (
            "<inertia ixx=\"18.01125\" ixy=\"0\" ixz=\"0\" iyy=\"18.01125\" iyz=\"0\" izz=\"36\"/>",
            "<inertia ixx=\"18.01125\" ixy=\"0\" ixz=\"0\" iyy=\"18.01125\" iyz=\"0\" izz=\"37\"/>",
            "triangle inequality",
        ),
        (
            "<geometry><box size=\"0.11 0.11 0.75\"/></geometry>",
            "<geometry><box size=\"NaN 0.11 0.75\"/></geometry>",
            "visual size",
        ),
    ];
    for (from, to, word) in urdf_cases {
        let (_d, p) = broken_model(|u| u.replacen(from, to, 1), |t| t);
        refused(&["model", "check", p.to_str().unwrap()], &[word]);
    }
    let toml_cases: [(&str, &str, &str); 19] = [
        ("stroke_m = 0.200", "stroke_m = 1e9", "stroke_m"),
        (
            "vertex_stiffness_n_per_m = 5.5e6",
            "vertex_stiffness_n_per_m = 1e300",
            "rail.vertex_stiffness_n_per_m",
        ),
        (
            "damping_ratio = 0.02",
            "damping_ratio = 1e12",
            "damping_ratio",
        ),
        ("count = 7 ", "count = 100000000 ", "feet.count"),
        (
            "position_gain_per_s = 251.32741228718345",
            "position_gain_per_s = 0.0",
            "servo.position_gain_per_s",
        ),
        (
            "coulomb_friction_n = 40.0",
            "coulomb_friction_n = -1.0",
            "servo.coulomb_friction_n",
        ),
        (
            "viscous_friction_nspm = 200.0",
            "viscous_friction_nspm = nan",
            "servo.viscous_friction_nspm",
        ),
        (
            "velocity_gain_rad_per_s = 1256.6370614359173",
            "velocity_gain_rad_per_s = 1e6",
            "servo.velocity_gain_rad_per_s",
        ),
        (
            "presliding_range_m = 5.0e-6",
            "presliding_range_m = 1e-300",
            "servo.presliding_range_m",
        ),
        (
            "stiffness_proportional_damping_s = 1.220703125e-4",
            "stiffness_proportional_damping_s = 0.5",
            "structure.stiffness_proportional_damping_s",
        ),
        (
            "velocity_integral_time_s = 0.03",
            "velocity_integral_time_s = 1e-300",
            "servo.velocity_integral_time_s",
        ),
        (
            "controller_rate_hz = 0.0 ",
            "controller_rate_hz = 100.0 ",
            "servo.controller_rate_hz",
        ),
        (
            "controller_rate_hz = 0.0 ",
            "controller_rate_hz = nan ",
            "servo.controller_rate_hz",
        ),
        (
            "controller_rate_hz = 0.0 ",
            "controller_rate_hz = -4000.0 ",
            "servo.controller_rate_hz",
        ),
        (
            "controller_rate_hz = 0.0 ",
            "controller_rate_hz = 2e6 ",
            "servo.controller_rate_hz",
        ),
        (
            // Within the outer bounds, but its lag would eat the velocity loop's margin.
            "controller_rate_hz = 0.0 ",
            "controller_rate_hz = 2000.0 ",
            "3 × servo.velocity_gain_rad_per_s",
        ),
        (
            "relaxation_frequencies_hz = [3.0, 30.0, 300.0]",
            "relaxation_frequencies_hz = [30.0, 3.0]",
            "relaxation frequencies",
        ),
        (
            "relaxation_frequencies_hz = [3.0, 30.0, 300.0]",
            "relaxation_frequencies_hz = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0]",
            "feet.relaxation_frequencies_hz",
        ),
        (
            "damping_law = \"hysteretic\"",
            "damping_law = \"elastic\"",
            "damping_law",
        ),
    ];
    for (from, to, word) in toml_cases {
        let (_d, p) = broken_model(|u| u, |t| t.replacen(from, to, 1));
        refused(&["model", "check", p.to_str().unwrap()], &[word]);
    }
}

#[test]
fn regression_inconsistent_trees_and_roles_are_refused_by_model_check() {
    // The same joint name twice.
    let (_d, p) = broken_model(
        |u| {
            u.replacen(
                "<joint name=\"axis_1_mount\"",
                "<joint name=\"slider_1\"",
                1,
            )
        },
        |t| t,
    );
    refused(&["model", "check", p.to_str().unwrap()], &["defined twice"]);
    // One slider for all three chains.
    let (_d, p) = broken_model(
        |u| u,
        |t| {
            t.replacen(
                "[\"slider_1\", \"slider_2\", \"slider_3\"]",
                "[\"slider_1\", \"slider_1\", \"slider_1\"]",
                1,
            )
        },
    );
    refused(
        &["model", "check", p.to_str().unwrap()],
        &["roles.sliders[1]", "slider_1"],
    );
}

#[test]
fn regression_unwritable_output_is_input_error_found_by_check_and_run() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("a_file");
    std::fs::write(&file, "x").unwrap();
    let out = file.join("run");
    let scen = repo_path("scenarios/sine_edges_x.toml");
    let s = scen.to_str().unwrap();
    refused(
        &["check", s, "--out", out.to_str().unwrap()],
        &["output directory"],
    );
    refused(
        &["run", s, "--out", out.to_str().unwrap()],
        &["output directory"],
    );
    refused(
        &["design", "atlas", "--out", out.to_str().unwrap()],
        &["output directory"],
    );
    assert!(!Path::new(&out).exists());
}

#[test]
fn regression_foot_iteration_and_set_counts_are_bounded() {
    refused(
        &["foot", "fit", "no_such.csv", "--generations", "1000000000"],
        &["--generations"],
    );
    refused(
        &["foot", "sensitivity", "--sets", "1000000000000"],
        &["--sets"],
    );
    refused(
        &["foot", "sensitivity", "--relative-sd", "1e300"],
        &["--relative-sd"],
    );
}

#[test]
fn regression_raise_limits_must_be_a_factor_of_at_least_one() {
    refused(&["--raise-limits", "0.5", "design"], &["--raise-limits"]);
}

#[test]
fn regression_absurd_scenario_physics_is_refused_by_check() {
    let cases: [(&str, &str, &str, &str); 4] = [
        (
            "design_forces.toml",
            "mass_kg = 200.0",
            "mass_kg = 1e30",
            "payload.mass_kg",
        ),
        (
            "design_forces.toml",
            "com_height_m = 0.0",
            "com_height_m = 1e6",
            "payload.com_height_m",
        ),
        (
            "crosstalk_x_1.toml",
            "rms_mps2 = 1.0",
            "rms_mps2 = 1e-300",
            "excitation.rms_mps2",
        ),
        (
            "drive_frf.toml",
            "band_hz = [1.0, 50.0]",
            "band_hz = [1.0, 200.0]",
            "analysis.band_hz",
        ),
    ];
    for (file, from, to, key) in cases {
        let edit = move |t: String| {
            assert!(t.contains(from), "{file} has no `{from}`");
            t.replacen(from, to, 1)
        };
        check_refuses(file, edit, &[key]);
    }
}

#[test]
fn regression_an_endless_virtual_ema_record_is_refused() {
    refused(
        &["simulate", "ema", "--record-s", "1e12"],
        &["--record-s", "limit"],
    );
}

/// A hammer force of 0, below 0 or NaN would make every FRF 0/0: refused before simulating.
#[test]
fn a_non_positive_hammer_force_is_refused() {
    for f in ["0", "-5", "NaN", "1e9"] {
        refused(
            &["simulate", "ema", &format!("--peak-force-n={f}")],
            &["--peak-force-n", "must be above 0"],
        );
    }
}

/// `check` builds every stage as `run` does and checks each drive against the machine's limits
/// (a dry run): a stroke breach in the last sine of a scenario is refused before anything runs,
/// naming the stage — `check` used to pass it and `run` stopped after simulating the first.
#[test]
fn regression_check_refuses_a_later_stage_breach_naming_the_stage() {
    check_refuses(
        "sine_edges_x.toml",
        |t| {
            t.replace("freq_hz = [5.0, 10.0, 15.0, 20.0]", "freq_hz = [20.0, 1.0]")
                .replace("rms_mps2 = 1.0", "rms_mps2 = 3.0")
        },
        &["limits", "stage `sine x 1 Hz`"],
    );
}

/// Every shipped scenario passes the dry run of `check`, stage by stage.
#[test]
fn every_shipped_scenario_passes_checks_dry_run() {
    let mut files: Vec<_> = std::fs::read_dir(repo_path("scenarios"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    for f in files {
        let out = run(&["check", f.to_str().unwrap(), "--json"]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success(), "{}: {err}", f.display());
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        let stages = v["stages"].as_array().unwrap().len();
        let design = f.file_name().unwrap() == "design_forces.toml";
        assert!(design || stages > 0, "{}: no stage checked", f.display());
    }
}

/// The kinematic drive follows any set-point, so absurd loads used to run as if the motors had
/// no limit: a stage whose read-back actuator forces exceed the drive's continuous (nominal
/// torque) or peak force is flagged in the report, naming stage and actuator; an ordinary test
/// is not.
#[test]
fn regression_forces_beyond_the_drive_are_flagged() {
    let warnings = |edit: &dyn Fn(String) -> String| {
        let (dir, p) = scenario("sine_edges_x.toml", |t| {
            edit(t)
                .replace("freq_hz = [5.0, 10.0, 15.0, 20.0]", "freq_hz = [20.0]")
                .replace("duration_s = 10.0", "duration_s = 1.0")
                + "\n[output]\nrrd = false\nplots = false\n"
        });
        let out_dir = dir.path().join("out");
        let out = run(&[
            "run",
            &p,
            "--plant",
            "linear",
            "--json",
            "--out",
            out_dir.to_str().unwrap(),
        ]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        v["warnings"]
            .as_array()
            .unwrap()
            .iter()
            .map(|w| w.as_str().unwrap().to_string())
            .filter(|w| w.contains("exceeds the drive"))
            .collect::<Vec<_>>()
    };
    assert!(warnings(&|t| t).is_empty());
    let heavy = warnings(&|t| {
        t.replace("axes = [\"x\"]", "axes = [\"z\"]")
            .replace("rms_mps2 = 1.0", "rms_mps2 = 20.0")
            + "\n[payload]\nkind = \"rigid\"\nmass_kg = 600.0\ncom_height_m = 0.3\n"
    });
    assert!(
        heavy
            .iter()
            .any(|w| w.contains("stage `sine z 20 Hz`: actuator 1 force RMS")),
        "{heavy:?}"
    );
}

/// `simulate sine --freq-hz 20000` ran and reported a "simulated amplitude" of an aliased sine:
/// a frequency at or above the simulation's Nyquist frequency is refused naming the flag.
#[test]
fn regression_simulate_sine_above_nyquist_is_refused() {
    refused(
        &["simulate", "sine", "--freq-hz", "20000"],
        &["--freq-hz", "Nyquist"],
    );
}

/// `foot fit` on a curve with one modulus of 1e308 ran and reported an infinite (later finite
/// but meaningless) error: a modulus beyond 1e3 is refused naming the line.
#[test]
fn regression_foot_fit_refuses_an_absurd_modulus_naming_the_line() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("curves.csv");
    std::fs::write(
        &csv,
        "function,freq_hz,modulus,phase_rad\nT1,1,1e308,0.0\nT1,2,1.0,0.0\n",
    )
    .unwrap();
    refused(
        &["foot", "fit", csv.to_str().unwrap()],
        &["curves.csv:2", "1e308", "1e3"],
    );
}

/// An HTML error page saved as the URDF was parsed by urdf-rs as a robot with no links and
/// reported as "roles.base refers to link `base`, which does not exist" against the model
/// file (found by `tests/py/hostile_survey.py`, case W3): the URDF must be named, with what
/// its root element is.
#[test]
fn regression_an_html_page_as_urdf_names_the_urdf_not_a_role() {
    let html = |_: String| "<!DOCTYPE html><html><body>Not found</body></html>\n".to_string();
    let (_d, p) = broken_model(html, |t| t);
    refused(
        &["model", "check", p.to_str().unwrap()],
        &["delta_shaker.urdf", "<html>", "expected <robot>"],
    );
}
