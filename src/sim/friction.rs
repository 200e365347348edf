//! Pre-sliding friction (issue 14 item 1): the Dahl model (P. R. Dahl, "A solid friction model",
//! 1968) of a preloaded rolling pair, and its use on the cardans' outer axes, where each cross
//! shaft turns in a preloaded 32912 pair (thesis 2.2 Table 6, 2.4 Fig. 34).
//!
//! A preloaded pair resists a small rotation elastically (pre-rolling: the rollers deform before
//! they roll) and, past a few tenths of a milliradian, rolls with a nearly constant friction
//! torque. Dahl's law with exponent 1, `dT/dθ = σ0 (1 − (T / Tc) sgn θ̇)`, has both: stiffness
//! `σ0` at small amplitude (what the EMA's hammer sees: it holds the platform's pitch), the
//! level `Tc` once the rotation exceeds the pre-sliding range `Tc / σ0` (what the drive's
//! swing sees: the links swing by milliradians, so the pair does not act as a spring on the
//! drive), and a hysteresis loop in between (damping that grows with amplitude). It is
//! rate-independent: the torque depends on the path of the angle only.
//!
//! On the cardans the element may carry LuGre's micro-damping σ1 (Canudas de Wit et al. 1995)
//! on its deflection rate (`[compliance.cardan] outer_axis_damping_law = "lugre"`): the damping
//! of a hammer's micro-radians, which fades as the element slides. The Dahl part stays
//! rate-independent; the σ1 part is a rate.
//!
//! Owns: [`Dahl`] (the element, pure), [`PreSlidingAxis`] (one element between two rapier
//! bodies about a joint axis: reads their relative rotation from their positions, applies the
//! torque pair, with its micro-damping) and [`PreSlidingNut`] (one element between a servo nut
//! and the base along the screw; the servo loop in `super::twin` applies its force with the
//! motor's).
//!
//! May use: rapier (bodies), nalgebra, [`crate::sim::convert`].

use super::convert::{to_na_iso, to_na_vec, to_rapier_vec};
use nalgebra::{UnitQuaternion, Vector3};
use rapier3d_f64::prelude::{PhysicsWorld, RigidBodyHandle};

/// One Dahl element (exponent 1) in generalised units: displacement `x` (m or rad), force
/// `F` (N or N·m). The state is the force; [`Dahl::advance`] moves it along the path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dahl {
    stiffness: f64,
    level: f64,
    force: f64,
}

impl Dahl {
    /// An unloaded element with pre-sliding stiffness `stiffness` (> 0) and sliding level
    /// `level` (> 0).
    pub fn new(stiffness: f64, level: f64) -> Self {
        Self {
            stiffness,
            level,
            force: 0.0,
        }
    }

    /// The pre-sliding stiffness σ0 (the tangent stiffness of the unloaded element).
    pub fn stiffness(&self) -> f64 {
        self.stiffness
    }

    /// The pre-sliding range `Tc / σ0`: the displacement over which the element goes from 0 to
    /// 63 % of its level.
    pub fn presliding_range(&self) -> f64 {
        self.level / self.stiffness
    }

    /// The element's force now (resisting the displacement: the body on the `+x` side feels
    /// `−force`).
    pub fn force(&self) -> f64 {
        self.force
    }

    /// Move the element by `dx` and return its new force. The exact solution of Dahl's law
    /// over a monotonic increment, `F = s Tc + (F0 − s Tc) exp(−σ0 |dx| / Tc)` with
    /// `s = sgn dx`: unconditionally stable, never beyond the level, and an increment split
    /// in two gives the same force as the whole (rate independence), so the result does not
    /// depend on the step.
    pub fn advance(&mut self, dx: f64) -> f64 {
        if dx != 0.0 {
            let s = dx.signum() * self.level;
            let decay = (-self.stiffness * dx.abs() / self.level).exp();
            self.force = s + (self.force - s) * decay;
        }
        self.force
    }
}

/// Body `b2`'s rotation in body `b1`'s frame, from their positions.
pub(crate) fn relative_rotation(
    world: &PhysicsWorld,
    b1: RigidBodyHandle,
    b2: RigidBodyHandle,
) -> UnitQuaternion<f64> {
    let q1 = to_na_iso(world.bodies[b1].position()).rotation;
    let q2 = to_na_iso(world.bodies[b2].position()).rotation;
    q1.inverse() * q2
}

/// The relative rotation of `b2` about `axis_in_body1` over the step just taken, rad: the
/// increment `q_rel,now · q_rel,before⁻¹` (body 1's frame) as a rotation vector along the
/// axis, from the bodies' positions; `previous` moves to now.
pub(crate) fn axis_increment(
    world: &PhysicsWorld,
    (b1, b2): (RigidBodyHandle, RigidBodyHandle),
    previous: &mut UnitQuaternion<f64>,
    axis_in_body1: &Vector3<f64>,
) -> f64 {
    let now = relative_rotation(world, b1, b2);
    let increment = now * previous.inverse();
    *previous = now;
    increment.scaled_axis().dot(axis_in_body1)
}

/// A Dahl element about a joint axis between two rapier bodies (the axis turns with body 1).
#[derive(Debug, Clone)]
pub struct PreSlidingAxis {
    /// The model joint it sits on (e.g. `cardan_lower_1_a`).
    pub joint: String,
    pub body1: RigidBodyHandle,
    pub body2: RigidBodyHandle,
    /// The joint axis in body 1's frame (unit).
    pub axis_in_body1: Vector3<f64>,
    /// The joint centre in the world at home, m (where the linear model places its tangent
    /// spring; a torque does not depend on it).
    pub anchor_home_m: Vector3<f64>,
    pub dahl: Dahl,
    /// LuGre's micro-damping σ1 on the element's deflection rate, N·m·s/rad (0: none; see
    /// [`crate::model::params::AxisDampingLaw::Lugre`]).
    pub micro_damping_nms: f64,
    /// The deflection rate `ż = ΔT / (σ0 h)` over the last step, rad/s.
    deflection_rate_radps: f64,
    /// Body 2's rotation relative to body 1 after the last update (the element's increment is
    /// read from positions, see [`PreSlidingAxis::update`]).
    previous_relative: UnitQuaternion<f64>,
}

impl PreSlidingAxis {
    /// An unloaded element between `body1` and `body2` of `world` as they stand now.
    pub fn new(
        world: &PhysicsWorld,
        joint: String,
        body1: RigidBodyHandle,
        body2: RigidBodyHandle,
        axis_in_body1: Vector3<f64>,
        anchor_home_m: Vector3<f64>,
        dahl: Dahl,
    ) -> Self {
        let mut axis = Self {
            joint,
            body1,
            body2,
            axis_in_body1,
            anchor_home_m,
            dahl,
            micro_damping_nms: 0.0,
            deflection_rate_radps: 0.0,
            previous_relative: UnitQuaternion::identity(),
        };
        axis.previous_relative = relative_rotation(world, axis.body1, axis.body2);
        axis
    }

    /// The axis in world axes now.
    pub fn axis_world(&self, world: &PhysicsWorld) -> Vector3<f64> {
        let r = *world.bodies[self.body1].rotation();
        to_na_vec(r * to_rapier_vec(&self.axis_in_body1))
    }

    /// With LuGre's micro-damping σ1 on the deflection rate (builder).
    pub fn with_micro_damping(mut self, micro_damping_nms: f64) -> Self {
        self.micro_damping_nms = micro_damping_nms;
        self
    }

    /// The element's torque for the coming step, N·m: the Dahl torque and the micro-damping
    /// `σ1 ż` on the last step's deflection rate. Explicit, as the torque, and not centred (the
    /// viscous law's dashpot is half implicit): the rate is half a step late, an apparent
    /// stiffness `+σ1 h ω² / 2`, ≈ +0.9 % on the pitch's frequency at 1/8192 s and +0.2 % at
    /// 1/32000 s; stable while `σ1 h` is well below the axis's inertia (2 J: the outer axis
    /// carries its link, ≥ 1e-2 kg·m², against σ1 h = 2.4e-3 at 1/8192 s).
    pub fn torque_nm(&self) -> f64 {
        self.dahl.force() + self.micro_damping_nms * self.deflection_rate_radps
    }

    /// Add this element's torque pair to the two bodies (body 2 gets `−T a`, body 1 `+T a`);
    /// the caller clears the bodies' torques first.
    pub fn apply(&self, world: &mut PhysicsWorld) {
        let t = to_rapier_vec(&(self.axis_world(world) * self.torque_nm()));
        world.bodies[self.body2].add_torque(-t, true);
        world.bodies[self.body1].add_torque(t, true);
    }

    /// Advance the element by the relative rotation of the step just taken, read from the two
    /// bodies' positions: the increment `q_rel,now · q_rel,before⁻¹` (in body 1's frame) as a
    /// rotation vector, along the axis. Not from `angvel()`: rapier's multibody links report
    /// the velocity of the step before (`docs/engine.md`, "Multibody joints"), and a spring fed
    /// a one-step-late displacement has a negative damping `−σ0 h` (regression test
    /// `regression_presliding_axis_reads_positions_not_late_velocities`; in the twin's virtual
    /// EMA the pitch read ζ 0.0065 that way, 0.0079 from positions, the linear model 0.0076).
    /// With positions the explicit torque is symplectic Euler's: no numerical damping.
    pub fn update(&mut self, world: &PhysicsWorld, dt_s: f64) {
        let turn = axis_increment(
            world,
            (self.body1, self.body2),
            &mut self.previous_relative,
            &self.axis_in_body1,
        );
        let before = self.dahl.force();
        self.dahl.advance(turn);
        // Only with a micro-damping: a zero σ0 or step would make the rate NaN, and 0 × NaN is
        // NaN in the torque.
        if self.micro_damping_nms > 0.0 {
            self.deflection_rate_radps =
                (self.dahl.force() - before) / (self.dahl.stiffness() * dt_s);
        }
    }
}

/// A Dahl element between a servo nut and the base along the screw (issue 14 item 1): the
/// pre-rolling friction of the preloaded ball nut and of the carriage's guide, lumped at the
/// nut. A pure Coulomb friction sticks and slips (a rapier velocity motor); this one has a
/// stiffness `Fc / range` inside its pre-sliding range and its level `Fc` beyond, so its
/// harmonics fall with the amplitude more slowly than a Coulomb friction's (issue 14: 54–64 %
/// less relative distortion for 5× the amplitude at 2–3 pre-sliding ranges, Coulomb 80 %).
///
/// The displacement is the nut's height above its home point on the base (what the encoder
/// reads), taken from positions after each step like [`PreSlidingAxis`]; the force acts the
/// next step, on the nut (`−F`) and on the base at the nut's point (`+F`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PreSlidingNut {
    pub dahl: Dahl,
    previous_m: f64,
}

impl PreSlidingNut {
    /// An unloaded element at the nut's displacement `displacement_m` now.
    pub fn new(dahl: Dahl, displacement_m: f64) -> Self {
        Self {
            dahl,
            previous_m: displacement_m,
        }
    }

    /// Advance to the nut's displacement after the step just taken.
    pub fn update(&mut self, displacement_m: f64) {
        self.dahl.advance(displacement_m - self.previous_m);
        self.previous_m = displacement_m;
    }

    /// The friction force now, N (the nut feels `−force_n` along +z).
    pub fn force_n(&self) -> f64 {
        self.dahl.force()
    }
}
