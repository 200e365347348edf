//! `deltatwin study`: what-if and uncertainty studies of one scenario.
//!
//! - `study FILE (--vary KEY=V1,… | --sample N --spread KEY=REL …) [--out DIR]`: the local study
//!   (plan, every variant on the local cores, merge).
//! - `study plan FILE … --out DIR`: the manifest only; `study run DIR [--shard I/N]`: one shard
//!   (on Slurm, the array task's); `study merge DIR [--partial]`: the report;
//!   `study slurm DIR`: the sbatch scripts of a job array and its merge job.
//!
//! Files: [`args`] (the clap arguments and their parsers), [`local`] (the local study),
//! [`cluster`] (the subcommands `plan`, `run`, `merge`, `slurm`); here the dispatch and what they
//! share: the design asked for, the plant of every variant, the thread pool, the progress bars
//! and the summary text. May use [`deltatwin::study`] and [`deltatwin::scenario`] (the library
//! does every step; this only reads arguments and prints).

mod args;
mod cluster;
mod local;

pub use args::StudyArgs;
pub(super) use local::run_local;

use super::progress::ParallelProgress;
use super::{CliError, CliResult};
use args::{DesignArgs, StudyCmd};
use cluster::{merge, plan, shard, slurm_cmd};
use deltatwin::model::Machine;
use deltatwin::scenario::run::{Plant, Progress, RunError};
use deltatwin::scenario::{LoadedScenario, Scenario};
use deltatwin::study::{self, DesignRequest, Manifest, RunSettings};
use local::local;
use std::path::Path;
use std::sync::OnceLock;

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
