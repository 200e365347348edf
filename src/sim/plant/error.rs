//! The plant's errors: what it refuses (bad input, exit 2) or fails on (exit 1), and how the
//! twin's own errors map onto the runner's.

use crate::body::foot_ankle::ParamsError;
use crate::kinematics::KinematicsError;
use crate::scenario::run::RunError;
use crate::sim::SimError;
use crate::sim::payload::PayloadError;
use std::path::PathBuf;
use thiserror::Error;

/// What the plant refuses or fails on, with the scenario file, key and value at fault.
#[derive(Debug, Error)]
pub enum PlantError {
    #[error("{}: {key} = {value} needs a [compliance] section in the model file", file.display())]
    MissingCompliance {
        file: PathBuf,
        key: &'static str,
        value: String,
    },
    #[error("{}: {key} = {value:?}: {source}", file.display())]
    FeetParams {
        file: PathBuf,
        key: &'static str,
        value: String,
        /// Boxed: the parameter file's error is large.
        #[source]
        source: Box<ParamsError>,
    },
    #[error("{}: {key}: {source}", file.display())]
    FeetModel {
        file: PathBuf,
        key: &'static str,
        #[source]
        source: PayloadError,
    },
    #[error(
        "at t = {time_s:.4} s (platform displacement x {:.2} mm, y {:.2} mm, z {:.2} mm): {source}",
        .displacement_m[0] * 1e3, .displacement_m[1] * 1e3, .displacement_m[2] * 1e3
    )]
    OutsideLimits {
        time_s: f64,
        displacement_m: [f64; 3],
        #[source]
        source: KinematicsError,
    },
}

/// A twin error as the runner's: leaving the machine is a limits error, an invalid twin
/// configuration (from the scenario's values) bad input, anything else a failure.
pub(crate) fn sim_err(e: SimError) -> RunError {
    match e {
        SimError::Trajectory { .. } | SimError::Kinematics(_) => RunError::limits(e),
        SimError::MissingCompliance
        | SimError::InvalidSetting { .. }
        | SimError::InvalidPlatformMass { .. }
        | SimError::InvalidPayload { .. } => RunError::plant_input(e),
        other => RunError::plant_failed(other),
    }
}
