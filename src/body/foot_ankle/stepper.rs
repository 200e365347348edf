//! Exact discrete-time stepper of the linear foot-ankle model, driven by the ground (platform)
//! vertical motion and returning the ground contact force — the piece a time-stepping coupling
//! with the platform simulation plugs into (issue 5 item 6).
//!
//! Eq 4.10 in state-space form, `x = [v_dof; v̇_dof]` (deviations from static equilibrium),
//! input `u = [y_in, ẏ_in, ÿ_in]`:
//! `ẋ = A x + B u`, `A = [[0, I], [−M_FF⁻¹K_FF, −M_FF⁻¹C_FF]]`,
//! `B = [[0], [−M_FF⁻¹K_FC, −M_FF⁻¹C_FC, −M_FF⁻¹M_FC]]`.
//! The input is taken as linear within a step (first-order hold) and the step is integrated
//! **exactly** with the matrix exponential of Van Loan's augmented matrix
//! `exp([[A h, B h, 0], [0, 0, I], [0, 0, 0]])`, so the scheme is unconditionally stable and the
//! very stiff modes (damping up to 3.4e6 N·m·s/rad on inertias of 1e-5 kg·m²) decay as they
//! should instead of ringing. Per step the cost is one 14 × 20 matrix–vector product.

use nalgebra::{DMatrix, DVector};

use super::{FootAnkleModel, GROUND_ELEMENTS, N_FREE};

/// Errors of building a stepper.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum StepperError {
    #[error("time step {dt_s} s must be finite and > 0")]
    BadTimeStep { dt_s: f64 },
    #[error(
        "the stepper does not model insoles (their massless node has no inertia to step); build the model without one"
    )]
    InsoleUnsupported,
    #[error("the mass matrix of the free coordinates is singular")]
    SingularMass,
    #[error("the discretisation produced non-finite values (time step {dt_s} s)")]
    NonFinite { dt_s: f64 },
}

/// Vertical motion of the ground (platform contact point) at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct GroundMotion {
    /// Displacement from the static position, m (up positive).
    pub disp_m: f64,
    pub vel_m_per_s: f64,
    pub acc_m_per_s2: f64,
}

/// Result of one step (values at the end of the step).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepOutput {
    /// Upward force of the ground on the foot, dynamic part (the static weight excluded), N.
    /// The platform receives the opposite.
    pub contact_force_n: f64,
    /// The same, split over the ground elements e (heel), f (forefoot), g (toe tip), N.
    pub element_forces_n: [f64; 3],
    /// Displacements y1..y5 of eqs 4.12–4.16 from static equilibrium, m.
    pub outputs_m: [f64; 5],
}

/// The stepper (see the module doc).
#[derive(Debug, Clone)]
pub struct FootAnkleStepper {
    dt_s: f64,
    phi: DMatrix<f64>,
    gamma_u: DMatrix<f64>,
    gamma_du: DMatrix<f64>,
    x: DVector<f64>,
    u_prev: DVector<f64>,
    /// Ground elements' Jacobian rows over the free coordinates and their y_in coefficients.
    ground_rows: [(DVector<f64>, f64); 3],
    ground_k: [f64; 3],
    ground_c: [f64; 3],
    output_rows: [DVector<f64>; 5],
    static_weight_n: f64,
}

impl FootAnkleStepper {
    /// Discretise `model` with time step `dt_s`. Starts at rest at static equilibrium with the
    /// ground at zero.
    pub fn new(model: &FootAnkleModel, dt_s: f64) -> Result<Self, StepperError> {
        if !dt_s.is_finite() || dt_s <= 0.0 {
            return Err(StepperError::BadTimeStep { dt_s });
        }
        if model.options.insole.is_some() {
            return Err(StepperError::InsoleUnsupported);
        }
        let p = model.partition();
        let m_inv = p.m_ff.try_inverse().ok_or(StepperError::SingularMass)?;
        let n = N_FREE;
        let ns = 2 * n;
        let na = ns + 6;
        let mut aug = DMatrix::<f64>::zeros(na, na);
        let mk = -(m_inv * p.k_ff);
        let mc = -(m_inv * p.c_ff);
        let bk = -(m_inv * p.k_fc);
        let bc = -(m_inv * p.c_fc);
        let bm = -(m_inv * p.m_fc);
        for i in 0..n {
            aug[(i, n + i)] = dt_s;
            for j in 0..n {
                aug[(n + i, j)] = mk[(i, j)] * dt_s;
                aug[(n + i, n + j)] = mc[(i, j)] * dt_s;
            }
            aug[(n + i, ns)] = bk[i] * dt_s;
            aug[(n + i, ns + 1)] = bc[i] * dt_s;
            aug[(n + i, ns + 2)] = bm[i] * dt_s;
        }
        for k in 0..3 {
            // d/dt u = Δu / h, so (u, Δu) block of A·h is the identity.
            aug[(ns + k, ns + 3 + k)] = 1.0;
        }
        let e = aug.exp();
        if e.iter().any(|v| !v.is_finite()) {
            return Err(StepperError::NonFinite { dt_s });
        }
        let phi = e.view((0, 0), (ns, ns)).into_owned();
        let gamma_u = e.view((0, ns), (ns, 3)).into_owned();
        let gamma_du = e.view((0, ns + 3), (ns, 3)).into_owned();
        let ks = model.elements.stiffness();
        let cs = model.elements.damping();
        let ground_rows = GROUND_ELEMENTS.map(|el| {
            let j = model.element_jacobian(el);
            (
                DVector::from_iterator(n, j.iter().take(n).copied()),
                j[super::geometry::Y_IN],
            )
        });
        let output_rows = std::array::from_fn(|k| {
            DVector::from_iterator(n, model.output_row(k).iter().take(n).copied())
        });
        Ok(FootAnkleStepper {
            dt_s,
            phi,
            gamma_u,
            gamma_du,
            x: DVector::zeros(ns),
            u_prev: DVector::zeros(3),
            ground_rows,
            ground_k: GROUND_ELEMENTS.map(|el| ks[el]),
            ground_c: GROUND_ELEMENTS.map(|el| cs[el]),
            output_rows,
            static_weight_n: model.static_mass_kg() * model.config.body.gravity_m_per_s2,
        })
    }

    /// Time step, s.
    pub fn dt_s(&self) -> f64 {
        self.dt_s
    }

    /// Weight carried by the ground at rest, N (add to [`StepOutput::contact_force_n`] for the
    /// total force on the platform).
    pub fn static_weight_n(&self) -> f64 {
        self.static_weight_n
    }

    /// Back to rest at static equilibrium with the ground at zero.
    pub fn reset(&mut self) {
        self.x.fill(0.0);
        self.u_prev.fill(0.0);
    }

    /// State `[v_dof; v̇_dof]` (deviations from equilibrium; m, rad, m/s, rad/s).
    pub fn state(&self) -> &DVector<f64> {
        &self.x
    }

    /// Set the state and the ground motion it corresponds to (e.g. a steady state from the FRF).
    pub fn set_state(&mut self, x: &[f64; 2 * N_FREE], ground: GroundMotion) {
        self.x = DVector::from_column_slice(x);
        self.u_prev =
            DVector::from_column_slice(&[ground.disp_m, ground.vel_m_per_s, ground.acc_m_per_s2]);
    }

    /// Advance one step to the instant where the ground motion is `ground` (the ground is taken
    /// as linear between the previous call's values and these).
    pub fn step(&mut self, ground: GroundMotion) -> StepOutput {
        let u =
            DVector::from_column_slice(&[ground.disp_m, ground.vel_m_per_s, ground.acc_m_per_s2]);
        let du = &u - &self.u_prev;
        self.x = &self.phi * &self.x + &self.gamma_u * &self.u_prev + &self.gamma_du * du;
        self.u_prev = u;
        self.output(ground)
    }

    fn output(&self, ground: GroundMotion) -> StepOutput {
        let n = N_FREE;
        let q = self.x.rows(0, n);
        let qd = self.x.rows(n, n);
        let mut element_forces_n = [0.0; 3];
        for (slot, (row, yin)) in self.ground_rows.iter().enumerate() {
            let d = row.dot(&q) + yin * ground.disp_m;
            let dd = row.dot(&qd) + yin * ground.vel_m_per_s;
            // Upward on the foot: −(k Δ + c Δ̇) (compression pushes up).
            element_forces_n[slot] = -(self.ground_k[slot] * d + self.ground_c[slot] * dd);
        }
        StepOutput {
            contact_force_n: element_forces_n.iter().sum(),
            element_forces_n,
            outputs_m: std::array::from_fn(|k| self.output_rows[k].dot(&q)),
        }
    }
}
