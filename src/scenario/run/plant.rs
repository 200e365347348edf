//! The runner's side of the plant: the [`Plant`] trait a simulator implements (the rapier twin
//! in `crate::sim::plant`, a linear test plant in the tests), the [`Channels`] it measures, the
//! [`Progress`] it reports and the [`RunError`] of a run.
//!
//! May use the scenario, model, signal, analysis, compensation and record error types; knows no
//! simulator (the plant depends on this trait, not the reverse).

use crate::compensate;
use crate::scenario::ScenarioError;
use crate::signal::DriveTrajectory;
use nalgebra::Isometry3;
use std::ops::ControlFlow;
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
    /// `stage` names the protocol's stage whose drive does (empty outside a stage).
    #[error("the scenario leaves the machine's limits{}: {source}", if stage.is_empty() { String::new() } else { format!(" in stage `{stage}`") })]
    Limits {
        stage: String,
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
            stage: String::new(),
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
    /// With a foot-ankle payload (`payload.kind = "two_feet"`), the acceleration of the ankle
    /// (the model's point A, eq 4.16), world x/y/z, m/s²: the mean of the two feet's ankles.
    /// The sagittal model moves the ankle vertically only; x and y are the platform's motion
    /// under it. `None` without feet (and on plants that carry none).
    pub ankle_accel_mps2: Option<[Vec<f64>; 3]>,
    /// Actuator (slider) forces, N.
    pub actuator_force_n: [Vec<f64>; 3],
    /// Link axial forces (tension positive), N; empty when the plant has none.
    pub link_axial_force_n: [Vec<f64>; 3],
    /// Reaction at each slider-side cardan (on the cross, at the cardan centre) in the actuator
    /// frame (x radial, y tangential, z vertical): Fx, Fy, Fz in N, Mx, My, Mz in N·m; empty
    /// when the plant has none.
    pub cardan_reaction: [[Vec<f64>; 6]; 3],
    /// The cardans' outer-axis friction torques (the Dahl elements of `sim::friction`) by the
    /// model joint they sit on, N·m; empty when the plant has none (rigid machine, linear plant,
    /// friction off).
    pub cardan_friction_torque_nm: Vec<(String, Vec<f64>)>,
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

    /// The drives' force budget per actuator, N: `[continuous, peak]` (the motor's nominal and
    /// peak torque through the screw). The kinematic drive follows any set-point, so a stage
    /// whose read-back forces exceed it is flagged in the report; `None`: no budget.
    fn force_budget_n(&self) -> Option<[f64; 2]> {
        None
    }
}
