//! The rubber feet's hysteretic damping in the rapier twin (issue 14 item 1; the series from
//! [`crate::model::rubber`]): each foot is an explicit force on the base, its equilibrium spring
//! `k∞` and its Maxwell branches `−k_b (d − x_b)`, `τ_b ẋ_b = d − x_b` (`d` the foot's
//! deformation, world axes), the dampers' displacements `x_b` states stepped here.
//!
//! Owns: the feet's spring and branch states, their force for the coming step and the update
//! after it. May use: rapier (the base body's pose), [`crate::model::rubber`].
//!
//! Why explicit and not a rapier joint: a joint's implicit spring adds the numerical damping
//! `k h` (backward Euler), which the compensated scheme can only hide under a stated damping
//! `≥ k h` (the structure's β = 1/8192 s); on the feet that meant a first-order damper of
//! ζ = π f β (3.7 % at 98 Hz) beside the rubber's own, and the runner's step missed the in-band
//! rule (1.87 % at 98 Hz at 1/8192 s, `deltatwin bench step`) once the rubber's viscous part,
//! which was centred, became the branches. Explicit, the feet add no numerical damping at all
//! (symplectic Euler: a phase error, second order), their damping is the rubber's alone (no
//! structural β: the loss factor is the rubber's whole loss), and they are stable at the
//! runner's step: the base (212 kg) on the feet's instantaneous stiffness, ω h ≈ 0.1.
//!
//! Timing: the force over a step is the feet's at the step's start, `−k∞ d₀ − Σ k_b (d₀ − x₀)`
//! (symplectic Euler's kick). After the step each state is advanced exactly for a deformation
//! linear between the step's ends (symplectic Euler moves it so): `x(h) = e^{−α} x₀ + (1 −
//! e^{−α}) d₀ + s (h − τ (1 − e^{−α}))`, `α = h/τ`, `s` the slope. (With the branches' springs
//! in a joint, a release from the state at the step's middle, its average or its end paired a
//! later state with the joint's start spring and under-damped the 300 Hz branch: the base's
//! free decay +3.3 / +3.3 / +7.1 % against 1/65536 s at 1/8192 s, −0.29 % from the start.)

use rapier3d_f64::math::Vector;
use rapier3d_f64::prelude::RigidBody;

/// One Maxwell branch of one foot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FootBranch {
    /// The branch's spring per world axis, N/m.
    pub stiffness_npm: [f64; 3],
    /// `τ = c_b / k_b`, s.
    pub relaxation_time_s: f64,
    /// The damper's displacement per world axis, m (the state).
    pub damper_m: [f64; 3],
}

/// A branch's exact update over one step of `h` s (see the module doc): `e^{−α}` and
/// `h − τ (1 − e^{−α})`, computed once for the twin's fixed step.
#[derive(Debug, Clone, Copy, PartialEq)]
struct StepCoefficients {
    decay: f64,
    ramp_s: f64,
}

impl StepCoefficients {
    fn new(relaxation_time_s: f64, h: f64) -> Self {
        let decay = (-h / relaxation_time_s).exp();
        Self {
            decay,
            ramp_s: h - relaxation_time_s * (1.0 - decay),
        }
    }
}

/// A foot between a ground point and a point of the base: its spring and Maxwell branches.
#[derive(Debug, Clone, PartialEq)]
pub struct MaxwellFoot {
    /// The foot's point in the base's frame, m.
    pub point_in_body_m: Vector,
    /// The same point at rest, world (the ground's end), m.
    pub anchor_m: Vector,
    /// The instantaneous stiffness `k∞ + Σ k_b` per world axis, N/m (the force `−k d` with the
    /// branches' releases `+k_b x_b`).
    pub spring_npm: [f64; 3],
    pub branches: Vec<FootBranch>,
    /// Each branch's update over the twin's step, and the step, s.
    coefficients: Vec<StepCoefficients>,
    step_s: f64,
    /// The deformation at the last step's end, world, m.
    deformation_m: Vector,
}

impl MaxwellFoot {
    /// A foot of the twin stepped at `step_s`.
    pub fn new(
        (point_in_body_m, anchor_m): (Vector, Vector),
        spring_npm: [f64; 3],
        branches: Vec<FootBranch>,
        step_s: f64,
    ) -> Self {
        let coefficients = branches
            .iter()
            .map(|b| StepCoefficients::new(b.relaxation_time_s, step_s))
            .collect();
        Self {
            point_in_body_m,
            anchor_m,
            spring_npm,
            branches,
            coefficients,
            step_s,
            deformation_m: Vector::ZERO,
        }
    }

    /// The deformation (base point − ground point), world.
    fn deformation(&self, base: &RigidBody) -> Vector {
        base.position() * self.point_in_body_m - self.anchor_m
    }

    /// The foot's force on the base for the coming step, and its point (see the module doc's
    /// timing).
    pub fn force_on(&self, base: &RigidBody) -> (Vector, Vector) {
        let d = self.deformation(base).to_array();
        let mut f: [f64; 3] = std::array::from_fn(|a| -self.spring_npm[a] * d[a]);
        for b in &self.branches {
            for (fa, (k, x)) in f.iter_mut().zip(b.stiffness_npm.iter().zip(b.damper_m)) {
                *fa += k * x;
            }
        }
        (
            Vector::from_array(f),
            base.position() * self.point_in_body_m,
        )
    }

    /// Advance the dampers over the step just taken (the base at its end).
    pub fn update(&mut self, base: &RigidBody) {
        let d1 = self.deformation(base);
        let (d0, d1a, h) = (self.deformation_m.to_array(), d1.to_array(), self.step_s);
        for (b, c) in self.branches.iter_mut().zip(&self.coefficients) {
            for a in 0..3 {
                let slope = (d1a[a] - d0[a]) / h;
                b.damper_m[a] =
                    c.decay * b.damper_m[a] + (1.0 - c.decay) * d0[a] + slope * c.ramp_s;
            }
        }
        self.deformation_m = d1;
    }
}
