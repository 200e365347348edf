//! The slider drive (thesis 2.2, 2.4: ball screws driven by servo motors): one nut per slider
//! at the slider joint's origin, joined to its carriage rigidly (design model) or by the screw
//! spring (compliant machine, [`super::compliance`]).
//!
//! Owns: the nut bodies and their joints. Kinematic drive: kinematic nuts that follow the
//! set-points exactly. Servo drive: dynamic nuts of the reflected mass `J_s (2π/p)²` (eq 2.47
//! data) on a prismatic guide to the ground, with a pure Coulomb friction to the base as a
//! capped velocity motor when the servo section gives no pre-sliding range (otherwise the
//! nut's friction is a Dahl element, [`crate::sim::friction::PreSlidingNut`], which the servo
//! loop applies). The servo loop itself runs in [`crate::sim::Twin::step_with`].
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
            rail_joints.push(insert_rail(
                world,
                c,
                cb,
                (d.base, carriage),
                (&frame, folded),
                generic,
                &d.config.solver,
            ));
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
/// joint to the base).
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

/// The servo's P–P cascade as a force-based motor spring base → nut along z:
/// `f = m Kv (v_set − v) + m Kv Kp (q_set − q)` is the spring-damper `k = m Kv Kp`,
/// `c = m Kv` towards the set-point. Why a rapier motor and not an explicit force: the motor
/// is implicit like every other spring of the twin (`f` at the step's end), so under the
/// compensated numerical-damping law it acts as stated at any step; an explicit loop force
/// has an error of order `Kv h` (the drive FRF and the screw forces then change with the step:
/// 1.5 % at 98 Hz at 1/32768 s against 1/65536 s, `deltatwin bench step`). Capped at the
/// drive's peak force. The set-point is written every step ([`crate::sim::Twin::step_with`]);
/// the frame's z is the base's (its tilt is micro-radians).
fn insert_servo_loop(
    world: &mut PhysicsWorld,
    d: &DriveInputs,
    frame: &SliderFrame,
    nut: RigidBodyHandle,
    sp: &ServoParams,
) -> ImpulseJointHandle {
    let m = d.machine.drive.reflected_mass_kg();
    let (k, c) = sp.loop_spring(m);
    let peak_n = d
        .machine
        .drive
        .force_from_torque_n(d.machine.drive.peak_torque_nm);
    let mut j = GenericJoint::new(JointAxesMask::empty());
    j.set_local_anchor1(to_rapier_vec(&frame.in_base.translation.vector));
    j.set_local_anchor2(Vector::ZERO);
    j.set_motor(
        JointAxis::LinZ,
        0.0,
        0.0,
        k,
        crate::sim::scheme_damping(k, c, &d.config.solver),
    );
    j.set_motor_model(JointAxis::LinZ, MotorModel::ForceBased);
    j.set_motor_max_force(JointAxis::LinZ, peak_n);
    world.insert_impulse_joint(d.base, nut, j)
}

/// A servo nut: a dynamic body of the reflected mass (no weight: the reflected mass is rotary
/// inertia), guided along z, with a pure Coulomb friction to the base when the servo has no
/// pre-sliding range (otherwise the servo loop applies the nut's Dahl element).
///
/// The reflected mass resists the nut's motion along the screw only. Guiding the nut laterally
/// by the base would load the base with 3 × 298 kg in every horizontal direction (measured:
/// structure modes on the feet at 11–13 Hz instead of ≈ 26 Hz), so the nut is guided by a
/// prismatic joint to the ground, and only the servo's forces (the loop's joint, the feedforward in `step_with`)
/// and the friction act between nut and base.
fn insert_servo_nut(
    world: &mut PhysicsWorld,
    d: &DriveInputs,
    frame: &SliderFrame,
    nut_pose: Pose,
    sp: &ServoParams,
) -> RigidBodyHandle {
    let reflected_kg = d.machine.drive.reflected_mass_kg();
    let nut = world.insert_body(
        RigidBodyBuilder::dynamic()
            .pose(nut_pose)
            .can_sleep(false)
            .gravity_scale(0.0)
            .additional_mass_properties(MassProperties::new(
                Vector::ZERO,
                reflected_kg,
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
    if sp.coulomb_friction_n > 0.0 && sp.nut_dahl().is_none() {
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
