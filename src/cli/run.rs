//! `deltatwin run FILE`: run a scenario on the twin with a progress bar; writes the report
//! directory and the `.rrd`. Ctrl-C stops the simulation cleanly: what was simulated is analysed,
//! the report is marked incomplete, the recording is valid, and the exit code is 130.

use super::{CliError, CliResult, emit};
use clap::Args;
use deltatwin::job;
use deltatwin::model::Machine;
use deltatwin::scenario::Scenario;
use deltatwin::scenario::run::{Progress, RunOptions};
use deltatwin::sim::plant::TwinPlant;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::ops::ControlFlow;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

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
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

pub fn run(a: RunArgs) -> CliResult {
    let loaded = Scenario::load(&a.file).map_err(CliError::input)?;
    let machine =
        Machine::load(loaded.resolve(&loaded.scenario.machine.model)).map_err(CliError::input)?;
    let mut plant = TwinPlant::new(&machine, &loaded).map_err(|e| {
        if e.is_input() {
            CliError::input(e)
        } else {
            CliError::internal(e)
        }
    })?;
    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = stop.clone();
        // A second Ctrl-C while stopping falls through to the default handler (kill).
        let _ = ctrlc::set_handler(move || {
            if stop.swap(true, Ordering::SeqCst) {
                std::process::exit(130);
            }
        });
    }
    let bar = if a.quiet || a.json {
        ProgressBar::with_draw_target(None, ProgressDrawTarget::hidden())
    } else {
        ProgressBar::new(1)
    };
    bar.set_style(
        ProgressStyle::with_template("{msg:32} [{bar:30}] {pos:>7}/{len:7} ms sim  ETA {eta}")
            .expect("valid template")
            .progress_chars("=> "),
    );
    let started = std::time::Instant::now();
    let mut stage_started = std::time::Instant::now();
    let mut last_stage = String::new();
    let mut progress = |p: Progress| {
        if p.stage != last_stage {
            last_stage = p.stage.to_string();
            stage_started = std::time::Instant::now();
            bar.reset();
            bar.set_length((p.total_s * 1e3).ceil() as u64);
        }
        bar.set_position((p.sim_time_s * 1e3) as u64);
        let wall = stage_started.elapsed().as_secs_f64().max(1e-9);
        bar.set_message(format!("{} ×{:.1} real time", p.stage, p.sim_time_s / wall));
        if stop.load(Ordering::SeqCst) {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    };
    let opts = RunOptions {
        out_dir: a.out.clone(),
        duration_scale: a.duration_scale,
    };
    let report = job::run_to_dir(&loaded, &mut plant, Some(&machine), &opts, &mut progress)
        .map_err(|e| {
            if e.is_input() {
                CliError::input(e)
            } else {
                CliError::internal(e)
            }
        })?;
    bar.finish_and_clear();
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
