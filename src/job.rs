//! One scenario run end to end, as the CLI's `run` and every variant of a `study` do it: check
//! the input, open the recording (with the machine drawn in it), run the protocol on the plant,
//! write the report directory, finish the recording.
//!
//! Owns the order of those steps and what is left behind when one fails: a run refused before
//! anything was simulated leaves no recording; a failed or interrupted one leaves its recording
//! marked incomplete. May use [`crate::scenario::run`], [`crate::record`], [`crate::report`] and
//! [`crate::model`]; the plant is the caller's.

use crate::model::Machine;
use crate::record::{RecordError, Recorder};
use crate::report::{self, ReportError};
use crate::scenario::LoadedScenario;
use crate::scenario::run::{self, Plant, Progress, RunError, RunOptions, RunReport};
use std::ops::ControlFlow;
use std::path::Path;
use thiserror::Error;

/// Errors of a whole run: the run's own, or writing its recording or report.
#[derive(Debug, Error)]
pub enum JobError {
    #[error(transparent)]
    Run(#[from] RunError),
    #[error(transparent)]
    Record(#[from] RecordError),
    #[error(transparent)]
    Report(#[from] ReportError),
}

impl JobError {
    /// True when the user's input is at fault (exit code 2 in the CLI).
    pub fn is_input(&self) -> bool {
        matches!(self, JobError::Run(e) if e.is_input())
    }
}

/// Run `scenario` on `plant` and write its report directory (`opts.out_dir`, else the
/// scenario's) and, with `output.rrd`, its recording. `machine` is drawn in the recording.
pub fn run_to_dir(
    scenario: &LoadedScenario,
    plant: &mut dyn Plant,
    machine: Option<&Machine>,
    opts: &RunOptions,
    progress: &mut dyn FnMut(Progress) -> ControlFlow<()>,
) -> Result<RunReport, JobError> {
    run::validate(scenario, opts)?;
    let s = &scenario.scenario;
    let out_dir = opts
        .out_dir
        .clone()
        .unwrap_or_else(|| scenario.output_dir());
    let rec = if s.output.rrd {
        let r = Recorder::create(rrd_path(&out_dir, &s.scenario.name), &s.scenario.name)?;
        r.send_blueprint(run::blueprint_protocol(&s.excitation))?;
        if let Some(m) = machine {
            r.log_machine(m)?;
        }
        Some(r)
    } else {
        None
    };
    // Whether any simulated time was reported: a run refused before that leaves no recording.
    let mut simulated = false;
    let mut watch = |p: Progress| {
        simulated |= p.sim_time_s > 0.0;
        progress(p)
    };
    let report = match run::run(scenario, plant, rec.as_ref(), opts, &mut watch) {
        Ok(r) => r,
        Err(e) => {
            if let Some(r) = rec {
                discard_recording(r, &e, simulated, &out_dir, &s.scenario.name);
            }
            return Err(e.into());
        }
    };
    let files = report::write_run_outputs(&report, scenario, &out_dir)?;
    let mut outputs = files.outputs;
    if let Some(r) = rec {
        r.log_markdown("report/comparison", &files.markdown)?;
        let path = if report.complete {
            r.finish()?
        } else {
            r.finish_incomplete(
                "The run was interrupted; the recording covers what was simulated.",
            )?
        };
        outputs.push(
            path.file_name()
                .map(|f| f.to_string_lossy().into_owned())
                .unwrap_or_default(),
        );
    }
    outputs.push("report.json".into());
    let report = RunReport { outputs, ..report };
    report::output::write_report_json(&report, &out_dir)?;
    Ok(report)
}

fn rrd_path(out_dir: &Path, name: &str) -> std::path::PathBuf {
    out_dir.join(format!("{name}.rrd"))
}

/// After a failed run: a run refused on its input before anything was simulated (e.g. beyond
/// the stroke) leaves no recording — dropping the recorder leaves only its `.partial` file
/// (record's documented naming), which is removed; otherwise the recording is kept, marked
/// incomplete with the reason.
fn discard_recording(r: Recorder, e: &RunError, simulated: bool, out_dir: &Path, name: &str) {
    if e.is_input() && !simulated {
        drop(r);
        let mut partial = rrd_path(out_dir, name).into_os_string();
        partial.push(".partial");
        // Best effort: the error being reported matters more than a leftover file.
        let _ = std::fs::remove_file(partial);
    } else {
        let _ = r.finish_incomplete(&format!("run failed: {e}"));
    }
}
