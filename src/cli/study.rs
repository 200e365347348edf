//! `deltatwin study FILE --vary KEY=V1,V2,…`: a what-if study — the scenario once per value,
//! the thesis comparisons side by side (`study.md`, `study.csv`, `study.json`).

use super::progress::ParallelProgress;
use super::run::{PlantArg, with_plant_arg};
use super::{CliError, CliResult, emit};
use clap::Args;
use deltatwin::model::Machine;
use deltatwin::scenario::Scenario;
use deltatwin::scenario::run::Progress;
use deltatwin::sim::scenario_plant;
use deltatwin::study::{self, Variation};
use std::path::PathBuf;

#[derive(Args, Debug)]
pub struct StudyArgs {
    /// Scenario file (TOML).
    pub file: PathBuf,
    /// The key to vary and its values, e.g. `machine.overrides.platform_mass_kg=16.8,2.4`.
    #[arg(long, value_parser = Variation::parse)]
    pub vary: Variation,
    /// Output folder (default: `out/<scenario>/study_<key>`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Scale every duration, 0 < F ≤ 1.
    #[arg(long)]
    pub duration_scale: Option<f64>,
    /// Variants run at once (default: one per core). The results do not depend on it.
    #[arg(long, value_parser = clap::value_parser!(u16).range(1..))]
    pub threads: Option<u16>,
    #[arg(long)]
    pub json: bool,
    /// The simulator of every variant (default: the scenario's `machine.plant`, else rapier).
    #[arg(long, value_enum)]
    pub plant: Option<PlantArg>,
}

pub fn run(a: StudyArgs) -> CliResult {
    let base = Scenario::load(&a.file).map_err(CliError::input)?;
    // Refuse a plant a variant cannot run on before any variant runs (the variants are re-read
    // from the file, so `--plant` is applied to each).
    with_plant_arg(base.clone(), a.plant)?;
    if a.plant.is_some() {
        for v in &a.vary.values {
            let variant = study::vary(&base, &a.vary.key, v).map_err(CliError::input)?;
            with_plant_arg(variant, a.plant)?;
        }
    }
    if a.vary.key == "machine.model" {
        return Err(CliError::input(anyhow::anyhow!(
            "--vary machine.model is not supported: vary the overrides of one model instead"
        )));
    }
    let machine =
        Machine::load(base.resolve(&base.scenario.machine.model)).map_err(CliError::input)?;
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| study::default_dir(&base, &a.vary));
    let plant = a.plant;
    let make = |sc: &deltatwin::scenario::LoadedScenario| match plant {
        Some(p) => scenario_plant(&machine, &sc.clone().with_plant(p.into())?),
        None => scenario_plant(&machine, sc),
    };
    let labels: Vec<String> = a
        .vary
        .values
        .iter()
        .map(|v| {
            format!(
                "{}={v}",
                a.vary.key.rsplit('.').next().unwrap_or(&a.vary.key)
            )
        })
        .collect();
    let shown = ParallelProgress::new(a.json, &labels);
    let progress = |k: usize, p: Progress| shown.report(k, p);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(a.threads.map_or(0, usize::from))
        .build()
        .map_err(CliError::internal)?;
    let r = pool
        .install(|| study::study(&base, &a.vary, &out, a.duration_scale, &make, &progress))
        .map_err(|e| {
            if e.is_input() {
                CliError::input(e)
            } else {
                CliError::internal(e)
            }
        })?;
    shown.finish();
    let interrupted = r.runs.iter().any(|run| !run.complete);
    emit(a.json, &r, || {
        format!(
            "study of `{}` over {} ({} runs) in {}\n\n{}",
            r.scenario,
            r.variation.key,
            r.runs.len(),
            out.display(),
            r.table.to_markdown()
        )
    })?;
    // As `deltatwin run`: an interrupted study has written what it has, and says so.
    if interrupted {
        std::process::exit(130);
    }
    Ok(())
}
