//! The loaded machine and its parts: bodies (URDF links), joints (URDF joints and the parameter
//! file's loop closures), the kinematic roles, and what the rest of the crate asks of them.

use super::components::{Bearing, DriveTrain};
use super::params::Params;
use crate::kinematics::{Geometry, Limits};
use nalgebra::{Isometry3, Matrix3, Unit, Vector3};
use serde::Serialize;
use std::path::PathBuf;

/// Joint types the twin supports.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum JointKind {
    Fixed,
    Revolute,
    Prismatic,
    Spherical,
}

/// A rigid body of the machine (a URDF link).
#[derive(Debug, Clone, Serialize)]
pub struct Body {
    pub name: String,
    pub mass_kg: f64,
    /// Centre of mass in the link frame, m.
    pub com_m: Vector3<f64>,
    /// Inertia tensor about the CoM, expressed in the link frame, kg·m².
    pub inertia_kgm2: Matrix3<f64>,
    /// Pose of the link frame in the world at home (all joints at 0).
    #[serde(skip)]
    pub home: Isometry3<f64>,
    /// Simple visual shapes (for recordings).
    pub visuals: Vec<Visual>,
}

/// A visual shape of a body, in the link frame.
#[derive(Debug, Clone, Serialize)]
pub struct Visual {
    #[serde(skip)]
    pub origin: Isometry3<f64>,
    pub shape: Shape,
    pub rgba: [f64; 4],
}

/// Visual geometry (URDF primitives; meshes are not used by this model).
#[derive(Debug, Clone, Copy, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Shape {
    Box { size_m: [f64; 3] },
    Cylinder { radius_m: f64, length_m: f64 },
    Sphere { radius_m: f64 },
}

/// A joint, from the URDF or a loop closure of the parameter file.
#[derive(Debug, Clone, Serialize)]
pub struct Joint {
    pub name: String,
    pub kind: JointKind,
    /// Index into [`Machine::bodies`].
    pub parent: usize,
    pub child: usize,
    /// Joint frame in the parent link frame.
    #[serde(skip)]
    pub frame_parent: Isometry3<f64>,
    /// Joint frame in the child link frame (identity for URDF joints).
    #[serde(skip)]
    pub frame_child: Isometry3<f64>,
    /// Axis in the joint frame (revolute, prismatic), unit.
    #[serde(skip)]
    pub axis: Unit<Vector3<f64>>,
    /// `(lower, upper)` position limits, rad or m, if any.
    pub limits: Option<(f64, f64)>,
    /// Effort limit, N or N·m, if any.
    pub effort: Option<f64>,
    /// True for the joints of the parameter file that close a loop.
    pub loop_closure: bool,
}

/// Indices of the kinematic roles.
#[derive(Debug, Clone, Serialize)]
pub struct RoleIndex {
    pub base: usize,
    pub platform: usize,
    /// Joint indices of the sliders.
    pub sliders: [usize; 3],
    pub lower_cardans: [[usize; 2]; 3],
    pub upper_cardans: [[usize; 2]; 3],
}

/// A loaded, validated machine.
#[derive(Debug, Clone)]
pub struct Machine {
    pub name: String,
    pub urdf_path: PathBuf,
    pub params_path: PathBuf,
    pub bodies: Vec<Body>,
    pub joints: Vec<Joint>,
    pub roles: RoleIndex,
    /// Geometry derived from the URDF.
    pub geometry: Geometry,
    /// Platform centre (TCP) at home, world frame, m.
    pub home_platform_m: Vector3<f64>,
    /// Slider-side cardan centres' height at home, m.
    pub home_slider_m: [f64; 3],
    pub limits: Limits,
    /// Nominal workspace half sides (x, y, z), m: a warning, not a hard limit.
    pub workspace_half_m: [f64; 3],
    pub drive: DriveTrain,
    pub ball_bearing: Bearing,
    pub tapered_bearing: Bearing,
    /// The parsed parameter file, for sections other modules read.
    pub params: Params,
}

/// One-line-per-fact summary of a machine (what `deltatwin model check` prints).
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    pub name: String,
    pub urdf: String,
    pub params: String,
    pub bodies: usize,
    pub joints_urdf: usize,
    pub loop_closures: usize,
    pub total_mass_kg: f64,
    /// Mass of everything that moves with the sliders (not fixed to the base), kg.
    pub moving_mass_kg: f64,
    pub base_radius_mm: f64,
    pub platform_radius_mm: f64,
    pub link_length_mm: f64,
    pub actuator_angles_deg: [f64; 3],
    pub home_platform_height_m: f64,
    pub stroke_mm: f64,
    pub swing_max_deg: f64,
}

impl Machine {
    /// Index of a body by URDF name.
    pub fn body(&self, name: &str) -> Option<usize> {
        self.bodies.iter().position(|b| b.name == name)
    }

    /// Bodies rigidly attached to the base through fixed joints (including the base).
    pub fn fixed_to_base(&self) -> Vec<bool> {
        let mut fixed = vec![false; self.bodies.len()];
        fixed[self.roles.base] = true;
        loop {
            let mut changed = false;
            for j in self
                .joints
                .iter()
                .filter(|j| j.kind == JointKind::Fixed && !j.loop_closure)
            {
                if fixed[j.parent] && !fixed[j.child] {
                    fixed[j.child] = true;
                    changed = true;
                }
            }
            if !changed {
                return fixed;
            }
        }
    }

    /// Total mass of the bodies that move (not fixed to the base), kg.
    pub fn moving_mass_kg(&self) -> f64 {
        let fixed = self.fixed_to_base();
        self.bodies
            .iter()
            .zip(fixed)
            .filter(|(_, f)| !f)
            .map(|(b, _)| b.mass_kg)
            .sum()
    }

    /// The summary printed by `deltatwin model check`.
    pub fn summary(&self) -> Summary {
        let g = &self.geometry;
        Summary {
            name: self.name.clone(),
            urdf: self.urdf_path.display().to_string(),
            params: self.params_path.display().to_string(),
            bodies: self.bodies.len(),
            joints_urdf: self.joints.iter().filter(|j| !j.loop_closure).count(),
            loop_closures: self.joints.iter().filter(|j| j.loop_closure).count(),
            total_mass_kg: self.bodies.iter().map(|b| b.mass_kg).sum(),
            moving_mass_kg: self.moving_mass_kg(),
            base_radius_mm: g.base_radius_m * 1e3,
            platform_radius_mm: g.platform_radius_m * 1e3,
            link_length_mm: g.link_length_m * 1e3,
            actuator_angles_deg: g.actuator_angles_rad.map(f64::to_degrees),
            home_platform_height_m: self.home_platform_m.z,
            stroke_mm: self.limits.stroke_m * 1e3,
            swing_max_deg: self.limits.swing_max_rad.to_degrees(),
        }
    }
}
