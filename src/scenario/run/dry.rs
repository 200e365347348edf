//! A dry run (`deltatwin check`): every stage of a scenario's protocol built as `run` builds it
//! and its drive checked against the real plant's hard limits ([`Plant::check_limits`]: stroke,
//! swing, reach), without simulating — so a breach in the last stage of a stepped sine is
//! refused before the first one runs (issue 16: everything `run` can refuse, `check` refuses).
//!
//! The response each stage gets is that of an ideal rigid machine: the platform follows its
//! drive exactly (centre and edge accelerometers read the commanded acceleration of their axis),
//! the sliders' forces read zero. A compensated multisine therefore converges at once, and its
//! drive is the ideal machine's, not the real one's: a real machine's resonance can still raise
//! the compensated drive above the limits during `run` (the one refusal `check` cannot foresee).
//! The design-force study (2.2) is not computed (its set count is bounded by the budget).

use super::{Channels, Plant, Progress, RunError};
use crate::signal::DriveTrajectory;
use std::ops::ControlFlow;

/// The edge accelerometers of the shipped plants (`X_y+`: the X accelerometer at the +y edge).
const EDGE_NAMES: [&str; 4] = ["x+", "x-", "y+", "y-"];

/// A plant that checks each drive against `inner`'s limits and answers as an ideal machine.
pub struct DryRun<'p> {
    pub inner: &'p dyn Plant,
    /// Stages met, in order (what `check` reports).
    pub stages: Vec<String>,
}

impl<'p> DryRun<'p> {
    pub fn new(inner: &'p dyn Plant) -> Self {
        Self {
            inner,
            stages: Vec::new(),
        }
    }
}

fn ideal_channels(drive: &DriveTrajectory) -> Channels {
    let n = drive.len();
    let a = drive.accel_mps2.clone();
    let mut edge_accel_mps2 = Vec::new();
    for edge in EDGE_NAMES {
        for (i, axis) in ["X", "Y", "Z"].iter().enumerate() {
            edge_accel_mps2.push((format!("{axis}_{edge}"), a[i].clone()));
        }
    }
    Channels {
        platform_accel_mps2: a,
        edge_accel_mps2,
        actuator_accel_mps2: std::array::from_fn(|_| vec![0.0; n]),
        actuator_force_n: std::array::from_fn(|_| vec![0.0; n]),
        samples: n,
        ..Channels::default()
    }
}

impl Plant for DryRun<'_> {
    fn simulate(
        &mut self,
        stage: &str,
        drive: &DriveTrajectory,
        _progress: &mut dyn FnMut(Progress) -> ControlFlow<()>,
    ) -> Result<Channels, RunError> {
        self.stages.push(stage.to_string());
        Ok(ideal_channels(drive))
    }

    fn settings(&self) -> serde_json::Value {
        serde_json::json!({ "plant": "dry run (ideal machine, the real plant's limits)" })
    }

    fn design_forces(&mut self, _sets: usize, _seed: u64) -> Result<serde_json::Value, RunError> {
        Ok(serde_json::json!({}))
    }

    fn check_limits(&self, drive: &DriveTrajectory) -> Result<Vec<String>, RunError> {
        self.inner.check_limits(drive)
    }
}
