//! Exact time discretisation of a [`LinearModel`] driven by its displacement inputs (issue 13
//! item 3, the linear plant's integrator).
//!
//! The reduced model is `M z̈ + C ż + K z = Bk u + Bc u̇ + Bm ü` (`Bk = Nᵀ input_stiffness`, …).
//! The input's acceleration enters the forces directly (a servo's acceleration feedforward), so
//! `[z, ż]` is not a state driven by `u` alone. A change of state variable removes the input
//! derivatives from the state equation (the observable realisation of a proper transfer):
//!
//! ```text
//! Em = M⁻¹ Bm,   G = M⁻¹ (Bc − C Em),   H = M⁻¹ (Bk − K Em − C G)
//! y = z − Em u,  v = ẏ − G u,            ξ = [y; v]
//! ξ̇ = A ξ + B u,  A = [0 I; −M⁻¹K −M⁻¹C],  B = [G; H]
//! z = y + Em u,  ż = v + G u + Em u̇,    z̈ = A₂ ξ + H u + G u̇ + Em ü   (A₂: A's lower rows)
//! ```
//!
//! (substitute: `ẏ = ż − Em u̇ = v + G u` and `v̇ = z̈ − Em ü − G u̇ = −M⁻¹K y − M⁻¹C v + H u`.)
//!
//! Integrators ([`super::Integrator`]: `ι̇ = R z − D u − Λ ι`, force `F ι`) append their states:
//! `ξ = [y; v; ι]`, `v̇ += M⁻¹F ι`, `ι̇ = R y − Λ ι + (R Em − D) u`; their input row of B is
//! `R Em − D`.
//!
//! Hold: over each step `[0, h]` the input is the quintic Hermite through `u, u̇, ü` at both
//! ends, so u, u̇ and ü are one consistent function (the outputs' feedthrough uses the same
//! samples). For a polynomial input `u(s) = Σ cⱼ sʲ/j!` the response is exact:
//! `ξ(h) = e^{Ah} ξ(0) + Σⱼ Γⱼ cⱼ`, `Γⱼ = ∫₀ʰ e^{A(h−s)} B sʲ/j! ds`, read off the exponential of
//! the augmented matrix `[[A, B, 0, …], [0, 0, I, …], …, [0 … 0]]·h` (the input and its five
//! derivatives as extra states: Van Loan's construction). The Hermite coefficients are linear in
//! the end samples, so the step is `ξ₊ = Φ ξ + P₀ s₀ + P₁ s₁` with `s = [u; u̇; ü]`.
//!
//! Owns: that realisation, Φ, P₀, P₁ and the output maps (any rows on the full coordinates, as
//! position, velocity or acceleration, as rows on `[ξ; s]`). Pure: nalgebra only (its `exp` is
//! Higham's scaling-and-squaring Padé approximant; matrices here are ≤ ~100 wide).

use super::{LinearError, LinearModel};
use nalgebra::{DMatrix, DVector};

/// Input samples per instant: u, u̇, ü of every input, stacked `[u; u̇; ü]`.
pub fn sample_len(inputs: usize) -> usize {
    3 * inputs
}

/// Rows on the state ξ and on the input sample s = [u; u̇; ü]: an output `y = X ξ + S s`.
#[derive(Debug, Clone, PartialEq)]
pub struct OutputMap {
    pub state: DMatrix<f64>,
    pub input: DMatrix<f64>,
}

impl OutputMap {
    /// Stack maps row-wise.
    pub fn stack(maps: &[OutputMap]) -> OutputMap {
        let rows: usize = maps.iter().map(|m| m.state.nrows()).sum();
        let (ns, ni) = maps
            .first()
            .map_or((0, 0), |m| (m.state.ncols(), m.input.ncols()));
        let mut out = OutputMap {
            state: DMatrix::zeros(rows, ns),
            input: DMatrix::zeros(rows, ni),
        };
        let mut r = 0;
        for m in maps {
            let k = m.state.nrows();
            out.state.rows_mut(r, k).copy_from(&m.state);
            out.input.rows_mut(r, k).copy_from(&m.input);
            r += k;
        }
        out
    }

    /// `y = X ξ + S s` into `out` (no allocation).
    pub fn eval_into(&self, xi: &DVector<f64>, s: &DVector<f64>, out: &mut DVector<f64>) {
        out.gemv(1.0, &self.state, xi, 0.0);
        out.gemv(1.0, &self.input, s, 1.0);
    }
}

/// The exactly discretised model at step `h` (see the module doc).
#[derive(Debug, Clone)]
pub struct DiscreteModel {
    pub step_s: f64,
    pub inputs: usize,
    /// Reduced coordinate count n (the state has 2n + the integrators).
    pub dof_r: usize,
    /// Integrator count p.
    pub integrators: usize,
    pub phi: DMatrix<f64>,
    pub p0: DMatrix<f64>,
    pub p1: DMatrix<f64>,
    /// Null-space basis (full × reduced), `Em`, `G`, `H`, and `A₂` (n × 2n).
    basis: DMatrix<f64>,
    em: DMatrix<f64>,
    g: DMatrix<f64>,
    h: DMatrix<f64>,
    a2: DMatrix<f64>,
}

/// Matrix of the quintic Hermite on τ ∈ [0, 1]: normalised end samples
/// `[u₀, h u̇₀, h² ü₀, u₁, h u̇₁, h² ü₁]` ↦ monomial coefficients `b₀ … b₅` of `Σ bⱼ τʲ`.
fn hermite_coefficients() -> nalgebra::SMatrix<f64, 6, 6> {
    // Row r: the end condition as a linear form of b (value, first, second derivative at 0, 1).
    let mut e = nalgebra::SMatrix::<f64, 6, 6>::zeros();
    for j in 0..6 {
        let jf = j as f64;
        e[(0, j)] = if j == 0 { 1.0 } else { 0.0 };
        e[(1, j)] = if j == 1 { 1.0 } else { 0.0 };
        e[(2, j)] = if j == 2 { 2.0 } else { 0.0 };
        e[(3, j)] = 1.0;
        e[(4, j)] = jf;
        e[(5, j)] = jf * (jf - 1.0);
    }
    e.try_inverse()
        .expect("the six end conditions of a quintic are independent")
}

impl DiscreteModel {
    /// Discretise `model` at step `step_s` (> 0).
    pub fn new(model: &LinearModel, step_s: f64) -> Result<Self, LinearError> {
        if !(step_s.is_finite() && step_s > 0.0) {
            return Err(LinearError::BadStep { step_s });
        }
        let n = model.dof_r();
        let m = model.input_stiffness.ncols();
        let bt = model.basis.transpose();
        let chol = model
            .mass_r
            .clone()
            .cholesky()
            .ok_or(LinearError::MassNotDefinite)?;
        let bk = &bt * &model.input_stiffness;
        let bc = &bt * &model.input_damping;
        let bm = &bt * &model.input_mass;
        let em = chol.solve(&bm);
        let g = chol.solve(&(&bc - &model.damping_r * &em));
        let h = chol.solve(&(&bk - &model.stiffness_r * &em - &model.damping_r * &g));
        // The same state matrix as the modes' (`[y; v; ι]` has `[z; ż; y]`'s dynamics).
        let a = super::modes::state_matrix(model, &chol);
        let (p, ns) = (model.integrator_count(), a.nrows());
        let (_, ty) = model.integrators_r();
        let a2 = a.rows(n, n).into_owned();
        // Augmented matrix: state, then the input and its derivatives 0..=5 (6 blocks of m).
        let na = ns + 6 * m;
        let mut z = DMatrix::zeros(na, na);
        z.view_mut((0, 0), (ns, ns)).copy_from(&a);
        z.view_mut((0, ns), (n, m)).copy_from(&g);
        z.view_mut((n, ns), (n, m)).copy_from(&h);
        if p > 0 {
            z.view_mut((2 * n, ns), (p, m))
                .copy_from(&(&ty * &em - &model.integrator_input));
        }
        for j in 0..5 {
            z.view_mut((ns + j * m, ns + (j + 1) * m), (m, m))
                .fill_with_identity();
        }
        let ez = (z * step_s).exp();
        let phi = ez.view((0, 0), (ns, ns)).into_owned();
        // Γⱼ multiplies cⱼ = u⁽ʲ⁾(0) = j! bⱼ / hʲ; b = Hc · normalised end samples.
        let hc = hermite_coefficients();
        let mut p0 = DMatrix::zeros(ns, 3 * m);
        let mut p1 = DMatrix::zeros(ns, 3 * m);
        let mut fact = 1.0;
        for j in 0..6 {
            if j > 0 {
                fact *= j as f64;
            }
            let gamma = ez.view((0, ns + j * m), (ns, m));
            let scale_c = fact / step_s.powi(j as i32);
            for d in 0..3 {
                // End sample d (u, u̇, ü) enters normalised by h^d.
                let w0 = hc[(j, d)] * step_s.powi(d as i32) * scale_c;
                let w1 = hc[(j, 3 + d)] * step_s.powi(d as i32) * scale_c;
                for i in 0..m {
                    let mut c0 = p0.column_mut(d * m + i);
                    c0.axpy(w0, &gamma.column(i), 1.0);
                    let mut c1 = p1.column_mut(d * m + i);
                    c1.axpy(w1, &gamma.column(i), 1.0);
                }
            }
        }
        Ok(Self {
            step_s,
            inputs: m,
            dof_r: n,
            integrators: p,
            phi,
            p0,
            p1,
            basis: model.basis.clone(),
            em,
            g,
            h,
            a2,
        })
    }

    /// State length (2n + p).
    pub fn state_len(&self) -> usize {
        2 * self.dof_r + self.integrators
    }

    /// One step: `x ← Φ x + P₀ s₀ + P₁ s₁` (`tmp` is scratch of the state's length).
    pub fn step(
        &self,
        x: &mut DVector<f64>,
        s0: &DVector<f64>,
        s1: &DVector<f64>,
        tmp: &mut DVector<f64>,
    ) {
        tmp.gemv(1.0, &self.phi, x, 0.0);
        tmp.gemv(1.0, &self.p0, s0, 1.0);
        tmp.gemv(1.0, &self.p1, s1, 1.0);
        std::mem::swap(x, tmp);
    }

    /// The state of the full-coordinate displacement `q` and integrator states `iota` at rest
    /// with inputs `u` (u̇ = ü = 0; [`LinearModel::static_state`]): `y = z − Em u`,
    /// `v = −G u`, `z = Nᵀ q`.
    pub fn state_at_rest(&self, q: &DVector<f64>, iota: &DVector<f64>, u: &[f64]) -> DVector<f64> {
        let n = self.dof_r;
        let u = DVector::from_row_slice(u);
        let z = self.basis.transpose() * q;
        let mut x = DVector::zeros(self.state_len());
        x.rows_mut(0, n).copy_from(&(z - &self.em * &u));
        x.rows_mut(n, n).copy_from(&(-(&self.g * &u)));
        x.rows_mut(2 * n, self.integrators).copy_from(iota);
        x
    }

    fn empty(&self, rows: usize) -> OutputMap {
        OutputMap {
            state: DMatrix::zeros(rows, self.state_len()),
            input: DMatrix::zeros(rows, 3 * self.inputs),
        }
    }

    /// `r q` (rows `r` on the full coordinates) as an output map.
    pub fn position(&self, r: &DMatrix<f64>) -> OutputMap {
        let (n, m) = (self.dof_r, self.inputs);
        let rn = r * &self.basis;
        let mut o = self.empty(r.nrows());
        o.state.columns_mut(0, n).copy_from(&rn);
        o.input.columns_mut(0, m).copy_from(&(&rn * &self.em));
        o
    }

    /// `r q̇` as an output map.
    pub fn velocity(&self, r: &DMatrix<f64>) -> OutputMap {
        let (n, m) = (self.dof_r, self.inputs);
        let rn = r * &self.basis;
        let mut o = self.empty(r.nrows());
        o.state.columns_mut(n, n).copy_from(&rn);
        o.input.columns_mut(0, m).copy_from(&(&rn * &self.g));
        o.input.columns_mut(m, m).copy_from(&(&rn * &self.em));
        o
    }

    /// `r q̈` as an output map.
    pub fn acceleration(&self, r: &DMatrix<f64>) -> OutputMap {
        let m = self.inputs;
        let rn = r * &self.basis;
        let mut o = self.empty(r.nrows());
        o.state.copy_from(&(&rn * &self.a2));
        o.input.columns_mut(0, m).copy_from(&(&rn * &self.h));
        o.input.columns_mut(m, m).copy_from(&(&rn * &self.g));
        o.input.columns_mut(2 * m, m).copy_from(&(&rn * &self.em));
        o
    }

    /// Rows acting on the input sample only (`r_u u + r_v u̇`).
    pub fn input_terms(&self, r_u: &DMatrix<f64>, r_v: &DMatrix<f64>) -> OutputMap {
        let m = self.inputs;
        let mut o = self.empty(r_u.nrows());
        o.input.columns_mut(0, m).copy_from(r_u);
        o.input.columns_mut(m, m).copy_from(r_v);
        o
    }

    /// Full-coordinate displacement `q = N (y + Em u)`.
    pub fn full_displacement(&self, x: &DVector<f64>, u: &[f64]) -> DVector<f64> {
        let n = self.dof_r;
        let u = DVector::from_row_slice(u);
        &self.basis * (x.rows(0, n) + &self.em * u)
    }
}

impl std::ops::Add for OutputMap {
    type Output = OutputMap;
    fn add(self, o: OutputMap) -> OutputMap {
        OutputMap {
            state: self.state + o.state,
            input: self.input + o.input,
        }
    }
}
