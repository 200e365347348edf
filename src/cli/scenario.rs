//! `deltatwin check FILE`: validate a scenario (and the machine it names) without running it.

use super::{CliError, CliResult, emit};
use clap::Args;
use deltatwin::model::Machine;
use deltatwin::scenario::Scenario;
use std::path::PathBuf;

#[derive(Args, Debug)]
pub struct CheckArgs {
    /// Scenario file (TOML).
    pub file: PathBuf,
    #[arg(long)]
    pub json: bool,
}

pub fn check(a: CheckArgs) -> CliResult {
    let loaded = Scenario::load(&a.file).map_err(CliError::input)?;
    let model_path = loaded.resolve(&loaded.scenario.machine.model);
    let machine = Machine::load(&model_path).map_err(CliError::input)?;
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
