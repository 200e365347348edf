//! The slider drive (thesis 2.2, 2.4: ball screws driven by servo motors): one nut per slider
//! at the slider joint's origin, joined to its carriage rigidly (design model) or by the screw
//! spring (compliant machine, [`super::compliance`]).
//!
//! Owns: the nut bodies and their joints. Kinematic drive: kinematic nuts that follow the
//! set-points exactly. Servo drive: dynamic nuts on a prismatic guide to the ground carrying
//! the rotor's reflected mass `J_s (2π/p)²` (eq 2.47 data) relative to the base — a light body
//! plus an inerter base → nut in the loop's motor row ([`NUT_BODY_FRACTION`]). The friction
//! of each screw + rail: a Dahl element when the servo section gives a pre-sliding range
//! ([`crate::sim::friction::PreSlidingNut`], which the servo loop applies), else a pure
//! Coulomb friction as a capped velocity motor, on the rail's slide of the compliant machine
//! and between nut and base on the rigid one. The servo loop itself runs in
//! [`crate::sim::Twin::step_with`].
//!
//! May use: rapier, [`crate::model`], [`crate::sim::config`], [`crate::sim::convert`].

use super::compliance::{FoldedLink, insert_rail, screw_joint};
use super::mass_groups::{Bodies, MassGroups};
use crate::model::Machine;
use crate::model::params::ComplianceParams;
use crate::sim::bushing::SolverPath;
use crate::sim::config::{DriveMode, ServoParams, Topology, TwinConfig};
use crate::sim::convert::{to_rapier_pose, to_rapier_vec};
use nalgebra::{Isometry3, Vector3};
use rapier3d_f64::math::{Pose, Vector};
use rapier3d_f64::prelude::{
    FixedJointBuilder, GenericJoint, ImpulseJointHandle, JointAxesMask, JointAxis, MassProperties,
    MotorModel, PhysicsWorld, PrismaticJointBuilder, RigidBodyBuilder, RigidBodyHandle,
    SpringCoefficients,
};

/// Gain of the friction joint's velocity motor towards 0, N·s/m. Why this value: the motor's
/// force is capped at the Coulomb friction, so the gain only has to make the cap bind at any
/// slip speed the twin sees (1 µm/s gives 10 N); being force-based and implicit, a large gain
/// stays stable. It makes the joint stick below the cap and slip at the cap.
const FRICTION_MOTOR_GAIN_NSPM: f64 = 1.0e7;

/// The slider joint's origin (world) and its pose in the base and carriage bodies' frames.
pub(super) struct SliderFrame {
    pub(super) origin: Isometry3<f64>,
    pub(super) in_base: Isometry3<f64>,
    pub(super) in_carriage: Isometry3<f64>,
}

impl SliderFrame {
    fn new(machine: &Machine, groups: &MassGroups, slider_joint: usize) -> Self {
        let j = &machine.joints[slider_joint];
        let origin = machine.bodies[j.parent].home * j.frame_parent;
        Self {
            origin,
            in_base: groups.body_home[j.parent].inverse() * origin,
            in_carriage: groups.body_home[j.child].inverse() * origin,
        }
    }
}

/// The drive as built: nuts, nut joints, rail joints (compliant only) and the nuts' homes.
pub(super) struct Drive {
    pub(super) nuts: [RigidBodyHandle; 3],
    pub(super) nut_joints: [ImpulseJointHandle; 3],
    /// Per chain the rail bushing's joints (compliant only): one, or two with a folded link
    /// (translations, rotations).
    pub(super) rail_joints: Vec<Vec<ImpulseJointHandle>>,
    /// Each nut's home point, world, m.
    pub(super) nut_home_m: [Vector3<f64>; 3],
    /// The servo loops' joints base → nut (servo drive only; empty when kinematic).
    pub(super) servo_joints: Vec<ImpulseJointHandle>,
}

/// The environment of the drive: the machine's bodies and the ground.
pub(super) struct DriveInputs<'a> {
    pub(super) machine: &'a Machine,
    pub(super) config: &'a TwinConfig,
    pub(super) groups: &'a MassGroups,
    pub(super) bodies: &'a Bodies,
    pub(super) compliance: Option<&'a ComplianceParams>,
    /// The link springs folded into the drive, chain by chain (`None`: split links or rigid).
    pub(super) folded: Option<&'a [FoldedLink; 3]>,
    pub(super) ground: RigidBodyHandle,
    pub(super) base: RigidBodyHandle,
    pub(super) softness: SpringCoefficients<f64>,
}

/// Insert the three nuts and their joints, slider by slider.
pub(super) fn insert_drive(world: &mut PhysicsWorld, d: &DriveInputs) -> Drive {
    let m = d.machine;
    let mut nuts = Vec::with_capacity(3);
    let mut nut_joints = Vec::with_capacity(3);
    let mut nut_home = Vec::with_capacity(3);
    let mut rail_joints = Vec::with_capacity(3);
    let mut servo_joints = Vec::with_capacity(3);
    // In the multibody topology the carriages are multibody links: their screw and rail joints
    // take rapier's generic solver path (`docs/engine.md`, "Generic path").
    let generic = match d.config.topology {
        Topology::Multibody => SolverPath::touching_multibody(&d.config.solver),
        Topology::ImpulseJoints => SolverPath::RigidBodies,
    };
    for (i, &s_idx) in m.roles.sliders.iter().enumerate() {
        let j = &m.joints[s_idx];
        let folded = d.folded.map(|f| &f[i]);
        let frame = SliderFrame::new(m, d.groups, s_idx);
        let (nut, servo) = insert_nut(world, d, &frame);
        servo_joints.extend(servo);
        let carriage = d.bodies.of_link[j.child];
        let data: GenericJoint = match d.compliance {
            None => FixedJointBuilder::new()
                .local_frame1(Pose::IDENTITY)
                .local_frame2(to_rapier_pose(&frame.in_carriage))
                .softness(d.softness)
                .build()
                .into(),
            Some(c) => screw_joint(
                c,
                m.bodies[j.child].mass_kg,
                &frame,
                folded,
                generic,
                &d.config.solver,
            ),
        };
        nut_joints.push(world.insert_impulse_joint(nut, carriage, data));
        if let Some(c) = d.compliance {
            let cb = &m.bodies[j.child];
            let rail = insert_rail(
                world,
                c,
                cb,
                (d.base, carriage),
                (&frame, folded),
                generic,
                &d.config.solver,
            );
            if let DriveMode::Servo(sp) = d.config.drive {
                add_rail_coulomb_friction(world, rail[0], &sp);
            }
            rail_joints.push(rail);
        }
        nuts.push(nut);
        nut_home.push(frame.origin.translation.vector);
    }
    Drive {
        nuts: [nuts[0], nuts[1], nuts[2]],
        nut_joints: [nut_joints[0], nut_joints[1], nut_joints[2]],
        rail_joints,
        nut_home_m: [nut_home[0], nut_home[1], nut_home[2]],
        servo_joints,
    }
}

/// One nut at the slider origin: kinematic (design model) or servo-driven (with its loop's
/// joint to the base, which also carries the rotor's inerter).
fn insert_nut(
    world: &mut PhysicsWorld,
    d: &DriveInputs,
    frame: &SliderFrame,
) -> (RigidBodyHandle, Option<ImpulseJointHandle>) {
    let nut_pose = Pose::from_translation(to_rapier_vec(&frame.origin.translation.vector));
    match d.config.drive {
        DriveMode::Kinematic => (
            world.insert_body(
                RigidBodyBuilder::kinematic_position_based()
                    .pose(nut_pose)
                    .can_sleep(false),
            ),
            None,
        ),
        DriveMode::Servo(sp) => {
            let nut = insert_servo_nut(world, d, frame, nut_pose, &sp);
            (nut, Some(insert_servo_loop(world, d, frame, nut, &sp)))
        }
    }
}

/// The servo's cascade as a force-based motor spring base → nut along z:
/// `f = m Kv (v_set − v) + m Kv (Kp + 1/Ti) (q_set − q)` is the spring-damper
/// `k = m Kv (Kp + 1/Ti)` (`m Kv Kp` with a P velocity loop), `c = m Kv` towards the set-point
/// (a PI loop's integral force is explicit: `Twin::step_with`). Why a rapier motor and not an explicit force: the motor
/// is implicit like every other spring of the twin (`f` at the step's end), so under the
/// compensated numerical-damping law it acts as stated at any step; an explicit loop force
/// has an error of order `Kv h` (the drive FRF and the screw forces then change with the step:
/// 1.5 % at 98 Hz at 1/32768 s against 1/65536 s, `deltatwin bench step`). The set-point is
/// written every step ([`crate::sim::Twin::step_with`]); the frame's z is the base's (its tilt
/// is micro-radians).
///
/// The same motor carries the rotor's inertia as an inerter base → nut, `f = −b (a_nut −
/// a_base)` with `b` = [`rotor_inertance_kg`]. rapier has no inerter; a force-based velocity
/// motor of damping `b/h` towards the relative velocity `v₀` of the step's start applies
/// `(b/h)(v₀ − v⁺) = −b (v⁺ − v₀)/h`, implicit in the step's end velocity `v⁺`: an exact
/// inertia under rapier's symplectic Euler (`(M + b)(v⁺ − v₀)/h = F`) at any step. Being
/// linear in `v⁺` it merges with the loop into one row (damping `c + b/h`, target velocity the
/// gains' mean of the set-point's and `v₀`: `step_with` writes it). Why one row and not a
/// joint of its own: two rows on the same light nut leave rapier's PGS far from converged at
/// the twin's 6 iterations (measured with a separate inerter joint: 1.3e-5 in position against
/// 48 iterations, and a 6 % error in the loop's static sag), one row converges as the heavy
/// nut did. The drive's torque limit is then not the row's cap (the row carries the rotor's
/// `b q̈` too): `Twin::step_with` decides it per step and applies a saturated loop explicitly.
fn insert_servo_loop(
    world: &mut PhysicsWorld,
    d: &DriveInputs,
    frame: &SliderFrame,
    nut: RigidBodyHandle,
    sp: &ServoParams,
) -> ImpulseJointHandle {
    let servo = servo_loop_coefficients(d.machine, sp, &d.config.solver);
    let (k, c) = (servo.stiffness_n_per_m, servo.damping_ns_per_m);
    let h = d.config.solver.dt_s / d.config.solver.substeps as f64;
    let mut j = GenericJoint::new(JointAxesMask::empty());
    j.set_local_anchor1(to_rapier_vec(&frame.in_base.translation.vector));
    j.set_local_anchor2(Vector::ZERO);
    j.set_motor(
        JointAxis::LinZ,
        0.0,
        0.0,
        k,
        c + rotor_inertance_kg(d.machine) / h,
    );
    j.set_motor_model(JointAxis::LinZ, MotorModel::ForceBased);
    world.insert_impulse_joint(d.base, nut, j)
}

/// The nut body's share of the rotor's reflected mass `m_r = J_s (2π/p)²` (an assumption of the
/// twin's numerics, not of the machine: see below); the rest is the rotor's inerter, which the
/// servo loop's joint carries ([`insert_servo_loop`]).
///
/// Why split (issue 14): the rotor's inertia belongs to the nut's motion *relative to the base*
/// (the screw turns with the rotor, its thrust bearing and the stator sit on the base), so a
/// ball-screw axis's frame feels the screw's thrust only, not `m_r ẍ_nut`. A nut body of the
/// whole `m_r` on a ground guide gave the base `m_r ẍ_nut` through the loop's joint and made it
/// carry 3 × 298 kg in every vertical motion (the calibration absorbed it in a 4.8e7 N/m feet
/// stiffness). With the inerter `b = m_r (1 − f)` between base and nut the relative inertia is
/// `m_r` again and the base carries only the bodies' `f m_r` (3 × 6.0 kg at 2 %).
/// Why 2 %: the body's own absolute inertia is an artefact (the real machine has no such body:
/// the ball nut is part of the slider), so as small as rapier's PGS allows. The light body sits
/// between two stiff rows (the loop's with the inerter, the screw's) and the PGS converges
/// worse as it gets lighter: at 1/9216 s (the runner's step when this was chosen; it is
/// 1/8192 s now) 6 against 48 iterations differ by
/// 1.2e-7 / 4.0e-6 in position / force at 2 %, 7.5e-6 / 5.9e-4 at 1 % (the guard's limits
/// 1e-5 / 1e-4: `sim::servo::compliant_twin_is_converged_at_its_pgs_iterations`). What 2 % still
/// weighs: under a 20 Hz vertical drive of the unloaded machine the base moves 1.55× what it
/// would with ideal displacement sources (1 %: 1.28×, 5 %: 2.39×, the whole reflected mass on
/// the body as before: 32.8×; `sim::servo::servo_nuts_do_not_load_the_base_with_their_
/// reflected_mass`).
pub(crate) const NUT_BODY_FRACTION: f64 = 0.02;

/// The servo section's pure Coulomb friction (a level without a pre-sliding range) on the
/// compliant machine: a velocity motor towards 0 capped at the level on the rail joint's free
/// slide (its z, the screw's axis), carriage → base, where a profile-rail guide's friction
/// acts. Why not on the nut: a second row on the light nut body (the loop's row carries the
/// rotor's inerter, [`NUT_BODY_FRACTION`]) left the PGS at 1.2e-3 in force against 48
/// iterations at the runner's step (limit 1e-4); on the heavy multibody carriage it converges.
fn add_rail_coulomb_friction(world: &mut PhysicsWorld, rail: ImpulseJointHandle, sp: &ServoParams) {
    if !(sp.coulomb_friction_n > 0.0 && sp.nut_dahl().is_none()) {
        return;
    }
    if let Some(j) = world.impulse_joints.get_mut(rail, false) {
        j.data
            .set_motor_velocity(JointAxis::LinZ, 0.0, FRICTION_MOTOR_GAIN_NSPM);
        j.data
            .set_motor_model(JointAxis::LinZ, MotorModel::ForceBased);
        j.data
            .set_motor_max_force(JointAxis::LinZ, sp.coulomb_friction_n);
    }
}

/// The servo loop's motor spring `k = m Kv (Kp + 1/Ti)` and damping `m Kv` under the solver's
/// numerical-damping law (`m` the reflected mass), without the rotor's inerter, and a PI
/// loop's integral gain.
pub(crate) fn servo_loop_coefficients(
    machine: &Machine,
    sp: &ServoParams,
    solver: &crate::sim::SolverSettings,
) -> crate::sim::twin::ServoLoop {
    let m = machine.drive.reflected_mass_kg();
    let (k, c) = sp.loop_spring(m);
    crate::sim::twin::ServoLoop {
        stiffness_n_per_m: k,
        damping_ns_per_m: crate::sim::scheme_damping(k, c, solver),
        undelayed_damping_ns_per_m: c,
        integral_gain_n_per_m_s: sp.integral_gain(m).unwrap_or(0.0),
    }
}

/// The rotor's inerter `b = m_r (1 − NUT_BODY_FRACTION)`, kg.
pub(crate) fn rotor_inertance_kg(machine: &Machine) -> f64 {
    machine.drive.reflected_mass_kg() * (1.0 - NUT_BODY_FRACTION)
}

/// A servo nut: a dynamic body of [`NUT_BODY_FRACTION`] of the reflected mass (no weight: the
/// reflected mass is rotary inertia), guided along z, with a pure Coulomb friction to the base
/// when the servo has no pre-sliding range (otherwise the servo loop applies the nut's Dahl
/// element).
///
/// The reflected mass resists the nut's motion along the screw only. Guiding the nut laterally
/// by the base would load the base with the nuts' mass in every horizontal direction, so the
/// nut is guided by a prismatic joint to the ground, and only the servo's forces (the loop's
/// joint, the rotor's inerter, the feedforward in `step_with`) and the friction act between
/// nut and base.
fn insert_servo_nut(
    world: &mut PhysicsWorld,
    d: &DriveInputs,
    frame: &SliderFrame,
    nut_pose: Pose,
    sp: &ServoParams,
) -> RigidBodyHandle {
    let body_kg = d.machine.drive.reflected_mass_kg() * NUT_BODY_FRACTION;
    let nut = world.insert_body(
        RigidBodyBuilder::dynamic()
            .pose(nut_pose)
            .can_sleep(false)
            .gravity_scale(0.0)
            .additional_mass_properties(MassProperties::new(
                Vector::ZERO,
                body_kg,
                Vector::splat(1.0),
            )),
    );
    let guide: GenericJoint = PrismaticJointBuilder::new(Vector::Z)
        .local_anchor1(to_rapier_vec(&frame.origin.translation.vector))
        .local_anchor2(Vector::ZERO)
        .softness(d.softness)
        .build()
        .into();
    world.insert_impulse_joint(d.ground, nut, guide);
    // On the compliant machine a pure Coulomb friction acts on the rail's slide instead
    // (`add_rail_coulomb_friction`): a second row on the light nut would not converge.
    if sp.coulomb_friction_n > 0.0 && sp.nut_dahl().is_none() && d.compliance.is_none() {
        // Coulomb friction (`docs/engine.md`): a velocity motor towards 0, capped at the
        // friction force; it sticks and slips. On a joint to the base that is free on every
        // other axis.
        let mut fj = GenericJoint::new(JointAxesMask::empty());
        fj.set_local_anchor1(to_rapier_vec(&frame.in_base.translation.vector));
        fj.set_local_anchor2(Vector::ZERO);
        fj.set_motor_velocity(JointAxis::LinZ, 0.0, FRICTION_MOTOR_GAIN_NSPM);
        fj.set_motor_model(JointAxis::LinZ, MotorModel::ForceBased);
        fj.set_motor_max_force(JointAxis::LinZ, sp.coulomb_friction_n);
        world.insert_impulse_joint(d.base, nut, fj);
    }
    nut
}
