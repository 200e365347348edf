//! The speed workload of the full twin (issue 13): compliant rails and screws, servo actuators
//! with reflected inertia and friction, a 200 kg payload (CoM 0.5 m), a three-axis multisine
//! (the 2.2 recipe, 0.5–30 Hz) faded in over 0.5 s, one thread, at the compliant twin's default
//! step and PGS iterations.
//!
//! Owns the workload's setup and its driving loop, so that `cargo bench --bench twin` and
//! `deltatwin bench twin` measure the same thing through one code path. Uses [`crate::model`]
//! and this module's [`Twin`]; it times nothing in tests (speed is never asserted).

use super::SolverSettings;
use super::trajectory::{SliderTrajectory, smoothstep5};
use super::{Multisine, RigidPayload, SimError, Twin, TwinConfig};
use crate::model::Machine;
use std::hint::black_box;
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

/// One timed run of the whole trajectory.
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct TwinTiming {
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
    pub fn time_full_run(&self) -> Result<TwinTiming, SimError> {
        let mut twin = self.twin()?;
        let cpu0 = thread_cpu_s();
        let t0 = Instant::now();
        self.drive(&mut twin, 1, self.trajectory.q_m.len());
        let wall_s = t0.elapsed().as_secs_f64();
        let cpu_s = cpu0.zip(thread_cpu_s()).map(|(a, b)| b - a);
        let steps = self.steps();
        let simulated_s = steps as f64 * self.config.solver.dt_s;
        Ok(TwinTiming {
            steps,
            wall_s,
            us_per_step: wall_s / steps.max(1) as f64 * 1e6,
            real_time_factor: simulated_s / wall_s,
            cpu_s,
            cpu_us_per_step: cpu_s.map(|c| c / steps.max(1) as f64 * 1e6),
            cpu_real_time_factor: cpu_s.map(|c| simulated_s / c),
        })
    }
}
