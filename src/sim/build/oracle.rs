//! The same parts as the rapier world, for the independent rigid inverse dynamics
//! ([`crate::kinematics::dynamics::RigidDelta`], used as a check of the twin's forces only).
//!
//! Owns: how the model's links map to the oracle's parts (carriage, crosses, link per chain;
//! the platform group with the same variant and payload as the twin).
//!
//! May use: [`crate::kinematics::dynamics`], [`crate::model`].

use super::mass_groups::GroupMass;
use super::payloads::add_rigid_payload;
use crate::kinematics::dynamics::{ChainParts, RigidDelta, RigidPart};
use crate::model::{Joint, Machine};
use crate::sim::GRAVITY_MPS2;
use crate::sim::config::TwinConfig;
use nalgebra::{Point3, Vector3};

/// Part of link `i` about `origin` (world), with the twist inertia for a link (`twist`).
fn part(
    machine: &Machine,
    config: &TwinConfig,
    i: usize,
    origin: Vector3<f64>,
    twist: bool,
) -> RigidPart {
    let b = &machine.bodies[i];
    let r = b.home.rotation.to_rotation_matrix();
    let mut inertia = r.matrix() * b.inertia_kgm2 * r.matrix().transpose();
    let com = b.home * Point3::from(b.com_m);
    if twist && let Some(ax) = config.link_twist_inertia_kgm2 {
        let u = (com.coords - origin).normalize();
        let current = u.dot(&(inertia * u));
        inertia += u * u.transpose() * (ax - current);
    }
    RigidPart {
        mass_kg: b.mass_kg,
        com_m: com.coords - origin,
        inertia_kgm2: inertia,
    }
}

/// Chain `i`'s parts: carriage and crosses about their cardan centres, the link with its twist
/// inertia.
fn chain(machine: &Machine, config: &TwinConfig, i: usize) -> ChainParts {
    let roles = &machine.roles;
    let la = &machine.joints[roles.lower_cardans[i][0]];
    let lb = &machine.joints[roles.lower_cardans[i][1]];
    let ub = &machine.joints[roles.upper_cardans[i][0]];
    let origin = |jt: &Joint| {
        (machine.bodies[jt.parent].home * jt.frame_parent)
            .translation
            .vector
    };
    let axis = |jt: &Joint| {
        (machine.bodies[jt.parent].home * jt.frame_parent).rotation * jt.axis.into_inner()
    };
    let (lower_o, upper_o) = (origin(la), origin(ub));
    ChainParts {
        carriage: part(machine, config, la.parent, lower_o, false),
        lower_cross: part(machine, config, la.child, lower_o, false),
        link: part(machine, config, lb.child, lower_o, true),
        upper_cross: part(machine, config, ub.child, upper_o, false),
        axis_a: axis(la),
        axis_b: axis(lb),
    }
}

/// The oracle for the twin built with `config`; `platform_parts` is the platform group's mass
/// before the payload, in the TCP frame (parallel to the world at home).
pub(super) fn rigid_delta(
    machine: &Machine,
    config: &TwinConfig,
    platform_parts: &GroupMass,
) -> RigidDelta {
    let mut platform = *platform_parts;
    if let Some(p) = &config.payload {
        add_rigid_payload(&mut platform, p);
    }
    RigidDelta {
        geometry: machine.geometry,
        home_m: machine.home_platform_m,
        platform: RigidPart {
            mass_kg: platform.mass_kg,
            com_m: platform.com_m,
            inertia_kgm2: platform.inertia_kgm2,
        },
        chains: std::array::from_fn(|i| chain(machine, config, i)),
        gravity_mps2: Vector3::new(0.0, 0.0, -GRAVITY_MPS2),
    }
}
