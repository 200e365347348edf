//! `deltatwin foot …` end to end: output forms, files, exit codes and error messages.

use crate::common::{repo_path, run_deltatwin as run, stdout_json as json};
use std::process::Output;

#[test]
fn frf_json_has_all_functions_and_the_thesis_peak() {
    let v = json(&run(&[
        "foot", "frf", "--json", "--fmin", "2", "--fmax", "20", "--step", "2",
    ]));
    assert_eq!(v["points"].as_array().unwrap().len(), 10);
    assert_eq!(v["points"][0]["t"].as_array().unwrap().len(), 5);
    let peak = v["am_peak_freq_hz"].as_f64().unwrap();
    assert!((4.5..5.5).contains(&peak), "{peak}");
    assert_eq!(v["convention"], "subtracted-ankle");
    // Table 27 through --set, geometric reading through --convention.
    let v = json(&run(&[
        "foot",
        "frf",
        "--json",
        "--set",
        "table27",
        "--convention",
        "geometric",
        "--fmin",
        "10",
        "--fmax",
        "10",
    ]));
    assert_eq!(v["set"], "table27");
    assert_eq!(v["convention"], "geometric");
}

#[test]
fn frf_human_table_csv_png_and_fit_round_trip() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("curves.csv");
    let png = dir.path().join("fig65.png");
    let out = run(&[
        "foot",
        "frf",
        "--csv",
        csv.to_str().unwrap(),
        "--png",
        png.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("apparent-mass peak: 4.92 Hz"), "{text}");
    assert!(text.lines().count() > 100);
    let bytes = std::fs::read(&png).unwrap();
    assert_eq!(&bytes[1..4], b"PNG");
    assert!(bytes.len() > 20_000, "a real plot, {} bytes", bytes.len());
    // The CSV is the fit's data format: fitting the model's own curves from the model's own
    // parameters (local stage only) gives a zero error.
    let v = json(&run(&[
        "foot",
        "fit",
        csv.to_str().unwrap(),
        "--generations",
        "0",
        "--json",
    ]));
    assert!(v["error_final"].as_f64().unwrap() < 1e-6, "{v}");
    assert_eq!(v["errors"].as_array().unwrap().len(), 6);
    assert!(v["elapsed_s"].as_f64().unwrap() >= 0.0);
}

#[test]
fn insole_changes_are_reported_per_function() {
    let v = json(&run(&[
        "foot",
        "frf",
        "--json",
        "--insole",
        "k=1e5,c=50",
        "--fmin",
        "10",
        "--fmax",
        "100",
    ]));
    let ch = v["insole_change"].as_array().unwrap();
    assert_eq!(ch.len(), 6);
    // A soft insole isolates the ankle at 10–100 Hz.
    let ankle = ch.iter().find(|c| c["function"] == "T5 ankle").unwrap();
    assert!(ankle["mean_modulus_ratio"].as_f64().unwrap() < 1.0);
    assert_eq!(v["insole_points"].as_array().unwrap().len(), 91);
    // Same through the scenario file.
    let v = json(&run(&[
        "foot",
        "frf",
        "--json",
        "--scenario",
        "scenarios/whatif/insole_foot.toml",
    ]));
    assert_eq!(v["insole"]["stiffness_n_per_m"].as_f64().unwrap(), 1e5);
    assert_eq!(v["points"].as_array().unwrap().len(), 100);
}

#[test]
fn sensitivity_json_repeats_for_a_seed_and_changes_with_it() {
    let a = json(&run(&[
        "foot",
        "sensitivity",
        "--sets",
        "20",
        "--seed",
        "4",
        "--json",
    ]));
    let b = json(&run(&[
        "foot",
        "sensitivity",
        "--sets",
        "20",
        "--seed",
        "4",
        "--json",
    ]));
    assert_eq!(a, b);
    assert_eq!(a["functions"].as_array().unwrap().len(), 6);
    let c = json(&run(&[
        "foot",
        "sensitivity",
        "--sets",
        "20",
        "--seed",
        "5",
        "--json",
    ]));
    assert_ne!(a["t_modulus"], c["t_modulus"]);
}

fn assert_input_error(out: &Output, needles: &[&str]) {
    assert_eq!(
        out.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let err = String::from_utf8_lossy(&out.stderr);
    for n in needles {
        assert!(err.contains(n), "stderr lacks `{n}`: {err}");
    }
}

#[test]
fn bad_foot_input_exits_2_naming_the_file_key_or_value() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.toml");
    let text = std::fs::read_to_string(repo_path("models/foot_ankle.toml"))
        .unwrap()
        .replace("k_e = 2.78e5", "k_e = -5.0");
    std::fs::write(&bad, text).unwrap();
    assert_input_error(
        &run(&["foot", "frf", "--params", bad.to_str().unwrap()]),
        &["bad.toml", "sets.table25.k_e", "-5"],
    );
    assert_input_error(
        &run(&["foot", "frf", "--set", "table99"]),
        &["table99", "table25"],
    );
    assert_input_error(&run(&["foot", "frf", "--insole", "k=abc"]), &["abc"]);
    assert_input_error(
        &run(&["foot", "frf", "--convention", "sideways"]),
        &["sideways"],
    );
    assert_input_error(&run(&["foot", "frf", "--fmin", "0"]), &["--fmin"]);
    assert_input_error(
        &run(&["foot", "fit", "/nonexistent/data.csv"]),
        &["data.csv"],
    );
    let data = dir.path().join("d.csv");
    std::fs::write(&data, "function,freq_hz,re,im\nT7,10,1,0\n").unwrap();
    assert_input_error(
        &run(&["foot", "fit", data.to_str().unwrap()]),
        &["d.csv:2", "T7"],
    );
    assert_input_error(&run(&["foot", "sensitivity", "--sets", "1"]), &["--sets"]);
}
