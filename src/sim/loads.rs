//! The loads the twin puts on its bodies each step besides the servo's: the external forces'
//! lists (base and platform: hammer, feet, standing body), the platform's and the cardans'
//! pre-sliding friction torques ([`super::friction`]) with the rule that keeps them from piling
//! up in rapier's user-force accumulators. (The base's list is applied in `Twin::step_with`,
//! which clears the base's forces together with the servo's reactions.)
//!
//! Owns: the external load lists and [`Twin::apply_body_loads`], called by `Twin::step_with`
//! before the world steps.
//!
//! May use: rapier bodies, [`super::payload::PointForce`], [`super::friction`].

use super::convert::to_rapier_vec;
use super::friction::PreSlidingAxis;
use super::payload::PointForce;
use super::twin::Twin;

impl Twin {
    /// Replace the external forces on the base (world points and forces, N) for the coming
    /// steps, e.g. a hammer hit on the structure. Only a base on rubber feet moves.
    pub fn apply_base_forces(&mut self, forces: &[PointForce]) {
        self.base_forces = forces.to_vec();
    }

    /// Replace the external forces on the platform body by `forces` (world points and world
    /// forces, N) for the coming steps: the feet's contact forces ([`super::payload`]), the
    /// standing body's, a hammer.
    pub fn apply_platform_forces(&mut self, forces: &[PointForce]) {
        self.platform_forces = forces.to_vec();
    }

    /// The pre-sliding friction elements, in the order the tree was built (the linear model
    /// takes their tangent stiffness and micro-damping; `torque_nm()` is each one's torque now,
    /// N·m).
    pub fn presliding_axes(&self) -> &[PreSlidingAxis] {
        &self.presliding
    }

    /// Put this step's loads on the platform and the cardan bodies. rapier keeps user forces
    /// until reset (`RigidBody::reset_forces` / `reset_torques`, 0.36.1 `dynamics/rigid_body.rs`),
    /// so every body loaded here is cleared first, forces and torques (clearing the force only
    /// kept the moment of every earlier step's off-centre force: regression test
    /// `regression_platform_torques_do_not_accumulate`); `add_force_at_point` adds the force
    /// and its moment about the body's world CoM. For multibody links the solver uses the same
    /// `forces.force`/`torque` (user + gravity, `compute_effective_force_and_torque`) in the
    /// reduced-coordinate dynamics (`multibody.rs`, `update_dynamics`).
    pub(super) fn apply_body_loads(&mut self) {
        let pb = &mut self.world.bodies[self.platform];
        pb.reset_forces(false);
        pb.reset_torques(false);
        for (b1, b2) in self
            .presliding
            .iter()
            .map(|a| (a.body1, a.body2))
            .chain(self.axis_dampers.iter().map(|d| (d.body1, d.body2)))
        {
            self.world.bodies[b1].reset_torques(false);
            self.world.bodies[b2].reset_torques(false);
        }
        let pb = &mut self.world.bodies[self.platform];
        for f in &self.platform_forces {
            pb.add_force_at_point(to_rapier_vec(&f.force_n), to_rapier_vec(&f.point_m), true);
        }
        for axis in &self.presliding {
            axis.apply(&mut self.world);
        }
        for d in &self.axis_dampers {
            d.apply(&mut self.world);
        }
    }
}
