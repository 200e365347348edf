//! One stage of a run on the plant (identification, a compensation iteration, the measurement,
//! one sine frequency): the run's state from stage to stage ([`Ctx`]: simulated time, the
//! interruption, warnings) and the small helpers every protocol uses on records.
//!
//! May use the runner's [`Plant`] and [`crate::record`]; no protocol logic lives here.

use super::{Channels, Plant, Progress, RunError, RunOptions};
use crate::analysis::{Averaging, Window};
use crate::record::Recorder;
use crate::scenario::LoadedScenario;
use crate::signal::DriveTrajectory;
use std::ops::ControlFlow;

/// The state a run carries from stage to stage.
pub(crate) struct Ctx<'a> {
    pub(crate) scenario: &'a LoadedScenario,
    pub(crate) fs: f64,
    pub(crate) progress: &'a mut dyn FnMut(Progress) -> ControlFlow<()>,
    pub(crate) interrupted: bool,
    pub(crate) simulated_s: f64,
    pub(crate) warnings: Vec<String>,
    /// The exposure through each recorded stage.
    pub(crate) exposure: Vec<super::StageExposure>,
}

impl<'a> Ctx<'a> {
    pub(crate) fn new(
        scenario: &'a LoadedScenario,
        progress: &'a mut dyn FnMut(Progress) -> ControlFlow<()>,
    ) -> Self {
        Self {
            scenario,
            fs: scenario.scenario.sensors.rate_hz,
            progress,
            interrupted: false,
            simulated_s: 0.0,
            warnings: Vec::new(),
            exposure: Vec::new(),
        }
    }

    /// Note a warning once (a warning met again, e.g. the plant's own caveat, is kept once).
    pub(crate) fn warn(&mut self, w: String) {
        if !self.warnings.contains(&w) {
            self.warnings.push(w);
        }
    }

    /// Simulate one stage on the plant (its limits checked first), counting the simulated time
    /// and noting an interruption.
    pub(crate) fn sim(
        &mut self,
        plant: &mut dyn Plant,
        stage: &str,
        drive: &DriveTrajectory,
    ) -> Result<Channels, RunError> {
        // Once the user has stopped the run, no further stage may start: hand back an empty
        // record (each stage then ends as interrupted) instead of asking the plant again.
        if self.interrupted {
            return Ok(Channels::default());
        }
        // Each stage checks its drive; a warning met again (e.g. the plant's own caveat) is kept once.
        let named = |e: RunError| match e {
            RunError::Limits { source, .. } => RunError::Limits {
                stage: stage.to_string(),
                source,
            },
            other => other,
        };
        for w in plant.check_limits(drive).map_err(named)? {
            self.warn(w);
        }
        let progress = &mut *self.progress;
        let mut stopped = false;
        let ch = plant.simulate(stage, drive, &mut |p| {
            let r = progress(p);
            if r.is_break() {
                stopped = true;
            }
            r
        })?;
        self.simulated_s += ch.samples as f64 / self.fs;
        if let Some(budget) = plant.force_budget_n() {
            for w in force_budget_warnings(stage, &ch.actuator_force_n, budget) {
                self.warn(w);
            }
        }
        if stopped || ch.samples < drive.len() {
            self.interrupted = true;
        }
        Ok(ch)
    }

    /// [`Self::sim`], then the stage's channels into the recording (if any), placed on the
    /// timeline after the stages before it.
    pub(crate) fn sim_logged(
        &mut self,
        plant: &mut dyn Plant,
        stage: &str,
        drive: &DriveTrajectory,
        rec: Option<&Recorder>,
    ) -> Result<Channels, RunError> {
        let ch = self.sim(plant, stage, drive)?;
        let n = ch.samples.min(drive.len());
        if n == 0 {
            return Ok(ch);
        }
        let t0_s = self.simulated_s - ch.samples as f64 / self.fs;
        if let Some(rec) = rec {
            super::record::log_channels(rec, &ch, drive, self.fs, t0_s)?;
        }
        // A person standing on the platform stands through every recorded stage.
        if let Some(platform) = first_n(&ch.platform_accel_mps2, n) {
            let accel = super::exposure::StageAccels {
                platform,
                ankle: ch.ankle_accel_mps2.as_ref().and_then(|a| first_n(a, n)),
            };
            match super::exposure::assess_stage(stage, accel, self.fs, t0_s, rec)? {
                Ok(e) => self.exposure.push(e),
                Err(why) => self.warn(why),
            }
        }
        Ok(ch)
    }
}

/// The first `n` samples of each of three channels, or `None` when one is shorter.
fn first_n(a: &[Vec<f64>; 3], n: usize) -> Option<[&[f64]; 3]> {
    match a.each_ref().map(|v| v.get(..n)) {
        [Some(x), Some(y), Some(z)] => Some([x, y, z]),
        _ => None,
    }
}

pub(crate) fn scaled(d: f64, opts: &RunOptions) -> f64 {
    d * opts.duration_scale.unwrap_or(1.0)
}

/// Whole periods of `period_s` in `duration_s` (at least 1).
pub(crate) fn periods_in(duration_s: f64, period_s: f64) -> usize {
    ((duration_s / period_s).round() as usize).max(1)
}

pub(crate) fn slice3(x: &[Vec<f64>; 3], from: usize, to: usize) -> [Vec<f64>; 3] {
    std::array::from_fn(|i| x[i][from.min(x[i].len())..to.min(x[i].len())].to_vec())
}

/// Average the whole periods of a steady record into one period.
pub(crate) fn period_average(x: &[Vec<f64>; 3], period_len: usize) -> [Vec<f64>; 3] {
    std::array::from_fn(|i| {
        let n = x[i].len() / period_len;
        let mut out = vec![0.0; period_len];
        for p in 0..n {
            for (o, v) in out
                .iter_mut()
                .zip(&x[i][p * period_len..(p + 1) * period_len])
            {
                *o += v;
            }
        }
        if n > 0 {
            out.iter_mut().for_each(|o| *o /= n as f64);
        }
        out
    })
}

/// The spectrum averaging of the scenario's `[analysis]`: segments of `segment_s`, its window.
pub(crate) fn spectrum_avg(
    fs: f64,
    segment_s: f64,
    window: crate::scenario::SpectrumWindow,
) -> Result<Averaging, RunError> {
    let w = match window {
        crate::scenario::SpectrumWindow::Hann => Window::Hann,
        crate::scenario::SpectrumWindow::Rectangular => Window::Rectangular,
    };
    Ok(Averaging::from_seconds(segment_s, fs, w)?)
}

/// RMS of the chain forces over samples `from..to` of a stage's channels.
pub(crate) fn chain_forces(ch: &Channels, from: usize, to: usize) -> super::ChainForces {
    let rms3 = |v: &[Vec<f64>; 3]| -> Option<[f64; 3]> {
        let mut out = [0.0; 3];
        for (o, x) in out.iter_mut().zip(v) {
            *o = crate::signal::rms(x.get(from..to).filter(|s| !s.is_empty())?);
        }
        Some(out)
    };
    super::ChainForces {
        actuator_rms_n: rms3(&ch.actuator_force_n),
        link_axial_rms_n: rms3(&ch.link_axial_force_n),
    }
}

/// The stage's actuator forces against the drives' `[continuous, peak]` budget: the RMS over the
/// stage against the continuous force, the largest magnitude against the peak force.
pub(crate) fn force_budget_warnings(
    stage: &str,
    force_n: &[Vec<f64>; 3],
    [continuous_n, peak_n]: [f64; 2],
) -> Vec<String> {
    let mut out = Vec::new();
    for (i, f) in force_n.iter().enumerate().filter(|(_, f)| !f.is_empty()) {
        let rms = crate::signal::rms(f);
        let max = f.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        if rms > continuous_n {
            out.push(format!(
                "stage `{stage}`: actuator {} force RMS {rms:.0} N exceeds the drive's continuous {continuous_n:.0} N (nominal torque through the screw lead): the real motor would overheat; the twin's kinematic drive does not limit it",
                i + 1
            ));
        }
        if max > peak_n {
            out.push(format!(
                "stage `{stage}`: actuator {} peak force {max:.0} N exceeds the drive's peak {peak_n:.0} N (peak torque through the screw lead): the real drive would saturate; the twin's kinematic drive does not limit it",
                i + 1
            ));
        }
    }
    out
}
