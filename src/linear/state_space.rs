//! The first-order (state-space) form of a [`LinearModel`] (issue 12 item 7): `ẋ = A x + B w`,
//! `y = C x + D w`, continuous or discretised with a zero-order hold, with named inputs and
//! outputs, its frequency response and a discrete simulation.
//!
//! Owns: the choice of states and inputs, the output rows, the zero-order hold and the
//! evaluation of `C (sI − A)⁻¹ B + D`. Pure: nalgebra only; files are written by
//! [`crate::exchange`].
//!
//! Why the set-points enter as accelerations. The reduced equations are
//! `M z̈ + C ż + K z = Bk u + Bc u̇ + Bm ü + Bf f` (`Bk`, `Bc`, `Bm`: the model's
//! `input_stiffness`, `input_damping`, `input_mass` on the null-space basis; `f` hammer forces).
//! With the set-point displacement `u` as the input, an acceleration output is not proper: as
//! ω → ∞, `z → M⁻¹Bm u`, so `z̈ → −ω² M⁻¹Bm u` (the servo's acceleration feedforward moves the
//! nut and the base directly), and no D matrix can carry that. So the set-point accelerations
//! `a = ü` are the inputs, and `u`, `v = u̇` are states (two integrators per set-point: a
//! set-point displacement is the double integral of its acceleration).
//!
//! Change of state variable: `z = w + G u` with `G = K⁻¹Bk`, the quasi-static following of the
//! set-points. Substituting, the `K G u = Bk u` terms cancel exactly:
//! `M ẅ + C ẇ + K w = (Bc − C G) v + (Bm − M G) a + Bf f`. Why: with `z` itself as the state,
//! an acceleration output at 1 Hz is the small difference of two spring forces of order
//! `K u` (`u = a/ω²`), and the FRF lost nine digits there (measured 2e-9 relative against
//! [`super::frf`]); with `w` (the dynamic part) it keeps them. With `x = [w; ẇ; u; v]`,
//! `P = M⁻¹` and the inputs `[a; f]`:
//!
//! ```text
//! A = [ 0      I      0   0           ]     B = [ 0              0     ]
//!     [ −P K   −P C   0   P(Bc − C G) ]         [ P(Bm − M G)    P Bf  ]
//!     [ 0      0      0   I           ]         [ 0              0     ]
//!     [ 0      0      0   0           ]         [ I              0     ]
//! ```
//!
//! Outputs, for a row `r` on the full coordinates (`q = N z`, `R = r N`): a displacement is
//! `R w + R G u` (D = 0); an acceleration `R (ẅ + G a)` is `R` times the second block row of
//! `[A B]` plus `R G` on the set-point inputs, so `D = R P [Bm Bf]`: the direct feedthrough
//! of the set-point acceleration (the servo's feedforward) and of the hammer force. A spring
//! force `−k d − c ḋ` with `d = T N w + (T N G − D_s) u` (`D_s` the spring's input direction).
//! For the same set-point history the state-space acceleration response equals [`super::frf`]
//! divided by `−ω²` (tested to 1e-9).
//!
//! Integrators ([`super::Integrator`], a servo's integral action) append their states `y`:
//! `ẏ = R N (w + G u) − D u − Λ y` (rows `[R N, 0, R N G − D, 0, −Λ]` of A) and their force
//! `M⁻¹ F y` on the second block row; `G` stays `K⁻¹Bk` (any `G` is an exact change of
//! variable; this one keeps the low-frequency digits of the springs' part).
//!
//! Discretisation: zero-order hold on `w`, `[Ad Bd; 0 I] = exp([A B; 0 0] dt)` (nalgebra's
//! Padé matrix exponential); C and D unchanged.

use super::{LinearError, LinearModel};
use nalgebra::{Complex, DMatrix, DVector, Vector3};
use serde::Serialize;

/// A named signal with its SI unit.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Signal {
    pub name: String,
    pub unit: String,
}

impl Signal {
    pub fn new(name: impl Into<String>, unit: impl Into<String>) -> Self {
        Self {
            name: name.into(),
            unit: unit.into(),
        }
    }
}

/// A force input: `direction` (world, normalised before use) at `point_m` on `body`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ForceInput {
    pub signal: Signal,
    pub body: Option<usize>,
    pub point_m: Vector3<f64>,
    pub direction: Vector3<f64>,
}

/// What an output reads.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum Quantity {
    /// Acceleration of a row on the full coordinates (a point's axis, a rotation).
    Acceleration(Vec<f64>),
    /// Displacement (or rotation) of a row on the full coordinates.
    Displacement(Vec<f64>),
    /// Force of spring `spring` on its body 2 along joint axis `axis` (0–5), `−k d − c ḋ`
    /// with the damping the model was assembled with, and `−g y` of the integrators attributed
    /// to that spring's axis ([`super::SpringAxisGain`]: a servo loop's integral). The feet's
    /// Maxwell branches act on the base's coordinates for all feet at once and are attributed
    /// to no foot: a foot spring's output is its instantaneous spring alone.
    SpringForce { spring: usize, axis: usize },
}

/// One output.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Output {
    pub signal: Signal,
    pub quantity: Quantity,
}

/// What to build: the force inputs (after the set-point accelerations) and the outputs.
#[derive(Debug, Clone, PartialEq, Serialize, Default)]
pub struct StateSpaceSpec {
    pub forces: Vec<ForceInput>,
    pub outputs: Vec<Output>,
}

/// `ẋ = A x + B w, y = C x + D w` (continuous) or `x[k+1] = A x[k] + B w[k]` (discrete).
#[derive(Debug, Clone, PartialEq)]
pub struct StateSpace {
    pub a: DMatrix<f64>,
    pub b: DMatrix<f64>,
    pub c: DMatrix<f64>,
    pub d: DMatrix<f64>,
    pub inputs: Vec<Signal>,
    pub outputs: Vec<Signal>,
    /// Names of the states: `w1…` (the reduced coordinates minus their quasi-static following
    /// of the set-points), their rates, the set-points and their rates, the integrators.
    pub states: Vec<String>,
    /// Sampling period of a zero-order-hold discretisation, s; `None`: continuous.
    pub dt_s: Option<f64>,
}

/// Build the continuous state-space model (see the module doc).
pub fn state_space(model: &LinearModel, spec: &StateSpaceSpec) -> Result<StateSpace, LinearError> {
    let n = model.dof_r();
    let nu = model.input_stiffness.ncols();
    let nf = spec.forces.len();
    let s = &model.structure;
    let chol = model
        .mass_r
        .clone()
        .cholesky()
        .ok_or(LinearError::MassNotDefinite)?;
    let bt = model.basis.transpose();
    let mut bf = DMatrix::zeros(n, nf);
    for (j, f) in spec.forces.iter().enumerate() {
        let dir = f.direction.normalize();
        bf.set_column(j, &(&bt * s.point_force(f.body, &f.point_m, &dir)));
    }
    let minv = |m: &DMatrix<f64>| chol.solve(m);
    let (bk, bc, bm) = (
        &bt * &model.input_stiffness,
        &bt * &model.input_damping,
        &bt * &model.input_mass,
    );
    let g = model
        .stiffness_r
        .clone()
        .lu()
        .solve(&bk)
        .ok_or(LinearError::Singular { freq_hz: 0.0 })?;
    let mk = minv(&model.stiffness_r);
    let mc = minv(&model.damping_r);
    let mbc = minv(&(&bc - &model.damping_r * &g));
    let mbm = minv(&(&bm - &model.mass_r * &g));
    let mbf = minv(&bf);
    let p = model.integrator_count();
    let ns = 2 * n + 2 * nu + p;
    let mut a = DMatrix::zeros(ns, ns);
    a.view_mut((0, n), (n, n)).fill_with_identity();
    a.view_mut((n, 0), (n, n)).copy_from(&(-mk));
    a.view_mut((n, n), (n, n)).copy_from(&(-mc));
    a.view_mut((n, 2 * n + nu), (n, nu)).copy_from(&mbc);
    a.view_mut((2 * n, 2 * n + nu), (nu, nu))
        .fill_with_identity();
    if p > 0 {
        // ẏ = R N (w + G u) − D u − Λ y; its force F y on the w equation.
        let (fy, ty) = model.integrators_r();
        let y0 = 2 * n + 2 * nu;
        a.view_mut((n, y0), (n, p)).copy_from(&minv(&fy));
        a.view_mut((y0, 0), (p, n)).copy_from(&ty);
        a.view_mut((y0, 2 * n), (p, nu))
            .copy_from(&(&ty * &g - &model.integrator_input));
        for j in 0..p {
            a[(y0 + j, y0 + j)] = -model.integrator_leak[j];
        }
    }
    let mut b = DMatrix::zeros(ns, nu + nf);
    b.view_mut((n, 0), (n, nu)).copy_from(&mbm);
    b.view_mut((n, nu), (n, nf)).copy_from(&mbf);
    b.view_mut((2 * n + nu, 0), (nu, nu)).fill_with_identity();
    let ny = spec.outputs.len();
    let mut c = DMatrix::zeros(ny, ns);
    let mut d = DMatrix::zeros(ny, nu + nf);
    let full = s.dof();
    for (i, o) in spec.outputs.iter().enumerate() {
        match &o.quantity {
            Quantity::Acceleration(row) | Quantity::Displacement(row) if row.len() != full => {
                return Err(LinearError::BadOutputRow {
                    name: o.signal.name.clone(),
                    len: row.len(),
                    expected: full,
                });
            }
            Quantity::Acceleration(row) => {
                let rn = DMatrix::from_row_slice(1, full, row) * &model.basis;
                c.row_mut(i).copy_from(&(&rn * a.view((n, 0), (n, ns))));
                d.row_mut(i)
                    .copy_from(&(&rn * b.view((n, 0), (n, nu + nf))));
                let mut dset = d.view_mut((i, 0), (1, nu));
                dset += &rn * &g;
            }
            Quantity::Displacement(row) => {
                let rn = DMatrix::from_row_slice(1, full, row) * &model.basis;
                c.view_mut((i, 0), (1, n)).copy_from(&rn);
                c.view_mut((i, 2 * n), (1, nu)).copy_from(&(&rn * &g));
            }
            Quantity::SpringForce { spring, axis } => {
                let row = spring_force_row(model, &g, *spring, *axis).ok_or_else(|| {
                    LinearError::BadIndex {
                        name: o.signal.name.clone(),
                        index: *spring,
                        count: s.springs.len(),
                    }
                })?;
                c.row_mut(i).copy_from(&row);
            }
        }
    }
    let mut states: Vec<String> = (1..=n).map(|k| format!("w{k}")).collect();
    states.extend((1..=n).map(|k| format!("w{k} rate")));
    states.extend((1..=nu).map(|k| format!("set-point {k}")));
    states.extend((1..=nu).map(|k| format!("set-point {k} rate")));
    states.extend(s.integrators.iter().map(|i| format!("{} state", i.name)));
    let mut inputs: Vec<Signal> = (1..=nu)
        .map(|k| Signal::new(format!("set-point {k} acceleration"), "m/s^2"))
        .collect();
    inputs.extend(spec.forces.iter().map(|f| f.signal.clone()));
    Ok(StateSpace {
        a,
        b,
        c,
        d,
        inputs,
        outputs: spec.outputs.iter().map(|o| o.signal.clone()).collect(),
        states,
        dt_s: None,
    })
}

/// The state row of a spring's force `−k d − c ḋ − g y` on axis `axis` (`y` its integrators'
/// states on that axis), `d = T N w + (T N G − D_s) u`.
fn spring_force_row(
    model: &LinearModel,
    g: &DMatrix<f64>,
    spring: usize,
    axis: usize,
) -> Option<DMatrix<f64>> {
    let s = model.structure.springs.get(spring)?;
    if axis >= 6 {
        return None;
    }
    let (n, nu) = (model.dof_r(), g.ncols());
    let h = model.options.numerical_damping_step_s.unwrap_or(0.0);
    let (k, c) = (
        s.stiffness[axis],
        s.damping[axis] + s.numerical_stiffness[axis] * h,
    );
    let t = model.structure.relative_rows(s.body1, s.body2, &s.frame);
    let tn = t.rows(axis, 1) * &model.basis;
    let mut tu = &tn * g;
    if let Some(inp) = s.input
        && inp.index < nu
        && axis < 3
    {
        tu[(0, inp.index)] -= (s.frame.axes.transpose() * inp.direction)[axis];
    }
    let p = model.integrator_count();
    let mut row = DMatrix::zeros(1, 2 * n + 2 * nu + p);
    row.view_mut((0, 0), (1, n)).copy_from(&(&tn * -k));
    row.view_mut((0, n), (1, n)).copy_from(&(&tn * -c));
    row.view_mut((0, 2 * n), (1, nu)).copy_from(&(&tu * -k));
    row.view_mut((0, 2 * n + nu), (1, nu))
        .copy_from(&(&tu * -c));
    // The spring's integrators on this axis add their force `−g y`.
    for (j, i) in model.structure.integrators.iter().enumerate() {
        if let Some(o) = i.output
            && o.spring == spring
            && o.axis == axis
        {
            row[(0, 2 * n + 2 * nu + j)] = -o.gain;
        }
    }
    Some(row)
}

impl StateSpace {
    /// Zero-order-hold discretisation at `dt_s` (see the module doc).
    pub fn discretize_zoh(&self, dt_s: f64) -> Result<StateSpace, LinearError> {
        if !(dt_s.is_finite() && dt_s > 0.0) || self.dt_s.is_some() {
            return Err(LinearError::BadSamplingPeriod { dt_s });
        }
        let (ns, ni) = (self.a.nrows(), self.b.ncols());
        let mut m = DMatrix::zeros(ns + ni, ns + ni);
        m.view_mut((0, 0), (ns, ns)).copy_from(&(&self.a * dt_s));
        m.view_mut((0, ns), (ns, ni)).copy_from(&(&self.b * dt_s));
        let e = m.exp();
        Ok(StateSpace {
            a: e.view((0, 0), (ns, ns)).into_owned(),
            b: e.view((0, ns), (ns, ni)).into_owned(),
            dt_s: Some(dt_s),
            ..self.clone()
        })
    }

    /// `C (sI − A)⁻¹ B + D` at each frequency, `s = jω` (continuous) or `s = e^{jω dt}`
    /// (discrete): `[freq][output][input]`.
    pub fn freq_response(
        &self,
        freq_hz: &[f64],
    ) -> Result<Vec<DMatrix<Complex<f64>>>, LinearError> {
        let cx = |m: &DMatrix<f64>| m.map(|v| Complex::new(v, 0.0));
        let (a, b, c, d) = (cx(&self.a), cx(&self.b), cx(&self.c), cx(&self.d));
        let ns = a.nrows();
        freq_hz
            .iter()
            .map(|&f| {
                let w = std::f64::consts::TAU * f;
                let s = match self.dt_s {
                    None => Complex::new(0.0, w),
                    Some(dt) => Complex::from_polar(1.0, w * dt),
                };
                let mut z = -a.clone();
                for i in 0..ns {
                    z[(i, i)] += s;
                }
                let x = z
                    .lu()
                    .solve(&b)
                    .ok_or(LinearError::Singular { freq_hz: f })?;
                Ok(&c * x + &d)
            })
            .collect()
    }

    /// Simulate a discrete model from rest: `inputs[k]` is `w[k]`; returns `y[k]`.
    pub fn simulate(&self, inputs: &[DVector<f64>]) -> Result<Vec<DVector<f64>>, LinearError> {
        if self.dt_s.is_none() {
            return Err(LinearError::BadSamplingPeriod { dt_s: 0.0 });
        }
        let mut x = DVector::zeros(self.a.nrows());
        let mut out = Vec::with_capacity(inputs.len());
        for w in inputs {
            if w.len() != self.b.ncols() {
                return Err(LinearError::BadInputLength {
                    len: w.len(),
                    expected: self.b.ncols(),
                });
            }
            out.push(&self.c * &x + &self.d * w);
            x = &self.a * &x + &self.b * w;
        }
        Ok(out)
    }
}
