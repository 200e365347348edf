//! Shards: the partition, Slurm's array variables, one shard = four shards = the local study,
//! resumption after an interruption, and the refusals of foreign results and changed inputs.

use super::{LINEAR, grid, load, make_plant, no_pending, quick_scenario, quiet, report_bytes};
use deltatwin::scenario::run::Progress;
use deltatwin::study::plan;
use deltatwin::study::shard::{self, ResultState};
use deltatwin::study::{self, Manifest, Shard, StudyError};
use proptest::prelude::*;
use std::collections::HashMap;
use std::ops::ControlFlow;
use std::path::Path;

proptest! {
    /// Every variant belongs to exactly one shard, and the shards' shares differ by one at most.
    #[test]
    fn shards_partition_the_variants(n in 0usize..200, count in 1usize..40) {
        let mut seen = vec![0usize; n];
        let mut sizes = Vec::new();
        for index in 0..count {
            let s = Shard { index, count };
            let mine: Vec<usize> = s.variants(n).collect();
            sizes.push(mine.len());
            for k in mine {
                seen[k] += 1;
            }
        }
        prop_assert!(seen.iter().all(|&c| c == 1));
        let (lo, hi) = (sizes.iter().min().unwrap(), sizes.iter().max().unwrap());
        prop_assert!(hi - lo <= 1);
    }
}

#[test]
fn shard_spec_and_slurm_array_variables() {
    assert_eq!(Shard::parse("2/4").unwrap(), Shard { index: 2, count: 4 });
    for bad in ["4/4", "1/0", "x/2", "1", "-1/2"] {
        assert!(Shard::parse(bad).is_err(), "{bad}");
    }
    let env = |pairs: &[(&str, &str)]| {
        let map: HashMap<String, String> = pairs
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        move |name: &str| map.get(name).cloned()
    };
    assert_eq!(Shard::from_slurm(env(&[])).unwrap(), None);
    let task = env(&[
        ("SLURM_ARRAY_TASK_ID", "3"),
        ("SLURM_ARRAY_TASK_COUNT", "4"),
    ]);
    assert_eq!(
        Shard::from_slurm(task).unwrap(),
        Some(Shard { index: 3, count: 4 })
    );
    // An array numbered from 10 (`--array=10-13`).
    let offset = env(&[
        ("SLURM_ARRAY_TASK_ID", "11"),
        ("SLURM_ARRAY_TASK_COUNT", "4"),
        ("SLURM_ARRAY_TASK_MIN", "10"),
    ]);
    assert_eq!(
        Shard::from_slurm(offset).unwrap(),
        Some(Shard { index: 1, count: 4 })
    );
    // A task id without a count, or out of the array, is refused naming the variable.
    let e = Shard::from_slurm(env(&[("SLURM_ARRAY_TASK_ID", "1")])).unwrap_err();
    assert!(e.to_string().contains("SLURM_ARRAY_TASK_COUNT"), "{e}");
    let e = Shard::from_slurm(env(&[
        ("SLURM_ARRAY_TASK_ID", "4"),
        ("SLURM_ARRAY_TASK_COUNT", "4"),
    ]))
    .unwrap_err();
    assert!(e.to_string().contains("SLURM_ARRAY_TASK_ID"), "{e}");
}

fn run(dir: &Path, shard: Shard) -> deltatwin::study::ShardSummary {
    shard::run_shard(dir, shard, &make_plant, &quiet, &mut no_pending).unwrap()
}

/// The merged report is the same bytes whether the variants ran as one shard, as four shards
/// (in reverse order), or as the local study, and whatever the thread count.
#[test]
fn one_shard_equals_four_shards_equals_the_local_study() {
    let tmp = tempfile::tempdir().unwrap();
    let base = load(&quick_scenario(tmp.path()));
    let request = grid("16.8,2.4", "1.0,3.0");
    let manifest = plan::plan(&base, &request, LINEAR).unwrap();
    let (one, four, local) = (
        tmp.path().join("one"),
        tmp.path().join("four"),
        tmp.path().join("local"),
    );
    manifest.save(&one).unwrap();
    manifest.save(&four).unwrap();
    let pool = |n| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap()
    };
    let s = pool(2).install(|| run(&one, Shard::ALL));
    assert_eq!(
        (s.assigned, s.ran.len(), s.skipped, s.complete),
        (4, 4, 0, true)
    );
    for index in (0..4).rev() {
        let s = pool(1).install(|| run(&four, Shard { index, count: 4 }));
        assert_eq!(s.ran, [manifest.variants[index].id.clone()]);
    }
    pool(2)
        .install(|| {
            study::local(
                &base,
                &request,
                LINEAR,
                &local,
                &make_plant,
                &quiet,
                &mut no_pending,
            )
        })
        .unwrap();
    let a = study::merge::merge(&one, false).unwrap();
    study::merge::merge(&four, false).unwrap();
    assert!(a.complete());
    assert_eq!(report_bytes(&one), report_bytes(&four));
    assert_eq!(report_bytes(&one), report_bytes(&local));
    // The variants changed the physics (a study of identical runs would prove nothing).
    let first: Vec<&String> = a.table.rows.iter().map(|r| &r[3]).collect();
    let last: Vec<&String> = a.table.rows.iter().map(|r| &r[6]).collect();
    assert_ne!(first, last);
}

#[test]
fn an_interrupted_shard_resumes_without_redoing_finished_variants() {
    let tmp = tempfile::tempdir().unwrap();
    let base = load(&quick_scenario(tmp.path()));
    let dir = tmp.path().join("study");
    let manifest = plan::plan(&base, &grid("16.8,2.4,8.0", "1.0"), LINEAR).unwrap();
    manifest.save(&dir).unwrap();
    // One thread; stop at the second variant's first progress report.
    let stop_second = |j: usize, _: Progress| {
        if j == 1 {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let s = pool
        .install(|| shard::run_shard(&dir, Shard::ALL, &make_plant, &stop_second, &mut no_pending))
        .unwrap();
    assert_eq!((s.ran.len(), s.complete), (1, false));
    let first = shard::result_path(&dir, &manifest.variants[0].id);
    let stamp = std::fs::metadata(&first).unwrap().modified().unwrap();
    // The interrupted variant left no result: it is pending again, as is the third.
    let todo = shard::pending(&dir, &manifest, Shard::ALL).unwrap();
    assert_eq!(todo, [1, 2]);
    let s = pool.install(|| run(&dir, Shard::ALL));
    assert_eq!((s.ran.len(), s.skipped, s.complete), (2, 1, true));
    assert_eq!(
        std::fs::metadata(&first).unwrap().modified().unwrap(),
        stamp
    );
    assert!(study::merge::merge(&dir, false).unwrap().complete());
}

#[test]
fn regression_a_result_from_another_scenario_version_is_refused_naming_it() {
    let tmp = tempfile::tempdir().unwrap();
    let base = load(&quick_scenario(tmp.path()));
    let dir = tmp.path().join("study");
    let manifest = plan::plan(&base, &grid("16.8,2.4", "1.0"), LINEAR).unwrap();
    manifest.save(&dir).unwrap();
    run(&dir, Shard::ALL);
    let path = shard::result_path(&dir, &manifest.variants[1].id);
    let text = std::fs::read_to_string(&path).unwrap();
    let sha = &manifest.variants[1].scenario_sha256;
    std::fs::write(&path, text.replace(sha.as_str(), &"0".repeat(64))).unwrap();
    let state = shard::read_result(&dir, &manifest, 1).unwrap();
    assert!(
        matches!(&state, ResultState::Foreign(p) if p.contains("another scenario version")),
        "{state:?}"
    );
    for e in [
        study::merge::merge(&dir, false).unwrap_err(),
        study::merge::merge(&dir, true).unwrap_err(),
        shard::run_shard(&dir, Shard::ALL, &make_plant, &quiet, &mut no_pending).unwrap_err(),
    ] {
        assert!(matches!(e, StudyError::ForeignResult { .. }), "{e}");
        assert!(e.is_input());
        assert!(e.to_string().contains("v0001.json"), "{e}");
    }
    // A run's report changed after its result was written: refused the same way.
    std::fs::write(&path, text).unwrap();
    let report = shard::run_dir(&dir, "v0000").join("report.json");
    let r = std::fs::read_to_string(&report).unwrap();
    std::fs::write(&report, r.replacen('1', "2", 1)).unwrap();
    let e = study::merge::merge(&dir, false).unwrap_err();
    assert!(
        e.to_string().contains("v0000.json") && e.to_string().contains("changed"),
        "{e}"
    );
}

#[test]
fn regression_a_scenario_changed_since_the_plan_is_refused_before_running() {
    let tmp = tempfile::tempdir().unwrap();
    let path = quick_scenario(tmp.path());
    let base = load(&path);
    let dir = tmp.path().join("study");
    plan::plan(&base, &grid("16.8,2.4", "1.0"), LINEAR)
        .unwrap()
        .save(&dir)
        .unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    std::fs::write(&path, text.replace("rms_mps2 = 1.0", "rms_mps2 = 2.0")).unwrap();
    let e = shard::run_shard(&dir, Shard::ALL, &make_plant, &quiet, &mut no_pending).unwrap_err();
    assert!(
        matches!(
            e,
            StudyError::InputChanged {
                what: "scenario file",
                ..
            }
        ),
        "{e}"
    );
    assert!(e.to_string().contains("shortened.toml"), "{e}");
    assert!(!dir.join("variants").exists(), "nothing ran");
    // Restored byte for byte: the plan holds again.
    std::fs::write(&path, text).unwrap();
    Manifest::load(&dir).unwrap().check_inputs().unwrap();
}

/// A variant that fails (here: a drive beyond the machine's limits, which only the run sees)
/// does not stop the shard's other variants; the error names it, and a re-run retries only it.
#[test]
fn regression_a_failing_variant_does_not_starve_the_rest_of_its_shard() {
    let tmp = tempfile::tempdir().unwrap();
    let path = quick_scenario(tmp.path());
    let text = std::fs::read_to_string(&path).unwrap();
    std::fs::write(&path, text.replace("rms_mps2 = 1.0", "rms_mps2 = 3.0")).unwrap();
    let base = load(&path);
    let dir = tmp.path().join("study");
    // 3 m/s² RMS at 1 Hz is ≈ 0.1 m of travel: beyond the machine's limits.
    let request = deltatwin::study::DesignRequest::Grid(vec![
        deltatwin::study::Variation::parse("excitation.freq_hz=[20.0],[1.0],[15.0]").unwrap(),
    ]);
    let manifest = plan::plan(&base, &request, LINEAR).unwrap();
    manifest.save(&dir).unwrap();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let e = pool
        .install(|| shard::run_shard(&dir, Shard::ALL, &make_plant, &quiet, &mut no_pending))
        .unwrap_err();
    assert!(e.is_input());
    assert!(
        e.to_string().contains("variant v0001") && e.to_string().contains("limits"),
        "{e}"
    );
    assert_eq!(shard::pending(&dir, &manifest, Shard::ALL).unwrap(), [1]);
}

/// Two processes on one variant (a task re-submitted while the first still runs): the second
/// leaves a variant whose lock is held to its holder and runs the others.
#[test]
fn regression_a_variant_locked_by_another_process_is_left_to_it() {
    let tmp = tempfile::tempdir().unwrap();
    let base = load(&quick_scenario(tmp.path()));
    let dir = tmp.path().join("study");
    let manifest = plan::plan(&base, &grid("16.8,2.4", "1.0"), LINEAR).unwrap();
    manifest.save(&dir).unwrap();
    std::fs::create_dir_all(dir.join("variants")).unwrap();
    let held = std::fs::File::create(dir.join("variants/v0000.lock")).unwrap();
    held.try_lock().unwrap();
    let s = run(&dir, Shard::ALL);
    assert_eq!(
        (s.ran.clone(), s.busy.clone(), s.complete),
        (vec!["v0001".to_string()], vec!["v0000".to_string()], true)
    );
    drop(held);
    let s = run(&dir, Shard::ALL);
    assert_eq!((s.ran, s.skipped), (vec!["v0000".to_string()], 1));
}
