//! `deltatwin study` end to end: plan, shards (by `--shard` and by Slurm's array variables),
//! merge, equal to the local study; a killed shard resumed; the refusals (exit 2).

use crate::common::{deltatwin, run_deltatwin, stdout_json};
use crate::study::{quick_scenario, report_bytes};
use std::path::Path;
use std::process::Output;

const VARY: [&str; 4] = [
    "--vary",
    "machine.overrides.platform_mass_kg=16.8,2.4",
    "--vary",
    "machine.overrides.rail_stiffness_factor=1.0,3.0",
];

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn exit_2(out: &Output, needles: &[&str]) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "stderr: {err}");
    for n in needles {
        assert!(err.contains(n), "`{n}` in: {err}");
    }
}

/// `study plan FILE` of the 2 × 2 grid on the linear plant into `dir`.
/// A quick scenario in a temporary folder with its grid planned into `study/` (the folder is
/// kept alive by the returned guard).
fn planned_grid() -> (tempfile::TempDir, std::path::PathBuf) {
    let tmp = tempfile::tempdir().unwrap();
    let file = quick_scenario(tmp.path());
    let dir = tmp.path().join("study");
    plan_grid(&file, &dir);
    (tmp, dir)
}

fn plan_grid(file: &Path, dir: &Path) {
    let mut plan = vec![
        "study",
        "plan",
        s(file),
        "--plant",
        "linear",
        "--out",
        s(dir),
    ];
    plan.extend(VARY);
    let out = run_deltatwin(&plan);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn study_plan_shards_and_merge_equal_the_local_study() {
    let tmp = tempfile::tempdir().unwrap();
    let file = quick_scenario(tmp.path());
    let (sharded, local) = (tmp.path().join("sharded"), tmp.path().join("local"));
    plan_grid(&file, &sharded);
    let manifest = std::fs::read(sharded.join("manifest.json")).unwrap();
    let m: serde_json::Value = serde_json::from_slice(&manifest).unwrap();
    assert_eq!(m["variants"].as_array().unwrap().len(), 4);
    // Shard 0 of 2 by flag, shard 1 of 2 as a Slurm array task would run it.
    let s0 = stdout_json(&run_deltatwin(&[
        "study",
        "run",
        s(&sharded),
        "--shard",
        "0/2",
        "--json",
    ]));
    assert_eq!(s0["ran"], serde_json::json!(["v0000", "v0002"]));
    let out = deltatwin()
        .args(["study", "run", s(&sharded), "--json"])
        .env("SLURM_ARRAY_TASK_ID", "1")
        .env("SLURM_ARRAY_TASK_COUNT", "2")
        .env("SLURM_CPUS_PER_TASK", "1")
        .output()
        .unwrap();
    assert_eq!(
        stdout_json(&out)["ran"],
        serde_json::json!(["v0001", "v0003"])
    );
    let merged = stdout_json(&run_deltatwin(&["study", "merge", s(&sharded), "--json"]));
    assert_eq!(merged["missing"], serde_json::json!([]));
    let mut one = vec![
        "study",
        s(&file),
        "--plant",
        "linear",
        "--out",
        s(&local),
        "--json",
    ];
    one.extend(VARY);
    stdout_json(&run_deltatwin(&one));
    assert!(
        report_bytes(&sharded) == report_bytes(&local),
        "sharded and local reports differ"
    );
}

#[test]
fn a_killed_shard_resumes_and_redoes_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let file = quick_scenario(tmp.path());
    let dir = tmp.path().join("study");
    stdout_json(&run_deltatwin(&[
        "study",
        "plan",
        s(&file),
        "--plant",
        "linear",
        "--out",
        s(&dir),
        "--json",
        "--vary",
        "machine.overrides.platform_mass_kg=16.8,2.4,4.0,8.0,12.0,20.0,24.0,30.0",
    ]));
    let mut child = deltatwin()
        .args(["study", "run", s(&dir), "--threads", "1", "--json"])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let first = dir.join("variants/v0000.json");
    let started = std::time::Instant::now();
    while !first.exists() {
        assert!(
            started.elapsed().as_secs() < 120,
            "no variant finished in 120 s"
        );
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let stamp = std::fs::metadata(&first).unwrap().modified().unwrap();
    let done_before = (0..8)
        .filter(|k| dir.join(format!("variants/v000{k}.json")).exists())
        .count();
    assert!(
        done_before < 8,
        "the shard finished before it was killed: make the variants longer"
    );
    let s1 = stdout_json(&run_deltatwin(&["study", "run", s(&dir), "--json"]));
    assert_eq!(s1["skipped"], done_before);
    assert_eq!(s1["ran"].as_array().unwrap().len(), 8 - done_before);
    assert_eq!(
        std::fs::metadata(&first).unwrap().modified().unwrap(),
        stamp
    );
    stdout_json(&run_deltatwin(&["study", "merge", s(&dir), "--json"]));
}

#[test]
fn study_refusals_exit_2_naming_what_is_wrong() {
    let tmp = tempfile::tempdir().unwrap();
    let file = quick_scenario(tmp.path());
    let dir = tmp.path().join("study");
    // Neither a grid nor a sample; both; a bad spread; a bad shard.
    exit_2(
        &run_deltatwin(&["study", s(&file)]),
        &["--vary", "--sample"],
    );
    let mut both = vec![
        "study",
        s(&file),
        "--sample",
        "4",
        "--spread",
        "machine.overrides.rail_stiffness_factor=0.2",
    ];
    both.extend(VARY);
    exit_2(&run_deltatwin(&both), &["one of them"]);
    // Named what-ifs name their variants themselves: not with a grid; a bad name is named.
    let mut whatif_and_grid = vec!["study", s(&file), "--whatif", "baseline,rails2"];
    whatif_and_grid.extend(VARY);
    exit_2(
        &run_deltatwin(&whatif_and_grid),
        &["--whatif", "without --vary"],
    );
    exit_2(
        &run_deltatwin(&["study", s(&file), "--whatif", "baseline,stiff-base"]),
        &["stiff-base", "light-links"],
    );
    // On a scenario that runs the rigid machine, a what-if of the compliant one is refused
    // before anything runs.
    let rigid = tmp.path().join("rigid.toml");
    std::fs::copy(&file, &rigid).unwrap();
    crate::common::make_rigid(&rigid);
    exit_2(
        &run_deltatwin(&["study", s(&rigid), "--whatif", "baseline,rails2"]),
        &["rails2", "rigid = true"],
    );
    exit_2(
        &run_deltatwin(&[
            "study",
            s(&file),
            "--sample",
            "4",
            "--spread",
            "machine.overrides.rail_stiffness_factor=1.5",
        ]),
        &["0 < REL < 1"],
    );
    plan_grid(&file, &dir);
    exit_2(
        &run_deltatwin(&["study", "run", s(&dir), "--shard", "2/2"]),
        &["I/N"],
    );
    // Merging before anything ran names the missing variants; --partial says what is missing.
    exit_2(
        &run_deltatwin(&["study", "merge", s(&dir)]),
        &["4 of 4 variants have no result", "v0000"],
    );
    // A manifest edited by hand.
    let manifest = dir.join("manifest.json");
    let text = std::fs::read_to_string(&manifest).unwrap();
    std::fs::write(&manifest, text.replacen("\"3.0\"", "\"5.0\"", 1)).unwrap();
    exit_2(
        &run_deltatwin(&["study", "run", s(&dir)]),
        &["manifest.json", "digest"],
    );
    std::fs::write(&manifest, &text).unwrap();
    // The scenario changed since the plan.
    let scenario = std::fs::read_to_string(&file).unwrap();
    std::fs::write(&file, scenario.replace("seed = 21", "seed = 22")).unwrap();
    exit_2(
        &run_deltatwin(&["study", "run", s(&dir)]),
        &["shortened.toml", "scenario file changed"],
    );
    std::fs::write(&file, &scenario).unwrap();
    // Another plan into the same directory.
    let mut other = vec![
        "study",
        "plan",
        s(&file),
        "--out",
        s(&dir),
        "--vary",
        "machine.overrides.platform_mass_kg=3.0",
    ];
    other.extend(["--plant", "linear"]);
    exit_2(&run_deltatwin(&other), &["another study's plan"]);
    // A missing manifest.
    exit_2(
        &run_deltatwin(&["study", "merge", s(tmp.path())]),
        &["manifest.json"],
    );
}

#[test]
fn study_slurm_writes_the_scripts_with_a_measured_time_limit() {
    let (_tmp, dir) = planned_grid();
    let out = stdout_json(&run_deltatwin(&[
        "study",
        "slurm",
        s(&dir),
        "--array-size",
        "2",
        "--partition",
        "ci",
        "--json",
    ]));
    let e = &out["scripts"]["estimate"];
    assert!(e["wall_per_simulated_s"].as_f64().unwrap() > 0.0, "{e}");
    assert_eq!(e["variants_per_task"], 2);
    let array = std::fs::read_to_string(dir.join("slurm/array.sbatch")).unwrap();
    assert!(
        array.contains("#SBATCH --array=0-1") && array.contains("#SBATCH --partition=ci"),
        "{array}"
    );
    assert!(dir.join("slurm/submit.sh").exists() && dir.join("slurm/merge.sbatch").exists());
    // The probe left nothing behind in the study directory.
    let entries: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    let mut entries = entries;
    entries.sort();
    assert_eq!(entries, ["manifest.json", "slurm"]);
    exit_2(
        &run_deltatwin(&[
            "study",
            "slurm",
            s(&dir),
            "--array-size",
            "5",
            "--time",
            "10",
        ]),
        &["4 variants"],
    );
    exit_2(
        &run_deltatwin(&["study", "slurm", s(&dir), "--time", "1:2"]),
        &["HH:MM:SS"],
    );
}

/// `[machine.parameters]` in a scenario: the named numbers of the model file replaced for that
/// scenario (what a study's `machine.parameters.` keys set); an unknown key or a non-finite
/// value is refused by `check` with exit 2, naming it.
#[test]
fn scenario_machine_parameters_replace_model_numbers_and_are_checked() {
    let tmp = tempfile::tempdir().unwrap();
    let file = quick_scenario(tmp.path());
    let text = std::fs::read_to_string(&file).unwrap();
    let with = |table: &str| {
        std::fs::write(&file, format!("{text}\n[machine.parameters]\n{table}\n")).unwrap();
        deltatwin::scenario::Scenario::load(&file)
    };
    let sc = with("\"compliance.link.twist_stiffness_nm_per_rad\" = 12345.0").unwrap();
    let m = deltatwin::job::scenario_machine(&sc).unwrap();
    let c = m
        .params
        .compliance
        .as_ref()
        .expect("the shipped model has compliance");
    assert_eq!(c.link.twist_stiffness_nm_per_rad, 12345.0);
    with("\"compliance.link.no_such_key\" = 1.0").unwrap();
    exit_2(
        &run_deltatwin(&["check", s(&file)]),
        &["compliance.link.no_such_key"],
    );
    assert!(with("\"compliance.link.twist_stiffness_nm_per_rad\" = nan").is_err());
    exit_2(
        &run_deltatwin(&["check", s(&file)]),
        &["machine.parameters", "finite"],
    );
    // Out of the model's plausible range: the model's own check names it.
    with("\"compliance.link.twist_stiffness_nm_per_rad\" = -5.0").unwrap();
    exit_2(
        &run_deltatwin(&["check", s(&file)]),
        &["twist_stiffness_nm_per_rad"],
    );
}

/// `study slurm --bench FILE`: the time limit from a `deltatwin bench twin --json` output (its
/// real-time factor) instead of the probe; a file that is not one is refused naming it.
#[test]
fn study_slurm_takes_the_time_limit_from_a_bench_output() {
    let (tmp, dir) = planned_grid();
    let bench = tmp.path().join("bench.json");
    std::fs::write(&bench, r#"{"result": {"real_time_factor": 0.25}}"#).unwrap();
    let out = stdout_json(&run_deltatwin(&[
        "study",
        "slurm",
        s(&dir),
        "--array-size",
        "2",
        "--bench",
        s(&bench),
        "--json",
    ]));
    let e = &out["scripts"]["estimate"];
    assert_eq!(e["wall_per_simulated_s"].as_f64(), Some(4.0), "{e}");
    std::fs::write(&bench, "{}").unwrap();
    exit_2(
        &run_deltatwin(&["study", "slurm", s(&dir), "--bench", s(&bench)]),
        &["bench.json", "real_time_factor"],
    );
}
