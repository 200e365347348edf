//! The compliant twin's step chosen by its in-band response (issue 13 item 1): the runner's own
//! path ([`TwinPlant`]: lab-rate drive, quintic interpolation, IK, servo, the twin, the
//! accelerometers' second differences and the anti-alias decimator) run at several steps per
//! lab sample on one periodic multisine, each compared line by line with a reference at a
//! finer step.
//!
//! Why this rule and not the stiffest spring's: the shaker works from 1 to 100 Hz. A spring
//! whose own mode is far above the band (the carriage's 929 Hz tilt) only has to be stable and
//! statically exact, which rapier's implicit motor springs are at any step; what a user reads
//! is the drive FRF and the actuator forces in the band. Those are what this study measures.
//!
//! The drive: one period of `period_s` (1 s: lines every 1 Hz) with lines up to `max_line_hz`,
//! interleaved over the axes (line k on axis (k − 1) mod 3), so one run gives the three direct
//! FRFs; Schroeder phases per axis; `rms_mps2` per axis; faded in over `lead_in_periods`
//! periods, then three periods run and the first one read (the last keeps the decimator's and
//! the accelerometer's end handling out of the first two). Why 12 s of fade-in: chosen when the 40 Hz platform
//! modes were damped ζ ≈ 0.25 % at the 1/65536 s reference (a decay time 1/(ζω) ≈ 1.6 s, the
//! transient down to e⁻⁷·⁵); with the structure's damping β the yaw's ζ is 3 % (decay 0.12 s)
//! and 12 s is ample; kept so that the tables compare. What is left of the transient is reported
//! ([`StepStudy::reference_settling`]: the reference's two periods compared, line by line) as
//! the floor under which differences between steps are not resolved.
//! Per line: the platform-centre accelerometer over the commanded acceleration (the drive FRF
//! of its axis), and the three actuator forces over the commanded acceleration. Errors are
//! complex (magnitude and phase), relative to the reference line.
//!
//! Owns: the study's drive, its per-line read-out and the error table. Uses the plant
//! ([`TwinPlant::with_step`]), [`crate::signal::DriveTrajectory`] and the scenario
//! (machine variant and payload). Writes nothing; `deltatwin bench step` prints it.

use super::TwinPlant;
use crate::model::Machine;
use crate::scenario::LoadedScenario;
use crate::scenario::run::{Plant, RunError};
use crate::signal::DriveTrajectory;
use crate::sim::NumericalDamping;
use rustfft::{FftPlanner, num_complex::Complex};
use serde::Serialize;
use std::f64::consts::{PI, TAU};
use std::time::Instant;

/// What the study runs.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StepStudyOptions {
    /// Simulation steps per lab sample of the cases (each must differ from the reference's).
    pub oversamplings: Vec<usize>,
    /// Steps per lab sample of the reference (64 at 1024 Hz: dt = 1/65536 s).
    pub reference_oversampling: usize,
    /// Period of the multisine, s (its line spacing is `1/period_s`).
    pub period_s: f64,
    /// Highest line, Hz.
    pub max_line_hz: f64,
    /// RMS of the commanded acceleration per axis, m/s².
    pub rms_mps2: f64,
    /// Fade-in before the recorded period, in periods.
    pub lead_in_periods: usize,
    /// The springs' numerical damping law, in the reference and the cases alike.
    pub numerical_damping: NumericalDamping,
}

impl StepStudyOptions {
    /// The study of the issue: 1–100 Hz every 1 Hz, 1 m/s² RMS per axis (the main job's level),
    /// 12 s of fade-in (module doc), reference dt = 1/65536 s at 1024 Hz, cases 1/32768 … 1/4096 s, the
    /// compliant machine's numerical-damping law.
    pub fn issue() -> Self {
        Self {
            oversamplings: vec![32, 16, 8, 4],
            reference_oversampling: 64,
            period_s: 1.0,
            max_line_hz: 100.0,
            rms_mps2: 1.0,
            lead_in_periods: 12,
            numerical_damping: NumericalDamping::Centred,
        }
    }
}

/// Errors of one quantity over a set of lines, relative to the reference.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct LineErrors {
    /// Largest complex error `|H − H_ref| / |H_ref|` of one line.
    pub worst: f64,
    /// Frequency of that line, Hz.
    pub worst_hz: f64,
    /// `sqrt(Σ |H − H_ref|² / Σ |H_ref|²)` over the lines.
    pub rms: f64,
    /// Lines compared.
    pub lines: usize,
}

/// The three bands the table splits the lines into, Hz (below, at and above the 25–46 Hz
/// structure and platform modes).
pub const BANDS_HZ: [(f64, f64); 3] = [(0.0, 20.0), (20.0, 50.0), (50.0, f64::INFINITY)];

/// One step's result.
#[derive(Debug, Clone, Serialize)]
pub struct StepCase {
    pub oversampling: usize,
    pub dt_s: f64,
    /// Drive FRF (platform centre over command, each axis on its own lines): all lines, then
    /// per band of [`BANDS_HZ`] (every axis together).
    pub drive_frf: LineErrors,
    pub drive_frf_by_band: [LineErrors; 3],
    /// Drive FRF per axis x, y, z over all its lines.
    pub drive_frf_by_axis: [LineErrors; 3],
    /// The three actuator forces per line (norm over the actuators).
    pub actuator_forces: LineErrors,
    pub actuator_forces_by_band: [LineErrors; 3],
    /// Relative difference of each actuator force's RMS about its mean (the dynamic force; the
    /// static load is left out) over the recorded period.
    pub actuator_force_rms_error: [f64; 3],
    /// Wall time of the simulation (the plant's build excluded), s.
    pub wall_s: f64,
    /// Wall time per simulation step, µs, and simulated seconds per wall second.
    pub us_per_step: f64,
    pub real_time_factor: f64,
}

/// The study: the reference's own cost, then every case against it.
#[derive(Debug, Clone, Serialize)]
pub struct StepStudy {
    pub options: StepStudyOptions,
    pub lab_rate_hz: f64,
    pub reference: StepCase,
    /// The reference's second recorded period against its first: the fade-in's transient left,
    /// the floor of the comparison (drive FRF, actuator forces).
    pub reference_settling: [LineErrors; 2],
    pub cases: Vec<StepCase>,
}

/// One run's per-line read-out of one recorded period.
struct LineResponse {
    freq_hz: Vec<f64>,
    axis: Vec<usize>,
    /// Centre accelerometer on the line's axis over the command.
    drive: Vec<Complex<f64>>,
    /// Actuator forces over the command.
    forces: Vec<[Complex<f64>; 3]>,
    force_rms_n: [f64; 3],
    wall_s: f64,
    steps: usize,
}

/// Run the study on `scenario`'s machine variant and payload (its excitation is not used).
pub fn step_convergence(
    machine: &Machine,
    scenario: &LoadedScenario,
    options: &StepStudyOptions,
) -> Result<StepStudy, RunError> {
    let fs = scenario.scenario.sensors.rate_hz;
    let drive = study_drive(fs, options)?;
    let [reference, settled] = respond(
        machine,
        scenario,
        &drive,
        options.reference_oversampling,
        options.numerical_damping,
    )?;
    let mut cases = Vec::with_capacity(options.oversamplings.len());
    for &os in &options.oversamplings {
        let [r, _] = respond(machine, scenario, &drive, os, options.numerical_damping)?;
        cases.push(compare(&r, &reference, os, fs));
    }
    let floor = compare(&settled, &reference, options.reference_oversampling, fs);
    Ok(StepStudy {
        options: options.clone(),
        lab_rate_hz: fs,
        reference: compare(&reference, &reference, options.reference_oversampling, fs),
        reference_settling: [floor.drive_frf, floor.actuator_forces],
        cases,
    })
}

/// The interleaved Schroeder multisine, faded in, three periods run.
fn study_drive(fs: f64, o: &StepStudyOptions) -> Result<DriveTrajectory, RunError> {
    let n = (o.period_s * fs).round() as usize;
    let df = fs / n as f64;
    let top = (o.max_line_hz / df + 1e-9).floor() as usize;
    let mut period: [Vec<f64>; 3] = Default::default();
    for (axis, samples) in period.iter_mut().enumerate() {
        let lines: Vec<usize> = (1..=top).filter(|k| (k - 1) % 3 == axis).collect();
        let count = lines.len().max(1) as f64;
        let amp = o.rms_mps2 * (2.0 / count).sqrt();
        *samples = (0..n)
            .map(|j| {
                lines
                    .iter()
                    .enumerate()
                    .map(|(m, &k)| {
                        let phase = -PI * (m * (m + 1)) as f64 / count;
                        amp * (TAU * (k * j) as f64 / n as f64 + phase).cos()
                    })
                    .sum()
            })
            .collect();
    }
    // Three periods: the first is read, the second is the reference's settling floor, the third
    // keeps the decimator's and the accelerometer's end handling out of both.
    DriveTrajectory::from_periodic(&period, fs, o.lead_in_periods, 3)
        .map_err(RunError::plant_failed)
}

/// Simulate `drive` at `os` steps per lab sample and read the lines of its first two
/// recorded periods.
fn respond(
    machine: &Machine,
    scenario: &LoadedScenario,
    drive: &DriveTrajectory,
    os: usize,
    law: NumericalDamping,
) -> Result<[LineResponse; 2], RunError> {
    let mut plant = TwinPlant::with_step(machine, scenario, os, law)?;
    let t0 = Instant::now();
    let ch = plant.simulate("step convergence", drive, &mut |_| {
        std::ops::ControlFlow::Continue(())
    })?;
    let wall_s = t0.elapsed().as_secs_f64();
    let steps = (drive.len() - 1) * os;
    let n = drive.period_len;
    let period = |p: usize| {
        let start = drive.lead_in_len + p * n;
        let window = |x: &[f64]| x[start..start + n].to_vec();
        lines(
            std::array::from_fn(|a| window(&drive.accel_mps2[a])),
            std::array::from_fn(|a| window(&ch.platform_accel_mps2[a])),
            std::array::from_fn(|i| window(&ch.actuator_force_n[i])),
            drive.fs_hz,
            (wall_s, steps),
        )
    };
    Ok([period(0), period(1)])
}

/// The lines of one period: command, centre accelerometer and actuator forces.
fn lines(
    command: [Vec<f64>; 3],
    accel: [Vec<f64>; 3],
    force: [Vec<f64>; 3],
    fs_hz: f64,
    (wall_s, steps): (f64, usize),
) -> LineResponse {
    let n = command[0].len();
    let dynamic_rms = |x: &[f64]| {
        let mean = x.iter().sum::<f64>() / x.len().max(1) as f64;
        crate::signal::rms(&x.iter().map(|v| v - mean).collect::<Vec<_>>())
    };
    let mut r = LineResponse {
        freq_hz: Vec::new(),
        axis: Vec::new(),
        drive: Vec::new(),
        forces: Vec::new(),
        force_rms_n: std::array::from_fn(|i| dynamic_rms(&force[i])),
        wall_s,
        steps,
    };
    let (command, accel, force) = (spectra(&command), spectra(&accel), spectra(&force));
    // Lines the command does not carry (beyond `max_line_hz`) are not part of the study.
    let commanded = |k: usize| command[(k - 1) % 3][k];
    let largest = (1..n / 2).fold(0.0f64, |m, k| m.max(commanded(k).norm()));
    for k in 1..n / 2 {
        let c = commanded(k);
        if c.norm() < 1e-9 * largest {
            continue;
        }
        let axis = (k - 1) % 3;
        r.freq_hz.push(k as f64 * fs_hz / n as f64);
        r.axis.push(axis);
        r.drive.push(accel[axis][k] / c);
        r.forces.push(std::array::from_fn(|i| force[i][k] / c));
    }
    r
}

/// The unnormalised DFT `X_k = Σ x_j e^{−2πi k j / n}` of each channel over one period (only
/// ratios of two spectra are used, so the normalisation cancels).
fn spectra(x: &[Vec<f64>; 3]) -> [Vec<Complex<f64>>; 3] {
    let fft = FftPlanner::new().plan_fft_forward(x[0].len());
    std::array::from_fn(|c| {
        let mut b: Vec<Complex<f64>> = x[c].iter().map(|v| Complex::new(*v, 0.0)).collect();
        fft.process(&mut b);
        b
    })
}

/// Accumulates one quantity's line errors.
#[derive(Default)]
struct Acc {
    e: LineErrors,
    d2: f64,
    r2: f64,
}

impl Acc {
    fn add(&mut self, f: f64, d2: f64, r2: f64) {
        let e = (d2 / r2).sqrt();
        if e > self.e.worst || self.e.lines == 0 {
            (self.e.worst, self.e.worst_hz) = (e, f);
        }
        self.d2 += d2;
        self.r2 += r2;
        self.e.lines += 1;
    }

    fn done(self) -> LineErrors {
        LineErrors {
            rms: if self.r2 > 0.0 {
                (self.d2 / self.r2).sqrt()
            } else {
                0.0
            },
            ..self.e
        }
    }
}

fn band_of(f: f64) -> usize {
    BANDS_HZ
        .iter()
        .position(|(lo, hi)| f >= *lo && f < *hi)
        .unwrap_or(BANDS_HZ.len() - 1)
}

fn compare(r: &LineResponse, reference: &LineResponse, os: usize, fs: f64) -> StepCase {
    let (mut all, mut by_band, mut by_axis) =
        (Acc::default(), <[Acc; 3]>::default(), <[Acc; 3]>::default());
    let (mut f_all, mut f_band) = (Acc::default(), <[Acc; 3]>::default());
    // Both runs read the same drive, so their lines are the same ones.
    assert_eq!(r.freq_hz, reference.freq_hz, "the runs' lines differ");
    for (l, &f) in r.freq_hz.iter().enumerate() {
        let (h, h_ref) = (r.drive[l], reference.drive[l]);
        let (d2, r2) = ((h - h_ref).norm_sqr(), h_ref.norm_sqr());
        all.add(f, d2, r2);
        by_band[band_of(f)].add(f, d2, r2);
        by_axis[r.axis[l]].add(f, d2, r2);
        let fd2: f64 = (0..3)
            .map(|i| (r.forces[l][i] - reference.forces[l][i]).norm_sqr())
            .sum();
        let fr2: f64 = (0..3).map(|i| reference.forces[l][i].norm_sqr()).sum();
        f_all.add(f, fd2, fr2);
        f_band[band_of(f)].add(f, fd2, fr2);
    }
    let dt_s = 1.0 / (os as f64 * fs);
    StepCase {
        oversampling: os,
        dt_s,
        drive_frf: all.done(),
        drive_frf_by_band: by_band.map(Acc::done),
        drive_frf_by_axis: by_axis.map(Acc::done),
        actuator_forces: f_all.done(),
        actuator_forces_by_band: f_band.map(Acc::done),
        actuator_force_rms_error: std::array::from_fn(|i| {
            r.force_rms_n[i] / reference.force_rms_n[i] - 1.0
        }),
        wall_s: r.wall_s,
        us_per_step: r.wall_s / r.steps.max(1) as f64 * 1e6,
        real_time_factor: r.steps as f64 * dt_s / r.wall_s,
    }
}
