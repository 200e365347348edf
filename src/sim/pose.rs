//! The twin at a pose of its workspace (issue 12 item 2: the linear model "about any pose in
//! the workspace", checked against the rapier EMA and drive FRF at workspace corners).
//!
//! A pose is the platform's offset from home, m. It is checked against the nominal workspace
//! box of the model file (`limits.workspace_half_m`, thesis Ch. II: ±20 / ±20 / ±30 mm; inside
//! the box, boundary included) and the hard limits (reach, stroke, swing:
//! [`crate::kinematics::Limits::check`]); the machine is then moved there by its own drive, on
//! a quintic ramp of the platform offset (no velocity or acceleration jump) with the servo's
//! velocity and acceleration feedforward, and held while it settles.
//!
//! Why the twin is moved rather than built at the pose: [`Twin::new`] makes every body, joint
//! frame and spring at the URDF's home, in one place; a pose reached by the drive is the
//! machine's own equilibrium there (gravity sag, servo error, spring preloads), as on the lab's
//! machine, with no second construction path to keep in step. The springs keep their home
//! values: the folded links' series stiffness is exact at home only (the link angle φ moves by
//! ≈ 4° at the workspace's edge, [`super::LinkCompliance::Folded`]), so the rapier twin and its
//! linear model at a corner are the same machine, which is a few per cent off the split one's
//! stiffness there.
//!
//! Owns [`PoseMove`] and the pose checks. May use [`super::Twin`], [`super::stepping`], the
//! trajectory's IK ([`super::trajectory`]) and [`crate::model::Machine`].

use super::stepping::{ChainCheck, step_loop};
use super::trajectory::{SliderTrajectory, smoothstep5};
use super::{SimError, Twin};
use crate::model::Machine;
use nalgebra::Vector3;
use serde::Serialize;
use std::ops::ControlFlow;

/// Steps between two chain checks while moving (as the periodic runs).
const CHAIN_CHECK_EVERY_STEPS: usize = 64;

/// A move of the platform from home to `offset_m` and the rest there.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PoseMove {
    /// Platform offset from home (x, y, z), m.
    pub offset_m: [f64; 3],
    /// Duration of the quintic ramp, s.
    pub ramp_s: f64,
    /// Rest at the pose after the ramp, s.
    pub hold_s: f64,
}

impl PoseMove {
    /// Ramp of the linear model's reads: 0.25 s takes the platform 20 mm at a peak 1.85 m/s²
    /// (5.77 d / T²), well inside the servo's reach.
    pub const RAMP_S: f64 = 0.25;
    /// Rest of the linear model's reads: the platform's 43 Hz yaw on the feet (ζ ≈ 0.036)
    /// decays by e^−2.4 in 0.25 s, the anchored one (ζ ≈ 0.018) by e^−1.2; what is left of the
    /// ramp's excitation, micrometres, moves no frame the linear model reads by a measurable
    /// amount (`sim::pose::move_to_pose_brings_the_platform_to_the_pose`).
    pub const HOLD_S: f64 = 0.25;

    /// The move to `offset_m` with the linear model's ramp and rest.
    pub fn to(offset_m: [f64; 3]) -> Self {
        Self {
            offset_m,
            ramp_s: Self::RAMP_S,
            hold_s: Self::HOLD_S,
        }
    }

    /// Home: no move at all (a zero offset takes no step, so every result at home is the
    /// one without a pose, bit for bit).
    pub fn is_home(&self) -> bool {
        self.offset_m == [0.0; 3]
    }

    /// The largest platform acceleration the allowed moves take, m/s² (assumption: the
    /// thesis's highest test level, 5 m/s² in 3.2.2, well inside the drive's reach). The
    /// linear model's move to the box's far corner (41 mm in 0.25 s) takes 3.8.
    pub const MAX_ACCEL_MPS2: f64 = 5.0;

    /// Peak acceleration of the quintic ramp, `(10/√3) |d| / T²`, m/s².
    pub fn peak_accel_mps2(&self) -> f64 {
        10.0 / 3f64.sqrt() * Vector3::from(self.offset_m).norm() / (self.ramp_s * self.ramp_s)
    }

    /// Check the ramp and the rest at step `dt_s` (home: nothing to check): a ramp too short
    /// for [`Self::MAX_ACCEL_MPS2`], a rest that is negative or not finite, or more steps than
    /// the run-sample limit ([`crate::limits::Limit::RunSamples`]) are refused.
    pub fn check(&self, dt_s: f64) -> Result<(), SimError> {
        if self.is_home() {
            return Ok(());
        }
        let refuse = |reason: &'static str| SimError::InvalidPoseMove {
            ramp_s: self.ramp_s,
            hold_s: self.hold_s,
            reason,
        };
        let finite = self.ramp_s.is_finite() && self.hold_s.is_finite() && dt_s.is_finite();
        if !(finite && self.ramp_s > 0.0 && self.hold_s >= 0.0 && dt_s > 0.0) {
            return Err(refuse(
                "the ramp must be > 0 s, the rest ≥ 0 s and the step > 0 s, all finite",
            ));
        }
        // Written so that a NaN acceleration is refused too.
        let within = self.peak_accel_mps2() <= Self::MAX_ACCEL_MPS2;
        if !within {
            return Err(refuse(
                "the ramp is too short: its peak acceleration exceeds 5 m/s²",
            ));
        }
        let steps = (self.ramp_s + self.hold_s) / dt_s;
        let bounded = steps <= crate::limits::Limit::RunSamples.value();
        if !bounded {
            return Err(refuse(
                "the move takes more steps than the run-sample limit (README \"Limits\")",
            ));
        }
        Ok(())
    }
}

/// The slider set-points of the pose `offset_m` (m from home): checked inside the nominal
/// workspace box and against the hard limits.
pub fn pose_setpoints(machine: &Machine, offset_m: [f64; 3]) -> Result<[f64; 3], SimError> {
    const AXES: [&str; 3] = ["x", "y", "z"];
    for (k, (&d, &half)) in offset_m.iter().zip(&machine.workspace_half_m).enumerate() {
        if !d.is_finite() || d.abs() > half * (1.0 + 1e-12) {
            return Err(SimError::PoseOutsideWorkspace {
                axis: AXES[k],
                offset_m: d,
                half_m: half,
            });
        }
    }
    let p = Vector3::from(machine.limits.home_m) + Vector3::from(offset_m);
    let check = machine.limits.check(&machine.geometry, &p)?;
    Ok(check.q_m)
}

/// Move `twin` (at rest at home, as [`Twin::new`] builds it) to `pose` by its drive and hold
/// it there; returns the pose's slider set-points (the hold's, for what follows). A home pose
/// takes no step.
pub fn move_to_pose(
    twin: &mut Twin,
    machine: &Machine,
    pose: &PoseMove,
) -> Result<[f64; 3], SimError> {
    let q_pose = pose_setpoints(machine, pose.offset_m)?;
    if pose.is_home() {
        return Ok(machine.home_slider_m);
    }
    let dt = twin.config().solver.dt_s;
    pose.check(dt)?;
    let ramp = (pose.ramp_s / dt).round().max(1.0) as usize;
    let steps = ramp + (pose.hold_s / dt).round() as usize;
    let offset = Vector3::from(pose.offset_m);
    let ramp_s = ramp as f64 * dt;
    let traj = SliderTrajectory::from_fn(
        |t| offset * smoothstep5(t / ramp_s),
        &machine.geometry,
        &machine.limits,
        dt,
        0.0,
        steps + 1,
    )?;
    let qs = &traj.q_m;
    let check = ChainCheck {
        every_steps: CHAIN_CHECK_EVERY_STEPS,
        phase_steps: 0,
    };
    step_loop(
        twin,
        None,
        steps,
        check,
        |n| Ok(super::periodic::backward_difference_setpoint(qs, n, dt)),
        |_, _, _| ControlFlow::Continue(()),
    )?;
    Ok(q_pose)
}
