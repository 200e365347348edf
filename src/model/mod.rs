//! The machine model: the URDF (read with `urdf-rs`) plus the parameter file keyed by URDF
//! names (thesis 2.1–2.3). Owns loading, validation and the derived geometry.
//!
//! May use: `urdf-rs`, `toml`, `toml_edit` (named parameters, [`named`]), `serde`, nalgebra, [`crate::kinematics`]. The parts' catalogue
//! data ([`components`]: drive train, bearings) are model data that [`crate::design`] checks.
//! Knows nothing of rapier or rerun: [`crate::sim`] builds its world from a [`Machine`].
//!
//! What the loader guarantees about a [`Machine`]:
//! - every joint's parent and child, every role and loop closure names an existing URDF element
//!   of the right type;
//! - every number is finite; masses are > 0; inertia tensors are positive semi-definite and their
//!   principal moments satisfy the triangle inequality; axes are non-zero;
//! - the URDF is a tree rooted at the base role;
//! - the three chains have the same `s`, `b`, `l` (within 1 µm) and the loop closures' anchors
//!   coincide at home: the kinematic [`Geometry`] is derived from the file, never from constants.

mod checks;
mod closures;
pub mod components;
mod geometry;
mod load;
mod machine;
pub mod named;
pub mod params;
mod roles;
pub mod rubber;
mod urdf;

pub use components::{Bearing, DriveTrain};
pub use machine::{Body, Joint, JointKind, Machine, RoleIndex, Shape, Summary, Visual};

use std::path::PathBuf;
use thiserror::Error;

/// Errors met while loading a model. Every variant names the file and the element.
#[derive(Debug, Error)]
pub enum ModelError {
    #[error(transparent)]
    File(#[from] crate::limits::InputFileError),
    #[error("{path}: [compliance.feet] damping_law = \"hysteretic\": {source}")]
    FeetDamping {
        path: PathBuf,
        #[source]
        source: rubber::RubberError,
    },
    #[error("{path}: not a valid URDF: {message}")]
    Urdf { path: PathBuf, message: String },
    #[error("{path}: the root element is <{found}>, expected <robot>: not a URDF")]
    NotARobot { path: PathBuf, found: String },
    #[error("{path}: elements nested deeper than {max_depth} levels (at byte {byte}): not a URDF")]
    TooDeep {
        path: PathBuf,
        byte: u64,
        max_depth: usize,
    },
    #[error("{path}: {message}")]
    Toml { path: PathBuf, message: String },
    #[error("{path}: {element} refers to {kind} `{name}`, which does not exist")]
    UnknownName {
        path: PathBuf,
        element: String,
        kind: &'static str,
        name: String,
    },
    #[error("{path}: {element}: {field} = {value} is not physical (expected {expected})")]
    NonPhysical {
        path: PathBuf,
        element: String,
        field: String,
        value: f64,
        expected: &'static str,
    },
    #[error("{path}: {element}: {problem}")]
    Inconsistent {
        path: PathBuf,
        element: String,
        problem: Inconsistency,
    },
}

/// What is inconsistent in a model whose every number is fine on its own.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum Inconsistency {
    #[error("defined twice")]
    DefinedTwice,
    #[error("a joint of this name is already in the URDF")]
    NameInUrdf,
    #[error("joint type {found} is not supported (fixed, revolute, continuous, prismatic)")]
    UnsupportedJointType { found: String },
    #[error(
        "link `{link}` has two parents: URDF must be a tree (close loops in the parameter file)"
    )]
    TwoParents { link: String },
    #[error("the base has a parent joint `{joint}`: the base must be the tree's root")]
    BaseHasParent { joint: String },
    #[error("has no parent joint but is not the base `{base}`")]
    Orphan { base: String },
    #[error("the link graph has a cycle")]
    Cycle,
    #[error("joint `{joint}` is {found}, expected {expected}")]
    WrongJointKind {
        joint: String,
        found: String,
        expected: String,
    },
    #[error("joint `{joint}` is already {first}: every role needs a joint of its own")]
    SharedRole { joint: String, first: String },
    #[error("anchors do not coincide at home: {parent_m:.6?} vs {child_m:.6?} m (world)")]
    AnchorsApart {
        parent_m: [f64; 3],
        child_m: [f64; 3],
    },
    #[error("slider axis must be vertical (+z), found {found:?}")]
    SliderNotVertical { found: [f64; 3] },
    #[error(
        "platform-side cardan centre at z = {cardan_z_m:.6} m, but the platform frame (TCP) is at z = {tcp_z_m:.6} m: the TCP must lie in the joint plane"
    )]
    TcpOffPlane { cardan_z_m: f64, tcp_z_m: f64 },
    #[error(
        "{quantity} differs between chains: {first_m:.6} m (chain 1) vs {other_m:.6} m (chain {chain})"
    )]
    ChainsDiffer {
        quantity: &'static str,
        first_m: f64,
        other_m: f64,
        chain: usize,
    },
    #[error(
        "home slider height {found_m:.6} m does not match the IK of the home platform ({ik_m:.6} m)"
    )]
    HomeOffIk { found_m: f64, ik_m: f64 },
    #[error(transparent)]
    Geometry(#[from] crate::kinematics::KinematicsError),
}
