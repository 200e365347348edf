//! Recording a periodic platform signal through the twin at the simulation rate (the
//! design-force study of 2.2 and the twin's checks): [`record_periodic`] → [`PeriodicRecord`].
//!
//! The twin starts at home at rest. The signal is faded in over a lead-in (quintic smoothstep of
//! the displacement, so no velocity or acceleration jump), then exactly `periods` periods are
//! recorded. Because the signal is periodic, the recorded part is the steady periodic response
//! of the rigid machine (no startup transient).
//!
//! Timing convention (symplectic Euler, as rapier integrates): the impulses of step `n` change
//! the velocities from `v_{n−1}` to `v_n`, i.e. they realise the acceleration
//! `(x_n − 2 x_{n−1} + x_{n−2})/dt²` ≈ `ẍ(t_{n−1})`. Forces read after step `n` are therefore
//! stamped `t_{n−1}` ([`PeriodicRecord::time_s`]); the platform acceleration is the same second difference,
//! stamped the same way.

use super::payload::FeetPayload;
use super::stepping::{ChainCheck, SliderSetpoint, step_loop};
use super::trajectory::{Multisine, SliderTrajectory, smoothstep5};
use super::twin::{JointReaction, Twin, TwinConfig};
use super::{SimError, SolverSettings};
use std::ops::ControlFlow;

pub use super::stepping::CHAIN_BROKEN_M;

/// Steps between two chain checks (cheap enough every 4 ms of simulated time at 1/16000 s).
const CHAIN_CHECK_EVERY_STEPS: usize = 64;
use crate::model::Machine;
use nalgebra::Vector3;
use serde::Serialize;

/// Recorded channels of one periodic run, at the simulation rate.
#[derive(Debug, Clone, Serialize)]
pub struct PeriodicRecord {
    pub solver: SolverSettings,
    /// Sample times (signal time, 0 = start of the recorded periods), s.
    pub time_s: Vec<f64>,
    /// Platform acceleration at the TCP (second difference of the positions), m/s².
    pub platform_accel_mps2: Vec<[f64; 3]>,
    /// Platform displacement from home, m.
    pub platform_displacement_m: Vec<[f64; 3]>,
    /// Platform rotation vector, rad (ideally zero: the delta only translates).
    pub platform_rotation_rad: Vec<[f64; 3]>,
    /// Actuator forces on the carriages (positive up), N.
    pub actuator_force_n: Vec<[f64; 3]>,
    /// Link axial forces (tension positive), N.
    pub link_axial_force_n: Vec<[f64; 3]>,
    /// Reactions at the slider-side cardan outer revolute (carriage → cross), world axes.
    pub lower_cardan: Vec<[JointReaction; 3]>,
    /// Carriage heights (slider positions), m, sampled with the platform displacement.
    pub carriage_z_m: Vec<[f64; 3]>,
    /// Link unit vectors (slider-side cardan → link CoM), world.
    pub link_unit: Vec<[[f64; 3]; 3]>,
    /// Largest joint-anchor separation seen, m.
    pub max_anchor_error_m: f64,
    /// Pose hash after the last step (determinism).
    pub final_state_hash: u64,
    /// Trajectory peaks (displacement, stroke, swing).
    pub peak_displacement_m: [f64; 3],
    pub peak_stroke_m: [f64; 3],
    pub peak_swing_rad: [f64; 3],
}

/// Record `signal` (period `period_s`) for `periods` periods after a `lead_in_s` fade-in.
pub fn record_periodic(
    machine: &Machine,
    config: &TwinConfig,
    signal: &Multisine,
    period_s: f64,
    periods: usize,
    lead_in_s: f64,
) -> Result<PeriodicRecord, SimError> {
    record_periodic_at(
        machine, config, signal, period_s, periods, lead_in_s, [0.0; 3],
    )
}

/// [`record_periodic`] about the pose `offset_m` (the platform's offset from home, m, inside
/// the nominal workspace, [`super::pose`]): the offset fades in with the signal over the
/// lead-in (which must then be long enough for [`super::pose::PoseMove::MAX_ACCEL_MPS2`]), so
/// the signal plays about the pose. The record's displacements stay measured from home.
pub fn record_periodic_at(
    machine: &Machine,
    config: &TwinConfig,
    signal: &Multisine,
    period_s: f64,
    periods: usize,
    lead_in_s: f64,
    offset_m: [f64; 3],
) -> Result<PeriodicRecord, SimError> {
    super::pose::pose_setpoints(machine, offset_m)?;
    let dt = config.solver.dt_s;
    // The offset fades in with the signal over the lead-in: the lead-in is the pose's ramp
    // (the signal's own fade-in does not need a bound).
    super::pose::PoseMove {
        offset_m,
        ramp_s: (lead_in_s / dt).round() * dt,
        hold_s: 0.0,
    }
    .check(dt)?;
    let offset = Vector3::from(offset_m);
    let lead_steps = (lead_in_s / dt).round() as usize;
    let rec_steps = (period_s * periods as f64 / dt).round() as usize;
    // Set-points from t0 = −lead_in (two extra samples for the second difference's stamp).
    let t0 = -(lead_steps as f64) * dt;
    let fade = |t: f64| {
        if lead_steps == 0 {
            1.0
        } else {
            smoothstep5((t - t0) / (lead_steps as f64 * dt))
        }
    };
    let traj = SliderTrajectory::from_fn(
        |t| (offset + signal.displacement_m(t)) * fade(t),
        &machine.geometry,
        &machine.limits,
        dt,
        t0,
        lead_steps + rec_steps + 1,
    )?;
    let mut twin = Twin::new(machine, config)?;
    let mut rec = PeriodicRecord::new(config.solver, &traj, rec_steps);
    let home = machine.home_platform_m;
    let mut x_prev2 = twin.platform_position_m();
    let mut x_prev1 = x_prev2;
    let mut z_prev1 = twin.carriage_heights_m();
    // The twin starts at q(t0) = home (the fade is 0 there): step n drives to q(t0 + n dt).
    let qs = &traj.q_m;
    let observe = |twin: &Twin, _: Option<&FeetPayload>, n: usize| {
        let x = twin.platform_position_m();
        // Samples stamped t_{n−1}; recording starts at signal time 0.
        let stamp_index = n as i64 - 1 - lead_steps as i64;
        if stamp_index >= 0 && (stamp_index as usize) < rec_steps {
            let t = stamp_index as f64 * dt;
            let a = (x - x_prev1 * 2.0 + x_prev2) / (dt * dt);
            rec.push(twin, t, a, x_prev1 - home, z_prev1);
        }
        x_prev2 = x_prev1;
        x_prev1 = x;
        z_prev1 = twin.carriage_heights_m();
        ControlFlow::Continue(())
    };
    let check = ChainCheck {
        every_steps: CHAIN_CHECK_EVERY_STEPS,
        phase_steps: 0,
    };
    let out = step_loop(
        &mut twin,
        None,
        qs.len() - 1,
        check,
        |n| Ok(backward_difference_setpoint(qs, n, dt)),
        observe,
    )?;
    rec.max_anchor_error_m = out.max_anchor_error_m;
    rec.final_state_hash = twin.state_hash();
    Ok(rec)
}

/// Set-point of step `n` from the IK samples `qs`: the runner's convention
/// (`sim::plant::TwinPlant::setpoint`): the position of the step's end, velocity and
/// acceleration (servo feedforward) by backward differences of the samples.
///
/// Why not central differences, though the trajectory is smooth: the servo loop's motor target
/// and its timing were made for the runner's backward differences
/// (`sim::servo::the_servo_adds_no_step_dependent_delay`); with central differences this
/// harness's drive FRF had a first-order step error against the linear model, its magnitude low
/// on z at 100 Hz by 0.50 / 1.00 / 1.92 / 3.9 % at 1/65536 / 1/32000 / 1/16384 / 1/8192 s,
/// while the runner's path was within 0.046 % of 1/65536 s at 1/8192 s (`bench step`, anchored
/// base); with backward differences the magnitude is within 0.08 % at 1/8192 s and the
/// response lags the samples by one step, a pure delay (the checks' time stamps take it).
pub(super) fn backward_difference_setpoint(qs: &[[f64; 3]], n: usize, dt: f64) -> SliderSetpoint {
    let (n1, n2) = (n.saturating_sub(1), n.saturating_sub(2));
    let v_mps: [f64; 3] = std::array::from_fn(|i| (qs[n][i] - qs[n1][i]) / dt);
    let v_prev: [f64; 3] = std::array::from_fn(|i| (qs[n1][i] - qs[n2][i]) / dt);
    SliderSetpoint {
        q_m: qs[n],
        v_mps,
        a_mps2: std::array::from_fn(|i| (v_mps[i] - v_prev[i]) / dt),
    }
}

impl PeriodicRecord {
    fn new(solver: SolverSettings, traj: &SliderTrajectory, rec_steps: usize) -> Self {
        Self {
            solver,
            time_s: Vec::with_capacity(rec_steps),
            platform_accel_mps2: Vec::with_capacity(rec_steps),
            platform_displacement_m: Vec::with_capacity(rec_steps),
            platform_rotation_rad: Vec::with_capacity(rec_steps),
            actuator_force_n: Vec::with_capacity(rec_steps),
            link_axial_force_n: Vec::with_capacity(rec_steps),
            lower_cardan: Vec::with_capacity(rec_steps),
            link_unit: Vec::with_capacity(rec_steps),
            carriage_z_m: Vec::with_capacity(rec_steps),
            max_anchor_error_m: 0.0,
            final_state_hash: 0,
            peak_displacement_m: traj.peak_displacement_m,
            peak_stroke_m: traj.peak_stroke_m,
            peak_swing_rad: traj.peak_swing_rad,
        }
    }

    /// One sample stamped `t`: the platform acceleration and displacement of `t`, the carriage
    /// heights of `t`, and the twin's read-backs after the step.
    fn push(
        &mut self,
        twin: &Twin,
        t: f64,
        accel_mps2: Vector3<f64>,
        displacement_m: Vector3<f64>,
        carriage_z_m: [f64; 3],
    ) {
        self.time_s.push(t);
        self.platform_accel_mps2.push(accel_mps2.into());
        self.platform_displacement_m.push(displacement_m.into());
        self.carriage_z_m.push(carriage_z_m);
        self.platform_rotation_rad
            .push(twin.platform_rotation_rad().into());
        self.actuator_force_n.push(twin.actuator_forces_n());
        let lower = twin.lower_cardan_reactions();
        self.link_axial_force_n
            .push(twin.link_axial_forces_from(&lower));
        self.lower_cardan.push(lower);
        self.link_unit.push(twin.link_units().map(|u| u.into()));
    }
}

/// RMS of a sequence.
pub fn rms(v: impl IntoIterator<Item = f64>) -> f64 {
    let (mut s, mut n) = (0.0, 0usize);
    for x in v {
        s += x * x;
        n += 1;
    }
    if n == 0 { 0.0 } else { (s / n as f64).sqrt() }
}

/// Least-squares amplitude of the component at `freq_hz` in `(t, x)` samples (fit of
/// `a cos ωt + b sin ωt + c`; exact for an integer number of periods).
pub fn amplitude_at(time_s: &[f64], x: &[f64], freq_hz: f64) -> f64 {
    let w = std::f64::consts::TAU * freq_hz;
    let (mut c, mut s) = (0.0, 0.0);
    let mean = x.iter().sum::<f64>() / x.len().max(1) as f64;
    for (t, v) in time_s.iter().zip(x) {
        c += (v - mean) * (w * t).cos();
        s += (v - mean) * (w * t).sin();
    }
    let n = x.len().max(1) as f64;
    2.0 * (c * c + s * s).sqrt() / n
}
