//! A scenario's recording as a user opens it, read back with the Python Rerun SDK: the blueprint
//! names the views a vibration engineer looks at first, and series that share a time base are
//! stored as one entity (one time column) each, the per-chain channels at a quarter of the lab
//! rate.

use crate::common::{python_or_skip, repo_path, run_deltatwin, shortened_scenario};
use std::process::Command;

fn require_python_rerun() -> bool {
    python_or_skip(
        "import rerun, json",
        "the .rrd layout read-back (python3 with rerun-sdk==0.36.3)",
        "python3 -m pip install 'rerun-sdk[datafusion]==0.36.3' (as .ci/run does)",
    )
}

/// One 5 Hz sine of 1 s on the rigid twin (the edge test's scenario, shortened).
fn short_sine_scenario(dir: &std::path::Path) -> std::path::PathBuf {
    shortened_scenario("scenarios/sine_edges_x.toml", dir, |s| {
        s.replace("freq_hz = [5.0, 10.0, 15.0, 20.0]", "freq_hz = [5.0]")
            .replace("duration_s = 10.0", "duration_s = 1.0")
    })
}

#[test]
fn recording_opens_on_the_blueprint_with_one_time_column_per_group() {
    if !require_python_rerun() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let scenario = short_sine_scenario(dir.path());
    let out = dir.path().join("out");
    let run = run_deltatwin(&[
        "run",
        scenario.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let rrd = out.join("sine_edges_x.rrd");
    let py = Command::new("python3")
        .arg(repo_path("tests/py/rrd_layout.py"))
        .arg(&rrd)
        .output()
        .unwrap();
    assert!(
        py.status.success(),
        "python: {}",
        String::from_utf8_lossy(&py.stderr)
    );
    let j: serde_json::Value = serde_json::from_slice(&py.stdout).unwrap();
    let views: Vec<(String, String)> = j["views"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| (v[0].as_str().unwrap().into(), v[1].as_str().unwrap().into()))
        .collect();
    for (name, class) in [
        ("Machine", "3D"),
        ("Platform x: target vs measured, m/s²", "TimeSeries"),
        ("Platform z: target vs measured, m/s²", "TimeSeries"),
        ("Thesis vs twin", "TextDocument"),
        ("Edge accelerometers, m/s²", "TimeSeries"),
        ("Sliders", "TimeSeries"),
        ("Cardans", "TimeSeries"),
    ] {
        assert!(
            views.contains(&(name.to_string(), class.to_string())),
            "view {name} ({class}) missing from {views:?}"
        );
    }
    let series = &j["series"];
    // The lead-in and the 1 s sine at 1024 Hz: one row per lab sample, target and platform in
    // each row of the per-axis entity.
    let accel = &series["/signals/accel/x_mps2"];
    let rows = accel["rows"].as_u64().unwrap();
    assert!(rows >= 1024, "{accel}");
    assert_eq!(accel["width"], serde_json::json!([2]), "{accel}");
    // Every edge accelerometer in one row (at least the thesis's eight of Tables 21–23).
    let edges = &series["/signals/edge/accel_mps2"]["width"][0];
    assert!(edges.as_u64().unwrap() >= 8, "{edges}");
    for chain_group in ["/signals/slider/force_n", "/signals/link/axial_force_n"] {
        let g = &series[chain_group];
        assert_eq!(g["width"], serde_json::json!([3]), "{chain_group}: {g}");
        assert_eq!(
            g["rows"].as_u64().unwrap(),
            rows.div_ceil(4),
            "{chain_group}: {g}"
        );
    }
    assert_eq!(
        series["/signals/cardan/2/moment_nm"]["width"],
        serde_json::json!([3])
    );
}
