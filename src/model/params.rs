//! The machine parameter file (`models/delta_shaker.toml`): the serde schema.
//!
//! Unknown keys are rejected (`deny_unknown_fields`), so a misspelt key is an error with its line
//! and column, not a silently ignored value. Numbers are checked for finiteness and physical
//! range by [`super::Machine::load`].

use crate::design::{Bearing, DriveTrain};
use serde::Deserialize;

/// Top level of the parameter file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Params {
    /// URDF file, relative to the parameter file.
    pub urdf: String,
    pub roles: Roles,
    #[serde(default)]
    pub loop_closure: Vec<LoopClosure>,
    pub limits: LimitsParams,
    pub drive: DriveTrain,
    pub bearings: Bearings,
}

/// URDF names of the machine's kinematic roles.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Roles {
    pub base: String,
    pub platform: String,
    /// Prismatic joints, actuator 1..3.
    pub sliders: [String; 3],
    /// Slider-side cardan revolutes, (carriage side, link side), per chain.
    pub lower_cardans: [[String; 2]; 3],
    /// Platform-side cardan revolutes, (link side, platform side), per chain.
    pub upper_cardans: [[String; 2]; 3],
}

/// Kind of a loop-closing joint.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ClosureKind {
    Revolute,
    Spherical,
    Fixed,
}

/// A joint URDF cannot express because it closes a kinematic loop.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LoopClosure {
    pub name: String,
    pub kind: ClosureKind,
    pub parent: String,
    pub child: String,
    /// Joint centre in the parent link frame, m.
    pub anchor_parent_m: [f64; 3],
    /// Joint centre in the child link frame, m.
    pub anchor_child_m: [f64; 3],
    /// Joint axis in the parent link frame (revolute), unit vector.
    pub axis: [f64; 3],
}

/// Hard limits and the nominal workspace.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LimitsParams {
    pub stroke_m: f64,
    pub swing_max_deg: f64,
    pub workspace_half_m: [f64; 3],
}

/// The two cardan bearing types.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bearings {
    pub ball: Bearing,
    pub tapered: Bearing,
}
