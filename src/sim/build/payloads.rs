//! Payloads built into the world: the rigid payload (thesis 2.2: 200 kg block, merged into the
//! platform's mass group) and the Matsumoto–Griffin 2-DOF standing body (model 2a, thesis Ch.
//! IV) as two rapier bodies on implicit spring-dampers. The feet (two foot-ankle models) are not
//! part of the world: they are co-simulated by [`crate::sim::payload`].
//!
//! Owns: where the payloads sit (the rigid one's CoM above the TCP, the standing body on the
//! platform's top-surface centre) and how the standing body is joined to the platform.
//!
//! May use: rapier, [`crate::sim::config`], [`crate::sim::convert`].

use super::mass_groups::{Bodies, GroupMass, MassGroups};
use crate::model::Machine;
use crate::sim::config::{RigidPayload, STANDING_GYRATION_M, TOP_SURFACE_M, Topology, TwinConfig};
use crate::sim::convert::to_rapier_vec;
use crate::sim::{GRAVITY_MPS2, SimError};
use nalgebra::{Matrix3, Point3, Vector3};
use rapier3d_f64::math::{Pose, Vector};
use rapier3d_f64::prelude::{
    GenericJoint, JointAxesMask, JointAxis, MassProperties, MotorModel, PhysicsWorld,
    RigidBodyBuilder, RigidBodyHandle,
};

/// Add the rigid payload to the platform group (its CoM `com_height_m` above the TCP).
pub(crate) fn add_rigid_payload(platform: &mut GroupMass, p: &RigidPayload) {
    platform.add(
        p.mass_kg,
        Vector3::new(0.0, 0.0, p.com_height_m),
        Matrix3::from_diagonal(&Vector3::from(p.inertia_kgm2)),
    );
}

/// A vertical spring-damper `(k, c)` carrying `load_kg` at home, as a force-based motor on z
/// (implicit). `free_xy`: the horizontal axes are free too (else locked).
fn vertical_spring(k: f64, c: f64, load_kg: f64, anchor1: Vector, free_xy: bool) -> GenericJoint {
    let mut j = GenericJoint::new(if free_xy {
        JointAxesMask::ANG_AXES
    } else {
        JointAxesMask::LIN_X | JointAxesMask::LIN_Y | JointAxesMask::ANG_AXES
    });
    j.set_local_anchor1(anchor1);
    j.set_local_anchor2(Vector::ZERO);
    j.set_motor(JointAxis::LinZ, load_kg * GRAVITY_MPS2 / k, 0.0, k, c);
    j.set_motor_model(JointAxis::LinZ, MotorModel::ForceBased);
    j
}

/// The standing body (if configured): M1 on the platform's top-surface centre through
/// (k1, c1), M2 on M1 through (k2, c2), both vertical force-based motor springs (implicit, so
/// the 1.3e6 N·s/m ankle damper is stable at any step; an explicit co-simulation of this body on
/// the compliant twin diverged within the first step, measured). M1 is free horizontally: model
/// 2a is vertical only, so the body loads the platform with its vertical force alone (choice; a
/// rigid lateral mass would invent a moment load the thesis does not give). The targets carry
/// the static preload, so home is equilibrium. Returns M1 and M2.
pub(super) fn insert_standing_body(
    world: &mut PhysicsWorld,
    machine: &Machine,
    config: &TwinConfig,
    groups: &MassGroups,
    bodies: &Bodies,
) -> Result<Option<[RigidBodyHandle; 2]>, SimError> {
    let Some(p) = &config.standing_body else {
        return Ok(None);
    };
    if config.topology != Topology::Multibody {
        return Err(SimError::NeedsMultibody {
            feature: "the standing body",
        });
    }
    let roles = &machine.roles;
    let surface = machine.bodies[roles.platform].home * Point3::new(0.0, 0.0, TOP_SURFACE_M);
    let platform_h = bodies.group(groups.platform_group);
    let in_platform = groups.body_home[roles.platform].inverse() * surface;
    let mut body = |m: f64| {
        let i = m * STANDING_GYRATION_M * STANDING_GYRATION_M;
        world.insert_body(
            RigidBodyBuilder::dynamic()
                .pose(Pose::from_translation(to_rapier_vec(&surface.coords)))
                .can_sleep(false)
                .additional_mass_properties(MassProperties::new(Vector::ZERO, m, Vector::splat(i))),
        )
    };
    let (m1, m2) = (body(p.m1_kg), body(p.m2_kg));
    let scheme = |k: f64, c: f64| crate::sim::scheme_damping(k, c, &config.solver);
    let j1 = vertical_spring(
        p.k1_npm,
        scheme(p.k1_npm, p.c1_nspm),
        p.m1_kg + p.m2_kg,
        to_rapier_vec(&in_platform.coords),
        true,
    );
    let j2 = vertical_spring(
        p.k2_npm,
        scheme(p.k2_npm, p.c2_nspm),
        p.m2_kg,
        Vector::ZERO,
        false,
    );
    world
        .insert_multibody_joint(platform_h, m1, j1)
        .and_then(|_| world.insert_multibody_joint(m1, m2, j2))
        .ok_or_else(|| SimError::MultibodyJointRefused {
            joint: "the standing body's springs".into(),
        })?;
    Ok(Some([m1, m2]))
}
