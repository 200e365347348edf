//! The twin at run time: stepping the rapier world with the slider set-points (kinematic nuts
//! or the servo loop), and reading forces and poses back (thesis 2.2: actuator forces, link
//! axial forces, joint reactions; the forces in [`forces`]). The world itself is built by
//! `super::build` (which holds [`Twin::new`]).
//!
//! Owns: the servo loop (position/velocity cascade with feedforward, a PI velocity loop's
//! integral as an explicit force, viscous friction, the rotor's inerter in the loop's motor row,
//! and the torque limit decided per step; or the cascade as a digital controller at the model
//! file's `servo.controller_rate_hz`, [`controller`]), the read-back
//! conventions (impulses / dt with rapier's sign, only the last substep's impulses; see
//! `docs/engine.md`), the Newton–Euler reconstruction of the slider-side cardan reactions and link
//! forces, and the standing body's contact force.
//!
//! May use: rapier, [`crate::model`], [`crate::kinematics::dynamics`] (the oracle's data type),
//! the rest of [`crate::sim`].

mod controller;
mod forces;

pub(crate) use controller::DigitalLoop;
use controller::LoopSample;

use super::GRAVITY_MPS2;
use super::bushing::LinkSpring;
use super::convert::{to_na_iso, to_na_vec, to_rapier_vec};
use super::payload::PointForce;
use crate::kinematics::dynamics::RigidDelta;
use nalgebra::{Isometry3, Vector3};
use rapier3d_f64::math::Vector;
use rapier3d_f64::prelude::{ImpulseJointHandle, JointAxis, PhysicsWorld, RigidBodyHandle};
use serde::Serialize;

pub use super::config::{
    BaseSupport, DriveMode, RigidPayload, STANDING_GYRATION_M, ServoParams, TOP_SURFACE_M,
    Topology, TwinConfig,
};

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
    pub(super) world: PhysicsWorld,
    pub(super) config: TwinConfig,
    /// Rapier body of each model body (merged groups share a handle).
    pub(super) body_of: Vec<RigidBodyHandle>,
    /// Pose of each model link frame in its rapier body's frame.
    pub(super) link_in_body: Vec<Isometry3<f64>>,
    /// Rapier joint of each model joint (fixed joints: `None`, they are merged).
    pub(super) joint_of: Vec<Option<ImpulseJointHandle>>,
    pub(super) platform: RigidBodyHandle,
    pub(super) base: RigidBodyHandle,
    /// The TCP in the platform body's frame (the body frame is at the group CoM), m.
    pub(super) tcp_in_platform_m: Vector3<f64>,
    pub(super) nuts: [RigidBodyHandle; 3],
    pub(super) nut_joints: [ImpulseJointHandle; 3],
    /// Rail bushings base → carriage (compliant machine only; empty when rigid).
    pub(super) rail_joints: Vec<Vec<ImpulseJointHandle>>,
    pub(super) nut_home_m: [Vector3<f64>; 3],
    /// Each nut's home point in the base body's frame, m.
    pub(super) nut_in_base_m: [Vector3<f64>; 3],
    /// Force on each nut from the servo last step, N, and whether it hit the torque limit.
    pub(super) motor_force_n: [f64; 3],
    pub(super) saturated: [bool; 3],
    /// The servo loops' motor joints base → nut (servo drive only).
    pub(super) servo_joints: Vec<ImpulseJointHandle>,
    /// Each nut's velocity relative to the base at the last step's start, m/s: the rotor's
    /// inerter's reference (`build::drive::insert_servo_loop`).
    pub(super) rotor_v0_mps: [f64; 3],
    pub(super) peak_force_n: f64,
    /// The nuts' reflected mass `J_s (2π/p)²`, kg: the servo's gain scale and the acceleration
    /// feedforward's mass (the nut's inertia relative to the base: body plus inerter). Not read
    /// from the rapier body, whose mass is 0 until the world's first step computes it.
    pub(super) reflected_mass_kg: f64,
    /// The rotors' inerter, kg (the part of `reflected_mass_kg` not on the nut body).
    pub(super) rotor_inertance_kg: f64,
    /// The servo loop's motor spring as built (without the inerter's `b/h`).
    pub(super) servo_loop: ServoLoop,
    /// Each loop's integral state (PI velocity loop; unused with a P loop).
    pub(super) loop_integral: [LoopIntegral; 3],
    /// Whether nut `i`'s loop is the explicit force at the torque limit this step (its row
    /// the rotor's inerter alone: `set_servo_motor`).
    pub(super) loop_explicit: [bool; 3],
    /// The cascade as a digital controller (`servo.controller_rate_hz` > 0; [`controller`]):
    /// its held force instead of the implicit motor spring.
    pub(super) digital: Option<DigitalLoop>,
    pub(super) home_slider_m: [f64; 3],
    pub(super) links: [usize; 3],
    pub(super) carriage_bodies: [RigidBodyHandle; 3],
    pub(super) lower_cross_bodies: [RigidBodyHandle; 3],
    /// Linear velocities (CoM) before the last step: carriages, lower crosses, m/s.
    pub(super) prev_vel: [[Vector3<f64>; 3]; 2],
    /// Linear velocities (CoM) after the last step.
    pub(super) vel: [[Vector3<f64>; 3]; 2],
    pub(super) steps: u64,
    /// The parts as the independent inverse dynamics sees them (same masses, same variant).
    pub(super) rigid_delta: RigidDelta,
    pub(super) link_spring: Option<LinkSpring>,
    /// External forces on the base, re-applied every step (the servo resets the base's forces).
    pub(super) base_forces: Vec<PointForce>,
    /// The rubber feet's explicit dampers (empty unless the solver's law is
    /// `NumericalDamping::Centred`), applied on the base every step.
    pub(super) foot_dampers: Vec<super::bushing::ExplicitDamper>,
    /// The hysteretic rubber feet (empty unless the model file's feet are hysteretic): each
    /// foot's whole force (its spring and its Maxwell branches) applied on the base every step.
    pub(super) foot_maxwell: Vec<super::hysteretic::MaxwellFoot>,
    /// External forces on the platform (feet, standing body, hammer), re-applied every step.
    pub(super) platform_forces: Vec<PointForce>,
    /// The outer cardan axes' pre-sliding friction (empty unless the model file sets it).
    pub(super) presliding: Vec<super::friction::PreSlidingAxis>,
    /// The nuts' pre-sliding friction (empty unless the servo's `presliding_range_m` > 0).
    pub(super) nut_presliding: Vec<super::friction::PreSlidingNut>,
    /// The outer cardan axes' explicit damper halves (empty unless the solver's law is
    /// `NumericalDamping::Centred`), applied with the cardans' pre-sliding torques.
    pub(super) axis_dampers: Vec<super::bushing::ExplicitAxisDamper>,
    pub(super) standing: Option<StandingState>,
}

/// The servo loop's motor spring `k = m Kv (Kp + 1/Ti)` (`m Kv Kp` with a P velocity loop),
/// `c = m Kv` (`m` the reflected mass), its damping under the solver's numerical-damping law
/// (`build::drive::servo_loop_coefficients`), and a PI loop's integral gain.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct ServoLoop {
    pub(crate) stiffness_n_per_m: f64,
    pub(crate) damping_ns_per_m: f64,
    /// `m Kv` as stated, before the numerical-damping law (the digital cascade's damper,
    /// an explicit force with no numerical part).
    pub(crate) undelayed_damping_ns_per_m: f64,
    /// A PI velocity loop's integral force per unit `∫ e dt`, `m Kv Kp / Ti`, N/(m·s); 0 with
    /// a P velocity loop.
    pub(crate) integral_gain_n_per_m_s: f64,
}

/// A PI loop's integral of the position error `∫ e dt` (m·s) and the error at the step's start
/// (m). The twin applies `g (∫ e + h e₀ / 2)`, the integral at the step's middle, as an
/// explicit force and updates the integral by the trapezoid `h (e₀ + e₁)/2` after the step:
/// second order in the step like the linear model's continuous integrator it is compared with.
/// A saturated drive does not integrate (conditional anti-windup).
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct LoopIntegral {
    pub(crate) integral_m_s: f64,
    pub(crate) error_m: f64,
}

/// A servo loop's target for one step: the motor's target position (set back by `h v_t`) and
/// velocity, and the nut's other forces at the step's start (feedforward − friction − screw),
/// for the torque limit's prediction.
struct LoopTarget {
    pos_m: f64,
    vel_mps: f64,
    other_forces_n: f64,
    /// The nut's height above its home point on the base at the step's start, m.
    rel_m: f64,
}

/// The standing body's rapier bodies and the contact force of the last step.
pub(super) struct StandingState {
    /// M1, M2.
    pub(super) bodies: [RigidBodyHandle; 2],
    pub(super) masses_kg: [f64; 2],
    /// Vertical velocities before the last step, m/s.
    pub(super) prev_vz_mps: [f64; 2],
    /// Upward force of the platform on the body over the last step, N.
    pub(super) contact_force_n: f64,
}

impl Twin {
    /// Nut `i` relative to its home point on the base (which may stand on rubber feet), as the
    /// encoder reads it: the height above that point (m), its rate (m/s), and the point in the
    /// world (where the motor's and the friction's reactions act on the base).
    pub(super) fn nut_on_base(&self, i: usize) -> (f64, f64, Vector) {
        let base = &self.world.bodies[self.base];
        let base_pt = base.position() * to_rapier_vec(&self.nut_in_base_m[i]);
        let base_v = base.velocity_at_point(base_pt).z;
        let nut = &self.world.bodies[self.nuts[i]];
        (
            nut.translation().z - base_pt.z,
            nut.linvel().z - base_v,
            base_pt,
        )
    }

    /// Nut `i`'s velocity relative to the base along the base's z as rapier's motor row on
    /// the base → nut joints measures it (frame 1 snapped onto the nut's origin, the base's
    /// axes: `JointConstraintHelper::new`), m/s. The rotor's inerter must hold exactly this
    /// value: its gain `b/h` (2.7e6 N·s/m at 1/9216 s) turns any mismatch into a force.
    fn rotor_relative_velocity_mps(&self, i: usize) -> f64 {
        let base = &self.world.bodies[self.base];
        let nut = &self.world.bodies[self.nuts[i]];
        let axis = base.rotation() * Vector::Z;
        (nut.linvel() - base.velocity_at_point(nut.translation())).dot(axis)
    }

    /// The outer cardan axes' explicit damper halves (see `NumericalDamping::Centred`; empty
    /// otherwise).
    pub fn axis_dampers(&self) -> &[super::bushing::ExplicitAxisDamper] {
        &self.axis_dampers
    }

    /// The rubber feet's Maxwell branches (hysteretic feet; empty with viscous feet).
    pub fn foot_maxwell(&self) -> &[super::hysteretic::MaxwellFoot] {
        &self.foot_maxwell
    }

    /// The rubber feet's explicit dampers (see `NumericalDamping::Centred`; empty otherwise).
    pub fn foot_dampers(&self) -> &[super::bushing::ExplicitDamper] {
        &self.foot_dampers
    }

    /// The nuts' pre-sliding friction elements (empty with a pure Coulomb friction).
    pub fn nut_presliding(&self) -> &[super::friction::PreSlidingNut] {
        &self.nut_presliding
    }

    /// The nuts' reflected mass `J_s (2π/p)²`, kg: their inertia relative to the base (the
    /// servo loop's gain scale).
    pub fn reflected_mass_kg(&self) -> f64 {
        self.reflected_mass_kg
    }

    /// The rotors' inerter base → nut, kg (the reflected mass less the nut body's; 0 with the
    /// kinematic drive).
    pub fn rotor_inertance_kg(&self) -> f64 {
        self.rotor_inertance_kg
    }

    /// The link spring of the compliant twin (`None` when rigid).
    pub fn link_spring(&self) -> Option<&LinkSpring> {
        self.link_spring.as_ref()
    }

    /// Base rotation from home as a rotation vector, rad.
    pub fn base_rotation_rad(&self) -> Vector3<f64> {
        let q = *self.world.bodies[self.base].rotation();
        let (axis, angle) = q.to_axis_angle();
        to_na_vec(axis) * angle
    }

    /// The rapier world, read-only (the linear model reads its bodies and joints).
    pub fn world(&self) -> &PhysicsWorld {
        &self.world
    }

    /// Rapier handles of the platform, the base and the three nuts.
    pub fn body_handles(&self) -> (RigidBodyHandle, RigidBodyHandle, [RigidBodyHandle; 3]) {
        (self.platform, self.base, self.nuts)
    }

    /// The servo loops' motor joints base → nut (empty with the kinematic drive).
    pub(crate) fn servo_joints(&self) -> &[ImpulseJointHandle] {
        &self.servo_joints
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
                base.add_force_at_point(to_rapier_vec(&f.force_n), to_rapier_vec(&f.point_m), true);
            }
            for d in &self.foot_dampers {
                let (force, point) = d.force_on(base);
                base.add_force_at_point(force, point, true);
            }
            for m in &self.foot_maxwell {
                let (force, point) = m.force_on(base);
                base.add_force_at_point(force, point, true);
            }
        }
        match self.config.drive {
            DriveMode::Kinematic => {
                for (i, q) in q_m.iter().enumerate() {
                    let target = self.nut_home_m[i] + Vector3::z() * (q - self.home_slider_m[i]);
                    self.world.bodies[self.nuts[i]]
                        .set_next_kinematic_translation(to_rapier_vec(&target));
                }
            }
            DriveMode::Servo(sp) => self.drive_servo(&sp, q_m, v_mps, a_mps2),
        }
        if let Some(s) = self.standing.as_mut() {
            s.prev_vz_mps = s.bodies.map(|b| self.world.bodies[b].linvel().z);
        }
        self.apply_body_loads();
        self.world.step();
        self.steps += 1;
        self.add_servo_loop_forces();
        if matches!(self.config.drive, DriveMode::Servo(_)) {
            self.update_loop_integrals(q_m);
        }
        let h = self.config.solver.dt_s;
        for axis in &mut self.presliding {
            axis.update(&self.world, h);
        }
        for d in &mut self.axis_dampers {
            d.update(&self.world, h);
        }
        for m in &mut self.foot_maxwell {
            m.update(&self.world.bodies[self.base]);
        }
        for i in 0..self.nut_presliding.len() {
            let (rel_m, _, _) = self.nut_on_base(i);
            self.nut_presliding[i].update(rel_m);
        }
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
            self.vel[0][i] = to_na_vec(self.world.bodies[self.carriage_bodies[i]].linvel());
            self.vel[1][i] = to_na_vec(self.world.bodies[self.lower_cross_bodies[i]].linvel());
        }
    }

    /// The servo's forces for the coming step: the loop's motor targets (the set-point of the
    /// step's end), the feedforward and the nuts' friction as explicit forces, their reactions
    /// on the base.
    fn drive_servo(
        &mut self,
        sp: &ServoParams,
        q_m: &[f64; 3],
        v_mps: &[f64; 3],
        a_mps2: &[f64; 3],
    ) {
        // The screw's force, fed forward only if the model file says the drive has it.
        let screw = self.actuator_forces_n();
        let load = if sp.load_feedforward { screw } else { [0.0; 3] };
        // The motor stator and the screw's support bearing sit on the base: the loop's
        // force has its reaction on the base through its joint, the feedforward's and
        // the friction's are applied at the nut's home point (added to the external base
        // forces `step_with` has set).
        let h_s = self.config.solver.dt_s / self.config.solver.substeps as f64;
        self.sample_digital_loop(q_m, v_mps);
        for i in 0..3 {
            let (rel_m, v, base_pt) = self.nut_on_base(i);
            // The loop (position error → velocity command, velocity error → force) is
            // the implicit motor spring of `servo_joints` towards this step's end
            // set-point (`build::drive::insert_servo_loop`); the feedforward and the
            // friction are explicit forces.
            // rapier's force-based motor acts as `k (p_t + h v_t − x⁺) + c (v_t − v⁺)`
            // (its velocity row's right-hand side is `erp (x − p_t) − v_t` with the
            // gain `h k + c`: `dynamics/solver/joint_constraint/joint_constraint_
            // helper.rs`, `motor_linear`), a lead of one step; the target position is
            // set back by `h v_t` so that the spring pulls towards the end set-point.
            // The drive's torque limit caps the sum: the feedforward first, the loop
            // with what is left (flagged saturated in `add_servo_loop_forces`).
            let ff_wanted = self.reflected_mass_kg * a_mps2[i] + load[i]
                - sp.viscous_friction_nspm * v
                + self.loop_integral_force_n(i);
            let ff = ff_wanted.clamp(-self.peak_force_n, self.peak_force_n);
            self.saturated[i] = ff != ff_wanted;
            // The nut's pre-sliding friction acts between nut and base with the motor.
            let friction = self.nut_presliding.get(i).map_or(0.0, |n| n.force_n());
            let target = LoopTarget {
                pos_m: q_m[i] - self.home_slider_m[i] - h_s * v_mps[i],
                vel_mps: v_mps[i],
                other_forces_n: ff - friction - screw[i],
                rel_m,
            };
            let cap_n = self.peak_force_n - ff.abs();
            let explicit_loop = match self.digital {
                Some(d) => self.set_digital_motor(i, d.held_n(i), cap_n),
                None => self.set_servo_motor(i, &target, cap_n),
            };
            let ff = ff + explicit_loop;
            self.motor_force_n[i] = ff;
            let nut = &mut self.world.bodies[self.nuts[i]];
            nut.reset_forces(false);
            nut.add_force(Vector::new(0.0, 0.0, ff - friction), true);
            let base = &mut self.world.bodies[self.base];
            if base.is_dynamic() {
                let on_base = Vector::new(0.0, 0.0, friction - ff);
                base.add_force_at_point(on_base, base_pt, true);
            }
        }
    }

    /// The digital cascade's sample at this step's start, if one is due: each nut's error
    /// towards the set-point at the step's start (`q_m − h v`, as the implicit loop's target).
    fn sample_digital_loop(&mut self, q_m: &[f64; 3], v_mps: &[f64; 3]) {
        let h = self.config.solver.dt_s;
        let t_s = self.steps as f64 * h;
        let Some(mut d) = self.digital else {
            return;
        };
        let v_set = d.sample_velocity_set_point(*v_mps);
        if !d.due(t_s, h) {
            self.digital = Some(d);
            return;
        }
        let samples = std::array::from_fn(|i| {
            let (rel_m, v, _) = self.nut_on_base(i);
            LoopSample {
                error_m: q_m[i] - h * v_mps[i] - self.home_slider_m[i] - rel_m,
                velocity_error_mps: v_set[i] - v,
            }
        });
        let sp = &self.servo_loop;
        d.sample(
            samples,
            self.saturated,
            (
                sp.stiffness_n_per_m,
                sp.undelayed_damping_ns_per_m,
                sp.integral_gain_n_per_m_s,
            ),
        );
        self.digital = Some(d);
    }

    /// Nut `i`'s motor row under the digital cascade: the rotor's inerter alone (`b/h` towards
    /// the step's start velocity); returns the held force, capped at `cap_n` (the peak less the
    /// feedforward; beyond it the drive is saturated), N.
    fn set_digital_motor(&mut self, i: usize, held_n: f64, cap_n: f64) -> f64 {
        let h_s = self.config.solver.dt_s / self.config.solver.substeps as f64;
        let v0 = self.rotor_relative_velocity_mps(i);
        self.rotor_v0_mps[i] = v0;
        self.loop_explicit[i] = true;
        let cap = cap_n.max(0.0);
        // A NaN force (a diverged state) is no force, and the drive saturated, as the
        // continuous loop's NaN prediction is.
        let force = if held_n.is_nan() {
            0.0
        } else {
            held_n.clamp(-cap, cap)
        };
        self.saturated[i] |= force != held_n;
        self.write_servo_row(i, (0.0, self.rotor_inertance_kg / h_s, v0), None);
        force
    }

    /// The PI loop's integral force on nut `i` over the coming step, N (0 with a P loop, and
    /// under the digital cascade, whose held force holds its integral).
    fn loop_integral_force_n(&self, i: usize) -> f64 {
        let g = self.servo_loop.integral_gain_n_per_m_s;
        if g == 0.0 || self.digital.is_some() {
            return 0.0;
        }
        let li = self.loop_integral[i];
        g * (li.integral_m_s + 0.5 * self.config.solver.dt_s * li.error_m)
    }

    /// Advance the PI loops' integrals over the step just taken towards the set-points `q_m`
    /// (see [`LoopIntegral`]).
    fn update_loop_integrals(&mut self, q_m: &[f64; 3]) {
        if self.servo_loop.integral_gain_n_per_m_s == 0.0 || self.digital.is_some() {
            return;
        }
        let h = self.config.solver.dt_s;
        for (i, q) in q_m.iter().enumerate() {
            let (rel_m, _, _) = self.nut_on_base(i);
            let e1 = q - self.home_slider_m[i] - rel_m;
            let li = &mut self.loop_integral[i];
            if !self.saturated[i] {
                li.integral_m_s += 0.5 * h * (li.error_m + e1);
            }
            li.error_m = e1;
        }
    }

    /// Write nut `i`'s loop motor for the coming step (towards `target`) with the rotor's
    /// inerter in it (`build::drive::insert_servo_loop`); returns the loop's force when it is
    /// applied explicitly instead, N.
    ///
    /// The torque limit `cap_n` (the peak less the feedforward) caps the motor's force, not the
    /// row's (the row carries the rotor's inertia too), so it is decided on the loop's force
    /// predicted for the step: beyond the cap (or not finite) the drive is a force source at the
    /// cap (a current-limited servo) and the row is the inerter alone; otherwise the row is the
    /// loop and the inerter, uncapped. The prediction is the loop's implicit force on the nut alone
    /// (its relative inertia `m_r`, the other forces on it as at the step's start):
    /// `f = [k (p − x) + G (v_t − v₀ − h R/m_r)] / (1 + G h/m_r)` with `G = h k + c`, `R` the
    /// feedforward less the friction and the screw. A prediction within the cap whose step ends beyond it (the base's or
    /// the screw's motion in the step) is flagged saturated by `add_servo_loop_forces`.
    fn set_servo_motor(&mut self, i: usize, target: &LoopTarget, cap_n: f64) -> f64 {
        let h_s = self.config.solver.dt_s / self.config.solver.substeps as f64;
        let v0 = self.rotor_relative_velocity_mps(i);
        self.rotor_v0_mps[i] = v0;
        let (k, c) = (
            self.servo_loop.stiffness_n_per_m,
            self.servo_loop.damping_ns_per_m,
        );
        let (m_r, b_per_h) = (self.reflected_mass_kg, self.rotor_inertance_kg / h_s);
        let gain = h_s * k + c;
        let drift = v0 + h_s * target.other_forces_n / m_r;
        let predicted_n = (k * (target.pos_m - target.rel_m) + gain * (target.vel_mps - drift))
            / (1.0 + gain * h_s / m_r);
        let explicit = predicted_n.is_nan() || predicted_n.abs() > cap_n;
        self.saturated[i] |= explicit;
        self.loop_explicit[i] = explicit;
        let row = if explicit {
            (0.0, b_per_h, v0)
        } else {
            // The loop's gain `h k + c` towards the set-point's velocity and the rotor's
            // `b/h` towards the step's start: one damping `c + b/h`, so the target is
            // their weighted mean.
            let target_vel = (gain * target.vel_mps + b_per_h * v0) / (gain + b_per_h);
            (k, c + b_per_h, target_vel)
        };
        if !self.write_servo_row(i, row, Some(target.pos_m)) || !explicit {
            return 0.0;
        }
        let sign = if predicted_n.is_nan() {
            0.0
        } else {
            predicted_n.signum()
        };
        sign * cap_n.max(0.0)
    }

    /// Write nut `i`'s loop motor row, `(stiffness, damping, target velocity)` and the target
    /// position if given, uncapped; false if the joint is gone.
    fn write_servo_row(
        &mut self,
        i: usize,
        (stiffness, damping, target_vel): (f64, f64, f64),
        target_pos_m: Option<f64>,
    ) -> bool {
        let Some(j) = self
            .world
            .impulse_joints
            .get_mut(self.servo_joints[i], false)
        else {
            return false;
        };
        let motor = &mut j.data.motors[JointAxis::LinZ as usize];
        motor.max_force = f64::MAX;
        if let Some(p) = target_pos_m {
            motor.target_pos = p;
        }
        (motor.stiffness, motor.damping, motor.target_vel) = (stiffness, damping, target_vel);
        true
    }

    /// The servo loops' forces of the last step (their motors' impulses / dt; the force on
    /// the nut, body 2, is the negated impulse as for every joint) added to the feedforward in
    /// `motor_force_n` (and to an explicit loop force at the cap); a force beyond the peak
    /// saturates the drive, as do a clamped feedforward and a loop at its cap.
    fn add_servo_loop_forces(&mut self) {
        let inv_dt = self.config.solver.substeps as f64 / self.config.solver.dt_s;
        for (i, &h) in self.servo_joints.iter().enumerate() {
            let Some(j) = self.world.impulse_joints.get(h) else {
                continue;
            };
            let motor = &j.data.motors[JointAxis::LinZ as usize];
            // A saturated loop is the explicit force at the cap (`set_servo_motor`); its row
            // is the rotor's inerter alone, whose force is not the motor's.
            if self.loop_explicit[i] {
                continue;
            }
            // The joint's force less the rotor's inerter `−b q̈` is the loop's.
            let q_ddot = (self.rotor_relative_velocity_mps(i) - self.rotor_v0_mps[i]) * inv_dt;
            let f_loop = -motor.impulse * inv_dt + self.rotor_inertance_kg * q_ddot;
            self.motor_force_n[i] += f_loop;
            self.saturated[i] |= self.motor_force_n[i].abs() > self.peak_force_n * (1.0 + 1e-9);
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
        let contact = PointForce {
            point_m: self.platform_position_m(),
            force_n: Vector3::new(0.0, 0.0, f),
        };
        self.apply_platform_forces(&[contact]);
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
        self.standing
            .as_ref()
            .map(|s| s.bodies.map(|b| to_na_iso(self.world.bodies[b].position())))
    }

    /// Base body position (its CoM), world, m.
    pub fn base_position_m(&self) -> Vector3<f64> {
        to_na_vec(self.world.bodies[self.base].translation())
    }

    /// Carriage CoM heights, world z, m (the vertical accelerometers on the actuators).
    pub fn carriage_heights_m(&self) -> [f64; 3] {
        std::array::from_fn(|i| self.world.bodies[self.carriage_bodies[i]].translation().z)
    }

    /// Platform centre (TCP), world, m.
    pub fn platform_position_m(&self) -> Vector3<f64> {
        let b = &self.world.bodies[self.platform];
        to_na_vec(b.position() * to_rapier_vec(&self.tcp_in_platform_m))
    }

    /// Platform velocity at the TCP, world, m/s.
    pub fn platform_velocity_mps(&self) -> Vector3<f64> {
        let b = &self.world.bodies[self.platform];
        to_na_vec(b.velocity_at_point(b.position() * to_rapier_vec(&self.tcp_in_platform_m)))
    }

    /// Platform rotation from home as a rotation vector, rad.
    pub fn platform_rotation_rad(&self) -> Vector3<f64> {
        let q = self.world.bodies[self.platform].rotation();
        let (axis, angle) = q.to_axis_angle();
        to_na_vec(axis) * angle
    }

    /// Pose of a model link in the world now (for recordings).
    pub fn link_pose(&self, body: usize) -> Isometry3<f64> {
        to_na_iso(self.world.bodies[self.body_of[body]].position()) * self.link_in_body[body]
    }

    /// The rapier body that carries model link `body` and the link's frame in that body.
    pub fn link_body(&self, body: usize) -> (RigidBodyHandle, Isometry3<f64>) {
        (self.body_of[body], self.link_in_body[body])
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
}
