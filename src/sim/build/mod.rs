//! The world builder: a [`Twin`] from a [`Machine`] and a [`TwinConfig`] (thesis 2.2: the
//! rigid design model; the compliance of 2.3 is added on the same bodies).
//!
//! Frames: rapier bodies are placed at their group's centre of mass with the axes of their
//! representative URDF link (the platform for the platform group, the base for the base group),
//! so every joint anchor is the URDF joint origin expressed in the two body frames.
//!
//! Owns the order in which the world is built (rapier's solver order follows the insertion
//! order, so it is part of the twin's bit-exact behaviour): group bodies, link halves, joints,
//! standing body, ground, rubber feet, then slider by slider nut, guide, friction, nut joint and
//! rail. The parts:
//! - [`mass_groups`]: merged links, mass properties, body frames, the group bodies;
//! - [`joint_tree`]: revolutes and loop closures, impulse or multibody topology;
//! - [`drive`]: nuts, servo guides, friction;
//! - [`compliance`]: rail bushings, screw springs, link springs (split links) or the links'
//!   compliance folded into the rail bushings and screws (folded links), rubber feet;
//! - [`payloads`]: the rigid payload and the standing body;
//! - [`oracle`]: the same parts for the independent rigid inverse dynamics.
//!
//! May use: rapier, [`crate::model`], [`crate::kinematics`], the rest of [`crate::sim`].

mod compliance;
mod drive;
mod joint_tree;
mod mass_groups;
mod oracle;
mod payloads;

use super::config::{BaseSupport, DriveMode, LinkCompliance, TwinConfig};
use super::friction::PreSlidingNut;
use super::twin::{StandingState, Twin};
use super::{GRAVITY_MPS2, SimError, SolverSettings};
use crate::model::Machine;
use nalgebra::Point3;
use rapier3d_f64::math::Vector;
use rapier3d_f64::prelude::{PhysicsWorld, RigidBodyBuilder, SpringCoefficients};

/// Check the configuration's numbers before anything is built.
fn validate(config: &TwinConfig) -> Result<(), SimError> {
    config.solver.validate()?;
    // The servo loop's motor target is set once a step and read back from the last substep
    // only (`Twin::step_with`): with substeps it would lead the set-point and misreport.
    if matches!(config.drive, DriveMode::Servo(_)) && config.solver.substeps > 1 {
        return Err(SimError::InvalidSetting {
            name: "substeps",
            value: config.solver.substeps as f64,
            expected: "1 with the servo drive (its loop and the rotor's inerter are set once a step)",
        });
    }
    if let Some(m) = config.platform_mass_kg
        && !(m.is_finite() && m > 0.0)
    {
        return Err(SimError::InvalidPlatformMass { mass_kg: m });
    }
    if let Some(p) = &config.payload
        && !(p.mass_kg.is_finite()
            && p.mass_kg >= 0.0
            && p.com_height_m.is_finite()
            && p.inertia_kgm2.iter().all(|v| v.is_finite() && *v >= 0.0))
    {
        return Err(SimError::InvalidPayload {
            mass_kg: p.mass_kg,
            com_height_m: p.com_height_m,
            inertia_kgm2: p.inertia_kgm2,
        });
    }
    if let Some(i) = config.link_twist_inertia_kgm2
        && !(i.is_finite() && i > 0.0)
    {
        return Err(SimError::InvalidLinkTwistInertia { inertia_kgm2: i });
    }
    Ok(())
}

/// rapier 0.36.1 gives every free angular DOF of a multibody joint (a dynamic root's free joint
/// included) a joint damping of 0.1 N·m·s/rad (`multibody_joint.rs` `default_damping`, applied
/// as a generalised force in `multibody.rs`): on this machine's cardan revolutes, link twist
/// joints and the platform's free root it added ≈ 0.44 %
/// of damping to the 38–41 Hz platform modes, the same at every step, that no model file
/// states (the rapier EMA's ζ was twice the linear model's; issue 12). The model's damping is
/// the twin's only damping: zero it once the tree is complete (appending a link resets its
/// rows). Pinned by `rapier_contract::multibody_joints_carry_a_default_angular_damping`.
pub(crate) fn zero_default_multibody_damping(world: &mut PhysicsWorld) {
    let mut multibodies = Vec::new();
    for (h, _) in world.bodies.iter() {
        if let Some(link) = world.multibody_joints.rigid_body_link(h)
            && !multibodies.contains(&link.multibody)
        {
            multibodies.push(link.multibody);
        }
    }
    for index in multibodies {
        if let Some(mb) = world.multibody_joints.get_multibody_mut(index) {
            mb.damping_mut().fill(0.0);
        }
    }
}

/// An empty world with gravity and the solver settings.
fn new_world(solver: &SolverSettings) -> PhysicsWorld {
    let mut world = PhysicsWorld::new();
    world.gravity = Vector::new(0.0, 0.0, -GRAVITY_MPS2);
    let ip = &mut world.integration_parameters;
    ip.dt = solver.dt_s;
    ip.num_solver_iterations = solver.substeps;
    ip.num_internal_pgs_iterations = solver.pgs_iterations;
    ip.num_internal_stabilization_iterations = solver.stabilization_iterations;
    ip.warmstart_joints = solver.warmstart_joints;
    world
}

impl Twin {
    /// Build the world (see the module doc of `sim::build` for the order): the rigid design
    /// model drives the carriages by kinematic nuts, the compliant machine by servo nuts through
    /// the screw springs.
    pub fn new(machine: &Machine, config: &TwinConfig) -> Result<Self, SimError> {
        build_twin(machine, config)
    }
}

/// Build the twin (see the module doc for the order).
fn build_twin(machine: &Machine, config: &TwinConfig) -> Result<Twin, SimError> {
    validate(config)?;
    let compliance = compliance::compliance(machine, config)?;
    // The links are split in two around their spring only when it is not folded into the drive.
    let split = compliance.is_some() && config.links == LinkCompliance::Split;
    let groups = mass_groups::mass_groups(machine, config, split)?;
    let mut world = new_world(&config.solver);
    let bodies = mass_groups::insert_bodies(&mut world, config, &groups);
    let halves =
        compliance::insert_link_halves(&mut world, compliance.as_ref().filter(|_| split), &groups);
    let softness = SpringCoefficients::new(
        config.solver.joint_natural_frequency_hz,
        config.solver.joint_damping_ratio,
    );
    let tree = joint_tree::TreeInputs {
        machine,
        config,
        groups: &groups,
        bodies: &bodies,
        halves: &halves,
        softness,
        cardan: compliance.as_ref().map(|c| &c.cardan),
    };
    let joints = joint_tree::insert_joints(&mut world, &tree)?;
    let standing = payloads::insert_standing_body(&mut world, machine, config, &groups, &bodies)?;
    let base = bodies.group(groups.base_group);
    // The ground: the feet stand on it and the nuts' guides are fixed to it.
    let ground = world.insert_body(RigidBodyBuilder::fixed());
    let feet = match (&compliance, config.base) {
        (Some(c), BaseSupport::RubberFeet) => compliance::insert_feet(
            &mut world,
            machine,
            c,
            &groups,
            (ground, base),
            &config.solver,
        )?,
        _ => Default::default(),
    };
    let folded = compliance::folded_links(machine, config, compliance.as_ref())?;
    let drive = drive::insert_drive(
        &mut world,
        &drive::DriveInputs {
            machine,
            config,
            groups: &groups,
            bodies: &bodies,
            compliance: compliance.as_ref(),
            folded: folded.as_ref(),
            ground,
            base,
            softness,
        },
    );
    zero_default_multibody_damping(&mut world);
    let rigid_delta = oracle::rigid_delta(machine, config, &groups.platform_parts_mass);
    let roles = &machine.roles;
    let lower_cardan = |i: usize| &machine.joints[roles.lower_cardans[i][0]];
    let base_home_inv = groups.body_home[roles.base].inverse();
    let mut twin = Twin {
        world,
        config: config.clone(),
        platform: bodies.group(groups.platform_group),
        base,
        tcp_in_platform_m: (groups.body_home[roles.platform].inverse()
            * machine.bodies[roles.platform].home)
            .translation
            .vector,
        nuts: drive.nuts,
        nut_joints: drive.nut_joints,
        rail_joints: drive.rail_joints,
        servo_joints: drive.servo_joints,
        rotor_v0_mps: [0.0; 3],
        nut_home_m: drive.nut_home_m,
        nut_in_base_m: drive
            .nut_home_m
            .map(|h| (base_home_inv * Point3::from(h)).coords),
        motor_force_n: [0.0; 3],
        saturated: [false; 3],
        reflected_mass_kg: machine.drive.reflected_mass_kg(),
        rotor_inertance_kg: match config.drive {
            DriveMode::Servo(_) => drive::rotor_inertance_kg(machine),
            DriveMode::Kinematic => 0.0,
        },
        servo_loop: match config.drive {
            DriveMode::Servo(sp) => drive::servo_loop_coefficients(machine, &sp, &config.solver),
            DriveMode::Kinematic => Default::default(),
        },
        loop_integral: Default::default(),
        loop_explicit: [false; 3],
        digital: digital_loop(config)?,
        peak_force_n: machine
            .drive
            .force_from_torque_n(machine.drive.peak_torque_nm),
        home_slider_m: machine.home_slider_m,
        links: groups.link_of_chain,
        carriage_bodies: std::array::from_fn(|i| bodies.of_link[lower_cardan(i).parent]),
        lower_cross_bodies: std::array::from_fn(|i| bodies.of_link[lower_cardan(i).child]),
        prev_vel: Default::default(),
        vel: Default::default(),
        steps: 0,
        rigid_delta,
        link_spring: halves.spring,
        base_forces: Vec::new(),
        foot_dampers: feet.dampers,
        foot_maxwell: feet.maxwell,
        standing: standing
            .zip(config.standing_body)
            .map(|(b, p)| StandingState {
                bodies: b,
                masses_kg: [p.m1_kg, p.m2_kg],
                prev_vz_mps: [0.0; 2],
                contact_force_n: (p.m1_kg + p.m2_kg) * GRAVITY_MPS2,
            }),
        body_of: bodies.of_link,
        link_in_body: groups.link_in_body,
        joint_of: joints.joint_of,
        presliding: joints.presliding,
        axis_dampers: joints.axis_dampers,
        platform_forces: Vec::new(),
        nut_presliding: Vec::new(),
    };
    if let DriveMode::Servo(sp) = config.drive
        && let Some(dahl) = sp.nut_dahl()
    {
        twin.nut_presliding = (0..3)
            .map(|i| PreSlidingNut::new(dahl, twin.nut_on_base(i).0))
            .collect();
    }
    Ok(twin)
}

/// The servo's digital cascade, if the model file gives it a rate: refused above the twin's
/// step rate (a sample every step at most; the linear model's lag is 1.5 of the rate's periods).
fn digital_loop(config: &TwinConfig) -> Result<Option<crate::sim::twin::DigitalLoop>, SimError> {
    let DriveMode::Servo(sp) = config.drive else {
        return Ok(None);
    };
    if sp.controller_rate_hz <= 0.0 {
        return Ok(None);
    }
    if sp.controller_rate_hz * config.solver.dt_s > 1.0 + 1e-9 {
        return Err(SimError::InvalidSetting {
            name: "servo.controller_rate_hz",
            value: sp.controller_rate_hz,
            expected: "at most the twin's step rate (1 / dt_s)",
        });
    }
    Ok(Some(crate::sim::twin::DigitalLoop::new(
        sp.controller_rate_hz,
    )))
}
