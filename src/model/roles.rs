//! The kinematic roles of the parameter file (`[roles]`): base and platform links, the three
//! sliders and the lower and upper cardans, each checked to name a joint of the right kind.

use super::ModelError;
use super::checks::Checker;
use super::machine::{Joint, JointKind, RoleIndex};
use super::params::Roles;
use std::collections::HashMap;

/// Resolve the roles to body and joint indices.
pub(super) fn resolve_roles(
    r: &Roles,
    base: usize,
    by_name: &HashMap<String, usize>,
    joints: &[Joint],
    joint_by_name: &HashMap<String, usize>,
    cp: &Checker,
) -> Result<RoleIndex, ModelError> {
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
    Ok(RoleIndex {
        base,
        platform,
        sliders,
        lower_cardans: lower,
        upper_cardans: upper,
    })
}
