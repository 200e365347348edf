//! `deltatwin study`: what-if and uncertainty studies of one scenario.
//!
//! - `study FILE (--vary KEY=V1,… | --sample N --spread KEY=REL …) [--out DIR]`: the local study
//!   (plan, every variant on the local cores, merge).
//! - `study plan FILE … --out DIR`: the manifest only; `study run DIR [--shard I/N]`: one shard
//!   (on Slurm, the array task's); `study merge DIR [--partial]`: the report;
//!   `study slurm DIR`: the sbatch scripts of a job array and its merge job.

use super::progress::ParallelProgress;
use super::run::PlantArg;
use super::{CliError, CliResult, emit};
use clap::{Args, Subcommand};
use deltatwin::model::Machine;
use deltatwin::scenario::run::{Plant, Progress, RunError};
use deltatwin::scenario::{LoadedScenario, Scenario};
use deltatwin::study::slurm::{self, SlurmOptions};
use deltatwin::study::{
    self, DesignRequest, Manifest, RunSettings, Sampling, Shard, SpreadSpec, Variation,
};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

#[derive(Args, Debug)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct StudyArgs {
    #[command(subcommand)]
    pub cmd: Option<StudyCmd>,
    #[command(flatten)]
    pub local: LocalArgs,
}

#[derive(Subcommand, Debug)]
pub enum StudyCmd {
    /// Write the study's manifest (its variants), deterministic from the arguments.
    Plan(PlanArgs),
    /// Run one shard of a planned study (default: the Slurm array task's, else all).
    Run(ShardArgs),
    /// Merge the variants' results into the study's report.
    Merge(MergeArgs),
    /// Write the sbatch scripts of a job array and its merge job (and submit them).
    Slurm(SlurmArgs),
}

/// What the study varies.
#[derive(Args, Debug, Clone)]
pub struct DesignArgs {
    /// Scenario file (TOML).
    #[arg(required = true)]
    pub file: Option<PathBuf>,
    /// A key and its values, e.g. `machine.overrides.platform_mass_kg=16.8,2.4`; several
    /// `--vary` make a full-factorial grid.
    #[arg(long, value_parser = parse_variation)]
    pub vary: Vec<Variation>,
    /// Named what-ifs instead of a grid or a sample: comma-separated items, each a `+`-joined
    /// set of baseline, anchored, light-platform, rails2, screw2, light-links
    /// (e.g. `baseline,rails2,light-platform+rails2`).
    #[arg(long)]
    pub whatif: Option<String>,
    /// Sampled study: this many variants (with `--spread`).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
    pub sample: Option<u64>,
    /// A key spread uniformly within nominal × (1 ± REL), e.g. `machine.overrides.rail_stiffness_factor=0.2`
    /// or `machine.parameters.compliance.link.twist_stiffness_nm_per_rad=0.2`.
    #[arg(long, value_parser = parse_spread)]
    pub spread: Vec<SpreadSpec>,
    /// Sampling of a sampled study.
    #[arg(long, value_enum, default_value = "latin-hypercube")]
    pub method: Sampling,
    /// Seed of the sampling.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Each variant gets its own excitation seed (default: the scenario's, common to all).
    #[arg(long)]
    pub reseed: bool,
    /// Scale every duration, 0 < F ≤ 1.
    #[arg(long)]
    pub duration_scale: Option<f64>,
    /// The simulator of every variant (default: the scenario's `machine.plant`, else rapier).
    #[arg(long, value_enum)]
    pub plant: Option<PlantArg>,
}

#[derive(Args, Debug)]
pub struct LocalArgs {
    #[command(flatten)]
    pub design: DesignArgs,
    /// Study directory (default: `out/<scenario>/study_<keys>_<first 8 digits of the plan's digest>`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Variants run at once (default: one per core). The results do not depend on it.
    #[arg(long, value_parser = clap::value_parser!(u16).range(1..))]
    pub threads: Option<u16>,
    #[arg(long)]
    pub json: bool,
}

#[derive(Args, Debug)]
pub struct PlanArgs {
    #[command(flatten)]
    pub design: DesignArgs,
    /// Study directory.
    #[arg(long)]
    pub out: PathBuf,
    #[arg(long)]
    pub json: bool,
}

#[derive(Args, Debug)]
pub struct ShardArgs {
    /// Study directory (with its `manifest.json`).
    pub dir: PathBuf,
    /// The shard `I/N` (default: `SLURM_ARRAY_TASK_ID`/`SLURM_ARRAY_TASK_COUNT` when set, else
    /// the whole study).
    #[arg(long, value_parser = parse_shard)]
    pub shard: Option<Shard>,
    /// Variants run at once (default: `SLURM_CPUS_PER_TASK` when set, else one per core).
    #[arg(long, value_parser = clap::value_parser!(u16).range(1..))]
    pub threads: Option<u16>,
    #[arg(long)]
    pub json: bool,
}

#[derive(Args, Debug)]
pub struct MergeArgs {
    /// Study directory.
    pub dir: PathBuf,
    /// Merge the results there are, naming the missing variants.
    #[arg(long)]
    pub partial: bool,
    #[arg(long)]
    pub json: bool,
}

#[derive(Args, Debug)]
pub struct SlurmArgs {
    /// Study directory.
    pub dir: PathBuf,
    /// Array tasks (shards), at most the number of variants (default: one per variant, at most 100).
    #[arg(long)]
    pub array_size: Option<usize>,
    /// CPUs per task (variants a task runs at once).
    #[arg(long, default_value_t = 1)]
    pub cpus_per_task: usize,
    /// Time limit per task: minutes, HH:MM:SS or D-HH:MM:SS (default: estimated by a probe run
    /// of the first variant here).
    #[arg(long, value_parser = parse_slurm_time)]
    pub time: Option<f64>,
    #[arg(long)]
    pub partition: Option<String>,
    /// The wall time per simulated second from a `deltatwin bench twin --json` output (run on a
    /// compute node: the compliant twin with servo and friction, the slowest plant, so an upper
    /// bound for a rapier study) instead of the probe run here.
    #[arg(long, conflicts_with = "time")]
    pub bench: Option<PathBuf>,
    /// The deltatwin binary the tasks run (default: this one).
    #[arg(long)]
    pub binary: Option<PathBuf>,
    /// Submit the job array and the merge job with sbatch.
    #[arg(long)]
    pub submit: bool,
    #[arg(long)]
    pub json: bool,
}

fn parse_variation(s: &str) -> Result<Variation, String> {
    Variation::parse(s).map_err(|e| e.to_string())
}
fn parse_spread(s: &str) -> Result<SpreadSpec, String> {
    SpreadSpec::parse(s).map_err(|e| e.to_string())
}
fn parse_shard(s: &str) -> Result<Shard, String> {
    Shard::parse(s).map_err(|e| e.to_string())
}

/// Slurm's time formats: `M`, `HH:MM:SS`, `D-HH:MM:SS`, as seconds.
fn parse_slurm_time(s: &str) -> Result<f64, String> {
    let bad = || format!("expected minutes, HH:MM:SS or D-HH:MM:SS, found `{s}`");
    let (days, rest) = match s.split_once('-') {
        Some((d, r)) => (d.parse::<u64>().map_err(|_| bad())?, r),
        None => (0, s),
    };
    let parts: Vec<u64> = rest
        .split(':')
        .map(|p| p.parse::<u64>().map_err(|_| bad()))
        .collect::<Result<_, _>>()?;
    let secs = match parts.as_slice() {
        [m] if days == 0 => m.checked_mul(60),
        [h, m, sec] if *m < 60 && *sec < 60 => h
            .checked_mul(3600)
            .and_then(|s| s.checked_add(m * 60 + sec)),
        _ => return Err(bad()),
    };
    // At most a year: Slurm's own limits are far below, and no overflow is possible.
    let total = secs.and_then(|s| days.checked_mul(86_400)?.checked_add(s));
    match total {
        Some(t) if t > 0 && t <= 366 * 86_400 => Ok(t as f64),
        _ => Err(format!("{}; at most a year", bad())),
    }
}

/// The plant of every variant: the scenario's (`machine.plant`, which the plan's `--plant` set).
fn make_plant<'m>(
    machine: &'m Machine,
    sc: &LoadedScenario,
) -> Result<Box<dyn Plant + 'm>, RunError> {
    deltatwin::sim::scenario_plant(machine, sc)
}

/// The base scenario and the design asked for.
fn design(a: &DesignArgs) -> Result<(LoadedScenario, DesignRequest, RunSettings), CliError> {
    let file = a.file.as_ref().expect("clap requires FILE");
    let base = Scenario::load(file).map_err(CliError::input)?;
    let keys = a
        .vary
        .iter()
        .map(|v| &v.key)
        .chain(a.spread.iter().map(|s| &s.key));
    if let Some(k) = keys.into_iter().find(|k| *k == "machine.model") {
        return Err(CliError::input(anyhow::anyhow!(
            "--vary/--spread {k} is not supported: vary the overrides or parameters of one model instead"
        )));
    }
    let request = match (a.vary.is_empty(), a.sample, a.spread.is_empty()) {
        (true, None, true) if a.whatif.is_some() => {
            let list = a.whatif.as_deref().unwrap_or_default();
            let whatifs = study::whatif::parse_list(list, 1).map_err(CliError::input)?;
            // Refused now, not after the other variants ran: the rigid design model has none of
            // what these change (the runner refuses their keys on it).
            if !base.scenario.machine.overrides.compliant()
                && let Some(w) = whatifs.iter().find(|w| !w.compliant_only().is_empty())
            {
                return Err(CliError::input(anyhow::anyhow!(
                    "--whatif `{}`: {} change(s) the compliant machine, and {} runs the rigid one; drop `rigid = true` from the scenario (the compliant machine is the default)",
                    w.name,
                    w.compliant_only().join(", "),
                    file.display()
                )));
            }
            DesignRequest::Named(
                whatifs
                    .iter()
                    .map(|w| study::plan::NamedVariant {
                        name: w.name.clone(),
                        overrides: w.overrides(),
                    })
                    .collect(),
            )
        }
        _ if a.whatif.is_some() => {
            return Err(CliError::input(anyhow::anyhow!(
                "--whatif names the variants itself: give it without --vary, --sample or --spread"
            )));
        }
        (false, None, true) => DesignRequest::Grid(a.vary.clone()),
        (true, Some(n), false) => DesignRequest::Sampled {
            method: a.method,
            samples: usize::try_from(n).unwrap_or(usize::MAX),
            seed: a.seed,
            spread: a.spread.clone(),
            reseed: a.reseed,
        },
        _ => {
            return Err(CliError::input(anyhow::anyhow!(
                "a study is a grid (--vary KEY=V1,V2,… one or more times), a sample (--sample N with --spread KEY=REL one or more times) or named what-ifs (--whatif A,B,…), one of them"
            )));
        }
    };
    let settings = RunSettings {
        duration_scale: a.duration_scale,
        plant: a.plant.map(Into::into),
    };
    Ok((base, request, settings))
}

fn pool(threads: Option<usize>) -> Result<rayon::ThreadPool, CliError> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
        .map_err(CliError::internal)
}

/// Progress bars for the variants a shard runs, made once it knows which.
struct ShardProgress {
    quiet: bool,
    shown: OnceLock<ParallelProgress>,
}

impl ShardProgress {
    fn new(quiet: bool) -> Self {
        Self {
            quiet,
            shown: OnceLock::new(),
        }
    }
    fn start(&self, m: &Manifest, todo: &[usize]) {
        let labels: Vec<String> = todo.iter().map(|&k| m.variants[k].id.clone()).collect();
        let _ = self.shown.set(ParallelProgress::new(self.quiet, &labels));
    }
    fn report(&self, j: usize, p: Progress) -> std::ops::ControlFlow<()> {
        match self.shown.get() {
            Some(s) => s.report(j, p),
            None => std::ops::ControlFlow::Continue(()),
        }
    }
    fn finish(self) {
        if let Some(s) = self.shown.into_inner() {
            s.finish();
        }
    }
}

pub fn run(a: StudyArgs) -> CliResult {
    match a.cmd {
        None => local(a.local),
        Some(StudyCmd::Plan(p)) => plan(p),
        Some(StudyCmd::Run(r)) => shard(r),
        Some(StudyCmd::Merge(m)) => merge(m),
        Some(StudyCmd::Slurm(s)) => slurm_cmd(s),
    }
}

fn summary_text(r: &study::StudyReport, dir: &Path) -> String {
    let mut s = format!(
        "study of `{}`: {} variants in {}\n",
        r.scenario,
        r.variants.len(),
        dir.display()
    );
    if !r.missing.is_empty() {
        s += &format!("missing: {}\n", r.missing.join(", "));
    }
    s + &std::fs::read_to_string(dir.join("study.md")).unwrap_or_default()
}

fn local(a: LocalArgs) -> CliResult {
    let (base, request, settings) = design(&a.design)?;
    let keys = match &request {
        DesignRequest::Grid(v) => v.iter().map(|v| v.key.clone()).collect::<Vec<_>>(),
        DesignRequest::Sampled { spread, .. } => spread.iter().map(|s| s.key.clone()).collect(),
        DesignRequest::Named(_) => vec![study::plan::WHATIF_KEY.to_string()],
    };
    // Without --out, each plan gets its own folder (the keys and the plan's digest): running
    // the same study again resumes it, another one does not meet the first one's results.
    let dir = match a.out.clone() {
        Some(d) => d,
        None => {
            let digest = study::plan::plan(&base, &request, settings)
                .map_err(CliError::from_fault)?
                .digest;
            let dir = study::default_dir(&base, &keys);
            let name = dir.file_name().map(|n| n.to_string_lossy().into_owned());
            dir.with_file_name(format!("{}_{}", name.unwrap_or_default(), &digest[..8]))
        }
    };
    let (r, summary) = run_local(&base, &request, settings, &dir, a.threads, a.json)?;
    emit(a.json, &r, || summary_text(&r, &dir))?;
    // As `deltatwin run`: an interrupted study has written what it has, and says so.
    if !summary.complete {
        std::process::exit(130);
    }
    Ok(())
}

/// A local study into `dir` on `threads` workers (default: one per core), with progress bars
/// unless `quiet`.
pub(super) fn run_local(
    base: &LoadedScenario,
    request: &DesignRequest,
    settings: RunSettings,
    dir: &Path,
    threads: Option<u16>,
    quiet: bool,
) -> Result<(study::StudyReport, study::ShardSummary), CliError> {
    let shown = ShardProgress::new(quiet);
    let progress = |j: usize, p: Progress| shown.report(j, p);
    let mut on_pending = |m: &Manifest, todo: &[usize]| shown.start(m, todo);
    let (r, summary) = pool(threads.map(usize::from))?
        .install(|| {
            study::local(
                base,
                request,
                settings,
                dir,
                &make_plant,
                &progress,
                &mut on_pending,
            )
        })
        .map_err(CliError::from_fault)?;
    shown.finish();
    Ok((r, summary))
}

fn plan(a: PlanArgs) -> CliResult {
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

fn shard(a: ShardArgs) -> CliResult {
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

fn merge(a: MergeArgs) -> CliResult {
    let r = study::merge::merge(&a.dir, a.partial).map_err(CliError::from_fault)?;
    emit(a.json, &r, || summary_text(&r, &a.dir))
}

fn slurm_cmd(a: SlurmArgs) -> CliResult {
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
