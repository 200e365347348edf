//! One scenario run end to end, as the CLI's `run` and every variant of a `study` do it: check
//! the input, open the recording (with the machine drawn in it), run the protocol on the plant,
//! write the report directory, finish the recording.
//!
//! Owns the order of those steps and what is left behind when one fails: a run refused before
//! anything was simulated leaves no recording; a failed or interrupted one leaves its recording
//! marked incomplete. May use [`crate::scenario::run`], [`crate::record`], [`crate::report`] and
//! [`crate::model`]; the plant is the caller's.

use crate::model::named::{ModelSource, NamedValue};
use crate::model::{Machine, ModelError};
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
    /// The output directory cannot be created or written (an existing file, a read-only file
    /// system, a name too long): the user's environment, exit 2, found before any simulation.
    #[error("output directory {path}: {source}")]
    Output {
        path: std::path::PathBuf,
        source: std::io::Error,
    },
}

impl JobError {
    /// True when the user's input is at fault (exit code 2 in the CLI).
    pub fn is_input(&self) -> bool {
        match self {
            JobError::Run(e) => e.is_input(),
            JobError::Output { .. } => true,
            _ => false,
        }
    }
}

/// The machine a scenario runs on: its model file, with the scenario's `machine.parameters` in
/// place of the file's numbers (a study's spread of calibrated parameters), checked like any
/// loaded machine.
pub fn scenario_machine(scenario: &LoadedScenario) -> Result<Machine, ModelError> {
    let path = scenario.resolve(&scenario.scenario.machine.model);
    let parameters = &scenario.scenario.machine.parameters;
    if parameters.is_empty() {
        return Machine::load(path);
    }
    let values: Vec<NamedValue> = parameters
        .iter()
        .map(|(key, value)| NamedValue {
            key: key.clone(),
            value: *value,
            comment: None,
        })
        .collect();
    ModelSource::read(&path)?.machine_with(&values)
}

/// Check that `dir` can receive a run's outputs by writing and removing a probe file in it.
/// With `create`, the directory (and its parents) is created first (`run`, before anything is
/// simulated); without, a missing directory is probed at its nearest existing ancestor, so that
/// `check` leaves nothing behind.
pub fn check_output_dir(dir: &Path, create: bool) -> Result<(), JobError> {
    let fail = |source| JobError::Output {
        path: dir.to_path_buf(),
        source,
    };
    let probe_in = if create {
        std::fs::create_dir_all(dir).map_err(fail)?;
        dir
    } else {
        let mut at = dir;
        while !at.exists() {
            at = match at.parent() {
                Some(p) if !p.as_os_str().is_empty() => p,
                _ => Path::new("."),
            };
        }
        at
    };
    if !probe_in.is_dir() {
        return Err(fail(std::io::Error::new(
            std::io::ErrorKind::NotADirectory,
            format!("{} exists and is not a directory", probe_in.display()),
        )));
    }
    // A probe through tempfile: a unique name, removed on drop, so nothing is left behind.
    tempfile::Builder::new()
        .prefix(".deltatwin-probe")
        .tempfile_in(probe_in)
        .map_err(fail)?;
    Ok(())
}

/// The output directory a run writes to: `opts.out_dir`, else the scenario's.
pub fn output_dir(scenario: &LoadedScenario, opts: &RunOptions) -> std::path::PathBuf {
    opts.out_dir
        .clone()
        .unwrap_or_else(|| scenario.output_dir())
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
    let final_dir = output_dir(scenario, opts);
    check_output_dir(&final_dir, false)?;
    let staging = Staging::create(&final_dir)?;
    let mut simulated = false;
    match run_in(
        scenario,
        plant,
        machine,
        opts,
        progress,
        staging.dir(),
        &mut simulated,
    ) {
        Ok(report) => {
            staging.commit()?;
            Ok(report)
        }
        Err(e) => {
            // Refused before anything was simulated: nothing to keep. Otherwise the outputs so
            // far (the recording, marked incomplete) are kept beside the older result.
            staging.abandon(simulated);
            Err(e)
        }
    }
}

/// The run itself, every output written into `out_dir` (the staging directory); `simulated`
/// tells whether any simulated time was reported.
fn run_in(
    scenario: &LoadedScenario,
    plant: &mut dyn Plant,
    machine: Option<&Machine>,
    opts: &RunOptions,
    progress: &mut dyn FnMut(Progress) -> ControlFlow<()>,
    out_dir: &Path,
    simulated: &mut bool,
) -> Result<RunReport, JobError> {
    let s = &scenario.scenario;
    let rec = if s.output.rrd {
        let r = Recorder::create(rrd_path(out_dir, &s.scenario.name), &s.scenario.name)?;
        r.send_blueprint(run::blueprint_protocol(&s.excitation))?;
        if let Some(m) = machine {
            r.log_machine(m)?;
        }
        Some(r)
    } else {
        None
    };
    let mut watch = |p: Progress| {
        *simulated |= p.sim_time_s > 0.0;
        progress(p)
    };
    let report = match run::run(scenario, plant, rec.as_ref(), opts, &mut watch) {
        Ok(r) => r,
        Err(e) => {
            if let Some(r) = rec {
                let _ = r.finish_incomplete(&format!("run failed: {e}"));
            }
            return Err(e.into());
        }
    };
    let files = report::write_run_outputs(&report, scenario, out_dir)?;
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
    // The run's metadata (wall time, version) apart from the deterministic report, so that two
    // runs of one scenario give byte-identical `report.json` files.
    report::output::write_run_meta(&report, out_dir)?;
    outputs.push(report::output::RUN_META_FILE.into());
    // `report.json` last: its presence marks the directory's outputs as complete.
    outputs.push("report.json".into());
    let report = RunReport { outputs, ..report };
    report::output::write_report_json(&report, out_dir)?;
    Ok(report)
}

fn rrd_path(out_dir: &Path, name: &str) -> std::path::PathBuf {
    out_dir.join(format!("{name}.rrd"))
}

/// The directory a run writes into before it is complete: `<name>.partial` beside the final
/// directory, so that the final one only ever holds one whole run (complete, or interrupted
/// and marked so) and never a mix of an older run's files and a newer one's. A run killed
/// outright leaves the `.partial` directory, whose name says what it is.
struct Staging {
    final_dir: std::path::PathBuf,
    dir: std::path::PathBuf,
}

impl Staging {
    fn create(final_dir: &Path) -> Result<Self, JobError> {
        let fail = |source| JobError::Output {
            path: final_dir.to_path_buf(),
            source,
        };
        let dir = sibling(final_dir, "partial");
        if dir.exists() {
            // A stale staging directory of a killed run: this run replaces it.
            std::fs::remove_dir_all(&dir).map_err(fail)?;
        }
        std::fs::create_dir_all(&dir).map_err(fail)?;
        Ok(Self {
            final_dir: final_dir.to_path_buf(),
            dir,
        })
    }

    fn dir(&self) -> &Path {
        &self.dir
    }

    /// Move the finished run into place, replacing an older one (two renames on one file
    /// system: the older directory is set aside first, then removed).
    fn commit(self) -> Result<(), JobError> {
        let fail = |source| JobError::Output {
            path: self.final_dir.clone(),
            source,
        };
        let old = sibling(&self.final_dir, "old");
        if old.exists() {
            std::fs::remove_dir_all(&old).map_err(fail)?;
        }
        if self.final_dir.exists() {
            std::fs::rename(&self.final_dir, &old).map_err(fail)?;
        }
        std::fs::rename(&self.dir, &self.final_dir).map_err(fail)?;
        if old.exists() {
            std::fs::remove_dir_all(&old).map_err(fail)?;
        }
        Ok(())
    }

    /// After a failed run: keep what was written as `<name>.incomplete` when something was
    /// simulated (its recording says why it stopped), else remove it. Best effort: the run's
    /// own error matters more than a leftover directory.
    fn abandon(self, keep: bool) {
        if keep {
            let kept = sibling(&self.final_dir, "incomplete");
            let _ = std::fs::remove_dir_all(&kept);
            let _ = std::fs::rename(&self.dir, &kept);
        } else {
            let _ = std::fs::remove_dir_all(&self.dir);
        }
    }
}

/// `<parent>/<name>.<suffix>` for a directory `<parent>/<name>`; a path without a name (`.`,
/// `/`) is taken by its absolute form.
fn sibling(dir: &Path, suffix: &str) -> std::path::PathBuf {
    let abs = std::path::absolute(dir).unwrap_or_else(|_| dir.to_path_buf());
    let name = abs
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "run".into());
    abs.with_file_name(format!("{name}.{suffix}"))
}
