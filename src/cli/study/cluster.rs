//! The cluster subcommands of `deltatwin study`: `plan` (the manifest only), `run` (one shard,
//! on Slurm the array task's), `merge` (the report from the manifest and the results) and
//! `slurm` (the sbatch scripts of a job array and its merge job, with the time limit from a
//! probe run or a bench file, optionally submitted).
//!
//! May use [`deltatwin::study`] (`plan`, `shard`, `merge`, `slurm`), [`deltatwin::limits`] (the
//! bench file's capped reader) and the shared parts of [`super`].

use super::args::{MergeArgs, PlanArgs, ShardArgs, SlurmArgs};
use super::{ShardProgress, design, make_plant, pool, summary_text};
use crate::cli::{CliError, CliResult, emit};
use deltatwin::scenario::run::Progress;
use deltatwin::study::slurm::{self, SlurmOptions};
use deltatwin::study::{self, Manifest, Shard};
use std::path::Path;

pub(super) fn plan(a: PlanArgs) -> CliResult {
    let (base, request, settings) = design(&a.design)?;
    let manifest = study::plan::plan(&base, &request, settings).map_err(CliError::from_fault)?;
    study::save_plan(&a.out, &manifest).map_err(CliError::from_fault)?;
    emit(a.json, &manifest, || {
        format!(
            "planned {} variants of `{}` in {} (manifest digest {})\n",
            manifest.variants.len(),
            manifest.scenario.name,
            a.out.display(),
            &manifest.digest[..16]
        )
    })
}

fn env_var(name: &str) -> Option<String> {
    std::env::var(name).ok().filter(|v| !v.is_empty())
}

pub(super) fn shard(a: ShardArgs) -> CliResult {
    let shard = match a.shard {
        Some(s) => s,
        None => Shard::from_slurm(env_var)
            .map_err(CliError::from_fault)?
            .unwrap_or(Shard::ALL),
    };
    let threads = match a.threads {
        Some(t) => Some(usize::from(t)),
        None => env_var("SLURM_CPUS_PER_TASK")
            .map(|v| {
                v.parse::<usize>().map_err(|_| {
                    CliError::input(anyhow::anyhow!(
                        "SLURM_CPUS_PER_TASK = `{v}`: expected a count"
                    ))
                })
            })
            .transpose()?,
    };
    let shown = ShardProgress::new(a.json);
    let progress = |j: usize, p: Progress| shown.report(j, p);
    let mut on_pending = |m: &Manifest, todo: &[usize]| shown.start(m, todo);
    let summary = pool(threads)?
        .install(|| study::shard::run_shard(&a.dir, shard, &make_plant, &progress, &mut on_pending))
        .map_err(CliError::from_fault)?;
    shown.finish();
    emit(a.json, &summary, || {
        format!(
            "shard {}/{} of {}: {} variants, {} run now, {} already complete, {} left to another process{}\n",
            shard.index,
            shard.count,
            a.dir.display(),
            summary.assigned,
            summary.ran.len(),
            summary.skipped,
            summary.busy.len(),
            if summary.complete {
                ""
            } else {
                " (interrupted)"
            }
        )
    })?;
    if !summary.complete {
        std::process::exit(130);
    }
    Ok(())
}

pub(super) fn merge(a: MergeArgs) -> CliResult {
    let r = study::merge::merge(&a.dir, a.partial).map_err(CliError::from_fault)?;
    emit(a.json, &r, || summary_text(&r, &a.dir))
}

pub(super) fn slurm_cmd(a: SlurmArgs) -> CliResult {
    let manifest = Manifest::load(&a.dir).map_err(CliError::from_fault)?;
    let binary = match a.binary.clone() {
        Some(b) => b,
        None => std::env::current_exe().map_err(CliError::internal)?,
    };
    let opts = SlurmOptions {
        array_size: a.array_size.unwrap_or(manifest.variants.len().min(100)),
        cpus_per_task: a.cpus_per_task,
        time_s: a.time,
        partition: a.partition.clone(),
        binary,
    };
    slurm::check_options(&manifest, &opts).map_err(CliError::from_fault)?;
    let measured = match (a.time, &a.bench) {
        (Some(_), _) => None,
        (None, Some(path)) => Some(bench_wall_per_simulated_s(path)?),
        (None, None) => {
            Some(slurm::probe(&a.dir, &manifest, &make_plant).map_err(CliError::from_fault)?)
        }
    };
    let estimate = slurm::estimate(&manifest, &opts, measured).map_err(CliError::from_fault)?;
    let scripts =
        slurm::write_scripts(&a.dir, &manifest, &opts, estimate).map_err(CliError::from_fault)?;
    let submitted = if a.submit {
        Some(submit(&scripts.submit)?)
    } else {
        None
    };
    let out = serde_json::json!({ "scripts": scripts, "submitted": submitted });
    emit(a.json, &out, || {
        let e = &scripts.estimate;
        let mut s = format!(
            "{} tasks × {} CPUs, time limit {} ({} variants per task, {:.1} s simulated each{})\n\
             submit with: sh {}\n",
            opts.array_size,
            opts.cpus_per_task,
            slurm::slurm_time(e.limit_s),
            e.variants_per_task,
            e.variant_simulated_s,
            e.wall_per_simulated_s.map_or(String::new(), |w| format!(
                ", measured {w:.3} s wall per simulated s here"
            )),
            scripts.submit.display()
        );
        if let Some(ids) = &submitted {
            s += &format!("submitted: array job {}, merge job {}\n", ids.0, ids.1);
        }
        s
    })
}

/// Wall seconds per simulated second from `deltatwin bench twin --json` (`result.real_time_factor`).
fn bench_wall_per_simulated_s(path: &Path) -> Result<f64, CliError> {
    let bad = |found: String| {
        CliError::input(anyhow::anyhow!(
            "--bench {}: expected the JSON of `deltatwin bench twin --json` with a positive result.real_time_factor, found {found}",
            path.display()
        ))
    };
    let text =
        deltatwin::limits::read_text(path, deltatwin::limits::Limit::JsonBytes, "bench JSON")
            .map_err(CliError::input)?;
    let v: serde_json::Value = serde_json::from_str(&text).map_err(|e| bad(e.to_string()))?;
    match v["result"]["real_time_factor"].as_f64() {
        Some(rtf) if rtf.is_finite() && rtf > 0.0 => Ok(1.0 / rtf),
        other => Err(bad(format!("{other:?}"))),
    }
}

/// Run the submit script; the array and merge job ids it prints.
fn submit(script: &Path) -> Result<(String, String), CliError> {
    let out = std::process::Command::new("sh")
        .arg(script)
        .output()
        .map_err(|e| CliError::input(anyhow::anyhow!("sh {}: {e}", script.display())))?;
    if !out.status.success() {
        return Err(CliError::input(anyhow::anyhow!(
            "sh {} failed ({}): {}",
            script.display(),
            out.status,
            String::from_utf8_lossy(&out.stderr).trim()
        )));
    }
    let text = String::from_utf8_lossy(&out.stdout);
    let mut ids = text.split_whitespace();
    match (ids.next(), ids.next()) {
        (Some(a), Some(b)) => Ok((a.to_string(), b.to_string())),
        _ => Err(CliError::internal(anyhow::anyhow!(
            "sh {}: expected two job ids, found `{}`",
            script.display(),
            text.trim()
        ))),
    }
}
