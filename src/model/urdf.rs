//! The URDF side of the loader (read with `urdf-rs`): links → [`Body`] (mass, CoM, inertia about
//! the CoM in the link frame, primitive visuals), joints → [`Joint`], and the home pose of every
//! link by walking the tree from the base with all joints at 0.

use super::checks::{Checker, check_inertia, ranges};
use super::machine::{Body, Joint, JointKind, Shape, Visual};
use super::{Inconsistency, ModelError};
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
            return Err(cu.inconsistent(&el, Inconsistency::DefinedTwice));
        }
        let m = cu.within(
            &el,
            "mass",
            l.inertial.mass.value,
            ranges::MASS_KG,
            "between 1 mg and 100 t",
        )?;
        let o = &l.inertial.origin;
        let xyz = coords(cu, &el, "inertial origin xyz", o.xyz.0)?;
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
        let largest = local.symmetric_eigenvalues().max();
        cu.within(
            &el,
            "inertia largest principal moment",
            largest,
            ranges::INERTIA_KGM2,
            "between 1e-12 and 1e5 kg·m² (not a zero tensor)",
        )?;
        for v in &l.visual {
            check_visual(cu, &el, v)?;
        }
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

/// An origin's coordinates: finite and within ±[`ranges::COORD_M`].
fn coords(cu: &Checker, el: &str, field: &str, v: [f64; 3]) -> Result<[f64; 3], ModelError> {
    let c = ranges::COORD_M;
    for (k, x) in v.iter().enumerate() {
        cu.within(el, &format!("{field}[{k}]"), *x, [-c, c], "within ±100 m")?;
    }
    Ok(v)
}

/// A visual's origin and primitive sizes (the recording draws them).
fn check_visual(cu: &Checker, el: &str, v: &urdf_rs::Visual) -> Result<(), ModelError> {
    coords(cu, el, "visual origin xyz", v.origin.xyz.0)?;
    cu.vec3(el, "visual origin rpy", v.origin.rpy.0)?;
    let sizes: Vec<f64> = match &v.geometry {
        urdf_rs::Geometry::Box { size } => size.0.to_vec(),
        urdf_rs::Geometry::Cylinder { radius, length } => vec![*radius, *length],
        urdf_rs::Geometry::Sphere { radius } => vec![*radius],
        _ => Vec::new(),
    };
    for (k, s) in sizes.iter().enumerate() {
        cu.within(
            el,
            &format!("visual size[{k}]"),
            *s,
            ranges::VISUAL_M,
            "between 1 µm and 100 m",
        )?;
    }
    Ok(())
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
                let found = format!("{other:?}");
                return Err(cu.inconsistent(&el, Inconsistency::UnsupportedJointType { found }));
            }
        };
        if joint_by_name.contains_key(&j.name) {
            return Err(cu.inconsistent(&el, Inconsistency::DefinedTwice));
        }
        let xyz = coords(cu, &el, "origin xyz", j.origin.xyz.0)?;
        let rpy = cu.vec3(&el, "origin rpy", j.origin.rpy.0)?;
        let axis_raw = Vector3::from(cu.vec3(&el, "axis xyz", j.axis.xyz.0)?);
        let axis = Unit::try_new(axis_raw, 1e-12)
            .ok_or_else(|| cu.bad(&el, "axis xyz norm", axis_raw.norm(), "a non-zero axis"))?;
        if parent_of[child].is_some() {
            let link = j.child.link.clone();
            return Err(cu.inconsistent(&el, Inconsistency::TwoParents { link }));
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
        // URDF's effort 0 means "not given"; NaN or a negative effort is an error, not that.
        let effort = cu.within(
            &el,
            "limit effort",
            j.limit.effort,
            [0.0, f64::MAX],
            "a finite effort ≥ 0",
        )?;
        let effort = (limited && effort > 0.0).then_some(effort);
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
    if let Some(j) = parent_of[base] {
        let joint = joints[j].name.clone();
        let el = format!("link `{base_name}`");
        return Err(cu.inconsistent(&el, Inconsistency::BaseHasParent { joint }));
    }
    for (k, p) in parent_of.iter().enumerate() {
        if p.is_none() && k != base {
            let base = base_name.to_string();
            let el = format!("link `{}`", bodies[k].name);
            return Err(cu.inconsistent(&el, Inconsistency::Orphan { base }));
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
            return Err(cu.inconsistent("robot", Inconsistency::Cycle));
        }
    }
    Ok(())
}
