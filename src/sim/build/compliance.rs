//! The compliant machine's springs (thesis 2.3, calibrated on the EMA of 3.1): rail bushings
//! carriage → base, screw springs nut → carriage, each link split in two halves joined by the
//! link spring, and the seven rubber feet base → ground. Every spring is a [`Bushing`]
//! (force-based motors: implicit, see [`crate::sim::bushing`]).
//!
//! Owns: where each spring is anchored and on which axes it acts. The spring constants come from
//! the parameter file's `[compliance]` section through [`crate::sim::bushing`].
//!
//! May use: rapier joints, [`crate::model`], [`crate::sim::bushing`], [`crate::sim::convert`].

use super::drive::SliderFrame;
use super::mass_groups::{MassGroups, dynamic_body};
use crate::model::params::ComplianceParams;
use crate::model::{Body, Machine};
use crate::sim::bushing::{Bushing, LinkSpring, SolverPath};
use crate::sim::config::{Topology, TwinConfig};
use crate::sim::convert::to_rapier_vec;
use crate::sim::{SimError, SolverSettings};
use nalgebra::{Point3, Vector3};
use rapier3d_f64::math::Vector;
use rapier3d_f64::prelude::{
    GenericJoint, ImpulseJointHandle, JointAxesMask, PhysicsWorld, RigidBodyHandle,
};

/// The `[compliance]` section when the twin is compliant (`None`: rigid).
pub(super) fn compliance(
    machine: &Machine,
    config: &TwinConfig,
) -> Result<Option<ComplianceParams>, SimError> {
    if !config.compliant {
        return Ok(None);
    }
    let c = machine
        .params
        .compliance
        .clone()
        .ok_or(SimError::MissingCompliance)?;
    if config.topology != Topology::Multibody {
        return Err(SimError::NeedsMultibody {
            feature: "the compliant twin (link springs)",
        });
    }
    Ok(Some(c))
}

/// The compliant links' lower halves and the spring between the halves.
pub(super) struct LinkHalves {
    /// Lower-half body of each chain's link (`None` when rigid).
    pub(super) lower: [Option<RigidBodyHandle>; 3],
    pub(super) spring: Option<LinkSpring>,
}

/// Insert the links' lower halves (the upper halves are the link groups' own bodies).
pub(super) fn insert_link_halves(
    world: &mut PhysicsWorld,
    compliance: Option<&ComplianceParams>,
    groups: &MassGroups,
) -> LinkHalves {
    let spring = compliance.map(|c| LinkSpring::new(&c.link, &c.bearings));
    let mut lower = [None; 3];
    if spring.is_some() {
        for (i, &l) in groups.link_of_chain.iter().enumerate() {
            let body = dynamic_body(&groups.body_home[l], &groups.link_halves[i]);
            lower[i] = Some(world.insert_body(body));
        }
    }
    LinkHalves { lower, spring }
}

/// The link spring of chain `i` between the two halves, on the link axis: free along and about
/// the axis (the spring's motors), locked across it.
pub(super) fn link_spring_joint(
    machine: &Machine,
    groups: &MassGroups,
    i: usize,
    spring: &LinkSpring,
    solver: &SolverSettings,
) -> Result<GenericJoint, SimError> {
    let u = machine.geometry.link_unit(&machine.home_platform_m, i)?;
    let u_body = groups.body_home[groups.link_of_chain[i]].rotation.inverse() * u;
    let half = &groups.link_halves[i];
    let j_axial = u_body.dot(&(half.inertia_kgm2 * u_body));
    let mut joint = spring
        .bushing(half.mass_kg, j_axial)
        .with_structural_damping(machine.params.structural_damping_s())
        .for_scheme(solver)
        .joint(Vector::ZERO, Vector::ZERO);
    joint.lock_axes(
        JointAxesMask::LIN_Y | JointAxesMask::LIN_Z | JointAxesMask::ANG_Y | JointAxesMask::ANG_Z,
    );
    joint.set_local_axis1(to_rapier_vec(&u_body));
    joint.set_local_axis2(to_rapier_vec(&u_body));
    Ok(joint)
}

/// The rubber feet (parameter file): one under the base centre, the others on a circle, in the
/// floor plane z = 0 of the base link; each a point spring-damper base → ground. Ring foot 1
/// (on the base link's +x axis) carries the levelling asymmetry `feet.foot_1_stiffness_factor`
/// on its stiffness and damping.
pub(super) fn insert_feet(
    world: &mut PhysicsWorld,
    machine: &Machine,
    c: &ComplianceParams,
    groups: &MassGroups,
    ground: RigidBodyHandle,
    base: RigidBodyHandle,
    solver: &SolverSettings,
) {
    let foot = Bushing::foot(&c.feet)
        .with_structural_damping(c.structure.stiffness_proportional_damping_s)
        .for_scheme(solver);
    let foot_1 = foot.scaled(c.feet.foot_1_stiffness_factor);
    let roles = &machine.roles;
    let base_link_home = machine.bodies[roles.base].home;
    let n_ring = c.feet.count - 1;
    for k in 0..c.feet.count {
        let local = if k == 0 {
            Vector3::zeros()
        } else {
            let a = std::f64::consts::TAU * (k - 1) as f64 / n_ring as f64;
            Vector3::new(a.cos(), a.sin(), 0.0) * c.feet.circle_radius_m
        };
        let world_pt = base_link_home * Point3::from(local);
        let in_base = groups.body_home[roles.base].inverse() * world_pt;
        let this = if k == 1 { &foot_1 } else { &foot };
        world.insert_impulse_joint(
            ground,
            base,
            this.joint(
                to_rapier_vec(&world_pt.coords),
                to_rapier_vec(&in_base.coords),
            ),
        );
    }
}

/// The screw spring nut → carriage (z only), anchored at the nut's origin and at the slider
/// origin in the carriage, for a carriage of `carriage_kg`. The carriage is a link of the
/// platform's multibody, so the joint takes rapier's generic path (`path`).
pub(super) fn screw_joint(
    c: &ComplianceParams,
    carriage_kg: f64,
    frame: &SliderFrame,
    path: SolverPath,
    solver: &SolverSettings,
) -> GenericJoint {
    Bushing::screw(&c.screw, carriage_kg)
        .with_structural_damping(c.structure.stiffness_proportional_damping_s)
        .for_scheme(solver)
        .joint_on(
            Vector::ZERO,
            to_rapier_vec(&frame.in_carriage.translation.vector),
            path,
        )
}

/// The rail bushing base → carriage at the slider origin (`frame`), for the carriage link
/// `carriage`. Its axes in the actuator frame are world x/y/z rotated about z; the bushing is
/// isotropic in the horizontal plane, so world axes serve. The carriage is a link of the
/// platform's multibody: rapier's generic path (`path`), whose angular springs the bushing
/// compensates (`docs/engine.md`, "Generic path").
pub(super) fn insert_rail(
    world: &mut PhysicsWorld,
    c: &ComplianceParams,
    carriage: &Body,
    bodies: (RigidBodyHandle, RigidBodyHandle),
    frame: &SliderFrame,
    path: SolverPath,
    solver: &SolverSettings,
) -> ImpulseJointHandle {
    let rail = Bushing::rail(&c.rail, carriage.mass_kg, carriage.inertia_kgm2[(0, 0)])
        .with_structural_damping(c.structure.stiffness_proportional_damping_s)
        .for_scheme(solver);
    let rj = rail.joint_on(
        to_rapier_vec(&frame.in_base.translation.vector),
        to_rapier_vec(&frame.in_carriage.translation.vector),
        path,
    );
    world.insert_impulse_joint(bodies.0, bodies.1, rj)
}
