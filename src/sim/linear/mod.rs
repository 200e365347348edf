//! The compliant twin's linear model (issue 12 item 2): the plain [`Structure`] of
//! [`crate::linear`] read from the rapier world that [`Twin::new`] builds from a [`Machine`].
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
//!   explicit torques in the twin, enter through [`CardanFriction`] (their tangent spring σ0 or
//!   nothing), read from `Twin::presliding_axes`;
//! - the nuts ([`DriveModel`]): with the servo model (the default) each nut is a body of its
//!   reflected mass on its guide to the ground, held to the base by the loop as a spring-damper
//!   (`m Kv Kp`, `m Kv + c_visc`) whose base end moves by the set-point; the screw's force on
//!   the nut is passed to the base when the model file's servo has a load feedforward (`load_
//!   feedforward = true`: non-symmetric K, C), and the nut's Dahl friction element enters as its
//!   tangent spring σ0 in the pre-sliding regime ([`CardanFriction`]); a pure Coulomb friction
//!   joint is dropped (friction off). With [`DriveModel::DisplacementSource`] the nuts are left
//!   out and the screw spring's base end moves by the set-point `u_i` along world z.
//!
//! rapier 0.36.1's generic solver path (an impulse joint that touches a multibody link, e.g. the
//! rail bushings; `docs/engine.md`, "Generic path") applies an angular motor with stored (k, c)
//! as −(k/2) θ − (c + k h) v. The builder reads every joint through the law rapier applies to
//! it, so the linear model is what rapier integrates; since the twin stores those springs
//! compensated (`Bushing::motor_coefficients`: 2k and c − k h), that is the stated physics.
//! Each spring's damping is stored under the build step's numerical-damping law
//! (`SolverSettings::numerical_damping`: compensated, `c − min(c, k h)`); a caller adding the
//! numerical part `k h` (`LinearOptions::numerical_damping_step_s`) builds at that same step
//! (`deltatwin modal --step-s` does), so the model's total is `max(c, k h)` as rapier's.

use super::DriveMode;
use super::{SimError, Twin, TwinConfig};
use crate::linear::{Body, Constraint, JointFrame, Point, Reroute, Spring, SpringInput, Structure};
use crate::model::Machine;
use nalgebra::{Matrix3, Vector3};
use rapier3d_f64::dynamics::RigidBodyAdditionalMassProps;
use rapier3d_f64::math::{Pose, Vector};
use rapier3d_f64::prelude::{GenericJoint, MotorModel, PhysicsWorld, RigidBodyHandle};
use serde::Serialize;

/// How the servo-driven nuts enter the model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum DriveModel {
    /// Each nut an exact displacement source on the base (the set-point): no servo dynamics.
    DisplacementSource,
    /// The twin's servo: the nut's reflected mass on its guide, the position/velocity cascade
    /// as a spring-damper to the base (`m Kv Kp`, `m Kv + c_visc`), the load feedforward when
    /// the servo has it (the screw's force on the nut passed to the base: non-symmetric K, C)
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

fn v_na(v: Vector) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

/// World rotation matrix of a pose (columns = the pose's axes).
fn axes_of(p: &Pose) -> Matrix3<f64> {
    let c = |v: Vector| Vector3::new(v.x, v.y, v.z);
    let r = p.rotation;
    Matrix3::from_columns(&[c(r * Vector::X), c(r * Vector::Y), c(r * Vector::Z)])
}

/// The bodies of the linear model: every dynamic rapier body but the nuts.
struct BodyMap {
    handles: Vec<RigidBodyHandle>,
    bodies: Vec<Body>,
}

impl BodyMap {
    fn index(&self, h: RigidBodyHandle) -> Option<usize> {
        self.handles.iter().position(|&x| x == h)
    }
}

fn read_bodies(
    world: &PhysicsWorld,
    skip: &[RigidBodyHandle],
    platform: RigidBodyHandle,
    base: RigidBodyHandle,
) -> Result<BodyMap, SimError> {
    let mut map = BodyMap {
        handles: Vec::new(),
        bodies: Vec::new(),
    };
    for (h, rb) in world.bodies.iter() {
        if !rb.is_dynamic() || skip.contains(&h) {
            continue;
        }
        let mp = match rb.mass_properties().additional_local_mprops.as_deref() {
            Some(RigidBodyAdditionalMassProps::MassProps(mp)) => *mp,
            _ => {
                return Err(SimError::NoMassProperties {
                    body: format!("{:?}", h),
                });
            }
        };
        let pose = rb.position();
        let r = axes_of(pose);
        let i_local = mp.reconstruct_inertia_matrix();
        let i_local = Matrix3::from_columns(&[
            v_na(i_local.x_axis),
            v_na(i_local.y_axis),
            v_na(i_local.z_axis),
        ]);
        let name = if h == platform {
            "platform".to_string()
        } else if h == base {
            "base".to_string()
        } else {
            format!("body {}", map.bodies.len())
        };
        map.handles.push(h);
        map.bodies.push(Body {
            name,
            mass_kg: mp.mass(),
            com_m: v_na(*pose * mp.local_com),
            inertia_kgm2: r * i_local * r.transpose(),
        });
    }
    Ok(map)
}

/// Split a rapier joint into its constraint (locked axes) and its spring (motors).
#[allow(clippy::too_many_arguments)]
fn add_joint(
    out: &mut Structure,
    name: String,
    data: &GenericJoint,
    pose1: &Pose,
    b1: Option<usize>,
    b2: Option<usize>,
    generic_path_substep_s: Option<f64>,
    input: Option<SpringInput>,
    reroute_body1: Option<Reroute>,
) {
    let f1 = *pose1 * data.local_frame1;
    let frame = JointFrame {
        anchor_m: v_na(f1.translation),
        axes: axes_of(&f1),
    };
    let bits = data.locked_axes.bits();
    let locked: [bool; 6] = std::array::from_fn(|a| bits & (1 << a) != 0);
    if locked.iter().any(|&l| l) {
        out.constraints.push(Constraint {
            name: name.clone(),
            body1: b1,
            body2: b2,
            frame,
            locked,
        });
    }
    let motor_bits = data.motor_axes.bits();
    let mut stiffness = [0.0; 6];
    let mut damping = [0.0; 6];
    let mut numerical = [0.0; 6];
    for a in 0..6 {
        let m = &data.motors[a];
        if locked[a] || motor_bits & (1 << a) == 0 || m.model != MotorModel::ForceBased {
            continue;
        }
        // A pure velocity motor with a force cap is friction, not a spring: skipped.
        if m.stiffness == 0.0 && m.max_force < 1.0e30 {
            continue;
        }
        // The law rapier applies: on the generic path an angular motor acts with k/2 and the
        // damping c + k h; the physical part is what remains after the numerical k_eff h that
        // the model adds back with its switch (as on every other spring).
        let (k, c) = match generic_path_substep_s {
            Some(h) if a >= 3 => (0.5 * m.stiffness, m.damping + 0.5 * m.stiffness * h),
            _ => (m.stiffness, m.damping),
        };
        stiffness[a] = k;
        damping[a] = c;
        numerical[a] = k;
    }
    if stiffness.iter().chain(&damping).any(|&v| v != 0.0) {
        out.springs.push(Spring {
            name,
            body1: b1,
            body2: b2,
            frame,
            stiffness,
            damping,
            numerical_stiffness: numerical,
            input,
            input_inertia_kg: 0.0,
            reroute_body1,
        });
    }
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

/// The linear structure with the twin (at rest, at home) it was read from and the rapier body
/// of each of the structure's bodies (to place the model's links and sensors on them).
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
    let twin = Twin::new(machine, config)?;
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
        let pose1 = world.bodies[h1].position();
        if let Some(i) = nuts.iter().position(|&n| n == h2) {
            // The nut's guide to the ground (kept with the servo model) or its friction joint.
            if servo.is_some() && !world.bodies[h1].is_dynamic() {
                let name = format!("nut guide {}", i + 1);
                add_joint(
                    &mut s,
                    name,
                    &j.data,
                    pose1,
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
                pose1,
                b1,
                b2,
                touches_mb.then_some(substep_s),
                input,
                reroute,
            );
            if let Some(sp) = servo {
                let nut_i = map.index(h1);
                let m = nut_i.map_or(0.0, |k| s.bodies[k].mass_kg);
                let anchor = v_na(world.bodies[h1].translation());
                s.springs.push(servo_spring(
                    i,
                    anchor,
                    (m, base_i, nut_i),
                    &sp,
                    &config.solver,
                ));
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
            pose1,
            b1,
            b2,
            touches_mb.then_some(substep_s),
            None,
            None,
        );
    }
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
        let pose1 = world.bodies[h1].position();
        let (b1, b2) = (map.index(h1), map.index(h2));
        add_joint(&mut s, name, data, pose1, b1, b2, None, None, None);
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

/// A pre-sliding friction element as its tangent spring about its axis (see
/// [`CardanFriction::PreSliding`]). The twin applies it as an explicit torque: no implicit
/// integration damping.
fn presliding_spring(
    n: usize,
    axis: &super::friction::PreSlidingAxis,
    world: &PhysicsWorld,
    map: &BodyMap,
) -> Spring {
    let a = axis.axis_world(world).normalize();
    // Any orthonormal frame whose x is the axis: only its x rotation carries stiffness.
    let helper = if a.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let b = a.cross(&helper).normalize();
    let c = a.cross(&b);
    let mut stiffness = [0.0; 6];
    stiffness[3] = axis.dahl.stiffness();
    Spring {
        name: format!("cardan {n}"),
        body1: map.index(axis.body1),
        body2: map.index(axis.body2),
        frame: JointFrame {
            anchor_m: axis.anchor_home_m,
            axes: Matrix3::from_columns(&[a, b, c]),
        },
        stiffness,
        damping: [0.0; 6],
        numerical_stiffness: [0.0; 6],
        input: None,
        input_inertia_kg: 0.0,
        reroute_body1: None,
    }
}

/// A spring-damper `k`, `c` along world z between `body1` and `body2` at `anchor_m`, an explicit
/// force in the twin (no implicit-integration damping), without input.
fn axial_z_spring(
    name: String,
    anchor_m: Vector3<f64>,
    body1: Option<usize>,
    body2: Option<usize>,
    k_n_per_m: f64,
    c_ns_per_m: f64,
) -> Spring {
    let mut stiffness = [0.0; 6];
    let mut damping = [0.0; 6];
    stiffness[2] = k_n_per_m;
    damping[2] = c_ns_per_m;
    Spring {
        name,
        body1,
        body2,
        frame: JointFrame {
            anchor_m,
            axes: Matrix3::identity(),
        },
        stiffness,
        damping,
        numerical_stiffness: [0.0; 6],
        input: None,
        input_inertia_kg: 0.0,
        reroute_body1: None,
    }
}

/// Nut `i`'s pre-sliding friction as its tangent spring `σ0` base → nut along z (see
/// [`CardanFriction::PreSliding`]).
fn nut_presliding_spring(
    i: usize,
    anchor_m: Vector3<f64>,
    base: Option<usize>,
    nut: Option<usize>,
    stiffness_n_per_m: f64,
) -> Spring {
    let name = format!("nut friction {}", i + 1);
    axial_z_spring(name, anchor_m, base, nut, stiffness_n_per_m, 0.0)
}

/// The servo of nut `i` (reflected mass `m`, between the model's `base` and `nut` bodies) as
/// a spring-damper base → nut along z with the set-point as input (see [`DriveModel::Servo`]).
/// The twin's loop is a motor spring (`build::drive::insert_servo_loop`): its damping is
/// stored under the solver's numerical-damping law and its numerical part `k h` added by the
/// model's switch, as for every other motor spring. The viscous friction is on the nut's
/// velocity relative to the base like the loop's damping, so it is lumped with it (the twin
/// does not feed it forward: the input's damping is high by `c_visc / (m Kv)` ≈ 5e-4).
fn servo_spring(
    i: usize,
    anchor_m: Vector3<f64>,
    (m, base, nut_index): (f64, Option<usize>, Option<usize>),
    sp: &super::ServoParams,
    solver: &super::SolverSettings,
) -> Spring {
    let (k, c_loop) = sp.loop_spring(m);
    let c = super::scheme_damping(k, c_loop, solver) + sp.viscous_friction_nspm;
    let name = format!("servo {}", i + 1);
    let mut numerical_stiffness = [0.0; 6];
    numerical_stiffness[2] = k;
    Spring {
        numerical_stiffness,
        input: Some(SpringInput {
            index: i,
            direction: Vector3::z(),
        }),
        input_inertia_kg: m,
        ..axial_z_spring(name, anchor_m, base, nut_index, k, c)
    }
}
