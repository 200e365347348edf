//! `deltatwin exposure RUN_DIR`: the exposure a run assessed, read back from its report and
//! recomputed for other hours (A(8) ∝ √T, daily VDV ∝ T^¼); a directory that is not a run exits 2.

use crate::common::{run_deltatwin, shortened_scenario, stdout_json};

#[test]
fn exposure_of_a_run_directory_scales_with_the_hours() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = shortened_scenario("scenarios/sine_edges_z.toml", dir.path(), |s| {
        s.replace("freq_hz = [5.0, 10.0, 15.0, 20.0]", "freq_hz = [10.0]")
            .replace("duration_s = 10.0", "duration_s = 2.0")
            + "\n[output]\nrrd = false\nplots = false\n"
    });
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
    let day = stdout_json(&run_deltatwin(&[
        "exposure",
        out.to_str().unwrap(),
        "--json",
    ]));
    let two = stdout_json(&run_deltatwin(&[
        "exposure",
        out.to_str().unwrap(),
        "--hours",
        "2",
        "--json",
    ]));
    let (a8, a2) = (
        day["stages"][0]["a8_mps2"].as_f64().unwrap(),
        two["stages"][0]["a8_mps2"].as_f64().unwrap(),
    );
    assert!(a8 > 0.0);
    assert!((a2 / a8 - 0.5).abs() < 1e-12, "A(8) ∝ √T: {a2} vs {a8}");
    let (v8, v2) = (
        day["stages"][0]["vdv_daily_mps1_75"].as_f64().unwrap(),
        two["stages"][0]["vdv_daily_mps1_75"].as_f64().unwrap(),
    );
    assert!(
        (v2 / v8 - 0.25f64.powf(0.25)).abs() < 1e-12,
        "daily VDV ∝ T^¼"
    );
    // The runner's own 8 h value is what the command gives for 8 h.
    let report: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("report.json")).unwrap()).unwrap();
    let stored = report["exposure"][0]["platform"]["daily"]["a8_mps2"]
        .as_f64()
        .unwrap();
    assert!((stored - a8).abs() < 1e-12);
    // Not a run directory: input error naming it.
    let bad = run_deltatwin(&["exposure", dir.path().to_str().unwrap()]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("report.json"));
}
