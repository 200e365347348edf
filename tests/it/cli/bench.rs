//! `deltatwin bench`: the JSON carries the machine, the settings and the crate version; bad
//! input exits 2. Figures are printed, never asserted (speed is not a test).

use crate::common::{run_deltatwin as run, stdout_json as json};

#[test]
fn bench_atlas_reports_machine_settings_and_rate() {
    let out = run(&[
        "bench",
        "atlas",
        "--l-range",
        "20:21:0.5",
        "--d-range",
        "1:2:0.5",
        "--json",
    ]);
    let v = json(&out);
    assert_eq!(v["workload"], "atlas");
    assert_eq!(v["crate_version"], env!("CARGO_PKG_VERSION"));
    assert!(v["machine"]["cores"].as_u64().unwrap() >= 1);
    assert_eq!(v["result"]["stats"]["pairs"], 9);
    assert_eq!(v["result"]["positions_per_pair"], 101 * 101);
    assert!(v["result"]["points_per_s"].as_f64().unwrap() > 0.0);
    assert_eq!(v["settings"]["spec"]["step"], 0.01);
}

#[test]
fn bench_twin_reports_solver_settings() {
    let out = run(&["bench", "twin", "--duration-s", "0.01", "--json"]);
    let v = json(&out);
    assert_eq!(v["workload"], "twin");
    assert_eq!(v["settings"]["dt_s"], 1.0 / 32000.0);
    assert_eq!(v["settings"]["substeps"], 1);
    assert_eq!(
        v["settings"]["pgs_iterations"],
        deltatwin::sim::SolverSettings::COMPLIANT_PGS_ITERATIONS
    );
    assert_eq!(v["settings"]["payload_kg"], 200.0);
    assert!(v["result"]["steps"].as_u64().unwrap() > 300);
    assert!(v["result"]["us_per_step"].as_f64().unwrap() > 0.0);
}

#[test]
fn bench_twin_refuses_a_bad_duration() {
    let out = run(&["bench", "twin", "--duration-s", "0"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--duration-s") && err.contains('0'), "{err}");
}
