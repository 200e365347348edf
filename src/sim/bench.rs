//! The speed workloads (issue 13 item 5), each owned here with its driving loop so that the
//! criterion bench and `deltatwin bench` measure the same thing through one code path; they time
//! nothing in tests (speed is never asserted).
//! - [`TwinWorkload`] (`cargo bench --bench twin`, `deltatwin bench twin`): the full twin,
//!   compliant rails and screws, servo actuators with reflected inertia and friction, a 200 kg
//!   payload (CoM 0.5 m), a three-axis multisine (the 2.2 recipe, 0.5–30 Hz) faded in over
//!   0.5 s, one thread, at the compliant twin's default step and PGS iterations.
//! - [`LinearWorkload`] (`cargo bench --bench linear_plant`, `deltatwin bench linear`): the
//!   linear plant (`machine.plant = "linear"`) of a scenario, the main job's by default, driven
//!   through the runner's `Plant::simulate` (set-points, exact steps, outputs, anti-alias
//!   decimation) by a three-axis periodic multisine, 1–100 Hz every 1 Hz, 1 m/s² RMS per axis,
//!   1 s period after a one-period lead-in, at the scenario's lab rate.
//!
//! Uses [`crate::model`], [`crate::scenario`] (the scenario and the `Plant` interface),
//! [`crate::signal`] (the drive) and this module's [`Twin`] and [`LinearPlant`].

use super::SolverSettings;
use super::linear_plant::{LINEAR_OVERSAMPLING, LinearPlant};
use super::trajectory::{SliderTrajectory, smoothstep5};
use super::{Multisine, RigidPayload, SimError, Twin, TwinConfig};
use crate::model::Machine;
use crate::scenario::run::{Plant, RunError};
use crate::scenario::{LoadedScenario, PlantKind};
use crate::signal::DriveTrajectory;
use std::hint::black_box;
use std::ops::ControlFlow;
use std::time::Instant;

/// Payload of the workload, kg, and the height of its centre of mass, m.
pub const PAYLOAD_KG: f64 = 200.0;
pub const PAYLOAD_COM_M: f64 = 0.5;
/// The multisine's seed and band, Hz (2.2 recipe).
const SEED: u64 = 22;
const BAND_HZ: (f64, f64) = (0.5, 30.0);
/// The fade-in that lets the servo start from rest, s.
const FADE_S: f64 = 0.5;

/// The full twin and the slider set-points of one multisine.
pub struct TwinWorkload {
    pub machine: Machine,
    pub config: TwinConfig,
    pub trajectory: SliderTrajectory,
    pub duration_s: f64,
}

/// One timed run of a workload's whole drive: its steps, wall clock and this thread's CPU time.
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct StepTiming {
    pub steps: usize,
    pub wall_s: f64,
    pub us_per_step: f64,
    /// Simulated seconds per wall-clock second.
    pub real_time_factor: f64,
    /// CPU time of this thread over the run (Linux `/proc/thread-self/schedstat`; absent
    /// elsewhere): on a shared machine the wall clock also counts the time other work had the
    /// core, the CPU time does not.
    pub cpu_s: Option<f64>,
    pub cpu_us_per_step: Option<f64>,
    /// Simulated seconds per CPU second.
    pub cpu_real_time_factor: Option<f64>,
}

impl StepTiming {
    /// The figures of `steps` steps simulating `simulated_s` s in `wall_s` s of wall clock
    /// (and `cpu_s` of CPU time where it could be read).
    fn new(steps: usize, simulated_s: f64, wall_s: f64, cpu_s: Option<f64>) -> Self {
        let per_step = 1e6 / steps.max(1) as f64;
        Self {
            steps,
            wall_s,
            us_per_step: wall_s * per_step,
            real_time_factor: simulated_s / wall_s,
            cpu_s,
            cpu_us_per_step: cpu_s.map(|c| c * per_step),
            cpu_real_time_factor: cpu_s.map(|c| simulated_s / c),
        }
    }
}

/// CPU time this thread has run, s (the first field of `schedstat` is in nanoseconds).
fn thread_cpu_s() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: f64 = s.split_whitespace().next()?.parse().ok()?;
    Some(ns * 1e-9)
}

impl TwinWorkload {
    /// The workload on `machine` for a multisine of `duration_s`.
    pub fn compliant(machine: Machine, duration_s: f64) -> Result<Self, SimError> {
        let config = TwinConfig::full(&machine, RigidPayload::block(PAYLOAD_KG, PAYLOAD_COM_M))?;
        let sig = Multisine::design_2_2(SEED, duration_s, BAND_HZ.0, BAND_HZ.1);
        let dt = config.solver.dt_s;
        let steps = (duration_s / dt).round() as usize;
        let trajectory = SliderTrajectory::from_fn(
            |t| sig.displacement_m(t) * smoothstep5(t / FADE_S),
            &machine.geometry,
            &machine.limits,
            dt,
            0.0,
            steps,
        )?;
        Ok(Self {
            machine,
            config,
            trajectory,
            duration_s,
        })
    }

    /// The solver settings the workload runs at.
    pub fn solver(&self) -> &SolverSettings {
        &self.config.solver
    }

    /// A fresh twin at rest.
    pub fn twin(&self) -> Result<Twin, SimError> {
        Twin::new(&self.machine, &self.config)
    }

    /// Steps the driving loop makes over the whole trajectory.
    pub fn steps(&self) -> usize {
        self.trajectory.q_m.len().saturating_sub(2)
    }

    /// Step `twin` through set-points `from..to` with central-difference velocity and
    /// acceleration feed-forward.
    pub fn drive(&self, twin: &mut Twin, from: usize, to: usize) {
        let q = &self.trajectory.q_m;
        let dt = self.config.solver.dt_s;
        for n in from.max(1)..to.min(q.len().saturating_sub(1)) {
            let v: [f64; 3] = std::array::from_fn(|i| (q[n + 1][i] - q[n - 1][i]) / (2.0 * dt));
            let a: [f64; 3] =
                std::array::from_fn(|i| (q[n + 1][i] - 2.0 * q[n][i] + q[n - 1][i]) / (dt * dt));
            twin.step_with(&q[n], &v, &a);
        }
        black_box(twin.actuator_forces_n());
    }

    /// Run the whole trajectory once on a fresh twin and time it (wall clock, this thread).
    pub fn time_full_run(&self) -> Result<StepTiming, SimError> {
        let mut twin = self.twin()?;
        let cpu0 = thread_cpu_s();
        let t0 = Instant::now();
        self.drive(&mut twin, 1, self.trajectory.q_m.len());
        let wall_s = t0.elapsed().as_secs_f64();
        let cpu_s = cpu0.zip(thread_cpu_s()).map(|(a, b)| b - a);
        let steps = self.steps();
        let simulated_s = steps as f64 * self.config.solver.dt_s;
        Ok(StepTiming::new(steps, simulated_s, wall_s, cpu_s))
    }
}

/// Lines of the linear workload's multisine: 1..=100 Hz every 1 Hz (a 1 s period).
const LINEAR_LINES: usize = 100;

/// The linear plant of a scenario and the drive that times it (see the module doc).
pub struct LinearWorkload {
    pub scenario: LoadedScenario,
    /// The multisine: one lead-in period, then `periods` periods.
    pub drive: DriveTrajectory,
    pub periods: usize,
}

/// One timed run of the linear workload.
#[derive(Debug, Clone, serde::Serialize)]
pub struct LinearTiming {
    /// Building the plant (the linear model read from the twin, its exact discretisation), s.
    pub build_s: f64,
    /// The plant's state count (structure, set-points, integrators).
    pub state_len: serde_json::Value,
    /// Lab samples written (`LINEAR_OVERSAMPLING` exact steps each) and the step, s.
    pub samples: usize,
    pub step_s: f64,
    #[serde(flatten)]
    pub timing: StepTiming,
}

impl LinearWorkload {
    /// The workload on `scenario`'s machine with the linear plant, `periods` periods long. The
    /// scenario's lab rate must be a whole number of hertz above 250 Hz (the 100 Hz lines below
    /// the runner's anti-alias pass band, 0.4 of the rate): `deltatwin bench linear` checks it.
    pub fn new(scenario: LoadedScenario, periods: usize) -> Result<Self, RunError> {
        let scenario = scenario.with_plant(PlantKind::Linear)?;
        let fs_hz = scenario.scenario.sensors.rate_hz;
        let drive = DriveTrajectory::from_periodic(&multisine_period(fs_hz), fs_hz, 1, periods)
            .map_err(RunError::plant_failed)?;
        Ok(Self {
            scenario,
            drive,
            periods,
        })
    }

    /// A fresh plant of `machine` (the scenario's machine) at rest.
    pub fn plant<'m>(&self, machine: &'m Machine) -> Result<LinearPlant<'m>, RunError> {
        LinearPlant::new(machine, &self.scenario)
    }

    /// Simulate the whole drive once on `plant`, returning the lab samples written.
    pub fn run(&self, plant: &mut LinearPlant<'_>) -> Result<usize, RunError> {
        let ch = plant.simulate("bench", &self.drive, &mut |_| ControlFlow::Continue(()))?;
        Ok(black_box(ch.samples))
    }

    /// Build a plant of `machine` and time one run of the whole drive (this thread).
    pub fn time_full_run(&self, machine: &Machine) -> Result<LinearTiming, RunError> {
        let t0 = Instant::now();
        let mut plant = self.plant(machine)?;
        let build_s = t0.elapsed().as_secs_f64();
        let (t0, cpu0) = (Instant::now(), thread_cpu_s());
        let samples = self.run(&mut plant)?;
        let wall_s = t0.elapsed().as_secs_f64();
        let cpu_s = cpu0.zip(thread_cpu_s()).map(|(a, b)| b - a);
        let fs_hz = self.drive.fs_hz;
        let steps = samples.saturating_sub(1) * LINEAR_OVERSAMPLING;
        let simulated_s = samples.saturating_sub(1) as f64 / fs_hz;
        Ok(LinearTiming {
            build_s,
            state_len: plant.settings()["state_len"].clone(),
            samples,
            step_s: 1.0 / (fs_hz * LINEAR_OVERSAMPLING as f64),
            timing: StepTiming::new(steps, simulated_s, wall_s, cpu_s),
        })
    }
}

/// One 1 s period per axis at `fs_hz`: lines 1..=100 Hz with phases from a fixed recurrence
/// (not a crest-factor design: the plant is linear, the phases only need to differ), each
/// `√(2/100)` m/s² so that every axis has 1 m/s² RMS.
fn multisine_period(fs_hz: f64) -> [Vec<f64>; 3] {
    let n = fs_hz.round() as usize;
    let amp = (2.0 / LINEAR_LINES as f64).sqrt();
    std::array::from_fn(|axis| {
        (0..n)
            .map(|k| {
                let t = k as f64 / fs_hz;
                (1..=LINEAR_LINES)
                    .map(|l| {
                        let phase = (l * l + 7 * axis) as f64 * 0.618;
                        amp * (std::f64::consts::TAU * l as f64 * t + phase).sin()
                    })
                    .sum()
            })
            .collect()
    })
}
