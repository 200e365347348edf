//! The scenario runner: replays a thesis test (Ch. II–III) on a [`Plant`] — the rapier twin in
//! production, a linear model in tests — and hands back the thesis's tables, a report directory
//! and a Rerun recording.
//!
//! May use: [`crate::signal`] (targets, drive compensation, trajectories), [`crate::analysis`]
//! (spectra, H1, harmonics, metrics), [`crate::record`], [`crate::report`], [`crate::model`],
//! rustfft (band-limiting the compensation error).
//! It does not talk to rapier: the twin is reached through the [`Plant`] trait.
//!
//! What each excitation kind runs and reports:
//! - `multisine` (3.2.1): optional drive compensation (white-noise identification, regularised
//!   inverse, iterations on one period; the iterations correct the error inside the band only,
//!   per axis on the driven axes only, MIMO on all three, which cancels the crosstalk), then the
//!   full record; per axis: RMS (Table 11), mean
//!   quadratic error of the spectrum modulus in the band (Table 9), RMS above the band (Table 10),
//!   ±tolerance check (Fig. 47); with one driven axis, the crosstalk row (Tables 12–20).
//! - `white_noise` (3.1.2, Fig. 46): H1 modulus, phase and coherence per axis, the 3×3 FRF.
//! - `sine` (3.2.2a): per frequency, edge-accelerometer RMS differences (Tables 21–23) and the
//!   phase between opposite vertical edges (rocking).
//! - `stepped_sine` (3.2.2b): per step, 1X–4X at the centre (driven axis) and vertical on the
//!   three actuators, complex-averaged over 1 s segments, normalised by the centre's 1X.
//! - `design_sets` (2.2): delegated to [`Plant::design_forces`].
//!
//! With `output.plots`, the PNG figures of [`crate::report::figures`] are written too. A stopped
//! run (progress callback returned `Break`) starts no further stage and still writes its report,
//! marked incomplete, with the figures of what was measured.
//!
//! Spectra use segments of `analysis.segment_s` with a Hann window and the RMS ("power") average
//! of the segments' linear spectra; for the twin's periodic responses this equals the modulus of
//! the complex average the thesis names. Thesis comparisons come from [`crate::report::thesis`].

use super::{
    Axis as SAxis, CompensationMode, Excitation, LoadedScenario, MultisineSpec, ScenarioError,
    SineSpec, SteppedSineSpec, WhiteNoiseSpec,
};
use crate::analysis::{
    self, Averaging, SpectrumAverage, Window, band_rms, linear_spectrum, mean_quadratic_error,
    tolerance_check,
};
use crate::record::Recorder;
use crate::report::{self, Comparison, Table, thesis};
use crate::signal::{
    self, DriveTrajectory, PhaseKind, compensate, seeded_rng, thesis_stepped_sine_amplitude_mps2,
};
use nalgebra::Isometry3;
use serde::Serialize;
use std::ops::ControlFlow;
use std::path::PathBuf;
use thiserror::Error;

/// Errors of a run. Input errors are found before anything is simulated.
#[derive(Debug, Error)]
pub enum RunError {
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    #[error(transparent)]
    Model(#[from] crate::model::ModelError),
    #[error("signal: {0}")]
    Signal(#[from] crate::signal::SignalError),
    #[error("analysis: {0}")]
    Analysis(#[from] crate::analysis::AnalysisError),
    #[error("drive compensation: {0}")]
    Compensation(#[from] compensate::CompensationError),
    /// The trajectory leaves the machine's stroke, swing or workspace (bad input, exit 2).
    #[error("the scenario leaves the machine's limits: {source}")]
    Limits {
        #[source]
        source: BoxError,
    },
    /// The plant refused its configuration (a missing payload file, a compliant machine without
    /// `[compliance]`): bad input, exit 2. The plant's own typed error is kept as the source.
    #[error("{source}")]
    PlantInput {
        #[source]
        source: BoxError,
    },
    /// The plant failed while simulating (a defect or a diverged model, exit 1).
    #[error("simulation failed: {source}")]
    PlantFailed {
        #[source]
        source: BoxError,
    },
    /// The protocol has too little data to analyse (the run was stopped before one segment).
    #[error(
        "only {simulated_s:.2} s simulated after the lead-in: less than one {segment_s} s analysis segment"
    )]
    TooShort { simulated_s: f64, segment_s: f64 },
    /// The plant does not implement the 2.2 design-force study.
    #[error("this plant does not implement the 2.2 design-force study")]
    NoDesignForces,
    #[error(transparent)]
    Record(#[from] crate::record::RecordError),
    #[error(transparent)]
    Report(#[from] crate::report::ReportError),
}

impl RunError {
    /// True when the user's input is at fault (exit code 2 in the CLI).
    pub fn is_input(&self) -> bool {
        matches!(
            self,
            RunError::Scenario(_)
                | RunError::Model(_)
                | RunError::Limits { .. }
                | RunError::PlantInput { .. }
        )
    }

    /// The trajectory leaves the machine's limits (exit 2).
    pub fn limits(source: impl Into<BoxError>) -> Self {
        RunError::Limits {
            source: source.into(),
        }
    }

    /// The plant refused its configuration (exit 2).
    pub fn plant_input(source: impl Into<BoxError>) -> Self {
        RunError::PlantInput {
            source: source.into(),
        }
    }

    /// The plant failed while simulating (exit 1).
    pub fn plant_failed(source: impl Into<BoxError>) -> Self {
        RunError::PlantFailed {
            source: source.into(),
        }
    }
}

/// A plant's own error type, boxed: the runner does not know the plant's types (the plant
/// depends on the runner, not the reverse).
pub type BoxError = Box<dyn std::error::Error + Send + Sync + 'static>;

/// What a plant measures, at the trajectory's sampling rate.
#[derive(Debug, Clone, Default)]
pub struct Channels {
    /// Platform-centre triaxial accelerometer, X/Y/Z, m/s².
    pub platform_accel_mps2: [Vec<f64>; 3],
    /// Single-axis edge accelerometers by name (`X_y+`: X-axis accelerometer at the +y edge).
    pub edge_accel_mps2: Vec<(String, Vec<f64>)>,
    /// Vertical accelerometers on the three actuator carriages, m/s².
    pub actuator_accel_mps2: [Vec<f64>; 3],
    /// Actuator (slider) forces, N.
    pub actuator_force_n: [Vec<f64>; 3],
    /// Link axial forces (tension positive), N; empty when the plant has none.
    pub link_axial_force_n: [Vec<f64>; 3],
    /// Reaction at each slider-side cardan (on the cross, at the cardan centre) in the actuator
    /// frame (x radial, y tangential, z vertical): Fx, Fy, Fz in N, Mx, My, Mz in N·m; empty
    /// when the plant has none.
    pub cardan_reaction: [[Vec<f64>; 6]; 3],
    /// Slider set-points and measured positions, m.
    pub slider_setpoint_m: [Vec<f64>; 3],
    pub slider_position_m: [Vec<f64>; 3],
    /// Body poses for the recording, at `pose_rate_hz`: (URDF body name, poses).
    pub body_poses: Vec<(String, Vec<Isometry3<f64>>)>,
    pub pose_rate_hz: f64,
    /// Samples actually simulated (less than the trajectory when interrupted).
    pub samples: usize,
}

/// Progress of a simulation, for progress bars.
#[derive(Debug, Clone, Copy)]
pub struct Progress<'a> {
    pub stage: &'a str,
    pub sim_time_s: f64,
    pub total_s: f64,
}

/// Something that turns a commanded platform trajectory into measured channels.
pub trait Plant {
    /// Simulate `drive` from rest at home. `progress` is called regularly; returning
    /// `ControlFlow::Break` stops the simulation, which then returns the samples done so far.
    fn simulate(
        &mut self,
        stage: &str,
        drive: &DriveTrajectory,
        progress: &mut dyn FnMut(Progress) -> ControlFlow<()>,
    ) -> Result<Channels, RunError>;

    /// Solver and model settings, recorded in every result.
    fn settings(&self) -> serde_json::Value;

    /// The design-force study of 2.2 (`design_sets` excitation).
    fn design_forces(&mut self, _sets: usize, _seed: u64) -> Result<serde_json::Value, RunError> {
        Err(RunError::NoDesignForces)
    }

    /// Check a trajectory against the machine's hard limits before simulating it.
    fn check_limits(&self, _drive: &DriveTrajectory) -> Result<Vec<String>, RunError> {
        Ok(Vec::new())
    }
}

/// |H1| a drive FRF must exceed above 20 Hz to count as a resonance (Fig. 46: the horizontal
/// axes peak well above 1 at 47 Hz).
pub const RESONANCE_MIN_GAIN: f64 = 1.1;

/// Opposite vertical edges' phase is reported only where both amplitudes exceed this fraction
/// of the drive amplitude.
pub const ROCKING_MIN_FRACTION: f64 = 1e-3;

/// Per-axis figures of a multisine run.
#[derive(Debug, Clone, Serialize)]
pub struct AxisFigures {
    pub axis: String,
    pub target_rms_mps2: f64,
    pub rms_mps2: f64,
    pub mqe_mmps2: f64,
    pub rms_above_band_mmps2: f64,
    pub bins_out_of_tolerance: usize,
    pub out_of_tolerance_hz: Vec<f64>,
    /// Averaged linear spectrum of the measured platform acceleration (RMS per bin), m/s².
    pub spectrum_freq_hz: Vec<f64>,
    pub spectrum_mps2: Vec<f64>,
    /// Same for the target (reference) signal, m/s².
    pub reference_mps2: Vec<f64>,
}

/// One compensation iteration's error.
#[derive(Debug, Clone, Serialize)]
pub struct IterationError {
    pub iteration: usize,
    /// RMS of (target − measured) over one steady period, per axis, m/s².
    pub rms_error_mps2: [f64; 3],
}

/// The results of a run, by kind.
#[derive(Debug, Clone, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Results {
    Multisine {
        axes: Vec<AxisFigures>,
        crosstalk: Option<analysis::CrosstalkRow>,
        compensation: Vec<IterationError>,
    },
    WhiteNoise {
        freq_hz: Vec<f64>,
        h1_modulus: [Vec<f64>; 3],
        h1_phase_deg: [Vec<f64>; 3],
        coherence: [Vec<f64>; 3],
        /// Frequency of the largest |H1| above 20 Hz per axis.
        peak_freq_hz: [f64; 3],
    },
    Sine {
        steps: Vec<SineStepResult>,
    },
    SteppedSine {
        steps: Vec<SteppedStepResult>,
    },
    DesignForces {
        study: serde_json::Value,
    },
}

/// One frequency of a sine test.
#[derive(Debug, Clone, Serialize)]
pub struct SineStepResult {
    pub axis: String,
    pub freq_hz: f64,
    pub rms_differences: Vec<analysis::RmsDifference>,
    pub vertical_edge_phase: Vec<(String, analysis::PhaseDifference)>,
}

/// One step of a stepped sine.
#[derive(Debug, Clone, Serialize)]
pub struct SteppedStepResult {
    pub axis: String,
    pub freq_hz: f64,
    pub amplitude_mps2: f64,
    /// Centre, driven axis: 1X..nX divided by the centre's 1X.
    pub centre: Vec<f64>,
    /// Actuators 1–3, vertical: 1X..nX divided by the centre's 1X.
    pub actuators: [Vec<f64>; 3],
}

/// The report of one run (written as `report.json`).
#[derive(Debug, Clone, Serialize)]
pub struct RunReport {
    pub scenario: String,
    pub thesis: String,
    pub seed: u64,
    /// False when the run was interrupted: the figures cover what was simulated.
    pub complete: bool,
    pub plant: serde_json::Value,
    pub fs_hz: f64,
    pub simulated_s: f64,
    pub wall_time_s: f64,
    pub warnings: Vec<String>,
    pub results: Results,
    pub comparisons: Vec<Comparison>,
    pub outputs: Vec<String>,
}

/// Options of a run from the CLI.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Override the report directory.
    pub out_dir: Option<PathBuf>,
    /// Scale every duration of the scenario (quick looks and tests), 0 < scale ≤ 1.
    pub duration_scale: Option<f64>,
}

struct Ctx<'a> {
    scenario: &'a LoadedScenario,
    fs: f64,
    progress: &'a mut dyn FnMut(Progress) -> ControlFlow<()>,
    interrupted: bool,
    simulated_s: f64,
    warnings: Vec<String>,
}

impl Ctx<'_> {
    fn sim(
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
        for w in plant.check_limits(drive)? {
            if !self.warnings.contains(&w) {
                self.warnings.push(w);
            }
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
        if stopped || ch.samples < drive.len() {
            self.interrupted = true;
        }
        Ok(ch)
    }

    /// [`Self::sim`], then the stage's channels into the recording (if any), placed on the
    /// timeline after the stages before it.
    fn sim_logged(
        &mut self,
        plant: &mut dyn Plant,
        stage: &str,
        drive: &DriveTrajectory,
        rec: Option<&Recorder>,
    ) -> Result<Channels, RunError> {
        let ch = self.sim(plant, stage, drive)?;
        if let Some(rec) = rec
            && ch.samples > 0
        {
            let t0_s = self.simulated_s - ch.samples as f64 / self.fs;
            log_channels(rec, &ch, drive, self.fs, t0_s)?;
        }
        Ok(ch)
    }
}

fn scaled(d: f64, opts: &RunOptions) -> f64 {
    d * opts.duration_scale.unwrap_or(1.0)
}

/// Whole periods of `period_s` in `duration_s` (at least 1).
fn periods_in(duration_s: f64, period_s: f64) -> usize {
    ((duration_s / period_s).round() as usize).max(1)
}

fn slice3(x: &[Vec<f64>; 3], from: usize, to: usize) -> [Vec<f64>; 3] {
    std::array::from_fn(|i| x[i][from.min(x[i].len())..to.min(x[i].len())].to_vec())
}

/// Average the whole periods of a steady record into one period.
fn period_average(x: &[Vec<f64>; 3], period_len: usize) -> [Vec<f64>; 3] {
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

fn multisine_period(spec: &MultisineSpec, fs: f64, seed: u64) -> Result<[Vec<f64>; 3], RunError> {
    let period = spec.period_s.unwrap_or(spec.duration_s);
    let n = signal::sample_count(period, fs)?;
    let mut out: [Vec<f64>; 3] = std::array::from_fn(|_| vec![0.0; n]);
    for a in &spec.axes {
        let ms = signal::multisine(
            &signal::MultisineSpec {
                f_lo_hz: spec.band_hz[0],
                f_hi_hz: spec.band_hz[1],
                duration_s: period,
                fs_hz: fs,
                amplitude_mps2: 1.0,
                phases: if spec.schroeder {
                    PhaseKind::Schroeder
                } else {
                    PhaseKind::Random
                },
                target_rms_mps2: Some(spec.rms_mps2),
            },
            &mut seeded_rng(seed, a.index() as u64),
        )?;
        out[a.index()] = ms.accel_mps2;
    }
    Ok(out)
}

/// What the compensation update may correct: `measured` with its error against `target` kept
/// only inside `band_hz` and on the axes in `correct`; elsewhere the target itself (zero error).
///
/// Why: outside the identified band the regularised inverse is the identity, so an error left
/// there (the harmonics the machine makes above the band) would be added to the drive at every
/// iteration and grow the error instead of lowering it; and in per-axis mode an undriven axis
/// must keep a zero drive (the thesis's single-axis crosstalk tests), not be driven to cancel
/// the crosstalk (that is what MIMO compensation is for).
fn correctable(
    target: &[Vec<f64>; 3],
    measured: &[Vec<f64>; 3],
    fs: f64,
    band_hz: [f64; 2],
    correct: [bool; 3],
) -> [Vec<f64>; 3] {
    use rustfft::{FftPlanner, num_complex::Complex64};
    let n = target[0].len();
    let mut planner = FftPlanner::new();
    let (fwd, inv) = (planner.plan_fft_forward(n), planner.plan_fft_inverse(n));
    std::array::from_fn(|i| {
        if !correct[i] {
            return target[i].clone();
        }
        let mut e: Vec<Complex64> = target[i]
            .iter()
            .zip(&measured[i])
            .map(|(t, m)| Complex64::new(m - t, 0.0))
            .collect();
        fwd.process(&mut e);
        for (k, c) in e.iter_mut().enumerate() {
            // Bin k and its mirror n − k share the frequency min(k, n − k) · fs / n.
            let f = k.min(n - k) as f64 * fs / n as f64;
            if k == 0 || f < band_hz[0] - 1e-9 || f > band_hz[1] + 1e-9 {
                *c = Complex64::new(0.0, 0.0);
            }
        }
        inv.process(&mut e);
        target[i]
            .iter()
            .zip(&e)
            .map(|(t, c)| t + c.re / n as f64)
            .collect()
    })
}

fn compensation(
    ctx: &mut Ctx,
    plant: &mut dyn Plant,
    target: &[Vec<f64>; 3],
    band_hz: [f64; 2],
    driven: &[SAxis],
    seed: u64,
    opts: &RunOptions,
) -> Result<([Vec<f64>; 3], Vec<IterationError>), RunError> {
    let c = &ctx.scenario.scenario.compensation;
    let mode = match c.mode {
        CompensationMode::None => return Ok((target.clone(), Vec::new())),
        CompensationMode::PerAxis => compensate::Mode::PerAxis,
        CompensationMode::Mimo => compensate::Mode::Mimo,
    };
    let fs = ctx.fs;
    let n = target[0].len();
    let period_s = n as f64 / fs;
    // Identification: independent white noise on the three axes over the band (+10 %), in
    // records of whole target periods so that the FRF's bins fall on the multisine's lines.
    // Never fewer than 8 periods, even when durations are scaled down: the 3×3 H1 needs several
    // averages (`compensate::MIN_IDENTIFICATION_SEGMENTS`).
    let ident_periods = periods_in(scaled(c.identification_s, opts), period_s).max(8);
    let ident_s = period_s * ident_periods as f64;
    let hi = (band_hz[1] * 1.1).min(0.45 * fs);
    let lo = (band_hz[0] * 0.5).max(1.0 / period_s);
    let mut noise: [Vec<f64>; 3] = Default::default();
    for (i, ch) in noise.iter_mut().enumerate() {
        *ch = signal::band_limited_white_noise(
            &signal::WhiteNoiseSpec {
                f_lo_hz: lo,
                f_hi_hz: hi,
                duration_s: ident_s,
                fs_hz: fs,
                rms_mps2: 1.0,
            },
            &mut seeded_rng(seed ^ 0x1de7, i as u64),
        )?;
    }
    let drive = DriveTrajectory::with_lead_in(&noise, fs, fs.round() as usize, 1)?;
    let ch = ctx.sim(plant, "identification", &drive)?;
    if ctx.interrupted {
        return Ok((target.clone(), Vec::new()));
    }
    let cmd = slice3(&drive.accel_mps2, drive.lead_in_len, drive.len());
    let resp = slice3(&ch.platform_accel_mps2, drive.lead_in_len, drive.len());
    let frf = compensate::identify(&cmd, &resp, fs, &Averaging::new(n, Window::Hann), [lo, hi])?;
    let mut d = compensate::prefilter(target, fs, &frf, mode, c.regularisation)?;
    let correct: [bool; 3] = std::array::from_fn(|i| {
        mode == compensate::Mode::Mimo || driven.iter().any(|a| a.index() == i)
    });
    let mut history = Vec::new();
    for it in 0..=c.iterations {
        let traj = DriveTrajectory::from_periodic(&d, fs, 1, 2)?;
        let ch = ctx.sim(plant, &format!("compensation {it}"), &traj)?;
        if ctx.interrupted {
            break;
        }
        let m = period_average(
            &slice3(&ch.platform_accel_mps2, traj.lead_in_len + n, traj.len()),
            n,
        );
        history.push(IterationError {
            iteration: it,
            rms_error_mps2: compensate::rms_error(target, &m),
        });
        if it < c.iterations {
            let m = correctable(target, &m, fs, band_hz, correct);
            d = compensate::update(&d, target, &m, fs, &frf, mode, c.regularisation)?;
        }
    }
    Ok((d, history))
}

fn spectrum_avg(
    fs: f64,
    segment_s: f64,
    window: super::SpectrumWindow,
) -> Result<Averaging, RunError> {
    let w = match window {
        super::SpectrumWindow::Hann => Window::Hann,
        super::SpectrumWindow::Rectangular => Window::Rectangular,
    };
    Ok(Averaging::from_seconds(segment_s, fs, w)?)
}

fn run_multisine(
    ctx: &mut Ctx,
    plant: &mut dyn Plant,
    spec: &MultisineSpec,
    opts: &RunOptions,
    rec: Option<&Recorder>,
) -> Result<(Results, Vec<Comparison>), RunError> {
    let s = &ctx.scenario.scenario;
    let fs = ctx.fs;
    let target = multisine_period(spec, fs, s.scenario.seed)?;
    let (drive_period, history) = compensation(
        ctx,
        plant,
        &target,
        spec.band_hz,
        &spec.axes,
        s.scenario.seed,
        opts,
    )?;
    if ctx.interrupted {
        // Stopped before the measurement: report what exists (the compensation history).
        return Ok((
            Results::Multisine {
                axes: Vec::new(),
                crosstalk: None,
                compensation: history,
            },
            Vec::new(),
        ));
    }
    let n = target[0].len();
    let period_s = n as f64 / fs;
    let repeats = periods_in(scaled(spec.duration_s, opts), period_s);
    let traj = DriveTrajectory::from_periodic(&drive_period, fs, 1, repeats)?;
    let ch = ctx.sim_logged(plant, "measurement", &traj, rec)?;
    let done = ch.samples.min(traj.len());
    let seg = (s.analysis.segment_s * fs).round() as usize;
    // Whole segments of the steady part.
    let steady_len = done.saturating_sub(traj.lead_in_len) / seg * seg;
    let measured = slice3(
        &ch.platform_accel_mps2,
        traj.lead_in_len,
        traj.lead_in_len + steady_len,
    );
    let reference: [Vec<f64>; 3] =
        std::array::from_fn(|i| target[i].iter().cycle().take(steady_len).copied().collect());
    if steady_len < seg && ctx.interrupted {
        return Ok((
            Results::Multisine {
                axes: Vec::new(),
                crosstalk: None,
                compensation: history,
            },
            Vec::new(),
        ));
    }
    if steady_len < seg && ctx.interrupted {
        // Stopped before one analysis segment was measured: an incomplete report with what
        // there is (the compensation history), not a failure.
        return Ok((
            Results::Multisine {
                axes: Vec::new(),
                crosstalk: None,
                compensation: history,
            },
            Vec::new(),
        ));
    }
    if steady_len < seg {
        return Err(RunError::TooShort {
            simulated_s: steady_len as f64 / fs,
            segment_s: s.analysis.segment_s,
        });
    }
    let avg = spectrum_avg(fs, s.analysis.segment_s, s.analysis.window)?;
    let band = s.analysis.band_hz.unwrap_or(spec.band_hz);
    let mut axes = Vec::new();
    for a in SAxis::ALL {
        let i = a.index();
        let ms = linear_spectrum(&measured[i], fs, &avg, SpectrumAverage::Power)?;
        let rs = linear_spectrum(&reference[i], fs, &avg, SpectrumAverage::Power)?;
        let driven = spec.axes.contains(&a);
        let (mqe, tol) = if driven {
            let mqe = mean_quadratic_error(&ms, &rs, band[0], band[1])?;
            let tol = tolerance_check(&ms, &rs, band[0], band[1], s.analysis.tolerance_db)?;
            (mqe, Some(tol))
        } else {
            (f64::NAN, None)
        };
        let above = band_rms(
            &measured[i],
            fs,
            band[1] * (1.0 + 1e-9) + 0.5 * fs / seg as f64,
            0.5 * fs,
        )?;
        if let Some(rec) = rec {
            rec.log_spectrum(
                &format!("spectra/platform/accel_{}", a.lower()),
                &ms.freq_hz,
                &ms.rms,
            )?;
            rec.log_spectrum(
                &format!("spectra/target/accel_{}", a.lower()),
                &rs.freq_hz,
                &rs.rms,
            )?;
        }
        axes.push(AxisFigures {
            axis: a.lower().into(),
            target_rms_mps2: signal::rms(&reference[i]),
            rms_mps2: signal::rms(&measured[i]),
            mqe_mmps2: mqe * 1e3,
            rms_above_band_mmps2: above * 1e3,
            bins_out_of_tolerance: tol.as_ref().map_or(0, |t| t.out_of_tolerance.len()),
            out_of_tolerance_hz: tol
                .map(|t| t.out_of_tolerance.iter().map(|o| o.freq_hz).collect())
                .unwrap_or_default(),
            spectrum_freq_hz: ms.freq_hz.clone(),
            spectrum_mps2: ms.rms.clone(),
            reference_mps2: rs.rms.clone(),
        });
    }
    let crosstalk = if spec.axes.len() == 1 {
        let m = signal::ThreeAxisSignal::new(
            fs,
            measured[0].clone(),
            measured[1].clone(),
            measured[2].clone(),
        )?;
        Some(analysis::crosstalk_row(
            spec.axes[0],
            spec.rms_mps2,
            &m,
            None,
        )?)
    } else {
        None
    };
    let comparisons = multisine_comparisons(ctx.scenario, spec, &axes, crosstalk.as_ref());
    Ok((
        Results::Multisine {
            axes,
            crosstalk,
            compensation: history,
        },
        comparisons,
    ))
}

fn loaded(ls: &LoadedScenario) -> bool {
    !matches!(ls.scenario.payload, super::Payload::None)
}

fn multisine_comparisons(
    ls: &LoadedScenario,
    spec: &MultisineSpec,
    axes: &[AxisFigures],
    crosstalk: Option<&analysis::CrosstalkRow>,
) -> Vec<Comparison> {
    let mut out = Vec::new();
    let names = ["X", "Y", "Z"];
    let band = ls.scenario.analysis.band_hz.unwrap_or(spec.band_hz);
    let all3 = spec.axes.len() == 3 && (spec.rms_mps2 - 1.0).abs() < 1e-12;
    if all3 && (band[1] - 100.0).abs() < 1e-9 {
        let (mqe, above, rms) = if loaded(ls) {
            (
                thesis::MQE_1_100_LOADED_MMPS2,
                thesis::RMS_ABOVE_100_LOADED_MMPS2,
                thesis::RMS_LOADED_MPS2,
            )
        } else {
            (
                thesis::MQE_1_100_UNLOADED_MMPS2,
                thesis::RMS_ABOVE_100_UNLOADED_MMPS2,
                thesis::RMS_UNLOADED_MPS2,
            )
        };
        for i in 0..3 {
            out.push(Comparison {
                quantity: format!("Table 9 MQE 1–100 Hz {}", names[i]),
                unit: "mm/s²".into(),
                thesis: mqe[i],
                twin: axes[i].mqe_mmps2,
                tolerance: None,
            });
            out.push(Comparison {
                quantity: format!("Table 10 RMS > 100 Hz {}", names[i]),
                unit: "mm/s²".into(),
                thesis: above[i],
                twin: axes[i].rms_above_band_mmps2,
                tolerance: None,
            });
            out.push(Comparison {
                quantity: format!("Table 11 RMS {}", names[i]),
                unit: "m/s²".into(),
                thesis: rms[i],
                twin: axes[i].rms_mps2,
                tolerance: None,
            });
        }
    }
    if all3 && (band[1] - 80.0).abs() < 1e-9 {
        let mean = axes.iter().map(|a| a.mqe_mmps2).sum::<f64>() / 3.0;
        out.push(Comparison {
            quantity: "MQE 1–80 Hz, mean of X, Y, Z".into(),
            unit: "mm/s²".into(),
            thesis: if loaded(ls) {
                thesis::MQE_1_80_LOADED_MEAN_MMPS2
            } else {
                thesis::MQE_1_80_UNLOADED_MEAN_MMPS2
            },
            twin: mean,
            tolerance: None,
        });
    }
    if let Some(c) = crosstalk {
        let level = spec.rms_mps2.round() as usize;
        if (1..=3).contains(&level) && (spec.rms_mps2 - level as f64).abs() < 1e-12 {
            let d = spec.axes[0].index();
            for i in 0..3 {
                out.push(Comparison {
                    quantity: format!(
                        "Tables 12–20: {} driven at {level} m/s², RMS {}",
                        names[d], names[i]
                    ),
                    unit: "m/s²".into(),
                    thesis: thesis::CROSSTALK_MPS2[d][level - 1][i],
                    twin: c.measured_rms_mps2[i],
                    tolerance: None,
                });
            }
        }
    }
    out
}

fn run_white_noise(
    ctx: &mut Ctx,
    plant: &mut dyn Plant,
    spec: &WhiteNoiseSpec,
    opts: &RunOptions,
    rec: Option<&Recorder>,
) -> Result<(Results, Vec<Comparison>), RunError> {
    let s = &ctx.scenario.scenario;
    let fs = ctx.fs;
    let seg_s = s.analysis.segment_s;
    let dur = seg_s * periods_in(scaled(spec.duration_s, opts), seg_s) as f64;
    let mut noise: [Vec<f64>; 3] = std::array::from_fn(|_| Vec::new());
    for a in SAxis::ALL {
        noise[a.index()] = if spec.axes.contains(&a) {
            signal::band_limited_white_noise(
                &signal::WhiteNoiseSpec {
                    f_lo_hz: spec.band_hz[0],
                    f_hi_hz: spec.band_hz[1],
                    duration_s: dur,
                    fs_hz: fs,
                    rms_mps2: spec.rms_mps2,
                },
                &mut seeded_rng(s.scenario.seed, a.index() as u64),
            )?
        } else {
            vec![0.0; signal::sample_count(dur, fs)?]
        };
    }
    let traj = DriveTrajectory::with_lead_in(&noise, fs, fs.round() as usize, 1)?;
    let ch = ctx.sim_logged(plant, "white noise", &traj, rec)?;
    let seg = (seg_s * fs).round() as usize;
    let done = ch.samples.min(traj.len());
    let steady = done.saturating_sub(traj.lead_in_len) / seg * seg;
    if steady < seg && ctx.interrupted {
        // Stopped before one analysis segment: an incomplete report without FRF.
        return Ok((
            Results::WhiteNoise {
                freq_hz: Vec::new(),
                h1_modulus: Default::default(),
                h1_phase_deg: Default::default(),
                coherence: Default::default(),
                peak_freq_hz: [f64::NAN; 3],
            },
            Vec::new(),
        ));
    }
    if steady < seg {
        return Err(RunError::TooShort {
            simulated_s: steady as f64 / fs,
            segment_s: s.analysis.segment_s,
        });
    }
    let cmd = slice3(
        &traj.accel_mps2,
        traj.lead_in_len,
        traj.lead_in_len + steady,
    );
    let resp = slice3(
        &ch.platform_accel_mps2,
        traj.lead_in_len,
        traj.lead_in_len + steady,
    );
    let avg = Averaging::new(seg, Window::Hann);
    let mut h1_modulus: [Vec<f64>; 3] = Default::default();
    let mut h1_phase_deg: [Vec<f64>; 3] = Default::default();
    let mut coherence: [Vec<f64>; 3] = Default::default();
    let mut freq_hz = Vec::new();
    let mut peak = [f64::NAN; 3];
    for a in &spec.axes {
        let i = a.index();
        let f = analysis::frf_h1(&cmd[i], &resp[i], fs, &avg)?;
        freq_hz = f.freq_hz.clone();
        h1_modulus[i] = f.h1_magnitude();
        h1_phase_deg[i] = f.h1_phase_deg();
        coherence[i] = f.coherence.clone();
        let mut best = (0.0, f64::NAN);
        for (k, fr) in f.freq_hz.iter().enumerate() {
            if *fr > 20.0 && *fr <= spec.band_hz[1] && h1_modulus[i][k] > best.0 {
                best = (h1_modulus[i][k], *fr);
            }
        }
        // A resonance is a peak that rises clearly above the flat (ideal) response; a twin that
        // tracks ideally has none, and its largest |H1| is then just numerical noise.
        peak[i] = if best.0 > RESONANCE_MIN_GAIN {
            best.1
        } else {
            f64::NAN
        };
        if let Some(rec) = rec {
            rec.log_spectrum(
                &format!("spectra/frf/h1_modulus_{}", a.lower()),
                &freq_hz,
                &h1_modulus[i],
            )?;
            rec.log_spectrum(
                &format!("spectra/frf/coherence_{}", a.lower()),
                &freq_hz,
                &coherence[i],
            )?;
        }
    }
    let mut comparisons = Vec::new();
    for a in [SAxis::X, SAxis::Y] {
        if spec.axes.contains(&a) {
            comparisons.push(Comparison {
                quantity: format!(
                    "Fig. 46 horizontal resonance ({})",
                    a.lower().to_uppercase()
                ),
                unit: "Hz".into(),
                thesis: thesis::DRIVE_FRF_HORIZONTAL_RESONANCE_HZ,
                twin: peak[a.index()],
                tolerance: None,
            });
        }
    }
    Ok((
        Results::WhiteNoise {
            freq_hz,
            h1_modulus,
            h1_phase_deg,
            coherence,
            peak_freq_hz: peak,
        },
        comparisons,
    ))
}

fn sine_period(
    fs: f64,
    freq_hz: f64,
    amp_peak: f64,
    axis: usize,
    duration_s: f64,
) -> Result<[Vec<f64>; 3], RunError> {
    let n = signal::sample_count(duration_s, fs)?;
    let mut out: [Vec<f64>; 3] = std::array::from_fn(|_| vec![0.0; n]);
    out[axis] = (0..n)
        .map(|k| amp_peak * (std::f64::consts::TAU * freq_hz * k as f64 / fs).sin())
        .collect();
    Ok(out)
}

fn run_sine(
    ctx: &mut Ctx,
    plant: &mut dyn Plant,
    spec: &SineSpec,
    opts: &RunOptions,
    rec: Option<&Recorder>,
) -> Result<(Results, Vec<Comparison>), RunError> {
    let fs = ctx.fs;
    let mut steps = Vec::new();
    let mut comparisons = Vec::new();
    for a in &spec.axes {
        for &f in &spec.freq_hz {
            // Whole cycles in whole samples: round the duration to a whole number of seconds
            // and cycles (the thesis's 5–20 Hz in 10 s satisfy both).
            let dur = scaled(spec.duration_s, opts).round().max(1.0);
            // One 1 s period (integer cycles for integer-Hz sines), faded in over one period,
            // then repeated for the test duration.
            let per = sine_period(
                fs,
                f,
                spec.rms_mps2 * std::f64::consts::SQRT_2,
                a.index(),
                1.0,
            )?;
            let traj = DriveTrajectory::from_periodic(&per, fs, 1, dur as usize)?;
            let ch = ctx.sim_logged(plant, &format!("sine {} {f} Hz", a.lower()), &traj, rec)?;
            if ctx.interrupted {
                break;
            }
            let from = traj.lead_in_len;
            let to = ch.samples.min(traj.len());
            let centre = &ch.platform_accel_mps2[a.index()][from..to];
            let prefix = a.lower().to_uppercase();
            let chans: Vec<(&str, &[f64])> = ch
                .edge_accel_mps2
                .iter()
                .filter(|(n, _)| n.starts_with(&prefix))
                .map(|(n, v)| (n.as_str(), &v[from..to]))
                .collect();
            let diffs = if chans.is_empty() {
                Vec::new()
            } else {
                analysis::rms_differences_pct(centre, &chans)?
            };
            let mut phases = Vec::new();
            for (p, m) in [("Z_x+", "Z_x-"), ("Z_y+", "Z_y-")] {
                let get = |n: &str| {
                    ch.edge_accel_mps2
                        .iter()
                        .find(|(k, _)| k == n)
                        .map(|(_, v)| &v[from..to])
                };
                if let (Some(pa), Some(pb)) = (get(p), get(m)) {
                    let d = analysis::phase_difference(pa, pb, fs, f)?;
                    // A phase is only defined for a motion that exists: below 1e-3 of the drive
                    // amplitude (numerical noise of an ideal machine) it is not reported.
                    let floor = ROCKING_MIN_FRACTION * spec.rms_mps2 * std::f64::consts::SQRT_2;
                    if d.amplitude_a >= floor && d.amplitude_b >= floor {
                        phases.push((format!("{p} vs {m}"), d));
                    }
                }
            }
            if let Some(row) = thesis::EDGE_FREQS_HZ
                .iter()
                .position(|x| (x - f).abs() < 1e-9)
            {
                for d in &diffs {
                    if let Some(col) = thesis::EDGE_CHANNELS.iter().position(|c| *c == d.channel) {
                        comparisons.push(Comparison {
                            quantity: format!("Tables 21–23 {} at {f} Hz", d.channel),
                            unit: "%".into(),
                            thesis: thesis::EDGE_DIFF_PCT[row][col],
                            twin: d.difference_pct,
                            tolerance: None,
                        });
                    }
                }
            }
            steps.push(SineStepResult {
                axis: a.lower().into(),
                freq_hz: f,
                rms_differences: diffs,
                vertical_edge_phase: phases,
            });
        }
    }
    Ok((Results::Sine { steps }, comparisons))
}

fn run_stepped(
    ctx: &mut Ctx,
    plant: &mut dyn Plant,
    spec: &SteppedSineSpec,
    opts: &RunOptions,
    rec: Option<&Recorder>,
) -> Result<(Results, Vec<Comparison>), RunError> {
    let fs = ctx.fs;
    let orders = ctx.scenario.scenario.analysis.harmonics;
    let seg = fs as usize; // 1 s segments (thesis): integer periods for integer-Hz steps
    let n_steps =
        ((spec.freq_to_hz - spec.freq_from_hz) / spec.freq_step_hz + 1e-9).floor() as usize + 1;
    let mut steps = Vec::new();
    let mut comparisons = Vec::new();
    for a in &spec.axes {
        let mut max3 = (0.0f64, f64::NAN);
        for k in 0..n_steps {
            let f = spec.freq_from_hz + k as f64 * spec.freq_step_hz;
            let mut amp = spec.amplitude_mps2;
            for r in &spec.reductions {
                if (r[0] - f).abs() < 1e-9 {
                    amp = amp.min(r[1]);
                }
            }
            if spec.reductions.is_empty() {
                amp = thesis_stepped_sine_amplitude_mps2(f, amp);
            }
            let settle = scaled(spec.settle_s, opts).ceil().max(1.0) as usize;
            let measure = scaled(spec.measure_s, opts).round().max(1.0) as usize;
            // The thesis's stepped-sine levels are amplitudes (peak), as in `signal::sine`.
            let per = sine_period(fs, f, amp, a.index(), 1.0)?;
            let traj = DriveTrajectory::from_periodic(&per, fs, settle, measure)?;
            let ch = ctx.sim_logged(
                plant,
                &format!("stepped sine {} {f} Hz", a.lower()),
                &traj,
                rec,
            )?;
            if ctx.interrupted {
                break;
            }
            let from = traj.lead_in_len;
            let to = from + (ch.samples.min(traj.len()) - from) / seg * seg;
            let centre = analysis::harmonics(
                &ch.platform_accel_mps2[a.index()][from..to],
                fs,
                f,
                seg,
                orders,
            )?;
            let c = centre.normalised_by(&centre)?;
            let mut act: [Vec<f64>; 3] = Default::default();
            for (i, a_i) in act.iter_mut().enumerate() {
                *a_i =
                    analysis::harmonics(&ch.actuator_accel_mps2[i][from..to], fs, f, seg, orders)?
                        .normalised_by(&centre)?;
            }
            if c.len() >= 3 && c[2] > max3.0 {
                max3 = (c[2], f);
            }
            steps.push(SteppedStepResult {
                axis: a.lower().into(),
                freq_hz: f,
                amplitude_mps2: amp,
                centre: c,
                actuators: act,
            });
        }
        let level = if (spec.amplitude_mps2 - 1.0).abs() < 1e-9 {
            Some(0)
        } else if (spec.amplitude_mps2 - 5.0).abs() < 1e-9 {
            Some(1)
        } else {
            None
        };
        if let Some(l) = level {
            let (r, fr) = thesis::STEPPED_SINE_MAX_3X[a.index()][l];
            comparisons.push(Comparison {
                quantity: format!(
                    "3.2.2b max 3X/1X {} at {} m/s²",
                    a.lower().to_uppercase(),
                    spec.amplitude_mps2
                ),
                unit: "".into(),
                thesis: r,
                twin: max3.0,
                tolerance: None,
            });
            comparisons.push(Comparison {
                quantity: format!(
                    "3.2.2b frequency of max 3X {} at {} m/s²",
                    a.lower().to_uppercase(),
                    spec.amplitude_mps2
                ),
                unit: "Hz".into(),
                thesis: fr,
                twin: max3.1,
                tolerance: None,
            });
        }
    }
    Ok((Results::SteppedSine { steps }, comparisons))
}

/// Log a simulated stretch: target and measured platform acceleration, slider set-points,
/// positions and forces, actuator accelerations, body poses.
fn log_channels(
    rec: &Recorder,
    ch: &Channels,
    traj: &DriveTrajectory,
    fs: f64,
    t0_s: f64,
) -> Result<(), RunError> {
    let n = ch.samples.min(traj.len());
    // Stages follow each other on the timeline: each starts where the previous ended.
    let t: Vec<f64> = (0..n).map(|k| t0_s + k as f64 / fs).collect();
    for (i, a) in ["x", "y", "z"].iter().enumerate() {
        rec.log_series(
            &format!("signals/target/accel_{a}"),
            &format!("target {a}"),
            &t,
            &traj.accel_mps2[i][..n],
        )?;
        if ch.platform_accel_mps2[i].len() >= n {
            rec.log_series(
                &format!("signals/platform/accel_{a}"),
                &format!("platform {a}"),
                &t,
                &ch.platform_accel_mps2[i][..n],
            )?;
        }
    }
    const CARDAN: [&str; 6] = ["fx", "fy", "fz", "mx", "my", "mz"];
    for i in 0..3 {
        let k = i + 1;
        // Per chain: (group, channel, label channel, samples); a channel the plant does not
        // provide (shorter than the run) is skipped.
        let mut chain: Vec<(&str, &str, &str, &Vec<f64>)> = vec![
            ("slider", "setpoint", "setpoint", &ch.slider_setpoint_m[i]),
            ("slider", "position", "position", &ch.slider_position_m[i]),
            ("slider", "force", "force", &ch.actuator_force_n[i]),
            ("slider", "accel", "accel", &ch.actuator_accel_mps2[i]),
            (
                "link",
                "axial_force",
                "axial force",
                &ch.link_axial_force_n[i],
            ),
        ];
        for (c, name) in CARDAN.iter().enumerate() {
            chain.push(("cardan", name, name, &ch.cardan_reaction[i][c]));
        }
        for (group, name, label, v) in chain {
            if v.len() >= n {
                rec.log_series(
                    &format!("signals/{group}/{k}/{name}"),
                    &format!("{group} {k} {label}"),
                    &t,
                    &v[..n],
                )?;
            }
        }
    }
    for (name, v) in &ch.edge_accel_mps2 {
        if v.len() >= n {
            let safe = name.replace('+', "p").replace('-', "m");
            rec.log_series(&format!("signals/edge/{safe}"), name, &t, &v[..n])?;
        }
    }
    if ch.pose_rate_hz > 0.0 {
        for (body, poses) in &ch.body_poses {
            // The plant records its first pose one pose interval after t = 0.
            let tp: Vec<f64> = (0..poses.len())
                .map(|k| t0_s + (k + 1) as f64 / ch.pose_rate_hz)
                .collect();
            let entity = if body.starts_with("payload/") {
                // Payload segments have no URDF visuals: draw each as a marker that moves with
                // its frame (logged static once; re-logging the same static data is harmless).
                rec.log_marker(&format!("{body}/marker"), 0.012, [0.9, 0.3, 0.3, 1.0])?;
                body.clone()
            } else {
                format!("machine/{body}")
            };
            rec.log_poses(&entity, &tp, poses)?;
        }
    }
    Ok(())
}

/// Run a loaded scenario on a plant, write the report directory (`report.json`, CSV tables,
/// `comparison.md`) and, if asked, the `.rrd`. Input errors are raised before simulating.
pub fn run(
    scenario: &LoadedScenario,
    plant: &mut dyn Plant,
    machine: Option<&crate::model::Machine>,
    opts: &RunOptions,
    progress: &mut dyn FnMut(Progress) -> ControlFlow<()>,
) -> Result<RunReport, RunError> {
    if let Some(sc) = opts.duration_scale
        && !(sc.is_finite() && sc > 0.0 && sc <= 1.0)
    {
        return Err(RunError::Scenario(ScenarioError::Invalid {
            path: scenario.path.clone(),
            key: "--duration-scale".into(),
            found: sc.to_string(),
            expected: "a number in (0, 1]".into(),
        }));
    }
    // A LoadedScenario's fields are public and may have been changed since it was loaded:
    // validate again so that nothing (not even the recording) starts on bad input.
    scenario.scenario.validate(&scenario.path)?;
    let s = &scenario.scenario;
    let started = std::time::Instant::now();
    let out_dir = opts
        .out_dir
        .clone()
        .unwrap_or_else(|| scenario.output_dir());
    let rec = if s.output.rrd {
        let r = Recorder::create(
            out_dir.join(format!("{}.rrd", s.scenario.name)),
            &s.scenario.name,
        )?;
        if let Some(m) = machine {
            r.log_machine(m)?;
        }
        Some(r)
    } else {
        None
    };
    let mut ctx = Ctx {
        scenario,
        fs: s.sensors.rate_hz,
        progress,
        interrupted: false,
        simulated_s: 0.0,
        warnings: Vec::new(),
    };
    let outcome = match &s.excitation {
        Excitation::Multisine(m) => run_multisine(&mut ctx, plant, m, opts, rec.as_ref()),
        Excitation::WhiteNoise(w) => run_white_noise(&mut ctx, plant, w, opts, rec.as_ref()),
        Excitation::Sine(x) => run_sine(&mut ctx, plant, x, opts, rec.as_ref()),
        Excitation::SteppedSine(x) => run_stepped(&mut ctx, plant, x, opts, rec.as_ref()),
        Excitation::DesignSets(d) => plant.design_forces(d.sets, s.scenario.seed).map(|study| {
            let c = design_force_comparisons(&study);
            (Results::DesignForces { study }, c)
        }),
    };
    let (results, comparisons) = match outcome {
        Ok(r) => r,
        Err(e) => {
            if let Some(r) = rec {
                if e.is_input() && ctx.simulated_s == 0.0 {
                    // Refused before anything was simulated (e.g. beyond the stroke): leave no
                    // recording behind. Dropping the recorder leaves only its `.partial` file
                    // (record's documented naming), which is removed.
                    drop(r);
                    let _ = std::fs::remove_file(
                        out_dir.join(format!("{}.rrd.partial", s.scenario.name)),
                    );
                } else {
                    let _ = r.finish_incomplete(&format!("run failed: {e}"));
                }
            }
            return Err(e);
        }
    };
    let mut outputs = Vec::new();
    let report = RunReport {
        scenario: s.scenario.name.clone(),
        thesis: s.scenario.thesis.clone(),
        seed: s.scenario.seed,
        complete: !ctx.interrupted,
        plant: plant.settings(),
        fs_hz: ctx.fs,
        simulated_s: ctx.simulated_s,
        wall_time_s: started.elapsed().as_secs_f64(),
        warnings: ctx.warnings.clone(),
        results,
        comparisons,
        outputs: Vec::new(),
    };
    let md = format!(
        "# {}\n\n{}\n\nThesis: {}. {}\n\n{}",
        report.scenario,
        s.scenario.description,
        report.thesis,
        if report.complete {
            "Complete run."
        } else {
            "**Incomplete run (interrupted).**"
        },
        report::comparisons_markdown("Thesis vs twin", &report.comparisons)
    );
    report::write_atomic(&out_dir.join("comparison.md"), md.as_bytes())?;
    outputs.push("comparison.md".to_string());
    for t in tables(&report) {
        let name = format!("{}.csv", t.name);
        report::write_atomic(&out_dir.join(&name), t.to_csv().as_bytes())?;
        outputs.push(name);
    }
    if s.output.plots {
        let settings = report::figures::FigureSettings {
            band_hz: match &s.excitation {
                Excitation::Multisine(m) => Some(s.analysis.band_hz.unwrap_or(m.band_hz)),
                Excitation::WhiteNoise(w) => Some(s.analysis.band_hz.unwrap_or(w.band_hz)),
                _ => s.analysis.band_hz,
            },
            tolerance_db: s.analysis.tolerance_db,
        };
        outputs.extend(report::figures::write_figures(
            &report, &settings, &out_dir,
        )?);
    }
    if let Some(r) = rec {
        r.log_markdown("report/comparison", &md)?;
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
    report::write_json(&out_dir.join("report.json"), &report)?;
    Ok(report)
}

/// Thesis 2.2 figures (955 N, 3.70 kN, Table 3) against a design-force study's JSON.
fn design_force_comparisons(study: &serde_json::Value) -> Vec<Comparison> {
    let mut out = Vec::new();
    let num = |k: &str| study.get(k).and_then(|v| v.as_f64());
    if let Some(v) = num("max_rms_actuator_force_n") {
        out.push(Comparison {
            quantity: "2.2 max RMS actuator force".into(),
            unit: "N".into(),
            thesis: 955.0,
            twin: v,
            tolerance: None,
        });
    }
    if let Some(v) = num("max_link_axial_force_n") {
        out.push(Comparison {
            quantity: "2.2 max link axial force".into(),
            unit: "N".into(),
            thesis: 3700.0,
            twin: v,
            tolerance: None,
        });
    }
    if let Some(t) = study.get("table3_twin").and_then(|v| v.as_array()) {
        let names = ["Fx", "Fy", "Fz", "Mx", "My", "Mz"];
        let thesis_t3 = [1916.0, 1908.0, 282.0, 148.0, 181.0, 320.0];
        for (k, v) in t.iter().enumerate().take(6) {
            if let Some(v) = v.as_f64() {
                out.push(Comparison {
                    quantity: format!("Table 3 {}", names[k]),
                    unit: if k < 3 { "N".into() } else { "N·m".into() },
                    thesis: thesis_t3[k],
                    twin: v,
                    tolerance: None,
                });
            }
        }
    }
    out
}

/// The CSV tables of a report.
pub fn tables(r: &RunReport) -> Vec<Table> {
    let mut out = Vec::new();
    let f = |v: f64| format!("{v:.6}");
    match &r.results {
        Results::Multisine {
            axes,
            crosstalk,
            compensation,
        } => {
            let mut t = Table::new(
                "axes",
                &[
                    "axis",
                    "target_rms_mps2",
                    "rms_mps2",
                    "mqe_mmps2",
                    "rms_above_band_mmps2",
                    "bins_out_of_tolerance",
                ],
            );
            for a in axes {
                let _ = t.push(vec![
                    a.axis.clone(),
                    f(a.target_rms_mps2),
                    f(a.rms_mps2),
                    f(a.mqe_mmps2),
                    f(a.rms_above_band_mmps2),
                    a.bins_out_of_tolerance.to_string(),
                ]);
            }
            out.push(t);
            if let Some(c) = crosstalk {
                let mut t = Table::new(
                    "crosstalk",
                    &[
                        "driven",
                        "reference_rms_mps2",
                        "x_rms_mps2",
                        "y_rms_mps2",
                        "z_rms_mps2",
                    ],
                );
                let _ = t.push(vec![
                    c.driven.name().into(),
                    f(c.reference_rms_mps2),
                    f(c.measured_rms_mps2[0]),
                    f(c.measured_rms_mps2[1]),
                    f(c.measured_rms_mps2[2]),
                ]);
                out.push(t);
            }
            if !compensation.is_empty() {
                let mut t = Table::new(
                    "compensation",
                    &[
                        "iteration",
                        "x_rms_error_mps2",
                        "y_rms_error_mps2",
                        "z_rms_error_mps2",
                    ],
                );
                for c in compensation {
                    let _ = t.push(vec![
                        c.iteration.to_string(),
                        f(c.rms_error_mps2[0]),
                        f(c.rms_error_mps2[1]),
                        f(c.rms_error_mps2[2]),
                    ]);
                }
                out.push(t);
            }
        }
        Results::WhiteNoise {
            freq_hz,
            h1_modulus,
            h1_phase_deg,
            coherence,
            ..
        } => {
            let mut t = Table::new(
                "frf",
                &[
                    "freq_hz",
                    "x_modulus",
                    "x_phase_deg",
                    "x_coherence",
                    "y_modulus",
                    "y_phase_deg",
                    "y_coherence",
                    "z_modulus",
                    "z_phase_deg",
                    "z_coherence",
                ],
            );
            for (k, fr) in freq_hz.iter().enumerate() {
                let g = |v: &Vec<f64>| v.get(k).map_or(String::new(), |x| f(*x));
                let _ = t.push(vec![
                    f(*fr),
                    g(&h1_modulus[0]),
                    g(&h1_phase_deg[0]),
                    g(&coherence[0]),
                    g(&h1_modulus[1]),
                    g(&h1_phase_deg[1]),
                    g(&coherence[1]),
                    g(&h1_modulus[2]),
                    g(&h1_phase_deg[2]),
                    g(&coherence[2]),
                ]);
            }
            out.push(t);
        }
        Results::Sine { steps } => {
            let mut t = Table::new(
                "edges",
                &[
                    "axis",
                    "freq_hz",
                    "channel",
                    "rms_mps2",
                    "reference_rms_mps2",
                    "difference_pct",
                ],
            );
            for s in steps {
                for d in &s.rms_differences {
                    let _ = t.push(vec![
                        s.axis.clone(),
                        f(s.freq_hz),
                        d.channel.clone(),
                        f(d.rms),
                        f(d.reference_rms),
                        f(d.difference_pct),
                    ]);
                }
            }
            out.push(t);
            let mut t = Table::new(
                "rocking_phase",
                &["axis", "freq_hz", "pair", "difference_deg"],
            );
            for s in steps {
                for (pair, p) in &s.vertical_edge_phase {
                    let _ = t.push(vec![
                        s.axis.clone(),
                        f(s.freq_hz),
                        pair.clone(),
                        f(p.difference_deg),
                    ]);
                }
            }
            out.push(t);
        }
        Results::SteppedSine { steps } => {
            let mut t = Table::new(
                "harmonics",
                &[
                    "axis",
                    "freq_hz",
                    "amplitude_mps2",
                    "channel",
                    "1x",
                    "2x",
                    "3x",
                    "4x",
                ],
            );
            for s in steps {
                let row = |name: &str, v: &Vec<f64>| {
                    let mut r = vec![
                        s.axis.clone(),
                        f(s.freq_hz),
                        f(s.amplitude_mps2),
                        name.to_string(),
                    ];
                    for k in 0..4 {
                        r.push(v.get(k).map_or(String::new(), |x| f(*x)));
                    }
                    r
                };
                let _ = t.push(row("centre", &s.centre));
                for (i, a) in s.actuators.iter().enumerate() {
                    let _ = t.push(row(&format!("actuator_{}", i + 1), a));
                }
            }
            out.push(t);
        }
        Results::DesignForces { .. } => {}
    }
    out
}
