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

#[test]
fn bench_linear_runs_the_main_jobs_linear_plant_and_reports_its_step() {
    let out = run(&["bench", "linear", "--periods", "1", "--json"]);
    let v = json(&out);
    assert_eq!(v["workload"], "linear");
    assert_eq!(
        v["settings"]["scenario"],
        "scenarios/pseudo_random_3axis_unloaded.toml"
    );
    assert_eq!(v["settings"]["lab_rate_hz"], 1024.0);
    let r = &v["result"];
    // A one-period lead-in and one period of 1 s at 1024 Hz, two exact steps a lab sample.
    assert_eq!(r["samples"], 2 * 1024);
    let oversampling = deltatwin::sim::linear_plant::LINEAR_OVERSAMPLING as u64;
    assert_eq!(r["steps"], (2 * 1024 - 1) * oversampling);
    assert_eq!(r["step_s"], 1.0 / (1024.0 * oversampling as f64));
    // The structure's states, the set-points' and the integrators' (PI loops, feet branches).
    assert!(r["state_len"].as_u64().unwrap() > 50, "{r}");
    assert!(r["us_per_step"].as_f64().unwrap() > 0.0);
}

#[test]
fn bench_linear_refuses_a_bad_period_count_and_a_missing_scenario() {
    for periods in ["0", "601"] {
        let out = run(&["bench", "linear", "--periods", periods]);
        assert_eq!(out.status.code(), Some(2));
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains("--periods") && err.contains(&format!("found {periods}")),
            "{err}"
        );
    }
    let out = run(&["bench", "linear", "--scenario", "no/such/scenario.toml"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("no/such/scenario.toml"), "{err}");
}

/// `benches/payload_200kg.toml` times the `bench twin` workload's payload at the runner's step
/// (README, Speed): it must stay that payload on the main job's machine.
#[test]
fn the_200_kg_bench_scenario_carries_the_bench_twin_payload() {
    use deltatwin::scenario::{Payload, Scenario};
    use deltatwin::sim::bench::{PAYLOAD_COM_M, PAYLOAD_KG};
    let root = crate::common::repo_root();
    let bench = Scenario::load(root.join("benches/payload_200kg.toml")).unwrap();
    let main = Scenario::load(root.join("scenarios/pseudo_random_3axis_unloaded.toml")).unwrap();
    assert_eq!(
        bench.scenario.payload,
        Payload::Rigid {
            mass_kg: PAYLOAD_KG,
            com_height_m: PAYLOAD_COM_M
        }
    );
    let model = |s: &deltatwin::scenario::LoadedScenario| {
        std::fs::canonicalize(s.resolve(&s.scenario.machine.model)).unwrap()
    };
    assert_eq!(model(&bench), model(&main));
    assert_eq!(bench.scenario.excitation, main.scenario.excitation);
}

#[test]
fn bench_linear_refuses_a_lab_rate_its_100_hz_lines_would_alias_at() {
    let dir = tempfile::tempdir().unwrap();
    let path = crate::common::shortened_scenario(
        "scenarios/pseudo_random_3axis_unloaded.toml",
        dir.path(),
        |t| {
            t.replace("rate_hz = 1024.0", "rate_hz = 200.0")
                .replace("band_hz = [1.0, 100.0]", "band_hz = [1.0, 50.0]")
        },
    );
    let out = run(&["bench", "linear", "--scenario", path.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("sensors.rate_hz") && err.contains("found 200"),
        "{err}"
    );
}
