//! The loop closures of the parameter file (what URDF cannot say): each a joint between two
//! existing links whose anchors must coincide at home; the child-side frame takes the parent
//! side's world orientation at home.

use super::checks::Checker;
use super::machine::{Body, Joint, JointKind};
use super::params::{ClosureKind, LoopClosure};
use super::{Inconsistency, ModelError};
use nalgebra::{Isometry3, Point3, Translation3, Unit, UnitQuaternion, Vector3};
use std::collections::HashMap;

/// Append the parameter file's loop closures to `joints`.
pub(super) fn add_loop_closures(
    closures: &[LoopClosure],
    bodies: &[Body],
    by_name: &HashMap<String, usize>,
    joints: &mut Vec<Joint>,
    joint_by_name: &mut HashMap<String, usize>,
    cp: &Checker,
) -> Result<(), ModelError> {
    for (k, lc) in closures.iter().enumerate() {
        let el = format!("loop_closure[{k}] `{}`", lc.name);
        if joint_by_name.contains_key(&lc.name) {
            return Err(cp.inconsistent(&el, Inconsistency::NameInUrdf));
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
            let (parent_m, child_m) = (wp.coords.into(), wc.coords.into());
            return Err(cp.inconsistent(&el, Inconsistency::AnchorsApart { parent_m, child_m }));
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
    Ok(())
}
