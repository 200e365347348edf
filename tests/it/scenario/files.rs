//! Every shipped scenario is valid, and bad scenarios are refused before anything runs.

use crate::common::{machine, repo_path, run_deltatwin as run, sine_edges_x_with_overrides};

#[test]
fn every_shipped_scenario_passes_check() {
    let dir = repo_path("scenarios");
    let mut n = 0;
    for e in std::fs::read_dir(&dir).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "toml") {
            let out = run(&["check", p.to_str().unwrap(), "--json"]);
            assert!(
                out.status.success(),
                "{}: {}",
                p.display(),
                String::from_utf8_lossy(&out.stderr)
            );
            n += 1;
        }
    }
    assert!(n >= 20, "expected the thesis scenarios, found {n}");
}

fn refused_with(edit: impl Fn(String) -> String, needles: &[&str]) {
    refused_in("scenarios/pseudo_random_3axis_unloaded.toml", edit, needles);
}

/// `check` refuses the shipped scenario `file` once `edit` has changed it, with exit 2 and a
/// message holding every needle.
fn refused_in(file: &str, edit: impl Fn(String) -> String, needles: &[&str]) {
    let src = std::fs::read_to_string(repo_path(file)).unwrap();
    let dir = tempfile::tempdir().unwrap();
    // Keep the relative model path valid.
    let p = dir.path().join("s.toml");
    let model = repo_path("models/delta_shaker.toml");
    let text = edit(src).replace(
        "\"../models/delta_shaker.toml\"",
        &format!("{:?}", model.to_str().unwrap()),
    );
    std::fs::write(&p, text).unwrap();
    let out = run(&["check", p.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    let e = String::from_utf8_lossy(&out.stderr);
    for n in needles {
        assert!(e.contains(n), "`{n}` not in: {e}");
    }
}

#[test]
fn regression_unknown_key_names_key_and_line() {
    refused_with(
        |s| s.replace("rms_mps2 = 1.0", "rms = 1.0"),
        &["rms", "line"],
    );
}

#[test]
fn regression_wrong_type_names_the_key() {
    refused_with(
        |s| s.replace("duration_s = 120.0", "duration_s = \"two minutes\""),
        &["duration_s", "line"],
    );
}

#[test]
fn regression_negative_duration_names_key_and_value() {
    refused_with(
        |s| s.replace("duration_s = 120.0", "duration_s = -5.0"),
        &["excitation.duration_s", "-5"],
    );
}

#[test]
fn regression_band_above_nyquist_is_refused() {
    refused_with(
        |s| {
            s.replace(
                "band_hz = [1.0, 100.0]\nduration",
                "band_hz = [1.0, 700.0]\nduration",
            )
        },
        &["excitation.band_hz", "Nyquist"],
    );
}

#[test]
fn regression_unknown_excitation_kind_lists_the_kinds() {
    refused_with(
        |s| s.replace("kind = \"multisine\"", "kind = \"chirp\""),
        &["excitation.kind", "chirp", "stepped_sine"],
    );
}

/// With the compliant machine the runner's default, a design-force study (2.2) that does not
/// ask for the rigid design model is refused by `check`, naming the key, not only when it runs.
#[test]
fn regression_design_sets_without_rigid_true_is_refused_by_check() {
    refused_in(
        "scenarios/design_forces.toml",
        |s| s.replacen("rigid = true", "", 1),
        &["machine.overrides.rigid", "unset", "design_sets"],
    );
    refused_in(
        "scenarios/design_forces.toml",
        |s| s.replacen("rigid = true", "rigid = false", 1),
        &["machine.overrides.rigid", "false"],
    );
}

/// Issue 14 item 3: a scenario that names no machine variant runs the calibrated compliant
/// machine at the runner's compliant step; `rigid = true` runs the 2.2 design model.
#[test]
fn the_compliant_machine_is_the_runners_default() {
    use deltatwin::scenario::run::Plant;
    use deltatwin::sim::plant::TwinPlant;
    use deltatwin::sim::{DriveMode, SolverSettings};
    let machine = machine();
    let twin = |overrides: &str, file: &str| {
        let sc = sine_edges_x_with_overrides(overrides, file);
        TwinPlant::new(&machine, &sc).unwrap().settings()
    };
    let default = twin("", "default.toml");
    let rigid = twin("rigid = true\n", "rigid.toml");
    let text = |v: &serde_json::Value| v["twin"].as_str().unwrap().to_string();
    assert!(text(&default).contains("compliant machine"), "{default}");
    assert!(text(&rigid).contains("rigid machine"), "{rigid}");
    // The compliant twin's solver (6 PGS iterations, compensated springs, the feet's damper
    // centred) at 1/8192 s (8 steps per 1024 Hz sample), the
    // servo drive; the rigid twin's position-driven sliders.
    let solver = &default["solver"];
    assert_eq!(
        solver["pgs_iterations"],
        SolverSettings::COMPLIANT_PGS_ITERATIONS,
        "{default}"
    );
    assert_eq!(solver["dt_s"], 1.0 / 8192.0, "{default}");
    assert_eq!(solver["numerical_damping"], "centred", "{default}");
    assert!(default["drive"].get("servo").is_some(), "{default}");
    assert_eq!(
        rigid["drive"],
        serde_json::to_value(DriveMode::Kinematic).unwrap(),
        "{rigid}"
    );
}

#[test]
fn regression_unmodelled_variant_is_refused_as_input_naming_the_key() {
    use deltatwin::sim::plant::TwinPlant;
    let anchored =
        sine_edges_x_with_overrides("rigid = true\nanchored_base = true\n", "anchored.toml");
    let machine = machine();
    let e = match TwinPlant::new(&machine, &anchored) {
        Ok(_) => panic!("an anchored base on the rigid machine must be refused"),
        Err(e) => e,
    };
    assert!(e.is_input(), "{e}");
    assert!(
        e.to_string().contains("machine.overrides.anchored_base")
            && e.to_string().contains("rigid = false"),
        "{e}"
    );
    // With `rigid = false` the same override builds the compliant twin.
    let compliant = sine_edges_x_with_overrides(
        "anchored_base = true\nrigid = false\n",
        "anchored_compliant.toml",
    );
    assert!(TwinPlant::new(&machine, &compliant).is_ok());
}

/// Regression: serde's fixed-size arrays dropped extra elements (`band_hz = [0.5, 50, 70]` ran as
/// `[0.5, 50]`); a wrong length is refused with its line and the length found.
#[test]
fn regression_extra_array_elements_are_refused_not_dropped() {
    refused_with(
        |s| s.replace("band_hz = [1.0, 100.0]", "band_hz = [1.0, 100.0, 120.0]"),
        &["line", "invalid length 3", "exactly 2 numbers"],
    );
    refused_with(
        |s| s.replace("band_hz = [1.0, 100.0]", "band_hz = [1.0]"),
        &["invalid length 1", "exactly 2 numbers"],
    );
}

/// Regression: `kind = 3` was reported as "`excitation.kind` = nothing".
#[test]
fn regression_a_non_string_excitation_kind_is_shown_as_written() {
    refused_with(
        |s| s.replace("kind = \"multisine\"", "kind = 3"),
        &["excitation.kind", "= 3", "one of multisine"],
    );
}

/// Regression: `rate_hz = 1000.5` in a sine test was reported as "`sensors.rate_hz` = 1".
#[test]
fn regression_a_fractional_sensor_rate_is_reported_with_its_value() {
    refused_in(
        "scenarios/sine_edges_x.toml",
        |s| s.replace("rate_hz = 1024.0", "rate_hz = 1000.5"),
        &["`sensors.rate_hz` = 1000.5"],
    );
}
