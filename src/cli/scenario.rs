//! `deltatwin check FILE`: validate a scenario (and the machine it names) without running it.

use super::{CliError, CliResult, emit};
use clap::Args;
use deltatwin::job;
use deltatwin::scenario::Scenario;
use deltatwin::scenario::run::RunOptions;
use deltatwin::sim::plant::TwinPlant;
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
    // (payload files, compliance) and the output directory.
    TwinPlant::new(&machine, &loaded).map_err(|e| {
        if e.is_input() {
            CliError::input(e)
        } else {
            CliError::internal(e)
        }
    })?;
    let opts = RunOptions {
        out_dir: a.out.clone(),
        duration_scale: None,
    };
    job::check_output_dir(&job::output_dir(&loaded, &opts), false).map_err(CliError::input)?;
    let s = &loaded.scenario;
    let out = serde_json::json!({
        "file": a.file.display().to_string(),
        "valid": true,
        "scenario": s,
        "machine": machine.summary(),
        "output_dir": loaded.output_dir().display().to_string(),
    });
    emit(a.json, &out, || {
        format!(
            "{}: valid — `{}` ({}), machine `{}`, excitation {}, outputs to {}\n",
            a.file.display(),
            s.scenario.name,
            s.scenario.thesis,
            machine.name,
            serde_json::to_value(&s.excitation)
                .ok()
                .and_then(|v| v.get("kind").and_then(|k| k.as_str()).map(str::to_owned))
                .unwrap_or_default(),
            loaded.output_dir().display()
        )
    })
}
