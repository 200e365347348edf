//! The URDF side of the loader (read with `urdf-rs`): links → [`Body`] (mass, CoM, inertia about
//! the CoM in the link frame, primitive visuals), joints → [`Joint`], and the home pose of every
//! link by walking the tree from the base with all joints at 0.

use super::ModelError;
use super::checks::{Checker, check_inertia};
use super::machine::{Body, Joint, JointKind, Shape, Visual};
use nalgebra::{Isometry3, Matrix3, Translation3, Unit, UnitQuaternion, Vector3};
use std::collections::HashMap;

/// A URDF origin (`xyz`, `rpy`: fixed-axis roll, pitch, yaw) as an isometry.
pub(super) fn iso(xyz: [f64; 3], rpy: [f64; 3]) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(xyz[0], xyz[1], xyz[2]),
        UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]),
    )
}

/// The URDF's links as bodies, and their indices by name.
pub(super) fn read_bodies(
    robot: &urdf_rs::Robot,
    cu: &Checker,
) -> Result<(Vec<Body>, HashMap<String, usize>), ModelError> {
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
        check_inertia(cu, &el, &local)?;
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
    Ok((bodies, by_name))
}

/// The URDF's joints, their indices by name, and each body's parent joint.
pub(super) struct UrdfJoints {
    pub(super) joints: Vec<Joint>,
    pub(super) joint_by_name: HashMap<String, usize>,
    pub(super) parent_of: Vec<Option<usize>>,
}

/// Read the URDF's joints (a tree: one parent per link).
pub(super) fn read_joints(
    robot: &urdf_rs::Robot,
    cu: &Checker,
    by_name: &HashMap<String, usize>,
    body_count: usize,
) -> Result<UrdfJoints, ModelError> {
    let mut joints = Vec::new();
    let mut joint_by_name: HashMap<String, usize> = HashMap::new();
    let mut parent_of: Vec<Option<usize>> = vec![None; body_count];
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
            urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => JointKind::Revolute,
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
    Ok(UrdfJoints {
        joints,
        joint_by_name,
        parent_of,
    })
}

/// Check the tree is rooted at `base` and set every body's home pose (joints at 0).
pub(super) fn place_at_home(
    bodies: &mut [Body],
    joints: &[Joint],
    parent_of: &[Option<usize>],
    base: usize,
    base_name: &str,
    cu: &Checker,
) -> Result<(), ModelError> {
    for (k, p) in parent_of.iter().enumerate() {
        if p.is_none() && k != base {
            return Err(cu.inconsistent(
                &format!("link `{}`", bodies[k].name),
                format!("has no parent joint but is not the base `{}`", base_name),
            ));
        }
    }
    // Home poses, by walking from the base (joints at 0).
    let mut done = vec![false; bodies.len()];
    done[base] = true;
    let mut remaining = bodies.len() - 1;
    while remaining > 0 {
        let mut progress = false;
        for j in joints {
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
    Ok(())
}
