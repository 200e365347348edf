//! The kinematic roles of the parameter file (`[roles]`): base and platform links, the three
//! sliders and the lower and upper cardans, each checked to name a joint of the right kind.

use super::checks::Checker;
use super::machine::{Joint, JointKind, RoleIndex};
use super::params::Roles;
use super::{Inconsistency, ModelError};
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
            let problem = Inconsistency::WrongJointKind {
                joint: name.to_string(),
                found: format!("{:?}", joints[j].kind),
                expected: format!("{kind:?}"),
            };
            return Err(cp.inconsistent(&key, problem));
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
    // Each role names its own joint: the same slider for two chains would build one chain
    // driven three times (the run found it only as "the closed chain came apart").
    let mut seen: HashMap<usize, String> = HashMap::new();
    let named = sliders
        .iter()
        .enumerate()
        .map(|(i, j)| (format!("roles.sliders[{i}]"), *j))
        .chain((0..6).map(|n| {
            (
                format!("roles.lower_cardans[{}][{}]", n / 2, n % 2),
                lower[n / 2][n % 2],
            )
        }))
        .chain((0..6).map(|n| {
            (
                format!("roles.upper_cardans[{}][{}]", n / 2, n % 2),
                upper[n / 2][n % 2],
            )
        }));
    for (key, j) in named {
        if let Some(first) = seen.insert(j, key.clone()) {
            let joint = joints[j].name.clone();
            return Err(cp.inconsistent(&key, Inconsistency::SharedRole { joint, first }));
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
