//! `deltatwin run FILE`: run a scenario on the twin with a progress bar; writes the report
//! directory and the `.rrd`. Ctrl-C stops the simulation cleanly: what was simulated is analysed,
//! the report is marked incomplete, the recording is valid, and the exit code is 130.

use super::progress::StageProgress;
use super::{CliError, CliResult, emit};
use clap::Args;
use deltatwin::job;
use deltatwin::scenario::run::{Progress, RunOptions};
use deltatwin::scenario::{LoadedScenario, PlantKind, Scenario};
use deltatwin::sim::scenario_plant;
use std::path::PathBuf;

/// `--plant`: which simulator runs the scenario (overrides the file's `machine.plant`).
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum PlantArg {
    /// The rapier twin.
    Rapier,
    /// The compliant machine's linear model, discretised exactly (friction off).
    Linear,
}

impl From<PlantArg> for PlantKind {
    fn from(p: PlantArg) -> Self {
        match p {
            PlantArg::Rapier => PlantKind::Rapier,
            PlantArg::Linear => PlantKind::Linear,
        }
    }
}

/// The scenario on the plant `--plant` names (re-validated), else as the file says.
pub fn with_plant_arg(
    loaded: LoadedScenario,
    plant: Option<PlantArg>,
) -> Result<LoadedScenario, CliError> {
    match plant {
        Some(p) => loaded.with_plant(p.into()).map_err(CliError::input),
        None => Ok(loaded),
    }
}

#[derive(Args, Debug)]
pub struct RunArgs {
    /// Scenario file (TOML).
    pub file: PathBuf,
    /// Report directory (default: the scenario's `output.dir`, else `out/<name>`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Scale every duration of the scenario, 0 < F ≤ 1 (a quick look; figures are then not
    /// comparable with the thesis).
    #[arg(long)]
    pub duration_scale: Option<f64>,
    /// Print the report as JSON on stdout.
    #[arg(long)]
    pub json: bool,
    /// The simulator (default: the scenario's `machine.plant`, else rapier).
    #[arg(long, value_enum)]
    pub plant: Option<PlantArg>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

pub fn run(a: RunArgs) -> CliResult {
    let loaded = Scenario::load(&a.file).map_err(CliError::input)?;
    let loaded = with_plant_arg(loaded, a.plant)?;
    let machine = deltatwin::job::scenario_machine(&loaded).map_err(CliError::input)?;
    let mut plant = scenario_plant(&machine, &loaded).map_err(CliError::from_fault)?;
    let started = std::time::Instant::now();
    let mut shown = StageProgress::new(a.quiet || a.json);
    let mut progress = |p: Progress| shown.report(p);
    let opts = RunOptions {
        out_dir: a.out.clone(),
        duration_scale: a.duration_scale,
    };
    let report = job::run_to_dir(
        &loaded,
        plant.as_mut(),
        Some(&machine),
        &opts,
        &mut progress,
    )
    .map_err(CliError::from_fault)?;
    shown.finish();
    let dir = opts.out_dir.unwrap_or_else(|| loaded.output_dir());
    emit(a.json, &report, || {
        let mut s = format!(
            "{}: {} — {:.1} s simulated in {:.1} s; outputs in {}\n",
            report.scenario,
            if report.complete {
                "complete"
            } else {
                "INCOMPLETE (interrupted)"
            },
            report.simulated_s,
            started.elapsed().as_secs_f64(),
            dir.display()
        );
        for w in &report.warnings {
            s += &format!("warning: {w}\n");
        }
        for c in &report.comparisons {
            s += &format!(
                "  {:<52} thesis {:>9.3} {:<6} twin {:>9.3}\n",
                c.quantity, c.thesis, c.unit, c.twin
            );
        }
        s
    })?;
    if !report.complete {
        std::process::exit(130);
    }
    Ok(())
}
