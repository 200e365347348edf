//! The mechanism's joints in rapier (thesis 2.1: three chains slider – cardan – link – cardan –
//! platform): every revolute and loop closure of the model except the sliders (replaced by the
//! nut drive, [`super::drive`]) and the fixed joints (merged, [`super::mass_groups`]).
//!
//! Owns: the joint frames and axes from the URDF (body 1 = the `from` side of an edge), and the
//! two topologies ([`Topology`]): all `ImpulseJoint`s, or the multibody tree rooted at the
//! platform (the chains hang from the platform in reduced coordinates; on the compliant twin
//! with split links each link is two halves joined by the link spring of [`super::compliance`]).
//!
//! May use: rapier joints, [`crate::model`], [`crate::sim::convert`].

use super::compliance::{LinkHalves, link_spring_joint};
use super::mass_groups::{Bodies, MassGroups};
use crate::model::params::{AxisDampingLaw, CardanParams};
use crate::model::{JointKind, Machine};
use crate::sim::bushing::ExplicitAxisDamper;
use crate::sim::config::{Topology, TwinConfig};
use crate::sim::convert::{to_na_vec, to_rapier_vec};
use crate::sim::friction::{Dahl, PreSlidingAxis};
use crate::sim::{SimError, SolverSettings};
use nalgebra::Isometry3;
use rapier3d_f64::math::Vector;
use rapier3d_f64::prelude::{
    GenericJoint, ImpulseJointHandle, JointAxis, MotorModel, PhysicsWorld, PrismaticJointBuilder,
    RevoluteJointBuilder, SpringCoefficients,
};

/// Rapier data of model joint `k` between the bodies at `body_home`; `reversed`: body 1 is the
/// model joint's child (the frames swap).
fn joint_data(
    machine: &Machine,
    body_home: &[Isometry3<f64>],
    softness: SpringCoefficients<f64>,
    k: usize,
    reversed: bool,
) -> Result<GenericJoint, SimError> {
    let j = &machine.joints[k];
    let world_frame = machine.bodies[j.parent].home * j.frame_parent;
    let home1 = body_home[j.parent];
    let home2 = body_home[j.child];
    let f1 = home1.inverse() * world_frame;
    // The child anchor: the loop closure's own child frame (checked to coincide at home by the
    // loader), or the parent's joint frame for URDF joints.
    let f2 = home2.inverse() * machine.bodies[j.child].home * j.frame_child;
    let axis_world = world_frame.rotation * j.axis.into_inner();
    let mut a1 = home1.rotation.inverse() * axis_world;
    let mut a2 = home2.rotation.inverse() * axis_world;
    let (mut p1, mut p2) = (f1.translation.vector, f2.translation.vector);
    if reversed {
        std::mem::swap(&mut a1, &mut a2);
        std::mem::swap(&mut p1, &mut p2);
    }
    let mut data: GenericJoint = match j.kind {
        JointKind::Revolute => RevoluteJointBuilder::new(to_rapier_vec(&a1))
            .local_anchor1(to_rapier_vec(&p1))
            .local_anchor2(to_rapier_vec(&p2))
            .softness(softness)
            .build()
            .into(),
        JointKind::Prismatic => PrismaticJointBuilder::new(to_rapier_vec(&a1))
            .local_anchor1(to_rapier_vec(&p1))
            .local_anchor2(to_rapier_vec(&p2))
            .softness(softness)
            .build()
            .into(),
        JointKind::Spherical | JointKind::Fixed => {
            return Err(SimError::UnsupportedJoint {
                joint: j.name.clone(),
                kind: j.kind,
            });
        }
    };
    data.set_local_axis2(to_rapier_vec(&a2));
    Ok(data)
}

/// Everything the joint tree needs from the bodies built before it.
pub(super) struct TreeInputs<'a> {
    pub(super) machine: &'a Machine,
    pub(super) config: &'a TwinConfig,
    pub(super) groups: &'a MassGroups,
    pub(super) bodies: &'a Bodies,
    pub(super) halves: &'a LinkHalves,
    pub(super) softness: SpringCoefficients<f64>,
    /// The outer cardan axes' spring-damper (compliant twin only).
    pub(super) cardan: Option<&'a CardanParams>,
}

/// Whether model joint `k` is an outer cardan axis: the cross shaft on its 32912 pair, i.e. the
/// carriage-side revolute of a slider-side cardan or the platform-side revolute of a
/// platform-side cardan.
fn is_outer_cardan_axis(machine: &Machine, k: usize) -> bool {
    let r = &machine.roles;
    (0..3).any(|i| r.lower_cardans[i][0] == k || r.upper_cardans[i][1] == k)
}

/// The outer axis's rotational spring-damper as a force-based motor on the revolute's free
/// axis (rapier's revolute frees AngX): a multibody joint measures its own coordinate, so the
/// stated stiffness acts as stated (no generic-path correction; docs/engine.md). With a Dahl
/// element on the axis the element is the stiffness (`k` = 0 here) and the motor is the
/// viscous part beside it. `damping` is the motor's part: under the centred law the stated
/// damping less the explicit half that the axis's `ExplicitAxisDamper` applies.
fn add_outer_axis_motor(data: &mut GenericJoint, k: f64, damping: f64, solver: &SolverSettings) {
    let c = crate::sim::scheme_damping(k, damping, solver);
    if k > 0.0 || c > 0.0 {
        data.set_motor(JointAxis::AngX, 0.0, 0.0, k, c);
        data.set_motor_model(JointAxis::AngX, MotorModel::ForceBased);
    }
}

/// The joints inserted: the rapier impulse joint of each model joint (`None` for merged,
/// slider and multibody joints) and the outer cardan axes' pre-sliding friction elements
/// (compliant twin with `outer_axis_friction_torque_nm > 0`; the twin applies them each step).
pub(super) struct Joints {
    pub(super) joint_of: Vec<Option<ImpulseJointHandle>>,
    pub(super) presliding: Vec<PreSlidingAxis>,
    /// The outer cardan axes' explicit damper halves (the centred law only).
    pub(super) axis_dampers: Vec<ExplicitAxisDamper>,
}

/// What one tree edge adds besides its joint: the outer axis's pre-sliding element and its
/// explicit damper half, if it has them.
#[derive(Default)]
struct EdgeElements {
    presliding: Option<PreSlidingAxis>,
    damper: Option<ExplicitAxisDamper>,
}

/// Insert the joints (see [`Joints`]).
pub(super) fn insert_joints(world: &mut PhysicsWorld, t: &TreeInputs) -> Result<Joints, SimError> {
    let m = t.machine;
    let mut joint_of = vec![None; m.joints.len()];
    let movable: Vec<usize> = (0..m.joints.len())
        .filter(|&k| m.joints[k].kind != JointKind::Fixed && !m.roles.sliders.contains(&k))
        .collect();
    match t.config.topology {
        Topology::ImpulseJoints => {
            for &k in &movable {
                let j = &m.joints[k];
                let data = joint_data(m, &t.groups.body_home, t.softness, k, false)?;
                let (b1, b2) = (t.bodies.of_link[j.parent], t.bodies.of_link[j.child]);
                joint_of[k] = Some(world.insert_impulse_joint(b1, b2, data));
            }
        }
        Topology::Multibody => {
            let (presliding, axis_dampers) = insert_multibody_tree(world, t, &movable)?;
            return Ok(Joints {
                joint_of,
                presliding,
                axis_dampers,
            });
        }
    }
    Ok(Joints {
        joint_of,
        presliding: Vec::new(),
        axis_dampers: Vec::new(),
    })
}

/// Without the base and the sliders the joint graph is a tree rooted at the platform: insert it
/// breadth-first so every multibody joint goes parent → child.
fn insert_multibody_tree(
    world: &mut PhysicsWorld,
    t: &TreeInputs,
    movable: &[usize],
) -> Result<(Vec<PreSlidingAxis>, Vec<ExplicitAxisDamper>), SimError> {
    let m = t.machine;
    let roots = &t.groups.roots;
    let mut presliding = Vec::new();
    let mut dampers = Vec::new();
    let mut reached = vec![false; roots.len()];
    let mut frontier = vec![t.groups.platform_group];
    reached[t.groups.platform_group] = true;
    let mut used = vec![false; m.joints.len()];
    while let Some(g) = frontier.pop() {
        for &k in movable {
            if used[k] {
                continue;
            }
            let j = &m.joints[k];
            let (pg, cg) = (roots[j.parent], roots[j.child]);
            let (from, to, reversed) = if pg == g {
                (pg, cg, false)
            } else if cg == g {
                (cg, pg, true)
            } else {
                continue;
            };
            if reached[to] {
                return Err(SimError::LoopNotThroughBase {
                    joint: j.name.clone(),
                });
            }
            used[k] = true;
            reached[to] = true;
            let edge = insert_tree_edge(world, t, k, from, to, reversed)?;
            presliding.extend(edge.presliding);
            dampers.extend(edge.damper);
            frontier.push(to);
        }
    }
    if let Some(k) = movable.iter().find(|&&k| !used[k]) {
        return Err(SimError::JointUnreachable {
            joint: m.joints[*k].name.clone(),
        });
    }
    Ok((presliding, dampers))
}

/// One multibody joint, model joint `k` from group `from` to group `to`. Compliant link: the
/// slider-side cardan hangs from the link's lower half, which hangs from the upper half by the
/// link spring. Returns the edge's pre-sliding friction element and explicit damper half, if it has them.
fn insert_tree_edge(
    world: &mut PhysicsWorld,
    t: &TreeInputs,
    k: usize,
    from: usize,
    to: usize,
    reversed: bool,
) -> Result<EdgeElements, SimError> {
    let m = t.machine;
    let j = &m.joints[k];
    let mut data = joint_data(m, &t.groups.body_home, t.softness, k, reversed)?;
    let mut friction = None;
    let mut explicit_damping = 0.0;
    if let Some(p) = t.cardan
        && is_outer_cardan_axis(m, k)
    {
        let elastic = if p.outer_axis_friction_torque_nm > 0.0 {
            0.0
        } else {
            p.outer_axis_stiffness_nm_per_rad
        };
        // LuGre's micro-damping acts on the Dahl element's deflection rate, inside the
        // element; the axis's own dashpot (motor and explicit half) is then none.
        // Without a Dahl element (Tc = 0) the axis is the elastic spring, whose deflection is
        // the rotation: LuGre's law is then the dashpot.
        let lugre = p.outer_axis_damping_law == AxisDampingLaw::Lugre
            && p.outer_axis_friction_torque_nm > 0.0;
        let c = p.outer_axis_damping_nms_per_rad;
        // (the axis's dashpot, the element's micro-damping)
        let (stated, micro_damping) = if lugre { (0.0, c) } else { (c, 0.0) };
        explicit_damping = crate::sim::explicit_damping_share(elastic, stated, &t.config.solver);
        if p.outer_axis_friction_torque_nm > 0.0 {
            friction = Some((
                Dahl::new(
                    p.outer_axis_stiffness_nm_per_rad,
                    p.outer_axis_friction_torque_nm,
                ),
                micro_damping,
            ));
        }
        add_outer_axis_motor(
            &mut data,
            elastic,
            stated - explicit_damping,
            &t.config.solver,
        );
    }
    let mut b1 = t.bodies.group(from);
    if let Some(i) = m.roles.lower_cardans.iter().position(|c| c[1] == k)
        && let (Some(lower), Some(spring)) = (t.halves.lower[i], t.halves.spring.as_ref())
        && t.groups.roots[t.groups.link_of_chain[i]] == from
    {
        let spring_joint = link_spring_joint(m, t.groups, i, spring, &t.config.solver)?;
        world
            .insert_multibody_joint(b1, lower, spring_joint)
            .ok_or_else(|| SimError::MultibodyJointRefused {
                joint: format!("the link spring of chain {}", i + 1),
            })?;
        b1 = lower;
    }
    let b2 = t.bodies.group(to);
    // Not `data.local_axis1()`: rapier 0.36.1 computes it as `local_frame1 * X`, a point
    // transform that adds the anchor (`generic_joint.rs`).
    let axis_in_body1 = to_na_vec(data.local_frame1.rotation * Vector::X);
    world
        .insert_multibody_joint(b1, b2, data)
        .ok_or_else(|| SimError::MultibodyJointRefused {
            joint: format!("`{}`", j.name),
        })?;
    // After the insertion: the element's reference is the two bodies' poses as they stand.
    let anchor_home_m = (m.bodies[j.parent].home * j.frame_parent)
        .translation
        .vector;
    Ok(EdgeElements {
        presliding: friction.map(|(dahl, micro_damping)| {
            PreSlidingAxis::new(
                world,
                j.name.clone(),
                b1,
                b2,
                axis_in_body1,
                anchor_home_m,
                dahl,
            )
            .with_micro_damping(micro_damping)
        }),
        damper: (explicit_damping > 0.0).then(|| {
            ExplicitAxisDamper::new(
                world,
                j.name.clone(),
                (b1, b2),
                axis_in_body1,
                anchor_home_m,
                explicit_damping,
            )
        }),
    })
}
