//! `deltatwin check FILE`: validate a scenario (and the machine it names) without running it.

use super::{CliError, CliResult, emit};
use clap::Args;
use deltatwin::job;
use deltatwin::scenario::Scenario;
use deltatwin::scenario::run::dry::DryRun;
use deltatwin::scenario::run::{self as run, Progress, RunOptions};
use std::ops::ControlFlow;
use std::path::PathBuf;

#[derive(Args, Debug)]
pub struct CheckArgs {
    /// Scenario file (TOML).
    pub file: PathBuf,
    /// The output directory `run --out` would write to (default: the scenario's).
    #[arg(long)]
    pub out: Option<PathBuf>,
    #[arg(long)]
    pub json: bool,
}

pub fn check(a: CheckArgs) -> CliResult {
    let loaded = Scenario::load(&a.file).map_err(CliError::input)?;
    let machine = job::scenario_machine(&loaded).map_err(CliError::input)?;
    // What `run` checks before simulating, in the same order: the plant's configuration
    // (payload files, compliance), the output directory; then every stage's drive against the
    // plant's limits, as `run` builds them (a dry run: nothing simulated).
    let plant = deltatwin::sim::scenario_plant(&machine, &loaded).map_err(CliError::from_fault)?;
    let opts = RunOptions {
        out_dir: a.out.clone(),
        duration_scale: None,
    };
    job::check_output_dir(&job::output_dir(&loaded, &opts), false).map_err(CliError::input)?;
    let mut dry = DryRun::new(plant.as_ref());
    let mut quiet = |_: Progress| ControlFlow::Continue(());
    let report =
        run::run(&loaded, &mut dry, None, &opts, &mut quiet).map_err(CliError::from_fault)?;
    let s = &loaded.scenario;
    let out = serde_json::json!({
        "file": a.file.display().to_string(),
        "valid": true,
        "scenario": s,
        "machine": machine.summary(),
        "output_dir": loaded.output_dir().display().to_string(),
        "stages": dry.stages,
        "warnings": report.warnings,
    });
    emit(a.json, &out, || {
        format!(
            "{}: valid — `{}` ({}), machine `{}`, excitation {}, {} stage(s) within the machine's limits, outputs to {}\n{}",
            a.file.display(),
            s.scenario.name,
            s.scenario.thesis,
            machine.name,
            serde_json::to_value(&s.excitation)
                .ok()
                .and_then(|v| v.get("kind").and_then(|k| k.as_str()).map(str::to_owned))
                .unwrap_or_default(),
            dry.stages.len(),
            loaded.output_dir().display(),
            report
                .warnings
                .iter()
                .map(|w| format!("warning: {w}\n"))
                .collect::<String>()
        )
    })
}
