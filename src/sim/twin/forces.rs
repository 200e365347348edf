//! The twin's force read-backs (thesis 2.2: actuator forces, joint reactions, link axial
//! forces): impulses / dt with rapier's sign, only the last substep's impulses (`docs/engine.md`),
//! and the Newton–Euler reconstruction of the slider-side cardan reactions and the link forces
//! (multibody joints have no read-back).
//!
//! May use: rapier, the rest of [`crate::sim`].

use super::{JointReaction, Twin};
use crate::sim::GRAVITY_MPS2;
use crate::sim::convert::to_na_vec;
use nalgebra::Vector3;
use rapier3d_f64::math::Vector;
use rapier3d_f64::prelude::ImpulseJointHandle;

impl Twin {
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
    /// Newton–Euler on the carriage, taken as translating only (with folded links it also turns
    /// with the link's twist, by µrad; its `J α` is left out): `F = F_nut + m_c (g − a_c)`,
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
            for &rail in self.rail_joints.get(i).into_iter().flatten() {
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
            let com = to_na_vec(c.center_of_mass());
            let t = Vector3::from(nut.torque_nm) + (com - o).cross(&inertial);
            JointReaction {
                force_n: f.into(),
                torque_nm: t.into(),
            }
        })
    }

    /// World position of nut `i`'s anchor (the slider-side cardan centre), m.
    fn nut_anchor_world_m(&self, i: usize) -> Vector3<f64> {
        to_na_vec(self.world.bodies[self.nuts[i]].translation())
    }

    /// Link directions (slider-side cardan centre → link CoM, on the link line), world, unit.
    pub fn link_units(&self) -> [Vector3<f64>; 3] {
        std::array::from_fn(|i| {
            let link = &self.world.bodies[self.body_of[self.links[i]]];
            (to_na_vec(link.center_of_mass()) - self.nut_anchor_world_m(i)).normalize()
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
            let u = (to_na_vec(link.center_of_mass()) - self.nut_anchor_world_m(i)).normalize();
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
}
