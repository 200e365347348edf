//! `deltatwin study slurm DIR`: the sbatch scripts of a study on a Slurm cluster — a job array
//! whose tasks each run one shard (`study run DIR`, the shard read from `SLURM_ARRAY_TASK_ID` /
//! `SLURM_ARRAY_TASK_COUNT`), and a merge job that depends on the whole array (`afterok`). The
//! scheduler is Slurm's; this only writes its input.
//!
//! The time limit is estimated from a measured probe: the study's first variant run here at a
//! reduced duration (the workload `deltatwin bench` measures, on the study's own plant and
//! scenario), scaled to each task's share of variants and its CPUs, with a safety factor for a
//! compute node slower than this one.

use super::StudyError;
use super::plan::Manifest;
use super::shard::PlantFactory;
use crate::job;
use crate::scenario::run::{Progress, RunOptions};
use serde::Serialize;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};

/// The time limit is the estimate times this (a compute node may be slower, or shared).
pub const SAFETY_FACTOR: f64 = 2.0;
/// … plus this, s (start-up, the file system).
pub const MARGIN_S: f64 = 120.0;
/// Simulated seconds of the probe run (at most the variant's own).
pub const PROBE_SIMULATED_S: f64 = 2.0;

/// What the user asks of the job array.
#[derive(Debug, Clone, PartialEq)]
pub struct SlurmOptions {
    /// Array tasks (shards); at most the number of variants.
    pub array_size: usize,
    pub cpus_per_task: usize,
    /// Time limit per task, s; `None`: estimated by a probe.
    pub time_s: Option<f64>,
    pub partition: Option<String>,
    /// The deltatwin binary the tasks run (on the cluster's shared file system).
    pub binary: PathBuf,
}

/// How the time limit was set.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TimeEstimate {
    /// Wall seconds per simulated second, measured by the probe (`None`: `--time` was given).
    pub wall_per_simulated_s: Option<f64>,
    /// Simulated seconds of one variant.
    pub variant_simulated_s: f64,
    /// Variants of the largest task.
    pub variants_per_task: usize,
    /// Of which at once (its CPUs).
    pub concurrent: usize,
    /// The limit written, s.
    pub limit_s: f64,
}

/// The scripts written.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SlurmScripts {
    pub array: PathBuf,
    pub merge: PathBuf,
    pub submit: PathBuf,
    pub estimate: TimeEstimate,
}

/// Slurm's `[D-]HH:MM:SS`, rounded up to whole minutes.
pub fn slurm_time(seconds: f64) -> String {
    let minutes = (seconds / 60.0).ceil().max(1.0) as u64;
    let (d, h, m) = (minutes / 1440, minutes / 60 % 24, minutes % 60);
    if d > 0 {
        format!("{d}-{h:02}:{m:02}:00")
    } else {
        format!("{h:02}:{m:02}:00")
    }
}

/// A word for a POSIX shell, single-quoted.
pub fn shell_quote(s: &str) -> String {
    format!("'{}'", s.replace('\'', r"'\''"))
}

/// Refuse options no job array can have, before any probe: an array size of 0 or above the
/// variants, no CPU, a partition name that is not one word, a study path sbatch would split or
/// expand (whitespace, `%`).
pub fn check_options(manifest: &Manifest, opts: &SlurmOptions) -> Result<(), StudyError> {
    let n = manifest.variants.len();
    if opts.array_size == 0 || opts.array_size > n || opts.cpus_per_task == 0 {
        return Err(StudyError::ArraySize {
            array_size: opts.array_size,
            cpus_per_task: opts.cpus_per_task,
            variants: n,
        });
    }
    if let Some(p) = &opts.partition
        && (p.is_empty()
            || !p
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || "_-,.".contains(c)))
    {
        return Err(StudyError::SlurmOption {
            option: "--partition",
            found: p.clone(),
            expected: "a partition name (letters, digits, _ - . ,)",
        });
    }
    Ok(())
}

fn check_path(path: &Path) -> Result<(), StudyError> {
    let s = path.to_string_lossy();
    if s.chars().any(|c| c.is_whitespace() || c == '%') {
        return Err(StudyError::SlurmOption {
            option: "DIR",
            found: s.into_owned(),
            expected: "a path without whitespace or `%` (sbatch splits #SBATCH lines at spaces and expands `%` in file names)",
        });
    }
    Ok(())
}

/// Measure the first variant at a reduced duration: wall seconds per simulated second.
pub fn probe(
    dir: &Path,
    manifest: &Manifest,
    make_plant: &PlantFactory<'_>,
) -> Result<f64, StudyError> {
    let base = manifest.check_inputs()?;
    let sc = manifest.variant_scenario(&base, 0)?;
    let full_s = sc.scenario.simulated_s() * manifest.settings.duration_scale.unwrap_or(1.0);
    let scale =
        (PROBE_SIMULATED_S / full_s).min(1.0) * manifest.settings.duration_scale.unwrap_or(1.0);
    let machine = job::scenario_machine(&sc)?;
    let mut plant = make_plant(&machine, &sc)?;
    let tmp = tempfile::tempdir_in(dir).map_err(|source| StudyError::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    let opts = RunOptions {
        out_dir: Some(tmp.path().join("probe")),
        duration_scale: Some(scale),
    };
    let mut quiet = |_: Progress| ControlFlow::Continue(());
    let started = std::time::Instant::now();
    let run = job::run_to_dir(&sc, plant.as_mut(), None, &opts, &mut quiet)?;
    let wall = started.elapsed().as_secs_f64();
    Ok(wall / run.simulated_s.max(1e-3))
}

/// The time limit of the largest task.
pub fn estimate(
    manifest: &Manifest,
    opts: &SlurmOptions,
    wall_per_simulated_s: Option<f64>,
) -> Result<TimeEstimate, StudyError> {
    check_options(manifest, opts)?;
    let base = manifest.check_inputs()?;
    // The longest variant (a grid may vary durations or frequencies).
    let mut variant_simulated_s = 0.0f64;
    for k in 0..manifest.variants.len() {
        let sc = manifest.variant_scenario(&base, k)?;
        variant_simulated_s = variant_simulated_s.max(sc.scenario.simulated_s());
    }
    variant_simulated_s *= manifest.settings.duration_scale.unwrap_or(1.0);
    let variants_per_task = manifest.variants.len().div_ceil(opts.array_size);
    let concurrent = opts.cpus_per_task.min(variants_per_task).max(1);
    let limit_s = match (opts.time_s, wall_per_simulated_s) {
        (Some(t), _) => t,
        (None, Some(w)) => {
            let rounds = variants_per_task.div_ceil(concurrent) as f64;
            SAFETY_FACTOR * rounds * variant_simulated_s * w + MARGIN_S
        }
        (None, None) => return Err(StudyError::NoEstimate),
    };
    Ok(TimeEstimate {
        wall_per_simulated_s: opts
            .time_s
            .is_none()
            .then_some(wall_per_simulated_s)
            .flatten(),
        variant_simulated_s,
        variants_per_task,
        concurrent,
        limit_s,
    })
}

fn header(name: &str, lines: &[String]) -> String {
    let mut s =
        format!("#!/bin/bash\n# Written by `deltatwin study slurm` for the study `{name}`.\n");
    for l in lines {
        s += &format!("#SBATCH {l}\n");
    }
    s + "set -euo pipefail\n"
}

/// Write `dir/slurm/{array.sbatch, merge.sbatch, submit.sh}`.
pub fn write_scripts(
    dir: &Path,
    manifest: &Manifest,
    opts: &SlurmOptions,
    estimate: TimeEstimate,
) -> Result<SlurmScripts, StudyError> {
    check_options(manifest, opts)?;
    let dir = std::path::absolute(dir).map_err(|source| StudyError::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    check_path(&dir)?;
    let sdir = dir.join("slurm");
    let logs = sdir.join("logs");
    std::fs::create_dir_all(&logs).map_err(|source| StudyError::Io {
        path: logs.clone(),
        source,
    })?;
    let name = &manifest.scenario.name;
    let bin = shell_quote(&opts.binary.to_string_lossy());
    let qdir = shell_quote(&dir.to_string_lossy());
    let mut common = vec![];
    if let Some(p) = &opts.partition {
        common.push(format!("--partition={p}"));
    }
    let mut array_lines = vec![
        format!("--job-name=dt-{name}"),
        format!("--array=0-{}", opts.array_size - 1),
        format!("--cpus-per-task={}", opts.cpus_per_task),
        format!("--time={}", slurm_time(estimate.limit_s)),
        format!("--output={}/array-%A_%a.out", logs.display()),
    ];
    array_lines.extend(common.iter().cloned());
    let array = header(name, &array_lines)
        + "# The shard is the task id of the whole array, also when some tasks are submitted\n\
           # again (`sbatch --array=3,7 array.sbatch`): SLURM_ARRAY_TASK_COUNT would then count\n\
           # the re-submitted tasks only. A task run again skips the variants already complete.\n"
        + &format!(
            "exec {bin} study run {qdir} --shard \"$SLURM_ARRAY_TASK_ID/{}\" --threads \"${{SLURM_CPUS_PER_TASK:-{}}}\"\n",
            opts.array_size, opts.cpus_per_task
        );
    let mut merge_lines = vec![
        format!("--job-name=dt-{name}-merge"),
        "--cpus-per-task=1".into(),
        "--time=00:15:00".into(),
        format!("--output={}/merge-%j.out", logs.display()),
    ];
    merge_lines.extend(common);
    let merge = header(name, &merge_lines) + &format!("exec {bin} study merge {qdir}\n");
    let (array_path, merge_path) = (sdir.join("array.sbatch"), sdir.join("merge.sbatch"));
    let submit = format!(
        "#!/bin/sh\n# Submits the job array and the merge job that runs once every task ended well.\n\
         set -eu\n\
         array=$(sbatch --parsable {})\n\
         array=${{array%%;*}}\n\
         merge=$(sbatch --parsable --dependency=afterok:$array --kill-on-invalid-dep=yes {})\n\
         echo \"$array $merge\"\n",
        shell_quote(&array_path.to_string_lossy()),
        shell_quote(&merge_path.to_string_lossy()),
    );
    let submit_path = sdir.join("submit.sh");
    for (path, text) in [
        (&array_path, &array),
        (&merge_path, &merge),
        (&submit_path, &submit),
    ] {
        crate::report::write_atomic(path, text.as_bytes())?;
        set_executable(path)?;
    }
    Ok(SlurmScripts {
        array: array_path,
        merge: merge_path,
        submit: submit_path,
        estimate,
    })
}

fn set_executable(path: &Path) -> Result<(), StudyError> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(path, std::fs::Permissions::from_mode(0o755)).map_err(
            |source| StudyError::Io {
                path: path.to_path_buf(),
                source,
            },
        )?;
    }
    Ok(())
}
