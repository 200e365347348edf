//! The sbatch scripts: Slurm's time format, quoting, the array and its dependent merge, the
//! time estimate's arithmetic. A real cluster runs them in `.ci/slurm/study.sh`.

use super::{LINEAR, grid, load, quick_scenario};
use deltatwin::study::plan;
use deltatwin::study::slurm::{self, SlurmOptions, TimeEstimate};

#[test]
fn slurm_time_and_shell_quoting() {
    assert_eq!(slurm::slurm_time(1.0), "00:01:00");
    assert_eq!(slurm::slurm_time(3600.0), "01:00:00");
    assert_eq!(slurm::slurm_time(3601.0), "01:01:00");
    assert_eq!(slurm::slurm_time(86_400.0 + 7200.0), "1-02:00:00");
    assert_eq!(slurm::shell_quote("a b"), "'a b'");
    assert_eq!(slurm::shell_quote("it's"), r"'it'\''s'");
}

fn options(array_size: usize, cpus: usize, time_s: Option<f64>) -> SlurmOptions {
    SlurmOptions {
        array_size,
        cpus_per_task: cpus,
        time_s,
        partition: Some("ci".into()),
        binary: "/opt/deltatwin bin/deltatwin".into(),
    }
}

#[test]
fn scripts_hold_the_array_its_merge_and_the_estimated_time() {
    let tmp = tempfile::tempdir().unwrap();
    let base = load(&quick_scenario(tmp.path()));
    let dir = tmp.path().join("study");
    let m = plan::plan(&base, &grid("16.8,2.4,8.0", "1.0,2.0,3.0"), LINEAR).unwrap();
    m.save(&dir).unwrap();
    // 9 variants on 4 tasks of 2 CPUs: the largest task has 3, two at once → 2 rounds.
    let e = slurm::estimate(&m, &options(4, 2, None), Some(10.0)).unwrap();
    let sim = base.scenario.simulated_s();
    assert_eq!((e.variants_per_task, e.concurrent), (3, 2));
    assert!((e.limit_s - (slurm::SAFETY_FACTOR * 2.0 * sim * 10.0 + slurm::MARGIN_S)).abs() < 1e-9);
    let s = slurm::write_scripts(&dir, &m, &options(4, 2, None), e.clone()).unwrap();
    let array = std::fs::read_to_string(&s.array).unwrap();
    for line in [
        "#SBATCH --array=0-3",
        "#SBATCH --cpus-per-task=2",
        "#SBATCH --partition=ci",
        &format!("#SBATCH --time={}", slurm::slurm_time(e.limit_s)),
        "exec '/opt/deltatwin bin/deltatwin' study run",
        "--shard \"$SLURM_ARRAY_TASK_ID/4\"",
    ] {
        assert!(array.contains(line), "{line} in\n{array}");
    }
    let merge = std::fs::read_to_string(&s.merge).unwrap();
    assert!(merge.contains("study merge"), "{merge}");
    let submit = std::fs::read_to_string(&s.submit).unwrap();
    assert!(submit.contains("--dependency=afterok:$array"), "{submit}");
    // --time wins over the probe; a bad array size is refused naming the variants.
    let given = slurm::estimate(&m, &options(4, 2, Some(600.0)), None).unwrap();
    assert_eq!(
        given,
        TimeEstimate {
            wall_per_simulated_s: None,
            limit_s: 600.0,
            ..e
        }
    );
    let err = slurm::write_scripts(&dir, &m, &options(10, 1, Some(60.0)), given).unwrap_err();
    assert!(
        err.is_input() && err.to_string().contains("9 variants"),
        "{err}"
    );
}
