//! The compliant twin's linear model (issue 12 item 2): the plain [`Structure`] of
//! [`crate::linear`] read from the rapier world that [`Twin::new`] builds from a [`Machine`],
//! at home or about a pose of the workspace the twin was moved to by its drive
//! ([`twin_structure_at`], [`super::pose`]).
//!
//! Why read the built world instead of re-deriving the bodies from the model: the twin's mass
//! grouping (fixed-joint merges, link halves, payload, the link twist inertia), its body frames
//! and every joint frame and spring ([`super::bushing`]: rail, screw, link spring, feet) are
//! made in one place, `Twin::new`; reading them back gives the same model file, the same spring
//! formulas and the same frames by construction, with nothing duplicated. What is read:
//! - every dynamic body except the nuts (its additional mass properties, pose, CoM);
//! - every joint, impulse or multibody: locked axes → ideal constraints; force-based motors
//!   with a stiffness or damping → springs (stiffness, damping on that joint axis); the
//!   multibody root's free joint is not a joint (the outer cardan axes' elastic springs are
//!   motors on their revolutes: springs named `cardan N`); the cardans' Dahl friction elements,
//!   explicit torques in the twin, enter through [`CardanFriction`] (their tangent spring σ0,
//!   with LuGre's micro-damping σ1 when the law has it, or nothing), read from
//!   `Twin::presliding_axes`;
//! - the nuts ([`DriveModel`]): with the servo model (the default) each nut is a body on its guide
//!   to the ground with the rotor's inerter to the base (together the reflected mass, relative to
//!   the base: `build::drive::NUT_BODY_FRACTION`; the loop's joint carries the inerter as a damping
//!   `b/h`, which the model takes as the servo spring's `inertance` from
//!   `Twin::rotor_inertance_kg`, not from the joint), held to the base by the loop as a
//!   spring-damper (`m Kv (Kp + 1/Ti)`, `m Kv + c_visc`; a PI loop's integral beside it) whose base end moves by the set-point; the screw's
//!   force on the nut is passed to the base when the model file's servo has a load feedforward
//!   (`load_feedforward = true`: non-symmetric K, C), and the nut's Dahl friction element enters
//!   as its tangent spring σ0 in the pre-sliding regime ([`CardanFriction`]); a pure Coulomb
//!   friction joint is dropped (friction off). With [`DriveModel::DisplacementSource`] the nuts are
//!   left out and the screw spring's base end moves by the set-point `u_i` along world z.
//!
//! rapier 0.36.1's generic solver path (an impulse joint that touches a multibody link, e.g. the
//! rail bushings; `docs/engine.md`, "Generic path") applies an angular motor with stored (k, c)
//! as −(k/2) θ − (c + k h) v. The builder reads every joint through the law rapier applies to
//! it, so the linear model is what rapier integrates; since the twin stores those springs
//! compensated (`Bushing::motor_coefficients`: 2k and c − k h), that is the stated physics.
//! Each spring's damping is stored under the build step's numerical-damping law
//! (`SolverSettings::numerical_damping`: compensated, `c − min(c, k h)`; with the centred law
//! the feet's explicit halves, `Twin::foot_dampers`, are added back to their springs); a caller adding the
//! numerical part `k h` (`LinearOptions::numerical_damping_step_s`) builds at that same step
//! (`deltatwin modal --step-s` does), so the model's total is `max(c, k h)` as rapier's.
//!
//! A PI servo loop's integral is an [`crate::linear::Integrator`] on the servo spring's axis; a
//! digital cascade's lag (`servo.controller_rate_hz` > 0) a Padé(1,1) delay, its direct part in
//! the servo spring and one leaky integrator per nut (`springs::digital_loop_integrator`); the
//! hysteretic feet (`Twin::foot_maxwell`: explicit forces in the twin, no joints) are springs
//! of their instantaneous stiffness `k∞ + Σ k_b` ([`springs::hysteretic_foot_spring`]) and
//! their Maxwell branches leaky integrators, six per branch for all seven feet
//! ([`springs::feet_branch_integrators`]).
//!
//! Files: [`read`] (the bodies and the joints read from the world: locked axes → constraints,
//! force-based motors → springs), [`springs`] (the springs the world does not hold as joints:
//! the pre-sliding elements' tangent springs and the servo loops; the feet's branches); here the
//! builds' options and the walk over the world's joints.

mod read;
mod springs;

use super::DriveMode;
use super::pose::PoseMove;
use super::{SimError, Twin, TwinConfig};
use crate::linear::{Point, Reroute, SpringInput, Structure};
use crate::model::Machine;
use nalgebra::Vector3;
use rapier3d_f64::prelude::RigidBodyHandle;
use read::{add_joint, read_bodies, v_na};
use serde::Serialize;
use springs::{axis_damper_spring, nut_presliding_spring, presliding_spring, servo_spring};

/// How the servo-driven nuts enter the model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum DriveModel {
    /// Each nut an exact displacement source on the base (the set-point): no servo dynamics.
    DisplacementSource,
    /// The twin's servo: the nut's reflected mass (body and rotor inerter), the position/velocity
    /// cascade as a spring-damper to the base (`m Kv (Kp + 1/Ti)`, `m Kv + c_visc`; a PI loop's
    /// integral as an integrator), the load feedforward
    /// when the servo has it (the screw's force on the nut passed to the base: non-symmetric K, C)
    /// and the acceleration and velocity feedforward of the set-point.
    #[default]
    Servo,
}

/// How the pre-sliding friction elements (`sim::friction`: the outer cardan axes' Dahl elements
/// when the model file gives them a level, and the nuts' when the servo's `presliding_range_m`
/// is above 0) enter the model. Their linearisation depends on the amplitude: well inside the
/// pre-sliding range (`Tc / σ0`: ≈ 0.5 mrad on the cardans, 5 µm at the nuts) each element is
/// the spring `σ0`; far beyond it, a constant force that a linear model leaves out.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum CardanFriction {
    /// Small amplitude (a hammer test, the EMA): each element is its tangent spring σ0 — the
    /// unloaded element's; after sliding the reversal stiffness is 2σ0 and it falls to
    /// σ0 (1 − |T|/Tc) going on, so this is the linearisation about rest.
    #[default]
    PreSliding,
    /// Large amplitude (the drive's swing of milliradians and tens of micrometres): the
    /// elements slide, no spring (friction off, like a pure Coulomb friction).
    Sliding,
}

/// What the builder reproduces of the twin.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct LinearBuild {
    pub drive: DriveModel,
    pub cardan_friction: CardanFriction,
}

/// The linear structure of the twin built from `machine` with `config` (compliant): the
/// slider set-points are inputs 0..3.
pub fn twin_structure(
    machine: &Machine,
    config: &TwinConfig,
    build: LinearBuild,
) -> Result<Structure, SimError> {
    Ok(twin_linear(machine, config, build)?.structure)
}

/// The linear structure with the twin (at rest at its pose: home unless moved) it was read from and
/// the rapier body of each of the structure's bodies (to place the model's links and sensors on
/// them).
pub struct TwinLinear {
    pub structure: Structure,
    pub twin: Twin,
    pub handles: Vec<RigidBodyHandle>,
}

impl TwinLinear {
    /// The structure body that carries model link `link` (`None`: a body the structure drops,
    /// e.g. a nut modelled as a displacement source).
    pub fn body_of_link(&self, link: usize) -> Option<usize> {
        let (h, _) = self.twin.link_body(link);
        self.handles.iter().position(|&x| x == h)
    }
}

/// [`twin_structure`] with the twin and the body map (see [`TwinLinear`]).
pub fn twin_linear(
    machine: &Machine,
    config: &TwinConfig,
    build: LinearBuild,
) -> Result<TwinLinear, SimError> {
    twin_linear_at(machine, config, build, &PoseMove::to([0.0; 3]))
}

/// The linear structure about a pose of the workspace: the twin moved there by its drive and
/// held ([`super::pose`]), then read as at home (every body's pose, every joint frame and
/// spring as they stand). Home takes no step: the same structure as [`twin_linear`].
pub fn twin_structure_at(
    machine: &Machine,
    config: &TwinConfig,
    build: LinearBuild,
    pose: &PoseMove,
) -> Result<Structure, SimError> {
    Ok(twin_linear_at(machine, config, build, pose)?.structure)
}

/// [`twin_structure_at`] for several builds of one moved twin (the move, the costly part, made
/// once): one structure per build, in order.
pub fn twin_structures_at(
    machine: &Machine,
    config: &TwinConfig,
    builds: &[LinearBuild],
    pose: &PoseMove,
) -> Result<Vec<Structure>, SimError> {
    let mut twin = Twin::new(machine, config)?;
    super::pose::move_to_pose(&mut twin, machine, pose)?;
    builds
        .iter()
        .map(|b| read_structure(&twin, config, *b).map(|(s, _)| s))
        .collect()
}

/// [`twin_structure_at`] with the twin and the body map.
pub fn twin_linear_at(
    machine: &Machine,
    config: &TwinConfig,
    build: LinearBuild,
    pose: &PoseMove,
) -> Result<TwinLinear, SimError> {
    let mut twin = Twin::new(machine, config)?;
    super::pose::move_to_pose(&mut twin, machine, pose)?;
    let (structure, handles) = read_structure(&twin, config, build)?;
    Ok(TwinLinear {
        structure,
        twin,
        handles,
    })
}

fn read_structure(
    twin: &Twin,
    config: &TwinConfig,
    build: LinearBuild,
) -> Result<(Structure, Vec<RigidBodyHandle>), SimError> {
    let world = twin.world();
    let (platform, base, nuts) = twin.body_handles();
    let servo = match config.drive {
        DriveMode::Servo(sp) if build.drive == DriveModel::Servo => Some(sp),
        _ => None,
    };
    let skip: &[RigidBodyHandle] = if servo.is_some() { &[] } else { &nuts };
    let map = read_bodies(world, skip, platform, base)?;
    let tcp = twin.platform_position_m();
    let base_com = v_na(world.bodies[base].translation());
    let mut s = Structure {
        bodies: map.bodies.clone(),
        springs: Vec::new(),
        constraints: Vec::new(),
        integrators: Vec::new(),
        input_count: 3,
        platform: Point {
            name: "platform TCP".into(),
            body: map.index(platform),
            point_m: tcp,
        },
        structure: Point {
            name: "base CoM".into(),
            body: map.index(base),
            point_m: base_com,
        },
    };
    for (i, &n) in nuts.iter().enumerate() {
        if let Some(k) = map.index(n) {
            s.bodies[k].name = format!("nut {}", i + 1);
        }
    }
    let substep_s = config.solver.dt_s / config.solver.substeps as f64;
    let on_multibody = |h: RigidBodyHandle| world.multibody_joints.rigid_body_link(h).is_some();
    let (mut rails, mut feet, mut links, mut cardans, mut other) = (0, 0, 0, 0, 0);
    let base_i = map.index(base);
    for (handle, j) in world.impulse_joints.iter() {
        // The servo loops' motors are the `servo_spring`s below (with the set-point input).
        if twin.servo_joints().contains(&handle) {
            continue;
        }
        let (h1, h2) = (j.body1(), j.body2());
        let touches_mb = on_multibody(h1) || on_multibody(h2);
        let poses = (world.bodies[h1].position(), world.bodies[h2].position());
        if let Some(i) = nuts.iter().position(|&n| n == h2) {
            // The nut's guide to the ground (kept with the servo model) or its friction joint.
            if servo.is_some() && !world.bodies[h1].is_dynamic() {
                let name = format!("nut guide {}", i + 1);
                add_joint(
                    &mut s,
                    name,
                    &j.data,
                    poses,
                    None,
                    map.index(h2),
                    None,
                    None,
                    None,
                );
            }
            continue;
        }
        if let Some(i) = nuts.iter().position(|&n| n == h1) {
            let name = format!("screw {}", i + 1);
            let (b1, input, reroute) = match (servo, config.drive) {
                (Some(sp), _) => {
                    // The load feedforward passes the screw's force on the nut to the base.
                    let reroute = sp.load_feedforward.then_some(Reroute { body: base_i });
                    (map.index(h1), None, reroute)
                }
                // Kinematic nuts follow the set-point in the world; servo nuts on the base.
                (None, DriveMode::Kinematic) => (None, Some(i), None),
                (None, DriveMode::Servo(_)) => (base_i, Some(i), None),
            };
            let input = input.map(|index| SpringInput {
                index,
                direction: Vector3::z(),
            });
            let b2 = map.index(h2);
            add_joint(
                &mut s,
                name,
                &j.data,
                poses,
                b1,
                b2,
                touches_mb.then_some(substep_s),
                input,
                reroute,
            );
            if let Some(sp) = servo {
                let anchor = v_na(world.bodies[h1].translation());
                s.springs.push(servo_spring(
                    i,
                    anchor,
                    (twin.reflected_mass_kg(), twin.rotor_inertance_kg()),
                    (base_i, map.index(h1)),
                    &sp,
                    &config.solver,
                ));
                // A PI velocity loop's integral: `ẏ = d = −e`, force `−g y = g ∫ e dt`.
                let spring = s.springs.len() - 1;
                if let Some(gain) = sp.integral_gain(twin.reflected_mass_kg()) {
                    let name = format!("servo {} integral", i + 1);
                    let integral = s.spring_axis_integrator(name, spring, 2, gain);
                    s.integrators
                        .push(integral.map_err(|source| SimError::LinearModel { source })?);
                }
                // A digital cascade's lag (`springs::digital_loop_integrator`).
                if let Some(lag) =
                    springs::digital_loop_integrator(&s, spring, i, (&sp, twin.reflected_mass_kg()))
                {
                    s.integrators
                        .push(lag.map_err(|source| SimError::LinearModel { source })?);
                }
            }
            continue;
        }
        let name = if h1 == base && touches_mb {
            rails += 1;
            format!("rail {rails}")
        } else if h2 == base && !world.bodies[h1].is_dynamic() {
            feet += 1;
            format!("foot {feet}")
        } else {
            other += 1;
            format!("joint {other}")
        };
        let (b1, b2) = (map.index(h1), map.index(h2));
        add_joint(
            &mut s,
            name,
            &j.data,
            poses,
            b1,
            b2,
            touches_mb.then_some(substep_s),
            None,
            None,
        );
        // A centred foot's explicit half (`NumericalDamping::Centred`) acts on the same
        // world axes as its joint (frame 1 on the ground, unrotated).
        if let Some(d) = twin.foot_dampers().iter().find(|d| d.joint == handle)
            && let Some(spring) = s
                .springs
                .last_mut()
                .filter(|sp| sp.name == format!("foot {feet}"))
        {
            for (c, e) in spring.damping.iter_mut().zip(d.damping_nspm) {
                *c += e;
            }
        }
    }
    // The hysteretic feet (explicit forces in the twin, no joints): their springs, then their
    // branches.
    let mut maxwell_feet = Vec::new();
    for (k, foot) in twin.foot_maxwell().iter().enumerate() {
        maxwell_feet.push((s.springs.len(), foot));
        s.springs
            .push(springs::hysteretic_foot_spring(k, base_i, foot));
    }
    s.integrators
        .extend(springs::feet_branch_integrators(&s, base_i, &maxwell_feet));
    for (_, _, mb, link) in world.multibody_joints.iter() {
        let Some(parent) = link.parent_id().and_then(|p| mb.link(p)) else {
            continue;
        };
        let (h1, h2) = (parent.rigid_body_handle(), link.rigid_body_handle());
        let data = &link.joint().data;
        let has_spring = data
            .motors
            .iter()
            .any(|m| m.stiffness > 0.0 || m.damping > 0.0);
        // A revolute (five locked axes) with a spring is an outer cardan axis; the link
        // spring leaves two axes free.
        let revolute = data.locked_axes.bits().count_ones() == 5;
        let name = if has_spring && revolute {
            cardans += 1;
            format!("cardan {cardans}")
        } else if has_spring {
            links += 1;
            format!("link {links}")
        } else {
            other += 1;
            format!("joint {other}")
        };
        let poses = (world.bodies[h1].position(), world.bodies[h2].position());
        let (b1, b2) = (map.index(h1), map.index(h2));
        add_joint(&mut s, name, data, poses, b1, b2, None, None, None);
    }
    // The centred outer axes' explicit damper halves, in both friction regimes (the viscous
    // law's dashpot beside the Dahl element is always on; the LuGre law has none here: its
    // damping is in the pre-sliding elements below).
    for (n, d) in twin.axis_dampers().iter().enumerate() {
        s.springs.push(axis_damper_spring(n + 1, d, world, &map));
    }
    if build.cardan_friction == CardanFriction::PreSliding {
        for axis in twin.presliding_axes() {
            cardans += 1;
            s.springs
                .push(presliding_spring(cardans, axis, world, &map));
        }
        // The nuts' Dahl elements as their tangent springs base → nut along z (with the servo
        // model only: without it the nuts are not bodies of the model).
        if servo.is_some() {
            for (i, nut) in twin.nut_presliding().iter().enumerate() {
                let anchor = v_na(world.bodies[nuts[i]].translation());
                let (b2, k) = (map.index(nuts[i]), nut.dahl.stiffness());
                s.springs
                    .push(nut_presliding_spring(i, anchor, base_i, b2, k));
            }
        }
    }
    Ok((s, map.handles))
}
