//! The machine model: the URDF (read with `urdf-rs`) plus the parameter file keyed by URDF
//! names (thesis 2.1–2.3). Owns loading, validation and the derived geometry.
//!
//! May use: `urdf-rs`, `toml`, `serde`, nalgebra, [`crate::kinematics`], [`crate::design`] (for the
//! drive-train and bearing data types). Knows nothing of rapier or rerun: [`crate::sim`] builds its
//! world from a [`Machine`].
//!
//! What the loader guarantees about a [`Machine`]:
//! - every joint's parent and child, every role and loop closure names an existing URDF element
//!   of the right type;
//! - every number is finite; masses are > 0; inertia tensors are positive semi-definite and their
//!   principal moments satisfy the triangle inequality; axes are non-zero;
//! - the URDF is a tree rooted at the base role;
//! - the three chains have the same `s`, `b`, `l` (within 1 µm) and the loop closures' anchors
//!   coincide at home: the kinematic [`Geometry`] is derived from the file, never from constants.

pub mod params;

use crate::design::{Bearing, DriveTrain};
use crate::kinematics::{Geometry, Limits};
use nalgebra::{Isometry3, Matrix3, Point3, Translation3, Unit, UnitQuaternion, Vector3};
use params::{ClosureKind, Params};
use serde::Serialize;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// Errors met while loading a model. Every variant names the file and the element.
#[derive(Debug, Error)]
pub enum ModelError {
    #[error("cannot read {path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path}: not a valid URDF: {message}")]
    Urdf { path: PathBuf, message: String },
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
    #[error("{path}: {element}: {message}")]
    Inconsistent {
        path: PathBuf,
        element: String,
        message: String,
    },
}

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

fn iso(xyz: [f64; 3], rpy: [f64; 3]) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(xyz[0], xyz[1], xyz[2]),
        UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]),
    )
}

struct Checker<'a> {
    path: &'a Path,
}

impl Checker<'_> {
    fn finite(&self, element: &str, field: &str, v: f64) -> Result<f64, ModelError> {
        if v.is_finite() {
            Ok(v)
        } else {
            Err(self.bad(element, field, v, "a finite number"))
        }
    }
    fn positive(&self, element: &str, field: &str, v: f64) -> Result<f64, ModelError> {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            Err(self.bad(element, field, v, "a finite value > 0"))
        }
    }
    fn vec3(&self, element: &str, field: &str, v: [f64; 3]) -> Result<[f64; 3], ModelError> {
        for (k, c) in v.iter().enumerate() {
            self.finite(element, &format!("{field}[{k}]"), *c)?;
        }
        Ok(v)
    }
    fn bad(&self, element: &str, field: &str, value: f64, expected: &'static str) -> ModelError {
        ModelError::NonPhysical {
            path: self.path.to_path_buf(),
            element: element.to_string(),
            field: field.to_string(),
            value,
            expected,
        }
    }
    fn inconsistent(&self, element: &str, message: String) -> ModelError {
        ModelError::Inconsistent {
            path: self.path.to_path_buf(),
            element: element.to_string(),
            message,
        }
    }
    fn unknown(&self, element: &str, kind: &'static str, name: &str) -> ModelError {
        ModelError::UnknownName {
            path: self.path.to_path_buf(),
            element: element.to_string(),
            kind,
            name: name.to_string(),
        }
    }
}

/// Validate an inertia tensor: symmetric by construction, principal moments ≥ 0 and each at
/// most the sum of the other two (a physical mass distribution).
fn check_inertia(c: &Checker, element: &str, i: &Matrix3<f64>) -> Result<(), ModelError> {
    let eig = i.symmetric_eigenvalues();
    let (a, b, d) = (eig[0], eig[1], eig[2]);
    let tol = 1e-12 * (a.abs() + b.abs() + d.abs()).max(1e-30);
    for (k, m) in [a, b, d].iter().enumerate() {
        if *m < -tol {
            return Err(c.bad(
                element,
                &format!("inertia principal moment {k}"),
                *m,
                "≥ 0 kg·m²",
            ));
        }
    }
    for (k, (m, o1, o2)) in [(a, b, d), (b, a, d), (d, a, b)].iter().enumerate() {
        if *m > o1 + o2 + tol {
            return Err(c.bad(
                element,
                &format!("inertia principal moment {k}"),
                *m,
                "at most the sum of the other two (triangle inequality)",
            ));
        }
    }
    Ok(())
}

impl Machine {
    /// Load a machine from its parameter file (which names its URDF) or from its URDF (the
    /// parameter file is then the `.toml` beside it with the same stem).
    pub fn load(path: impl AsRef<Path>) -> Result<Self, ModelError> {
        let path = path.as_ref();
        let params_path = if path.extension().is_some_and(|e| e == "urdf") {
            path.with_extension("toml")
        } else {
            path.to_path_buf()
        };
        let text = std::fs::read_to_string(&params_path).map_err(|source| ModelError::Io {
            path: params_path.clone(),
            source,
        })?;
        let params: Params = toml::from_str(&text).map_err(|e| ModelError::Toml {
            path: params_path.clone(),
            message: e.to_string().trim_end().to_string(),
        })?;
        let urdf_path = params_path
            .parent()
            .unwrap_or(Path::new("."))
            .join(&params.urdf);
        let urdf_text = std::fs::read_to_string(&urdf_path).map_err(|source| ModelError::Io {
            path: urdf_path.clone(),
            source,
        })?;
        Self::from_parts(&urdf_text, &urdf_path, params, &params_path)
    }

    /// Build from an URDF text and parsed parameters (paths are used in messages only).
    pub fn from_parts(
        urdf_text: &str,
        urdf_path: &Path,
        params: Params,
        params_path: &Path,
    ) -> Result<Self, ModelError> {
        let robot = urdf_rs::read_from_string(urdf_text).map_err(|e| ModelError::Urdf {
            path: urdf_path.to_path_buf(),
            message: e.to_string(),
        })?;
        let cu = Checker { path: urdf_path };
        let cp = Checker { path: params_path };

        // Bodies.
        let mut bodies = Vec::with_capacity(robot.links.len());
        let mut by_name: HashMap<String, usize> = HashMap::new();
        for l in &robot.links {
            let el = format!("link `{}`", l.name);
            if by_name.insert(l.name.clone(), bodies.len()).is_some() {
                return Err(cu.inconsistent(&el, "defined twice".into()));
            }
            let m = cu.positive(&el, "mass", l.inertial.mass.value)?;
            let o = &l.inertial.origin;
            let xyz = cu.vec3(&el, "inertial origin xyz", o.xyz.0)?;
            let rpy = cu.vec3(&el, "inertial origin rpy", o.rpy.0)?;
            let n = &l.inertial.inertia;
            for (f, v) in [
                ("ixx", n.ixx),
                ("ixy", n.ixy),
                ("ixz", n.ixz),
                ("iyy", n.iyy),
                ("iyz", n.iyz),
                ("izz", n.izz),
            ] {
                cu.finite(&el, f, v)?;
            }
            let local = Matrix3::new(
                n.ixx, n.ixy, n.ixz, n.ixy, n.iyy, n.iyz, n.ixz, n.iyz, n.izz,
            );
            check_inertia(&cu, &el, &local)?;
            let r = *iso(xyz, rpy).rotation.to_rotation_matrix().matrix();
            let visuals = l
                .visual
                .iter()
                .filter_map(|v| {
                    let shape = match &v.geometry {
                        urdf_rs::Geometry::Box { size } => Shape::Box { size_m: size.0 },
                        urdf_rs::Geometry::Cylinder { radius, length } => Shape::Cylinder {
                            radius_m: *radius,
                            length_m: *length,
                        },
                        urdf_rs::Geometry::Sphere { radius } => Shape::Sphere { radius_m: *radius },
                        _ => return None,
                    };
                    let rgba = v
                        .material
                        .as_ref()
                        .and_then(|m| m.color.as_ref())
                        .map(|c| c.rgba.0)
                        .unwrap_or([0.6, 0.6, 0.6, 1.0]);
                    Some(Visual {
                        origin: iso(v.origin.xyz.0, v.origin.rpy.0),
                        shape,
                        rgba,
                    })
                })
                .collect();
            bodies.push(Body {
                name: l.name.clone(),
                mass_kg: m,
                com_m: Vector3::from(xyz),
                inertia_kgm2: r * local * r.transpose(),
                home: Isometry3::identity(),
                visuals,
            });
        }

        // URDF joints.
        let mut joints = Vec::new();
        let mut joint_by_name: HashMap<String, usize> = HashMap::new();
        let mut parent_of: Vec<Option<usize>> = vec![None; bodies.len()];
        for j in &robot.joints {
            let el = format!("joint `{}`", j.name);
            let parent = *by_name
                .get(&j.parent.link)
                .ok_or_else(|| cu.unknown(&el, "parent link", &j.parent.link))?;
            let child = *by_name
                .get(&j.child.link)
                .ok_or_else(|| cu.unknown(&el, "child link", &j.child.link))?;
            let kind = match j.joint_type {
                urdf_rs::JointType::Fixed => JointKind::Fixed,
                urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => {
                    JointKind::Revolute
                }
                urdf_rs::JointType::Prismatic => JointKind::Prismatic,
                urdf_rs::JointType::Spherical => JointKind::Spherical,
                ref other => {
                    return Err(cu.inconsistent(
                        &el,
                        format!("joint type {other:?} is not supported (fixed, revolute, continuous, prismatic)"),
                    ));
                }
            };
            let xyz = cu.vec3(&el, "origin xyz", j.origin.xyz.0)?;
            let rpy = cu.vec3(&el, "origin rpy", j.origin.rpy.0)?;
            let axis_raw = Vector3::from(cu.vec3(&el, "axis xyz", j.axis.xyz.0)?);
            let axis = Unit::try_new(axis_raw, 1e-12)
                .ok_or_else(|| cu.bad(&el, "axis xyz norm", axis_raw.norm(), "a non-zero axis"))?;
            if parent_of[child].is_some() {
                return Err(cu.inconsistent(
                    &el,
                    format!("link `{}` has two parents: URDF must be a tree (close loops in the parameter file)", j.child.link),
                ));
            }
            parent_of[child] = Some(joints.len());
            let limited = matches!(
                j.joint_type,
                urdf_rs::JointType::Revolute | urdf_rs::JointType::Prismatic
            );
            let limits = if limited {
                let lo = cu.finite(&el, "limit lower", j.limit.lower)?;
                let hi = cu.finite(&el, "limit upper", j.limit.upper)?;
                if hi < lo {
                    return Err(cu.bad(&el, "limit upper", hi, "≥ limit lower"));
                }
                Some((lo, hi))
            } else {
                None
            };
            let effort = if limited && j.limit.effort > 0.0 {
                Some(cu.positive(&el, "limit effort", j.limit.effort)?)
            } else {
                None
            };
            joint_by_name.insert(j.name.clone(), joints.len());
            joints.push(Joint {
                name: j.name.clone(),
                kind,
                parent,
                child,
                frame_parent: iso(xyz, rpy),
                frame_child: Isometry3::identity(),
                axis,
                limits,
                effort,
                loop_closure: false,
            });
        }

        // Tree rooted at the base role.
        let base = *by_name
            .get(&params.roles.base)
            .ok_or_else(|| cp.unknown("roles.base", "link", &params.roles.base))?;
        for (k, p) in parent_of.iter().enumerate() {
            if p.is_none() && k != base {
                return Err(cu.inconsistent(
                    &format!("link `{}`", bodies[k].name),
                    format!(
                        "has no parent joint but is not the base `{}`",
                        params.roles.base
                    ),
                ));
            }
        }
        // Home poses, by walking from the base (joints at 0).
        let mut done = vec![false; bodies.len()];
        done[base] = true;
        let mut remaining = bodies.len() - 1;
        while remaining > 0 {
            let mut progress = false;
            for j in &joints {
                if done[j.parent] && !done[j.child] {
                    bodies[j.child].home = bodies[j.parent].home * j.frame_parent;
                    done[j.child] = true;
                    remaining -= 1;
                    progress = true;
                }
            }
            if !progress {
                return Err(cu.inconsistent("robot", "the link graph has a cycle".into()));
            }
        }

        // Loop closures.
        for (k, lc) in params.loop_closure.iter().enumerate() {
            let el = format!("loop_closure[{k}] `{}`", lc.name);
            if joint_by_name.contains_key(&lc.name) {
                return Err(
                    cp.inconsistent(&el, "a joint of this name is already in the URDF".into())
                );
            }
            let parent = *by_name
                .get(&lc.parent)
                .ok_or_else(|| cp.unknown(&el, "parent link", &lc.parent))?;
            let child = *by_name
                .get(&lc.child)
                .ok_or_else(|| cp.unknown(&el, "child link", &lc.child))?;
            let ap = Vector3::from(cp.vec3(&el, "anchor_parent_m", lc.anchor_parent_m)?);
            let ac = Vector3::from(cp.vec3(&el, "anchor_child_m", lc.anchor_child_m)?);
            let ax = Vector3::from(cp.vec3(&el, "axis", lc.axis)?);
            let axis = Unit::try_new(ax, 1e-12)
                .ok_or_else(|| cp.bad(&el, "axis norm", ax.norm(), "a non-zero axis"))?;
            let wp = bodies[parent].home * Point3::from(ap);
            let wc = bodies[child].home * Point3::from(ac);
            if (wp - wc).norm() > 1e-6 {
                return Err(cp.inconsistent(
                    &el,
                    format!(
                        "anchors do not coincide at home: {:.6?} vs {:.6?} m (world)",
                        wp.coords.as_slice(),
                        wc.coords.as_slice()
                    ),
                ));
            }
            // Child-side frame: same world orientation as the parent-side frame at home.
            let frame_parent =
                Isometry3::from_parts(Translation3::from(ap), UnitQuaternion::identity());
            let world_frame = bodies[parent].home * frame_parent;
            let frame_child = bodies[child].home.inverse() * world_frame;
            joint_by_name.insert(lc.name.clone(), joints.len());
            joints.push(Joint {
                name: lc.name.clone(),
                kind: match lc.kind {
                    ClosureKind::Revolute => JointKind::Revolute,
                    ClosureKind::Spherical => JointKind::Spherical,
                    ClosureKind::Fixed => JointKind::Fixed,
                },
                parent,
                child,
                frame_parent,
                frame_child,
                axis,
                limits: None,
                effort: None,
                loop_closure: true,
            });
        }

        // Roles.
        let r = &params.roles;
        let platform = *by_name
            .get(&r.platform)
            .ok_or_else(|| cp.unknown("roles.platform", "link", &r.platform))?;
        let joint_of = |key: String, name: &str, kind: JointKind| -> Result<usize, ModelError> {
            let j = *joint_by_name
                .get(name)
                .ok_or_else(|| cp.unknown(&key, "joint", name))?;
            if joints[j].kind != kind {
                return Err(cp.inconsistent(
                    &key,
                    format!("joint `{name}` is {:?}, expected {kind:?}", joints[j].kind),
                ));
            }
            Ok(j)
        };
        let mut sliders = [0; 3];
        let mut lower = [[0; 2]; 3];
        let mut upper = [[0; 2]; 3];
        for i in 0..3 {
            sliders[i] = joint_of(
                format!("roles.sliders[{i}]"),
                &r.sliders[i],
                JointKind::Prismatic,
            )?;
            for k in 0..2 {
                lower[i][k] = joint_of(
                    format!("roles.lower_cardans[{i}][{k}]"),
                    &r.lower_cardans[i][k],
                    JointKind::Revolute,
                )?;
                upper[i][k] = joint_of(
                    format!("roles.upper_cardans[{i}][{k}]"),
                    &r.upper_cardans[i][k],
                    JointKind::Revolute,
                )?;
            }
        }

        // Limits.
        let lp = &params.limits;
        cp.positive("limits", "stroke_m", lp.stroke_m)?;
        cp.positive("limits", "swing_max_deg", lp.swing_max_deg)?;
        for (k, v) in lp.workspace_half_m.iter().enumerate() {
            cp.positive("limits", &format!("workspace_half_m[{k}]"), *v)?;
        }
        params
            .drive
            .validate()
            .map_err(|e| cp.inconsistent("drive", e.to_string()))?;
        for (key, b) in [
            ("bearings.ball", &params.bearings.ball),
            ("bearings.tapered", &params.bearings.tapered),
        ] {
            for (f, v) in [
                ("bore_m", b.bore_m),
                ("outer_diameter_m", b.outer_diameter_m),
                ("width_m", b.width_m),
                ("dynamic_rating_n", b.dynamic_rating_n),
                ("static_rating_n", b.static_rating_n),
                ("e", b.e),
                ("y0", b.y0),
                ("y1", b.y1),
                ("x", b.x),
            ] {
                cp.positive(key, f, v)?;
            }
        }

        if let Some(c) = &params.compliance {
            for (key, v) in [
                (
                    "rail.vertex_stiffness_n_per_m",
                    c.rail.vertex_stiffness_n_per_m,
                ),
                ("rail.vertex_spacing_along_m", c.rail.vertex_spacing_along_m),
                (
                    "rail.vertex_spacing_across_m",
                    c.rail.vertex_spacing_across_m,
                ),
                (
                    "screw.axial_stiffness_n_per_m",
                    c.screw.axial_stiffness_n_per_m,
                ),
                (
                    "bearings.ball_radial_deflection_m",
                    c.bearings.ball_radial_deflection_m,
                ),
                ("bearings.ball_radial_load_n", c.bearings.ball_radial_load_n),
                (
                    "bearings.tapered_radial_deflection_m",
                    c.bearings.tapered_radial_deflection_m,
                ),
                (
                    "bearings.tapered_radial_load_n",
                    c.bearings.tapered_radial_load_n,
                ),
                ("bearings.ball_pair_spread_m", c.bearings.ball_pair_spread_m),
                (
                    "bearings.tapered_pair_spread_m",
                    c.bearings.tapered_pair_spread_m,
                ),
                ("link.youngs_modulus_pa", c.link.youngs_modulus_pa),
                ("link.section_side_m", c.link.section_side_m),
                ("link.free_length_m", c.link.free_length_m),
                ("feet.circle_radius_m", c.feet.circle_radius_m),
                (
                    "feet.shear_stiffness_n_per_m",
                    c.feet.shear_stiffness_n_per_m,
                ),
                (
                    "feet.vertical_stiffness_n_per_m",
                    c.feet.vertical_stiffness_n_per_m,
                ),
                ("feet.reference_frequency_hz", c.feet.reference_frequency_hz),
            ] {
                cp.positive("compliance", key, v)?;
            }
            for (key, v) in [
                ("rail.damping_ratio", c.rail.damping_ratio),
                ("screw.damping_ratio", c.screw.damping_ratio),
                ("link.damping_ratio", c.link.damping_ratio),
                ("feet.loss_factor", c.feet.loss_factor),
            ] {
                if !(v.is_finite() && v >= 0.0) {
                    return Err(cp.bad("compliance", key, v, "finite and ≥ 0"));
                }
            }
            if !(c.link.poisson_ratio > -1.0 && c.link.poisson_ratio < 0.5) {
                return Err(cp.bad(
                    "compliance",
                    "link.poisson_ratio",
                    c.link.poisson_ratio,
                    "between -1 and 0.5",
                ));
            }
            if c.feet.count < 3 {
                return Err(cp.bad(
                    "compliance",
                    "feet.count",
                    c.feet.count as f64,
                    "at least 3 feet",
                ));
            }
        }

        // Geometry from the URDF: s, b, l per chain, which must agree.
        let world_point = |j: usize| -> Vector3<f64> {
            let jt = &joints[j];
            (bodies[jt.parent].home * jt.frame_parent)
                .translation
                .vector
        };
        let pc = bodies[platform].home.translation.vector;
        let mut s = [0.0; 3];
        let mut b = [0.0; 3];
        let mut l = [0.0; 3];
        let mut ang = [0.0; 3];
        let mut qz = [0.0; 3];
        for i in 0..3 {
            let sl = &joints[sliders[i]];
            let ax_world =
                (bodies[sl.parent].home * sl.frame_parent).rotation * sl.axis.into_inner();
            if (ax_world - Vector3::z()).norm() > 1e-9 {
                return Err(cu.inconsistent(
                    &format!("joint `{}`", sl.name),
                    format!(
                        "slider axis must be vertical (+z), found {:?}",
                        ax_world.as_slice()
                    ),
                ));
            }
            let lo = world_point(lower[i][0]);
            let up = world_point(upper[i][0]);
            s[i] = (lo.x * lo.x + lo.y * lo.y).sqrt();
            ang[i] = lo.y.atan2(lo.x).rem_euclid(std::f64::consts::TAU);
            b[i] = ((up.x - pc.x).powi(2) + (up.y - pc.y).powi(2)).sqrt();
            l[i] = (up - lo).norm();
            qz[i] = lo.z;
            if (up.z - pc.z).abs() > 1e-6 {
                return Err(cu.inconsistent(
                    &format!("joint `{}`", joints[upper[i][0]].name),
                    format!(
                        "platform-side cardan centre at z = {:.6} m, but the platform frame (TCP) is at z = {:.6} m: the TCP must lie in the joint plane",
                        up.z, pc.z
                    ),
                ));
            }
        }
        for i in 1..3 {
            for (name, v) in [
                ("base radius s", s),
                ("platform radius b", b),
                ("link length l", l),
            ] {
                if (v[i] - v[0]).abs() > 1e-6 {
                    return Err(cu.inconsistent(
                        "robot",
                        format!("{name} differs between chains: {:.6} m (chain 1) vs {:.6} m (chain {})", v[0], v[i], i + 1),
                    ));
                }
            }
        }
        let geometry = Geometry::with_angles(s[0], b[0], l[0], ang)
            .map_err(|e| cu.inconsistent("robot", e.to_string()))?;
        let home_platform_m = pc;
        let limits = Limits {
            home_m: home_platform_m.into(),
            stroke_m: lp.stroke_m,
            swing_max_rad: lp.swing_max_deg.to_radians(),
        };
        let q_home = geometry
            .inverse(&home_platform_m)
            .map_err(|e| cu.inconsistent("robot", e.to_string()))?;
        for i in 0..3 {
            if (q_home[i] - qz[i]).abs() > 1e-6 {
                return Err(cu.inconsistent(
                    &format!("joint `{}`", joints[sliders[i]].name),
                    format!("home slider height {:.6} m does not match the IK of the home platform ({:.6} m)", qz[i], q_home[i]),
                ));
            }
        }

        Ok(Machine {
            name: robot.name.clone(),
            urdf_path: urdf_path.to_path_buf(),
            params_path: params_path.to_path_buf(),
            roles: RoleIndex {
                base,
                platform,
                sliders,
                lower_cardans: lower,
                upper_cardans: upper,
            },
            geometry,
            home_platform_m,
            home_slider_m: qz,
            limits,
            workspace_half_m: lp.workspace_half_m,
            drive: params.drive,
            ball_bearing: params.bearings.ball.clone(),
            tapered_bearing: params.bearings.tapered.clone(),
            bodies,
            joints,
            params,
        })
    }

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

#[cfg(test)]
mod tests {
    use super::*;

    fn model_path() -> PathBuf {
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("models/delta_shaker.toml")
    }

    #[test]
    fn thesis_model_geometry_comes_from_the_urdf() {
        let m = Machine::load(model_path()).unwrap();
        let g = m.geometry;
        assert!((g.base_radius_m - 0.420).abs() < 1e-9);
        assert!((g.platform_radius_m - 0.250).abs() < 1e-9);
        assert!((g.link_length_m - 0.215).abs() < 1e-9);
        let deg = g.actuator_angles_rad.map(f64::to_degrees);
        for (d, e) in deg.iter().zip([0.0, 120.0, 240.0]) {
            assert!((d - e).abs() < 1e-9, "{deg:?}");
        }
        assert_eq!(m.joints.iter().filter(|j| j.loop_closure).count(), 2);
    }

    #[test]
    fn moving_mass_is_the_thesis_32_kg() {
        let m = Machine::load(model_path()).unwrap();
        assert!(
            (m.moving_mass_kg() - 32.0).abs() < 0.5,
            "{}",
            m.moving_mass_kg()
        );
    }

    #[test]
    fn loading_the_urdf_path_finds_the_parameter_file() {
        let p = model_path().with_extension("urdf");
        assert!(Machine::load(p).is_ok());
    }

    #[test]
    fn inertia_violating_the_triangle_inequality_is_rejected() {
        let c = Checker {
            path: Path::new("x.urdf"),
        };
        let i = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, 3.0));
        assert!(matches!(
            check_inertia(&c, "link `a`", &i),
            Err(ModelError::NonPhysical { .. })
        ));
        let ok = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, 2.0));
        assert!(check_inertia(&c, "link `a`", &ok).is_ok());
    }
}
