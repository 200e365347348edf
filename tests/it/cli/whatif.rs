//! `deltatwin whatif` end to end: the linear part (modes, drive FRF) by default, the rapier runs
//! on shortened scenarios as a long check; the refusals exit 2.

use crate::common::{run_deltatwin, shortened_scenario, stdout_json};

#[test]
fn whatif_linear_only_writes_the_mode_table_and_the_drive_frf_features() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("w");
    let j = stdout_json(&run_deltatwin(&[
        "whatif",
        "--linear-only",
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]));
    let names: Vec<&str> = j["variants"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v[0].as_str().unwrap())
        .collect();
    assert_eq!(
        names,
        [
            "baseline",
            "rails2",
            "light-platform",
            "anchored",
            "light-links"
        ]
    );
    assert_eq!(j["modes"]["reference"], "baseline");
    let frf = j["drive_frf"].as_array().unwrap();
    let x_at_1hz = |k: usize| frf[k]["at_points"][0][0].as_f64().unwrap();
    let x_at_15hz = |k: usize| frf[k]["at_points"][0][3].as_f64().unwrap();
    // The drive tracks at 1 Hz whatever the what-if (Fig. 46: within 10 % to 15 Hz).
    assert_eq!(frf.len(), names.len());
    for (k, name) in names.iter().enumerate() {
        assert!((x_at_1hz(k) - 1.0).abs() < 0.1, "{name}: {}", x_at_1hz(k));
    }
    // The bolted base does not move on its feet: the drive tracks closer to ideal at 15 Hz.
    assert!(
        (x_at_15hz(3) - 1.0).abs() < (x_at_15hz(0) - 1.0).abs(),
        "{frf:?}"
    );
    assert_eq!(j["runs"].as_array().unwrap().len(), 0);
    let md = std::fs::read_to_string(out.join("whatif.md")).unwrap();
    for n in names {
        assert!(md.contains(n), "{md}");
    }
    assert!(md.contains("## Drive FRF"));
    let back: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("whatif.json")).unwrap()).unwrap();
    assert_eq!(back, j);
}

#[test]
fn whatif_refuses_an_unknown_name_and_a_missing_scenario_with_exit_2() {
    let out = run_deltatwin(&["whatif", "--linear-only", "--variants", "baseline,rails3"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("rails3") && err.contains("light-links"),
        "{err}"
    );
    let one = run_deltatwin(&["whatif", "--linear-only", "--variants", "rails2"]);
    assert_eq!(one.status.code(), Some(2));
    let missing = run_deltatwin(&["whatif", "--crosstalk", "/nonexistent/x.toml"]);
    assert_eq!(missing.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&missing.stderr).contains("/nonexistent/x.toml"));
}

/// The rapier half on two what-ifs and shortened scenarios (≈ 2 min): both studies run, every
/// thesis row has a value for each what-if, and the stiffer rails change the crosstalk.
#[test]
#[ignore = "long check: rapier runs of the compliant twin (≈ 6 min); cargo test --release --test it cli::whatif -- --ignored"]
fn whatif_runs_the_crosstalk_and_the_stepped_sine_on_rapier() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    std::fs::create_dir_all(&a).unwrap();
    std::fs::create_dir_all(&b).unwrap();
    let crosstalk = shortened_scenario("scenarios/crosstalk_x_1.toml", &a, |t| {
        t.replace("duration_s = 120.0", "duration_s = 8.0")
            .replace("iterations = 2", "iterations = 1")
            + "\n[output]\nrrd = false\nplots = false\n"
    });
    let stepped = shortened_scenario("scenarios/stepped_sine_x_1.toml", &b, |t| {
        t.replace("freq_from_hz = 1.0", "freq_from_hz = 13.0")
            .replace("freq_to_hz = 30.0", "freq_to_hz = 15.0")
            + "\n[output]\nrrd = false\nplots = false\n"
    });
    let out = dir.path().join("w");
    let j = stdout_json(&run_deltatwin(&[
        "whatif",
        "--variants",
        "baseline,rails2",
        "--crosstalk",
        crosstalk.to_str().unwrap(),
        "--stepped-sine",
        stepped.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]));
    let runs = j["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 2);
    for run in runs {
        let rows = run["rows"].as_array().unwrap();
        assert!(!rows.is_empty(), "{run}");
        for r in rows {
            let v = r["values"].as_array().unwrap();
            assert!(v.iter().all(|x| x.as_f64().is_some()), "{r}");
        }
    }
    let z = runs[0]["rows"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["quantity"].as_str().unwrap().ends_with("RMS Z"))
        .unwrap();
    assert_ne!(z["values"][0], z["values"][1], "{z}");
}
