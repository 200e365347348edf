//! The rapier world of the delta shaker, built from a [`Machine`] (thesis 2.2: the rigid design
//! model; compliance of 2.3 is added on the same bodies).
//!
//! Frames: rapier bodies are placed at the home pose of their representative URDF link (the
//! platform for the platform group, the base for the base group), so every joint anchor is the
//! URDF joint origin expressed in the two body frames. The platform body's origin is the TCP.

use super::bushing::{Bushing, LinkSpring, SolverPath};
use super::{GRAVITY_MPS2, SimError, SolverSettings};
use crate::kinematics::dynamics::{ChainParts, RigidDelta, RigidPart};
use crate::model::{JointKind, Machine};
use nalgebra::{Isometry3, Matrix3, UnitQuaternion, Vector3};
use rapier3d_f64::math::{Pose, Rotation, Vector};
use rapier3d_f64::prelude::{
    FixedJointBuilder, GenericJoint, ImpulseJointHandle, JointAxesMask, JointAxis, MassProperties,
    MotorModel, PhysicsWorld, PrismaticJointBuilder, RevoluteJointBuilder, RigidBodyBuilder,
    RigidBodyHandle, SpringCoefficients,
};
use serde::Serialize;

fn v_glam(v: &Vector3<f64>) -> Vector {
    Vector::new(v.x, v.y, v.z)
}
fn v_na(v: Vector) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}
fn rot_glam(q: &UnitQuaternion<f64>) -> Rotation {
    Rotation::from_xyzw(q.i, q.j, q.k, q.w)
}
fn pose_glam(iso: &Isometry3<f64>) -> Pose {
    Pose::from_parts(v_glam(&iso.translation.vector), rot_glam(&iso.rotation))
}
fn mat_glam(m: &Matrix3<f64>) -> rapier3d_f64::math::Matrix {
    rapier3d_f64::math::Matrix::from_cols(
        Vector::new(m[(0, 0)], m[(1, 0)], m[(2, 0)]),
        Vector::new(m[(0, 1)], m[(1, 1)], m[(2, 1)]),
        Vector::new(m[(0, 2)], m[(1, 2)], m[(2, 2)]),
    )
}

/// A rigid payload on the platform (thesis 2.2: 200 kg, the apparent mass of a 100 kg person at
/// 6 Hz). Its CoM height above the TCP is not in the thesis.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Payload {
    pub mass_kg: f64,
    /// CoM height above the platform centre (TCP), m.
    pub com_height_m: f64,
    /// Inertia about the CoM (diagonal, world axes), kg·m².
    pub inertia_kgm2: [f64; 3],
}

impl Payload {
    /// A rigid block of mass `mass_kg` standing on the platform with its CoM at `com_height_m`.
    /// Assumption: a uniform box 0.5 × 0.5 m in plan and `2 h` tall (its CoM at mid-height) —
    /// the inertia only enters the cardan reaction moments, never the actuator or link axial
    /// forces of the translating delta (see [`crate::kinematics::dynamics`]).
    pub fn block(mass_kg: f64, com_height_m: f64) -> Self {
        let (a, b, c) = (0.5, 0.5, (2.0 * com_height_m).max(0.05));
        let k = mass_kg / 12.0;
        Self {
            mass_kg,
            com_height_m,
            inertia_kgm2: [
                k * (b * b + c * c),
                k * (a * a + c * c),
                k * (a * a + b * b),
            ],
        }
    }
}

/// How the twin is built from the machine.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TwinConfig {
    pub solver: SolverSettings,
    /// Design variant of 2.2: replace the mass of the platform group (platform + wedges) by this
    /// value, scaling its inertia in proportion (`None`: the model's masses).
    pub platform_mass_kg: Option<f64>,
    pub payload: Option<Payload>,
    /// Axial ("twist") inertia of each link about its own axis, kg·m² (`None`: the URDF value).
    ///
    /// Why: the URDF's link is a bare Ø30 mm rod (axial inertia 5.6e-5 kg·m²); the real link
    /// carries the cardan yokes and the bearing housings of its two crosses at its ends. With a
    /// tiny axial inertia the twist constraint through the two cardans converges badly in PGS
    /// and the platform's x amplitude is silently wrong (engine notes; tested in
    /// `tests/sim_tracking.rs`). [`TwinConfig::LINK_TWIST_INERTIA_KGM2`] is the physical value
    /// assumed here.
    pub link_twist_inertia_kgm2: Option<f64>,
    pub topology: Topology,
    pub drive: DriveMode,
    /// Base support when compliant: anchored (bolted to the ground) or on its rubber feet.
    pub base: BaseSupport,
    /// Use the `[compliance]` springs of the parameter file (rail bushing carriage → base, screw
    /// spring nut → carriage). `false` is the rigid switch (design model of 2.2).
    pub compliant: bool,
    /// The Matsumoto–Griffin 2-DOF standing body (model 2a) on the platform's top-surface
    /// centre, as two rapier bodies on implicit spring-dampers (see [`Twin::new`]); its weight
    /// is carried by the platform. Multibody topology only.
    pub standing_body: Option<crate::body::standing::TwoDofParams>,
}

/// Height of the platform's top surface above the TCP, m (the URDF plate: 25 mm thick, 45 mm
/// above the joint plane). The standing body and the centre accelerometer sit on it.
pub const TOP_SURFACE_M: f64 = 0.070;

/// Radius of gyration given to each mass of the standing body, m (assumption: model 2a has no
/// rotational inertia; the masses turn with the platform, and a 0.05 m radius keeps their
/// contribution to the platform's rocking inertia small, as a point-like body would).
pub const STANDING_GYRATION_M: f64 = 0.05;

/// How the base stands (thesis 2.3, 3.1: on seven rubber feet; the bolted what-if raised the
/// first structure mode 25 → 34 Hz).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum BaseSupport {
    Anchored,
    /// Only with `compliant`; with the kinematic drive the nuts move in the world frame, so the
    /// base's motion does not reach the mechanism (use the servo drive).
    RubberFeet,
}

/// How the sliders are driven.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum DriveMode {
    /// Rigid design model of 2.2: the nuts follow the set-points exactly (kinematic bodies).
    Kinematic,
    /// Servo actuators: each nut carries the reflected motor + coupling + screw inertia
    /// `J_s (2π/p)²` (eq 2.47 data) on a prismatic joint to the base, driven by a
    /// position/velocity cascade with feedforward, torque-limited, with Coulomb + viscous friction.
    Servo(ServoParams),
}

/// Servo loop and friction. All values are assumptions (documented guesses, calibration targets
/// of a later issue): the thesis gives no controller data.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ServoParams {
    /// Position loop gain, 1/s (velocity command per metre of error).
    pub position_gain_per_s: f64,
    /// Velocity loop bandwidth, rad/s (force = reflected mass × gain × velocity error).
    pub velocity_gain_rad_per_s: f64,
    /// Coulomb friction of screw + rail per actuator, N.
    pub coulomb_friction_n: f64,
    /// Viscous friction per actuator, N·s/m.
    pub viscous_friction_nspm: f64,
}

impl Default for ServoParams {
    /// Assumptions: position loop 2π·40 rad/s, velocity loop 2π·200 rad/s (a stiff industrial
    /// servo on a direct-coupled screw); Coulomb friction 40 N (≈ 0.2 N·m at the motor through
    /// the 32 mm lead: preloaded nut + guide seals), viscous 200 N·s/m.
    fn default() -> Self {
        Self {
            position_gain_per_s: std::f64::consts::TAU * 40.0,
            velocity_gain_rad_per_s: std::f64::consts::TAU * 200.0,
            coulomb_friction_n: 40.0,
            viscous_friction_nspm: 200.0,
        }
    }
}

/// How rapier represents the mechanism.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Topology {
    /// Every revolute (and loop closure) an `ImpulseJoint`, solved by PGS.
    ImpulseJoints,
    /// The platform as a free-floating multibody root with the three chains (12 revolutes) in
    /// reduced coordinates; the carriages close the loops through impulse joints to the nuts.
    /// The model's loop closures become tree joints (the tree is rooted at the platform).
    Multibody,
}

impl TwinConfig {
    /// Assumption: axial inertia of a link with its two cardan yokes, kg·m². Each yoke holds two
    /// BEP 7200 bearings (Ø30 mm, thesis Table 5) about 40 mm off the link axis; yokes + bearings
    /// ≈ 0.25 kg per end at a radius of gyration of ≈ 40 mm → 2 × 0.25 × 0.04² = 8e-4 kg·m².
    pub const LINK_TWIST_INERTIA_KGM2: f64 = 8.0e-4;

    /// The rigid design model of 2.2 with the model's own masses, no payload.
    pub fn rigid() -> Self {
        Self {
            solver: SolverSettings::default(),
            platform_mass_kg: None,
            payload: None,
            link_twist_inertia_kgm2: Some(Self::LINK_TWIST_INERTIA_KGM2),
            topology: Topology::Multibody,
            drive: DriveMode::Kinematic,
            compliant: false,
            base: BaseSupport::Anchored,
            standing_body: None,
        }
    }

    /// The full twin: compliant rails and screws, servo actuators with friction, the model's
    /// own masses, payload `payload`.
    pub fn full(payload: Payload) -> Self {
        Self {
            solver: SolverSettings::compliant(),
            payload: Some(payload),
            drive: DriveMode::Servo(ServoParams::default()),
            compliant: true,
            base: BaseSupport::RubberFeet,
            ..Self::rigid()
        }
    }

    /// The design model of 2.2: moving parts only, rigid, platform 20 kg, payload `payload`.
    pub fn design(payload: Payload) -> Self {
        Self {
            platform_mass_kg: Some(20.0),
            payload: Some(payload),
            ..Self::rigid()
        }
    }
}

/// Mass properties of a merged group, in the group body's frame.
#[derive(Debug, Clone, Copy)]
struct GroupMass {
    mass_kg: f64,
    com_m: Vector3<f64>,
    inertia_kgm2: Matrix3<f64>,
}

impl GroupMass {
    fn zero() -> Self {
        Self {
            mass_kg: 0.0,
            com_m: Vector3::zeros(),
            inertia_kgm2: Matrix3::zeros(),
        }
    }
    /// Add a part (mass, CoM, inertia about its CoM, all in the group frame): parallel-axis sum.
    fn add(&mut self, m: f64, c: Vector3<f64>, i: Matrix3<f64>) {
        let total = self.mass_kg + m;
        if total <= 0.0 {
            return;
        }
        let com = (self.com_m * self.mass_kg + c * m) / total;
        let shift = |mass: f64, d: Vector3<f64>| {
            (Matrix3::identity() * d.dot(&d) - d * d.transpose()) * mass
        };
        self.inertia_kgm2 =
            self.inertia_kgm2 + shift(self.mass_kg, self.com_m - com) + i + shift(m, c - com);
        self.com_m = com;
        self.mass_kg = total;
    }
}

/// Forces read back at one step (after [`Twin::step`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct JointReaction {
    /// Force on the joint's child-side body (body 2), world axes, N.
    pub force_n: [f64; 3],
    /// Torque on body 2 about the joint centre, world axes (approximate: rapier's angular rows
    /// follow the relative rotation of the joint frames), N·m.
    pub torque_nm: [f64; 3],
}

/// The twin: a rapier world plus the bookkeeping between URDF names and rapier handles.
pub struct Twin {
    world: PhysicsWorld,
    config: TwinConfig,
    /// Rapier body of each model body (merged groups share a handle).
    body_of: Vec<RigidBodyHandle>,
    /// Pose of each model link frame in its rapier body's frame.
    link_in_body: Vec<Isometry3<f64>>,
    /// Rapier joint of each model joint (fixed joints: `None`, they are merged).
    joint_of: Vec<Option<ImpulseJointHandle>>,
    platform: RigidBodyHandle,
    base: RigidBodyHandle,
    /// The TCP in the platform body's frame (the body frame is at the group CoM), m.
    tcp_in_platform_m: Vector3<f64>,
    nuts: [RigidBodyHandle; 3],
    nut_joints: [ImpulseJointHandle; 3],
    /// Rail bushings base → carriage (compliant machine only; empty when rigid).
    rail_joints: Vec<ImpulseJointHandle>,
    nut_home_m: [Vector3<f64>; 3],
    /// Each nut's home point in the base body's frame, m.
    nut_in_base_m: [Vector3<f64>; 3],
    /// Force on each nut from the servo last step, N, and whether it hit the torque limit.
    motor_force_n: [f64; 3],
    saturated: [bool; 3],
    peak_force_n: f64,
    home_slider_m: [f64; 3],
    links: [usize; 3],
    carriage_bodies: [RigidBodyHandle; 3],
    lower_cross_bodies: [RigidBodyHandle; 3],
    /// Linear velocities (CoM) before the last step: carriages, lower crosses, m/s.
    prev_vel: [[Vector3<f64>; 3]; 2],
    /// Linear velocities (CoM) after the last step.
    vel: [[Vector3<f64>; 3]; 2],
    steps: u64,
    /// The parts as the independent inverse dynamics sees them (same masses, same variant).
    rigid_delta: RigidDelta,
    link_spring: Option<LinkSpring>,
    /// External forces on the base, re-applied every step (the servo resets the base's forces).
    base_forces: Vec<super::payload::PointForce>,
    standing: Option<StandingState>,
}

/// The standing body's rapier bodies and the contact force of the last step.
struct StandingState {
    /// M1, M2.
    bodies: [RigidBodyHandle; 2],
    masses_kg: [f64; 2],
    /// Vertical velocities before the last step, m/s.
    prev_vz_mps: [f64; 2],
    /// Upward force of the platform on the body over the last step, N.
    contact_force_n: f64,
}

impl Twin {
    /// Build the world (rigid design model: kinematic nuts drive the carriages).
    pub fn new(machine: &Machine, config: &TwinConfig) -> Result<Self, SimError> {
        config.solver.validate()?;
        if let Some(m) = config.platform_mass_kg
            && !(m.is_finite() && m > 0.0)
        {
            return Err(SimError::InvalidConfig {
                what: format!("platform mass {m} kg must be > 0"),
            });
        }
        if let Some(p) = &config.payload
            && !(p.mass_kg.is_finite()
                && p.mass_kg >= 0.0
                && p.com_height_m.is_finite()
                && p.inertia_kgm2.iter().all(|v| v.is_finite() && *v >= 0.0))
        {
            return Err(SimError::InvalidConfig {
                what: format!("payload {p:?} must have finite, non-negative mass and inertia"),
            });
        }
        if let Some(i) = config.link_twist_inertia_kgm2
            && !(i.is_finite() && i > 0.0)
        {
            return Err(SimError::InvalidConfig {
                what: format!("link twist inertia {i} kg·m² must be > 0"),
            });
        }
        let n = machine.bodies.len();
        let roles = &machine.roles;

        // 1. Merge fixed-jointed links: union-find over fixed joints.
        let mut group: Vec<usize> = (0..n).collect();
        fn find(g: &mut [usize], mut i: usize) -> usize {
            while g[i] != i {
                g[i] = g[g[i]];
                i = g[i];
            }
            i
        }
        for j in machine.joints.iter().filter(|j| j.kind == JointKind::Fixed) {
            let (a, b) = (find(&mut group, j.parent), find(&mut group, j.child));
            if a != b {
                group[b] = a;
            }
        }
        let roots: Vec<usize> = (0..n).map(|i| find(&mut group, i)).collect();
        // Representative link of each group: platform or base role if present, else the root.
        let mut rep: Vec<usize> = roots.clone();
        for special in [roles.platform, roles.base] {
            let r = roots[special];
            for (i, root) in roots.iter().enumerate() {
                if *root == r {
                    rep[i] = special;
                }
            }
        }
        let platform_group = roots[roles.platform];
        let base_group = roots[roles.base];
        let link_of_chain: [usize; 3] =
            std::array::from_fn(|i| machine.joints[roles.lower_cardans[i][1]].child);
        let mut masses = vec![GroupMass::zero(); n];
        let mut link_in_body = vec![Isometry3::identity(); n];
        for (i, body) in machine.bodies.iter().enumerate() {
            let g = roots[i];
            let rel = machine.bodies[rep[i]].home.inverse() * body.home;
            link_in_body[i] = rel;
            let com = rel * nalgebra::Point3::from(body.com_m);
            let r = rel.rotation.to_rotation_matrix();
            let mut inertia = r.matrix() * body.inertia_kgm2 * r.matrix().transpose();
            if link_of_chain.contains(&i)
                && let Some(ax) = config.link_twist_inertia_kgm2
            {
                // Replace the axial moment (about the link line) keeping the transverse ones.
                let u = machine.geometry.link_unit(
                    &machine.home_platform_m,
                    link_of_chain.iter().position(|&l| l == i).unwrap_or(0),
                )?;
                let u_body = body.home.rotation.inverse() * u;
                let u_rel = rel.rotation * u_body;
                let current = u_rel.dot(&(inertia * u_rel));
                inertia += u_rel * u_rel.transpose() * (ax - current);
            }
            masses[g].add(body.mass_kg, com.coords, inertia);
        }
        if let Some(m) = config.platform_mass_kg {
            let g = &mut masses[platform_group];
            let k = m / g.mass_kg;
            g.mass_kg = m;
            g.inertia_kgm2 *= k;
        }
        // The platform-group mass before the payload (for the inverse-dynamics parts).
        let platform_parts_mass = masses[platform_group];
        if let Some(p) = &config.payload {
            masses[platform_group].add(
                p.mass_kg,
                Vector3::new(0.0, 0.0, p.com_height_m),
                Matrix3::from_diagonal(&Vector3::from(p.inertia_kgm2)),
            );
        }

        // Compliant links (multibody only): each link is two rapier bodies, its two halves, joined
        // by the link spring on the link axis (`LinkSpring`); both halves keep the link's CoM and
        // take half its mass and inertia (a lumped split: the spring is at mid-link).
        let compliance = if config.compliant {
            Some(machine.params.compliance.clone().ok_or_else(|| SimError::InvalidConfig {
                what: "compliant twin requested but the parameter file has no [compliance] section".into(),
            })?)
        } else {
            None
        };
        let split_links = compliance.is_some();
        if split_links && config.topology != Topology::Multibody {
            return Err(SimError::InvalidConfig {
                what: "the compliant twin (link springs) needs the multibody topology".into(),
            });
        }
        let mut link_halves = [GroupMass::zero(); 3];
        if split_links {
            for (i, &l) in link_of_chain.iter().enumerate() {
                let g = &mut masses[roots[l]];
                g.mass_kg *= 0.5;
                g.inertia_kgm2 *= 0.5;
                link_halves[i] = *g;
            }
        }

        // Every rapier body's frame sits at its group's centre of mass (axes of the representative
        // link). Why: with the 200 kg payload's CoM 0.5 m above the TCP and the body frame at the
        // TCP, the multibody root went unstable within 0.1 s (measured); with the frame at the
        // CoM it is stable.
        let body_home: Vec<Isometry3<f64>> = (0..n)
            .map(|i| {
                let g = roots[i];
                machine.bodies[rep[i]].home * nalgebra::Translation3::from(masses[g].com_m)
            })
            .collect();
        for i in 0..n {
            link_in_body[i] = body_home[i].inverse() * machine.bodies[i].home;
        }
        // 2. Rapier bodies.
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::new(0.0, 0.0, -GRAVITY_MPS2);
        let ip = &mut world.integration_parameters;
        ip.dt = config.solver.dt_s;
        ip.num_solver_iterations = config.solver.substeps;
        ip.num_internal_pgs_iterations = config.solver.pgs_iterations;
        ip.num_internal_stabilization_iterations = config.solver.stabilization_iterations;
        ip.warmstart_joints = config.solver.warmstart_joints;
        let mut handle_of_group = vec![None; n];
        for i in 0..n {
            let g = roots[i];
            if handle_of_group[g].is_some() {
                continue;
            }
            let home = pose_glam(&body_home[i]);
            let m = &masses[g];
            let on_feet = config.compliant && config.base == BaseSupport::RubberFeet;
            let builder = if g == base_group && !on_feet {
                // Anchored (and the rigid design model): the base is the ground.
                RigidBodyBuilder::fixed()
            } else {
                RigidBodyBuilder::dynamic()
            }
            .pose(home)
            .can_sleep(false)
            .additional_mass_properties(MassProperties::with_inertia_matrix(
                Vector::ZERO,
                m.mass_kg,
                mat_glam(&m.inertia_kgm2),
            ));
            handle_of_group[g] = Some(world.insert_body(builder));
        }
        let body_of: Vec<RigidBodyHandle> = (0..n)
            .map(|i| handle_of_group[roots[i]].expect("every group has a body"))
            .collect();
        // The lower halves of the compliant links, and the link spring between the halves.
        let link_spring = compliance
            .as_ref()
            .map(|c| LinkSpring::new(&c.link, &c.bearings));
        let mut lower_half_of_chain: [Option<RigidBodyHandle>; 3] = [None; 3];
        if split_links {
            for (i, &l) in link_of_chain.iter().enumerate() {
                let h = &link_halves[i];
                lower_half_of_chain[i] = Some(
                    world.insert_body(
                        RigidBodyBuilder::dynamic()
                            .pose(pose_glam(&body_home[l]))
                            .can_sleep(false)
                            .additional_mass_properties(MassProperties::with_inertia_matrix(
                                Vector::ZERO,
                                h.mass_kg,
                                mat_glam(&h.inertia_kgm2),
                            )),
                    ),
                );
            }
        }

        // 3. Joints (revolute and loop closures). Sliders are replaced by the nut drive below.
        let softness = SpringCoefficients::new(
            config.solver.joint_natural_frequency_hz,
            config.solver.joint_damping_ratio,
        );
        let mut joint_of = vec![None; machine.joints.len()];
        // Joint data with body 1 = `from` side: for a reversed edge the frames swap.
        let joint_data = |k: usize, reversed: bool| -> Result<GenericJoint, SimError> {
            let j = &machine.joints[k];
            let world_frame = machine.bodies[j.parent].home * j.frame_parent;
            let home1 = body_home[j.parent];
            let home2 = body_home[j.child];
            let f1 = home1.inverse() * world_frame;
            // The child anchor: the loop closure's own child frame (checked to coincide at home
            // by the loader), or the parent's joint frame for URDF joints.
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
                JointKind::Revolute => RevoluteJointBuilder::new(v_glam(&a1))
                    .local_anchor1(v_glam(&p1))
                    .local_anchor2(v_glam(&p2))
                    .softness(softness)
                    .build()
                    .into(),
                JointKind::Prismatic => PrismaticJointBuilder::new(v_glam(&a1))
                    .local_anchor1(v_glam(&p1))
                    .local_anchor2(v_glam(&p2))
                    .softness(softness)
                    .build()
                    .into(),
                JointKind::Spherical | JointKind::Fixed => {
                    return Err(SimError::InvalidConfig {
                        what: format!("joint `{}`: kind {:?} is not supported", j.name, j.kind),
                    });
                }
            };
            data.set_local_axis2(v_glam(&a2));
            Ok(data)
        };
        let movable: Vec<usize> = (0..machine.joints.len())
            .filter(|&k| machine.joints[k].kind != JointKind::Fixed && !roles.sliders.contains(&k))
            .collect();
        match config.topology {
            Topology::ImpulseJoints => {
                for &k in &movable {
                    let j = &machine.joints[k];
                    let data = joint_data(k, false)?;
                    joint_of[k] =
                        Some(world.insert_impulse_joint(body_of[j.parent], body_of[j.child], data));
                }
            }
            Topology::Multibody => {
                // Without the base and the sliders the joint graph is a tree rooted at the
                // platform; insert it breadth-first so every multibody joint goes parent → child.
                let mut reached = vec![false; n];
                let mut frontier = vec![platform_group];
                reached[platform_group] = true;
                let mut used = vec![false; machine.joints.len()];
                while let Some(g) = frontier.pop() {
                    for &k in &movable {
                        if used[k] {
                            continue;
                        }
                        let j = &machine.joints[k];
                        let (pg, cg) = (roots[j.parent], roots[j.child]);
                        let (from, to, reversed) = if pg == g {
                            (pg, cg, false)
                        } else if cg == g {
                            (cg, pg, true)
                        } else {
                            continue;
                        };
                        if reached[to] {
                            return Err(SimError::InvalidConfig {
                                what: format!(
                                    "joint `{}` closes a loop that does not pass through the base",
                                    j.name
                                ),
                            });
                        }
                        used[k] = true;
                        reached[to] = true;
                        let data = joint_data(k, reversed)?;
                        let mut b1 = handle_of_group[from].expect("body");
                        // Compliant link: the slider-side cardan hangs from the link's lower half,
                        // which hangs from the upper half by the link spring.
                        if let Some(i) = roles.lower_cardans.iter().position(|c| c[1] == k)
                            && let (Some(lower), Some(spring)) =
                                (lower_half_of_chain[i], link_spring.as_ref())
                            && roots[link_of_chain[i]] == from
                        {
                            let u = machine.geometry.link_unit(&machine.home_platform_m, i)?;
                            let u_body = body_home[link_of_chain[i]].rotation.inverse() * u;
                            let half = &link_halves[i];
                            let j_axial = u_body.dot(&(half.inertia_kgm2 * u_body));
                            let mut spring_joint = spring
                                .bushing(half.mass_kg, j_axial)
                                .joint(Vector::ZERO, Vector::ZERO);
                            spring_joint.lock_axes(
                                JointAxesMask::LIN_Y
                                    | JointAxesMask::LIN_Z
                                    | JointAxesMask::ANG_Y
                                    | JointAxesMask::ANG_Z,
                            );
                            spring_joint.set_local_axis1(v_glam(&u_body));
                            spring_joint.set_local_axis2(v_glam(&u_body));
                            world
                                .insert_multibody_joint(b1, lower, spring_joint)
                                .ok_or_else(|| SimError::InvalidConfig {
                                    what: format!(
                                        "rapier refused the link spring of chain {}",
                                        i + 1
                                    ),
                                })?;
                            b1 = lower;
                        }
                        let b2 = handle_of_group[to].expect("body");
                        world.insert_multibody_joint(b1, b2, data).ok_or_else(|| {
                            SimError::InvalidConfig {
                                what: format!("rapier refused multibody joint `{}`", j.name),
                            }
                        })?;
                        frontier.push(to);
                    }
                }
                if let Some(k) = movable.iter().find(|&&k| !used[k]) {
                    return Err(SimError::InvalidConfig {
                        what: format!(
                            "joint `{}` is not reachable from the platform",
                            machine.joints[*k].name
                        ),
                    });
                }
            }
        }

        // 3b. The standing body: M1 on the platform's top-surface centre through (k1, c1), M2 on
        // M1 through (k2, c2), both vertical force-based motor springs (implicit, so the
        // 1.3e6 N·s/m ankle damper is stable at any step; an explicit co-simulation of this
        // body on the compliant twin diverged within the first step, measured). M1 is free
        // horizontally: model 2a is vertical only, so the body loads the platform with its
        // vertical force alone (choice; a rigid lateral mass would invent a moment load the
        // thesis does not give). The targets carry the static preload, so home is equilibrium.
        let mut standing_bodies = None;
        if let Some(p) = &config.standing_body {
            if config.topology != Topology::Multibody {
                return Err(SimError::InvalidConfig {
                    what: "the standing body needs the multibody topology".into(),
                });
            }
            let surface = machine.bodies[roles.platform].home
                * nalgebra::Point3::new(0.0, 0.0, TOP_SURFACE_M);
            let platform_h = handle_of_group[platform_group].expect("platform body");
            let in_platform = body_home[roles.platform].inverse() * surface;
            let mut body = |m: f64| {
                let i = m * STANDING_GYRATION_M * STANDING_GYRATION_M;
                world.insert_body(
                    RigidBodyBuilder::dynamic()
                        .pose(Pose::from_translation(v_glam(&surface.coords)))
                        .can_sleep(false)
                        .additional_mass_properties(MassProperties::new(
                            Vector::ZERO,
                            m,
                            Vector::splat(i),
                        )),
                )
            };
            let (m1, m2) = (body(p.m1_kg), body(p.m2_kg));
            let spring = |k: f64, c: f64, load_kg: f64, anchor1: Vector, free_xy: bool| {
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
            };
            let j1 = spring(
                p.k1_npm,
                p.c1_nspm,
                p.m1_kg + p.m2_kg,
                v_glam(&in_platform.coords),
                true,
            );
            let j2 = spring(p.k2_npm, p.c2_nspm, p.m2_kg, Vector::ZERO, false);
            world
                .insert_multibody_joint(platform_h, m1, j1)
                .and_then(|_| world.insert_multibody_joint(m1, m2, j2))
                .ok_or_else(|| SimError::InvalidConfig {
                    what: "rapier refused the standing body's joints".into(),
                })?;
            standing_bodies = Some([m1, m2]);
        }

        // 4. Nuts at each slider joint's origin. Kinematic drive: kinematic bodies following the
        // set-points. Servo: dynamic bodies of the reflected mass on a prismatic joint to the
        // base (no weight: the reflected mass is rotary inertia), friction as a capped velocity
        // motor on that joint. Rigid: nut fixed to the carriage. Compliant: screw spring on z
        // only, and the carriage guided by the rail bushing to the base.
        let base_handle = handle_of_group[base_group].expect("base body");
        // The ground: the feet stand on it and the nuts' guides are fixed to it.
        let ground = world.insert_body(RigidBodyBuilder::fixed());
        if let (Some(c), BaseSupport::RubberFeet) = (&compliance, config.base) {
            // Seven feet (parameter file): one under the base centre, the others on a circle,
            // in the floor plane z = 0 of the base link; each a point spring-damper to ground.
            let foot = Bushing::foot(&c.feet);
            let base_link_home = machine.bodies[roles.base].home;
            let n_ring = c.feet.count - 1;
            for k in 0..c.feet.count {
                let local = if k == 0 {
                    Vector3::zeros()
                } else {
                    let a = std::f64::consts::TAU * (k - 1) as f64 / n_ring as f64;
                    Vector3::new(a.cos(), a.sin(), 0.0) * c.feet.circle_radius_m
                };
                let world_pt = base_link_home * nalgebra::Point3::from(local);
                let in_base = body_home[roles.base].inverse() * world_pt;
                world.insert_impulse_joint(
                    ground,
                    base_handle,
                    foot.joint(v_glam(&world_pt.coords), v_glam(&in_base.coords)),
                );
            }
        }
        let reflected_kg = machine.drive.reflected_mass_kg();
        let mut nuts = Vec::with_capacity(3);
        let mut nut_joints = Vec::with_capacity(3);
        let mut nut_home = Vec::with_capacity(3);
        let mut rail_joints = Vec::with_capacity(3);
        for &s_idx in &roles.sliders {
            let j = &machine.joints[s_idx];
            let origin = machine.bodies[j.parent].home * j.frame_parent;
            let nut_pose = Pose::from_translation(v_glam(&origin.translation.vector));
            let nut = match config.drive {
                DriveMode::Kinematic => world.insert_body(
                    RigidBodyBuilder::kinematic_position_based()
                        .pose(nut_pose)
                        .can_sleep(false),
                ),
                DriveMode::Servo(sp) => {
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
                    // The reflected mass is rotor inertia: it resists the nut's motion along
                    // the screw only. Guiding the nut laterally by the base would load the base
                    // with 3 × 298 kg in every horizontal direction (measured: structure modes on
                    // the feet at 11–13 Hz instead of ≈ 26 Hz), so the nut is guided by a
                    // prismatic joint to the ground, and only the motor force (reaction on the
                    // base, `step_with`) and the friction act between nut and base.
                    let guide: GenericJoint = PrismaticJointBuilder::new(Vector::Z)
                        .local_anchor1(v_glam(&origin.translation.vector))
                        .local_anchor2(Vector::ZERO)
                        .softness(softness)
                        .build()
                        .into();
                    world.insert_impulse_joint(ground, nut, guide);
                    if sp.coulomb_friction_n > 0.0 {
                        // Coulomb friction (engine notes): a velocity motor towards 0 with a
                        // large gain, capped at the friction force; it sticks and slips. On a
                        // joint to the base that is free on every other axis.
                        let anchor_base = body_home[j.parent].inverse() * origin;
                        let mut fj = GenericJoint::new(JointAxesMask::empty());
                        fj.set_local_anchor1(v_glam(&anchor_base.translation.vector));
                        fj.set_local_anchor2(Vector::ZERO);
                        fj.set_motor_velocity(JointAxis::LinZ, 0.0, 1.0e7);
                        fj.set_motor_model(JointAxis::LinZ, MotorModel::ForceBased);
                        fj.set_motor_max_force(JointAxis::LinZ, sp.coulomb_friction_n);
                        world.insert_impulse_joint(base_handle, nut, fj);
                    }
                    nut
                }
            };
            let carriage_home = body_home[j.child];
            let anchor2 = carriage_home.inverse() * origin;
            let data: GenericJoint = match &compliance {
                None => FixedJointBuilder::new()
                    .local_frame1(Pose::IDENTITY)
                    .local_frame2(pose_glam(&anchor2))
                    .softness(softness)
                    .build()
                    .into(),
                Some(c) => {
                    let m_c = machine.bodies[j.child].mass_kg;
                    Bushing::screw(&c.screw, m_c).joint_on(
                        Vector::ZERO,
                        v_glam(&anchor2.translation.vector),
                        SolverPath::touching_multibody(&config.solver),
                    )
                }
            };
            nut_joints.push(world.insert_impulse_joint(nut, body_of[j.child], data));
            if let Some(c) = &compliance {
                let cb = &machine.bodies[j.child];
                let rail = Bushing::rail(&c.rail, cb.mass_kg, cb.inertia_kgm2[(0, 0)]);
                // Rail bushing axes in the actuator frame are world x/y/z rotated about z; the
                // bushing is isotropic in the horizontal plane, so world axes serve.
                let anchor_base = body_home[j.parent].inverse() * origin;
                // The carriage is a link of the platform's multibody: rapier's generic path.
                let rj = rail.joint_on(
                    v_glam(&anchor_base.translation.vector),
                    v_glam(&anchor2.translation.vector),
                    SolverPath::touching_multibody(&config.solver),
                );
                rail_joints.push(world.insert_impulse_joint(base_handle, body_of[j.child], rj));
            }
            nuts.push(nut);
            nut_home.push(origin.translation.vector);
        }

        // 5. The same parts for the independent inverse dynamics.
        let rigid_delta = {
            let part = |i: usize, origin: Vector3<f64>, twist: bool| -> RigidPart {
                let b = &machine.bodies[i];
                let r = b.home.rotation.to_rotation_matrix();
                let mut inertia = r.matrix() * b.inertia_kgm2 * r.matrix().transpose();
                let com = b.home * nalgebra::Point3::from(b.com_m);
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
            };
            let home_p = machine.home_platform_m;
            let chains: [ChainParts; 3] = std::array::from_fn(|i| {
                let la = &machine.joints[roles.lower_cardans[i][0]];
                let lb = &machine.joints[roles.lower_cardans[i][1]];
                let ub = &machine.joints[roles.upper_cardans[i][0]];
                let lower_o = (machine.bodies[la.parent].home * la.frame_parent)
                    .translation
                    .vector;
                let upper_o = (machine.bodies[ub.parent].home * ub.frame_parent)
                    .translation
                    .vector;
                let axis = |jt: &crate::model::Joint| {
                    (machine.bodies[jt.parent].home * jt.frame_parent).rotation
                        * jt.axis.into_inner()
                };
                ChainParts {
                    carriage: part(la.parent, lower_o, false),
                    lower_cross: part(la.child, lower_o, false),
                    link: part(lb.child, lower_o, true),
                    upper_cross: part(ub.child, upper_o, false),
                    axis_a: axis(la),
                    axis_b: axis(lb),
                }
            });
            let pm = &platform_parts_mass;
            let mut platform = GroupMass {
                mass_kg: pm.mass_kg,
                com_m: pm.com_m,
                inertia_kgm2: pm.inertia_kgm2,
            };
            if let Some(p) = &config.payload {
                platform.add(
                    p.mass_kg,
                    Vector3::new(0.0, 0.0, p.com_height_m),
                    Matrix3::from_diagonal(&Vector3::from(p.inertia_kgm2)),
                );
            }
            // The platform body frame is the TCP frame (parallel to the world at home).
            RigidDelta {
                geometry: machine.geometry,
                home_m: home_p,
                platform: RigidPart {
                    mass_kg: platform.mass_kg,
                    com_m: platform.com_m,
                    inertia_kgm2: platform.inertia_kgm2,
                },
                chains,
                gravity_mps2: Vector3::new(0.0, 0.0, -GRAVITY_MPS2),
            }
        };

        let carriage_bodies =
            std::array::from_fn(|i| body_of[machine.joints[roles.lower_cardans[i][0]].parent]);
        let lower_cross_bodies =
            std::array::from_fn(|i| body_of[machine.joints[roles.lower_cardans[i][0]].child]);
        Ok(Self {
            world,
            config: config.clone(),
            body_of,
            link_in_body,
            joint_of,
            platform: handle_of_group[platform_group].expect("platform body"),
            base: handle_of_group[base_group].expect("base body"),
            tcp_in_platform_m: (body_home[roles.platform].inverse()
                * machine.bodies[roles.platform].home)
                .translation
                .vector,
            nuts: [nuts[0], nuts[1], nuts[2]],
            nut_joints: [nut_joints[0], nut_joints[1], nut_joints[2]],
            rail_joints,
            nut_home_m: [nut_home[0], nut_home[1], nut_home[2]],
            nut_in_base_m: std::array::from_fn(|i| {
                (body_home[roles.base].inverse() * nalgebra::Point3::from(nut_home[i])).coords
            }),
            motor_force_n: [0.0; 3],
            saturated: [false; 3],
            peak_force_n: machine
                .drive
                .force_from_torque_n(machine.drive.peak_torque_nm),
            home_slider_m: machine.home_slider_m,
            links: link_of_chain,
            carriage_bodies,
            lower_cross_bodies,
            prev_vel: [[Vector3::zeros(); 3]; 2],
            vel: [[Vector3::zeros(); 3]; 2],
            steps: 0,
            rigid_delta,
            link_spring,
            base_forces: Vec::new(),
            standing: standing_bodies.map(|b| StandingState {
                bodies: b,
                masses_kg: config
                    .standing_body
                    .map(|p| [p.m1_kg, p.m2_kg])
                    .unwrap_or_default(),
                prev_vz_mps: [0.0; 2],
                contact_force_n: config
                    .standing_body
                    .map(|p| (p.m1_kg + p.m2_kg) * GRAVITY_MPS2)
                    .unwrap_or_default(),
            }),
        })
    }

    /// The link spring of the compliant twin (`None` when rigid).
    pub fn link_spring(&self) -> Option<&LinkSpring> {
        self.link_spring.as_ref()
    }

    /// Replace the external forces on the base (world points and forces, N) for the coming
    /// steps, e.g. a hammer hit on the structure. Only a base on rubber feet moves.
    pub fn apply_base_forces(&mut self, forces: &[super::payload::PointForce]) {
        self.base_forces = forces.to_vec();
    }

    /// Base rotation from home as a rotation vector, rad.
    pub fn base_rotation_rad(&self) -> Vector3<f64> {
        let q = *self.world.bodies[self.base].rotation();
        let (axis, angle) = q.to_axis_angle();
        v_na(axis) * angle
    }

    /// The configuration the twin was built with (solver settings included).
    pub fn config(&self) -> &TwinConfig {
        &self.config
    }

    /// The same parts and variant for [`RigidDelta::actuator_forces_n`] (the independent check).
    pub fn rigid_delta(&self) -> &RigidDelta {
        &self.rigid_delta
    }

    /// Steps taken so far.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Advance one step with the slider set-points `q_m` (slider-side cardan heights, the `q`
    /// of eq 2.7, m) reached at the end of the step.
    pub fn step(&mut self, q_m: &[f64; 3]) {
        self.step_with(q_m, &[0.0; 3], &[0.0; 3]);
    }

    /// Advance one step with position, velocity and acceleration set-points of the sliders
    /// (m, m/s, m/s²). The kinematic drive uses the positions only; the servo uses all three
    /// (velocity and acceleration feedforward).
    pub fn step_with(&mut self, q_m: &[f64; 3], v_mps: &[f64; 3], a_mps2: &[f64; 3]) {
        let base = &mut self.world.bodies[self.base];
        if base.is_dynamic() {
            base.reset_forces(false);
            base.reset_torques(false);
            for f in &self.base_forces {
                base.add_force_at_point(v_glam(&f.force_n), v_glam(&f.point_m), true);
            }
        }
        match self.config.drive {
            DriveMode::Kinematic => {
                for (i, q) in q_m.iter().enumerate() {
                    let target = self.nut_home_m[i] + Vector3::z() * (q - self.home_slider_m[i]);
                    self.world.bodies[self.nuts[i]].set_next_kinematic_translation(v_glam(&target));
                }
            }
            DriveMode::Servo(sp) => {
                let load = self.actuator_forces_n();
                // The motor stator and the screw's support bearing sit on the base: each motor
                // force has its reaction on the base at the nut's home point (added to the
                // external base forces set above).
                for i in 0..3 {
                    let base = &self.world.bodies[self.base];
                    // The encoder measures the nut relative to the base (which may stand on
                    // rubber feet): the slider position is the nut's height above its home point
                    // on the base.
                    let anchor = v_glam(&self.nut_in_base_m[i]);
                    let base_pt = base.position() * anchor;
                    let base_v = base.velocity_at_point(base_pt).z;
                    let nut = &self.world.bodies[self.nuts[i]];
                    let q = nut.translation().z - base_pt.z + self.home_slider_m[i];
                    let v = nut.linvel().z - base_v;
                    let m_r = nut.mass();
                    // Cascade: position error → velocity command (+ velocity feedforward);
                    // velocity error → force; acceleration and load feedforward.
                    let v_cmd = v_mps[i] + sp.position_gain_per_s * (q_m[i] - q);
                    let f =
                        m_r * a_mps2[i] + load[i] + m_r * sp.velocity_gain_rad_per_s * (v_cmd - v)
                            - sp.viscous_friction_nspm * v;
                    let fl = f.clamp(-self.peak_force_n, self.peak_force_n);
                    self.saturated[i] = fl != f;
                    self.motor_force_n[i] = fl;
                    let nut = &mut self.world.bodies[self.nuts[i]];
                    nut.reset_forces(false);
                    nut.add_force(Vector::new(0.0, 0.0, fl), true);
                    let base = &mut self.world.bodies[self.base];
                    if base.is_dynamic() {
                        base.add_force_at_point(Vector::new(0.0, 0.0, -fl), base_pt, true);
                    }
                }
            }
        }
        if let Some(s) = self.standing.as_mut() {
            s.prev_vz_mps = s.bodies.map(|b| self.world.bodies[b].linvel().z);
        }
        self.world.step();
        self.steps += 1;
        if let Some(s) = self.standing.as_mut() {
            // Newton on the body: the contact force is what changed its momentum besides gravity
            // (symplectic Euler: exactly the impulse of this step over dt).
            let dt = self.config.solver.dt_s;
            s.contact_force_n = (0..2)
                .map(|i| {
                    let vz = self.world.bodies[s.bodies[i]].linvel().z;
                    s.masses_kg[i] * ((vz - s.prev_vz_mps[i]) / dt + GRAVITY_MPS2)
                })
                .sum();
        }
        self.prev_vel = self.vel;
        for i in 0..3 {
            self.vel[0][i] = v_na(self.world.bodies[self.carriage_bodies[i]].linvel());
            self.vel[1][i] = v_na(self.world.bodies[self.lower_cross_bodies[i]].linvel());
        }
    }

    /// Step with a standing payload model (e.g. [`crate::body::standing::TwoDofBody`] or a
    /// foot-ankle model) on the platform centre: the body is advanced with the platform's
    /// vertical motion at the start of the step (explicit coupling, one step of lag: at 1/16000 s
    /// that is 0.4° of phase at 20 Hz) and its contact force is applied at the TCP for this step.
    /// Its static weight is part of the returned force, so do not also add it as a rigid payload.
    pub fn step_with_contact(
        &mut self,
        q_m: &[f64; 3],
        v_mps: &[f64; 3],
        a_mps2: &[f64; 3],
        body: &mut dyn crate::body::standing::GroundContact,
        home_platform_m: &Vector3<f64>,
    ) -> f64 {
        let z = self.platform_position_m().z - home_platform_m.z;
        let vz = self.platform_velocity_mps().z;
        let f = body.step(z, vz, self.config.solver.dt_s);
        let tcp = v_glam(&self.platform_position_m());
        let pb = &mut self.world.bodies[self.platform];
        pb.reset_forces(false);
        pb.add_force_at_point(Vector::new(0.0, 0.0, f), tcp, true);
        self.step_with(q_m, v_mps, a_mps2);
        f
    }

    /// Upward force of the platform on the standing body during the last step (its weight
    /// included), N; `None` without a standing body.
    pub fn standing_contact_force_n(&self) -> Option<f64> {
        self.standing.as_ref().map(|s| s.contact_force_n)
    }

    /// World poses of the standing body's M1 and M2 (their centres of mass).
    pub fn standing_poses(&self) -> Option<[Isometry3<f64>; 2]> {
        self.standing.as_ref().map(|s| {
            s.bodies.map(|b| {
                let p = self.world.bodies[b].position();
                Isometry3::from_parts(
                    nalgebra::Translation3::from(v_na(p.translation)),
                    UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
                        p.rotation.w,
                        p.rotation.x,
                        p.rotation.y,
                        p.rotation.z,
                    )),
                )
            })
        })
    }

    /// The rapier world, read-only (the linear model reads its bodies and joints).
    pub fn world(&self) -> &PhysicsWorld {
        &self.world
    }

    /// Rapier handles of the platform, the base and the three nuts.
    pub fn body_handles(&self) -> (RigidBodyHandle, RigidBodyHandle, [RigidBodyHandle; 3]) {
        (self.platform, self.base, self.nuts)
    }

    /// Base body position (its CoM), world, m.
    pub fn base_position_m(&self) -> Vector3<f64> {
        v_na(self.world.bodies[self.base].translation())
    }

    /// Carriage CoM heights, world z, m (the vertical accelerometers on the actuators).
    pub fn carriage_heights_m(&self) -> [f64; 3] {
        std::array::from_fn(|i| self.world.bodies[self.carriage_bodies[i]].translation().z)
    }

    /// Platform centre (TCP), world, m.
    pub fn platform_position_m(&self) -> Vector3<f64> {
        let b = &self.world.bodies[self.platform];
        v_na(b.position() * v_glam(&self.tcp_in_platform_m))
    }

    /// Platform velocity at the TCP, world, m/s.
    pub fn platform_velocity_mps(&self) -> Vector3<f64> {
        let b = &self.world.bodies[self.platform];
        v_na(b.velocity_at_point(b.position() * v_glam(&self.tcp_in_platform_m)))
    }

    /// Platform rotation from home as a rotation vector, rad.
    pub fn platform_rotation_rad(&self) -> Vector3<f64> {
        let q = self.world.bodies[self.platform].rotation();
        let (axis, angle) = q.to_axis_angle();
        v_na(axis) * angle
    }

    /// Reaction of a rapier joint over the last step: the impulses / dt, in world axes.
    fn reaction(&self, h: ImpulseJointHandle) -> JointReaction {
        let j = self.world.impulse_joints.get(h).expect("joint handle");
        let b1 = &self.world.bodies[j.body1()];
        let basis = *b1.rotation() * j.data.local_frame1.rotation;
        // Only the last substep's impulses are written back: divide by the substep length.
        let inv_dt = self.config.solver.substeps as f64 / self.config.solver.dt_s;
        // Locked axes carry their impulse in `impulses`, free axes driven by a motor (the
        // compliant twin's springs) in their motor; an axis is one or the other, so the sum is
        // the joint's whole impulse.
        let imp: [f64; 6] = std::array::from_fn(|k| j.impulses[k] + j.data.motors[k].impulse);
        // rapier's rows push body 1 along +impulse (measured: the home statics test reads
        // −weight/3 otherwise), so the force on body 2 is the negated impulse.
        let f = basis * Vector::new(imp[0], imp[1], imp[2]) * -inv_dt;
        let t = basis * Vector::new(imp[3], imp[4], imp[5]) * -inv_dt;
        JointReaction {
            force_n: [f.x, f.y, f.z],
            torque_nm: [t.x, t.y, t.z],
        }
    }

    /// Actuator forces over the last step: the vertical force of each nut on its carriage, N
    /// (positive up) = the locked z impulse / dt.
    pub fn actuator_forces_n(&self) -> [f64; 3] {
        if self.config.compliant {
            // Screw spring: the motor impulse on z / dt (same sign convention as the rows).
            let inv_dt = self.config.solver.substeps as f64 / self.config.solver.dt_s;
            std::array::from_fn(|i| {
                let j = self
                    .world
                    .impulse_joints
                    .get(self.nut_joints[i])
                    .expect("nut joint");
                -j.data.motors[2].impulse * inv_dt
            })
        } else {
            std::array::from_fn(|i| self.reaction(self.nut_joints[i]).force_n[2])
        }
    }

    /// Servo motor forces on the nuts over the last step, N (zero for the kinematic drive), and
    /// whether each hit the torque limit.
    pub fn motor_forces_n(&self) -> ([f64; 3], [bool; 3]) {
        (self.motor_force_n, self.saturated)
    }

    /// Rail reactions (nut–carriage joint, the 5 components other than the screw force).
    pub fn slider_reactions(&self) -> [JointReaction; 3] {
        std::array::from_fn(|i| self.reaction(self.nut_joints[i]))
    }

    /// Reaction of a model joint by index, or `None` for merged (fixed) joints.
    pub fn joint_reaction(&self, joint: usize) -> Option<JointReaction> {
        self.joint_of
            .get(joint)
            .copied()
            .flatten()
            .map(|h| self.reaction(h))
    }

    /// Reactions at the slider-side cardans' outer revolute (carriage → cross): force and torque
    /// the carriage applies to the cross, about the cardan centre, world axes.
    ///
    /// Newton–Euler on the carriage, which only translates: `F = F_nut + m_c (g − a_c)`,
    /// `T = T_nut + (c − o) × m_c (g − a_c)`, with `F_nut, T_nut` the nut joint's reaction (its
    /// anchor is the cardan centre `o`), `a_c` the carriage's acceleration over the last step.
    /// This works for both topologies (multibody joints have no read-back).
    pub fn lower_cardan_reactions(&self) -> [JointReaction; 3] {
        let g = Vector3::new(0.0, 0.0, -GRAVITY_MPS2);
        let dt = self.config.solver.dt_s;
        std::array::from_fn(|i| {
            // Newton on the carriage: what the nut (screw) and, on the compliant machine, the
            // rail bushing do not carry of its weight and inertia goes through the cardan. Both
            // joints have their anchor at the slider joint origin `o`.
            let mut nut = self.reaction(self.nut_joints[i]);
            if let Some(&rail) = self.rail_joints.get(i) {
                let r = self.reaction(rail);
                for k in 0..3 {
                    nut.force_n[k] += r.force_n[k];
                    nut.torque_nm[k] += r.torque_nm[k];
                }
            }
            let c = &self.world.bodies[self.carriage_bodies[i]];
            let a = (self.vel[0][i] - self.prev_vel[0][i]) / dt;
            let inertial = (g - a) * c.mass();
            let f = Vector3::from(nut.force_n) + inertial;
            let o = self.nut_anchor_world_m(i);
            let com = v_na(c.center_of_mass());
            let t = Vector3::from(nut.torque_nm) + (com - o).cross(&inertial);
            JointReaction {
                force_n: f.into(),
                torque_nm: t.into(),
            }
        })
    }

    /// World position of nut `i`'s anchor (the slider-side cardan centre), m.
    fn nut_anchor_world_m(&self, i: usize) -> Vector3<f64> {
        v_na(self.world.bodies[self.nuts[i]].translation())
    }

    /// Link directions (slider-side cardan centre → link CoM, on the link line), world, unit.
    pub fn link_units(&self) -> [Vector3<f64>; 3] {
        std::array::from_fn(|i| {
            let link = &self.world.bodies[self.body_of[self.links[i]]];
            (v_na(link.center_of_mass()) - self.nut_anchor_world_m(i)).normalize()
        })
    }

    /// Link axial forces at the slider-side end, N (tension positive): Newton on the lower cross,
    /// `F_link→cross = m_x (a_x − g) − F_carriage→cross`, projected on the link direction.
    pub fn link_axial_forces_n(&self) -> [f64; 3] {
        self.link_axial_forces_from(&self.lower_cardan_reactions())
    }

    /// [`Self::link_axial_forces_n`] from this step's [`Self::lower_cardan_reactions`] (for a
    /// caller that records both).
    pub fn link_axial_forces_from(&self, lower: &[JointReaction; 3]) -> [f64; 3] {
        let g = Vector3::new(0.0, 0.0, -GRAVITY_MPS2);
        let dt = self.config.solver.dt_s;
        std::array::from_fn(|i| {
            let x = &self.world.bodies[self.lower_cross_bodies[i]];
            let a = (self.vel[1][i] - self.prev_vel[1][i]) / dt;
            let f_link = (a - g) * x.mass() - Vector3::from(lower[i].force_n);
            let link = &self.world.bodies[self.body_of[self.links[i]]];
            let u = (v_na(link.center_of_mass()) - self.nut_anchor_world_m(i)).normalize();
            f_link.dot(&u)
        })
    }

    /// Largest anchor separation over all revolute joints, m (the chain's assembly error).
    pub fn max_anchor_error_m(&self) -> (f64, String) {
        let mut worst = (0.0, String::new());
        let nut = self.nut_joints.map(Some);
        for (k, h) in self.joint_of.iter().chain(nut.iter()).enumerate() {
            let Some(h) = h else { continue };
            let j = self.world.impulse_joints.get(*h).unwrap();
            let p1 = self.world.bodies[j.body1()].position() * j.data.local_frame1.translation;
            let p2 = self.world.bodies[j.body2()].position() * j.data.local_frame2.translation;
            let e = (p1 - p2).length();
            if e > worst.0 {
                worst = (e, format!("#{k}"));
            }
        }
        worst
    }

    /// Pose of a model link in the world now (for recordings).
    pub fn link_pose(&self, body: usize) -> Isometry3<f64> {
        let p = self.world.bodies[self.body_of[body]].position();
        let iso = Isometry3::from_parts(
            nalgebra::Translation3::new(p.translation.x, p.translation.y, p.translation.z),
            UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
                p.rotation.w,
                p.rotation.x,
                p.rotation.y,
                p.rotation.z,
            )),
        );
        iso * self.link_in_body[body]
    }

    /// A 64-bit FNV-1a hash of every body's pose bits (determinism checks).
    pub fn state_hash(&self) -> u64 {
        let mut h: u64 = 0xcbf29ce484222325;
        for (_, b) in self.world.bodies.iter() {
            let p = b.position();
            for v in [
                p.translation.x,
                p.translation.y,
                p.translation.z,
                p.rotation.x,
                p.rotation.y,
                p.rotation.z,
                p.rotation.w,
            ] {
                for byte in v.to_bits().to_le_bytes() {
                    h ^= byte as u64;
                    h = h.wrapping_mul(0x100000001b3);
                }
            }
        }
        h
    }

    /// Replace the external forces on the platform body by `forces` (world points and world
    /// forces, N) for the coming steps: the feet's contact forces ([`super::payload`]).
    ///
    /// rapier keeps user forces until reset (`RigidBody::reset_forces` / `reset_torques`, 0.36.1
    /// `dynamics/rigid_body.rs`), so both are cleared first; `add_force_at_point` adds the
    /// force and its moment about the body's world CoM. For the multibody root the solver uses
    /// the same `forces.force`/`torque` (user + gravity, `compute_effective_force_and_torque`)
    /// in the reduced-coordinate dynamics (`multibody.rs`, `update_dynamics`).
    pub fn apply_platform_forces(&mut self, forces: &[super::payload::PointForce]) {
        let b = &mut self.world.bodies[self.platform];
        b.reset_forces(false);
        b.reset_torques(false);
        for f in forces {
            b.add_force_at_point(v_glam(&f.force_n), v_glam(&f.point_m), true);
        }
    }
}
