//! Linear structural model of a set of rigid bodies joined by 6-DOF spring-dampers and ideal
//! joints (issue 12 item 2): assembly of M, C, K in the bodies' small-motion coordinates,
//! elimination of the ideal joints, undamped modes, damped poles, strain-energy shares and FRFs;
//! its first-order (state-space) form in [`state_space`] (issue 12 item 7).
//!
//! Owns: the small-motion kinematics of a joint between two bodies, the assembly, the
//! null-space reduction, the eigen-analysis and the frequency-response solve. Pure: takes plain
//! data ([`Structure`]) and uses nalgebra only; [`crate::sim::linear`] builds that data from the
//! rapier twin.
//!
//! Coordinates: for each body, the translation of its centre of mass and a small rotation
//! vector, both in world axes (6 per body). A joint frame (anchor point and axes, world) relates
//! the two bodies: the relative displacement in the joint frame is `d = T q` with
//! `T = T₂ − T₁`, `Tᵢ = [Fᵀ, −Fᵀ[rᵢ]×; 0, Fᵀ]`, `rᵢ` the anchor relative to body i's CoM and `F`
//! the joint axes. A spring adds `Tᵀ k T` to K and `Tᵀ c T` to C; an ideal joint's locked axes
//! are rows of the constraint matrix `G q = 0`, eliminated by an orthonormal basis N of its null
//! space (`q = N z`, from the SVD of `GᵀG`). Gravity's geometric stiffness (preload of the
//! springs at the static sag) is neglected: the sag is micrometres to a millimetre, the loads a
//! few kN, so its terms are orders below the springs' (an assumption, not measured).
//!
//! Damping: the springs' physical damping, plus optionally the force-based motor's numerical
//! part `k h` (rapier: f = −k x − (c + k h) v, so ζ_num = π f h) to compare with a simulation
//! at step h.

mod discrete;
mod modes;
pub mod state_space;
pub use discrete::{DiscreteModel, OutputMap, sample_len};
pub use modes::{Mode, ModeLabel, SHAPE_RADIUS_M, TEMPLATES, frf, modes};
pub use state_space::{StateSpace, StateSpaceSpec, state_space};

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use serde::Serialize;
use thiserror::Error;

/// Errors of the linear model.
#[derive(Debug, Error)]
pub enum LinearError {
    #[error("body `{name}`: mass {mass_kg} kg and inertia must be finite and > 0")]
    BadBody { name: String, mass_kg: f64 },
    #[error("spring `{name}`: inertance {inertance:?} must be finite and ≥ 0 on every axis")]
    BadInertance { name: String, inertance: [f64; 6] },
    #[error("element `{name}` refers to body {index}, but there are {count} bodies")]
    BadIndex {
        name: String,
        index: usize,
        count: usize,
    },
    #[error("the constrained mass matrix is not positive definite (a body without mass moves)")]
    MassNotDefinite,
    #[error("the structure has no degree of freedom left after the constraints")]
    NoFreedom,
    #[error(
        "the constraints' null space is inaccurate: |G N| {residual:.1e} of |G| (limit 1e-5), |NᵀN − I| {orthogonality:.1e} (limit 1e-9)"
    )]
    NullSpaceInaccurate { residual: f64, orthogonality: f64 },
    #[error("frequency grid value {freq_hz} Hz at line {line} must be finite, ≥ 0 and increasing")]
    BadFrequency { freq_hz: f64, line: usize },
    #[error("time step {step_s} s must be finite and > 0")]
    BadStep { step_s: f64 },
    #[error("integrator `{name}`: {field} {found}, expected {expected}")]
    BadIntegrator {
        name: String,
        field: &'static str,
        found: String,
        expected: String,
    },
    #[error("the dynamic stiffness is singular at {freq_hz} Hz")]
    Singular { freq_hz: f64 },
    #[error("output `{name}`: row of {len} values, expected {expected} (the full coordinates)")]
    BadOutputRow {
        name: String,
        len: usize,
        expected: usize,
    },
    #[error("sampling period {dt_s} s: must be finite and > 0, on a continuous model")]
    BadSamplingPeriod { dt_s: f64 },
    #[error("input sample of {len} values, expected {expected}")]
    BadInputLength { len: usize, expected: usize },
}

/// A rigid body: mass, CoM and inertia about the CoM, world axes, at the reference pose.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Body {
    pub name: String,
    pub mass_kg: f64,
    pub com_m: Vector3<f64>,
    pub inertia_kgm2: Matrix3<f64>,
}

/// A joint frame at the reference pose: anchor point and axes (columns: joint x, y, z), world.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct JointFrame {
    pub anchor_m: Vector3<f64>,
    pub axes: Matrix3<f64>,
}

/// A prescribed displacement of a spring's body-1 end: that end moves by `u · direction`
/// (world) on top of body 1's motion. The drive set-points enter this way.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SpringInput {
    pub index: usize,
    pub direction: Vector3<f64>,
}

/// A 6-DOF spring-damper between two bodies (`None` = the ground).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Spring {
    pub name: String,
    pub body1: Option<usize>,
    pub body2: Option<usize>,
    pub frame: JointFrame,
    /// Per joint axis (x, y, z linear, N/m; rotations N·m/rad).
    pub stiffness: [f64; 6],
    /// Per joint axis, N·s/m and N·m·s/rad.
    pub damping: [f64; 6],
    /// The stiffness that sets the integrator's numerical damping `k h` (rapier's stated motor
    /// stiffness, which may differ from the acting one: see `sim::linear`).
    pub numerical_stiffness: [f64; 6],
    pub input: Option<SpringInput>,
    /// Feedforward inertia of the input, kg: the input's acceleration ü adds a force `m ü`
    /// along the input direction on body 2 and `−m ü` on body 1 (a servo's acceleration
    /// feedforward acting between its stator and its mover).
    pub input_inertia_kg: f64,
    /// Per joint axis an inerter, kg (linear) and kg·m² (rotations): a force `−b (a₂ − a₁)`
    /// on the relative acceleration along the axis, i.e. `Tᵀ B T` added to the mass matrix (a
    /// servo rotor's inertia, which belongs to the nut's motion relative to the stator).
    pub inertance: [f64; 6],
    /// When set, the force of this spring on body 1 is carried by this body instead (at the
    /// same anchor): a servo with load feedforward cancels the spring's force on its mover and
    /// passes it to its stator. This makes K and C non-symmetric.
    pub reroute_body1: Option<Reroute>,
}

/// A first-order internal state (a servo's integral action, a Maxwell element's damper): `ẏ =
/// d − λ y` with `d = r q − D u` a deformation (a row on the full coordinates less an input
/// part), and a generalised force `F y` on the structure. `λ = 0` is a pure integrator (a PI
/// servo: `y = ∫ d dt`, `d` the loop's spring deformation `−e`, `F = −g` on that axis); a leak
/// `λ > 0` is a relaxation (a Maxwell branch `k_b` + `c_b`: its spring `k_b` in a spring of the
/// structure, its damper's displacement `λ y`, `λ = k_b/c_b`, and `F = λ k_b` on its axis).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Integrator {
    pub name: String,
    /// `r`, on the full coordinates.
    pub deformation_row: Vec<f64>,
    /// `D`, one value per input.
    pub input_row: Vec<f64>,
    /// `F`, the generalised force per unit state (full coordinates).
    pub force: Vec<f64>,
    /// `λ`, 1/s (≥ 0).
    pub leak_per_s: f64,
    /// The spring axis whose force output includes `−gain · y` (a servo loop's integral
    /// force), if any.
    pub output: Option<SpringAxisGain>,
}

/// A spring's axis and the gain of an [`Integrator`] acting on it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SpringAxisGain {
    pub spring: usize,
    pub axis: usize,
    pub gain: f64,
}

/// The body that carries a spring's body-1 force (`None` = the ground).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Reroute {
    pub body: Option<usize>,
}

/// An ideal joint: its locked axes (x, y, z linear, then rotations) hold the relative motion
/// at zero.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Constraint {
    pub name: String,
    pub body1: Option<usize>,
    pub body2: Option<usize>,
    pub frame: JointFrame,
    pub locked: [bool; 6],
}

/// A point whose motion is read (or where a force is applied): `body`, point, world.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Point {
    pub name: String,
    pub body: Option<usize>,
    pub point_m: Vector3<f64>,
}

/// The plain description the model is assembled from.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Structure {
    pub bodies: Vec<Body>,
    pub springs: Vec<Spring>,
    pub constraints: Vec<Constraint>,
    /// First-order states (the servo loops' integrals on their springs' axes, the feet's
    /// Maxwell branches on the base's coordinates).
    pub integrators: Vec<Integrator>,
    /// Number of displacement inputs (the largest `SpringInput::index` + 1 at most).
    pub input_count: usize,
    /// The platform's reference point (TCP) and the structure's (base CoM) for the 12 rigid-body
    /// coordinates; `None` body = the ground (the coordinates read 0).
    pub platform: Point,
    pub structure: Point,
}

/// Assembly options.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct LinearOptions {
    /// Add the force-based motor's numerical damping `k h` for this step h, s.
    pub numerical_damping_step_s: Option<f64>,
}

/// The assembled model: full matrices on the 6·bodies coordinates, the null-space basis and
/// the reduced matrices.
#[derive(Debug, Clone)]
pub struct LinearModel {
    pub structure: Structure,
    pub options: LinearOptions,
    pub mass: DMatrix<f64>,
    pub stiffness: DMatrix<f64>,
    pub damping: DMatrix<f64>,
    /// Null-space basis of the constraints, columns orthonormal (full × reduced).
    pub basis: DMatrix<f64>,
    pub mass_r: DMatrix<f64>,
    pub stiffness_r: DMatrix<f64>,
    pub damping_r: DMatrix<f64>,
    /// Generalised force per unit input displacement (full coordinates × inputs), per unit
    /// input velocity and per unit input acceleration.
    pub input_stiffness: DMatrix<f64>,
    pub input_damping: DMatrix<f64>,
    pub input_mass: DMatrix<f64>,
    /// Whether K and C are symmetric (no rerouted spring).
    pub symmetric: bool,
    /// The integrators (see [`Integrator`]): generalised force per unit state (full × p),
    /// the deformation rows `d = R q − D u` (p × full) and their input part `D` (p × inputs),
    /// and the leaks λ (p).
    pub integrator_force: DMatrix<f64>,
    pub integrator_rows: DMatrix<f64>,
    pub integrator_input: DMatrix<f64>,
    pub integrator_leak: DVector<f64>,
    /// The 12 rigid-body coordinates (platform TCP translation and rotation, structure
    /// translation and rotation) as rows on the full coordinates.
    pub coordinates: DMatrix<f64>,
}

/// Skew matrix `[v]×`.
fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

impl Structure {
    fn check(&self) -> Result<(), LinearError> {
        for s in &self.springs {
            if !s.inertance.iter().all(|b| b.is_finite() && *b >= 0.0) {
                return Err(LinearError::BadInertance {
                    name: s.name.clone(),
                    inertance: s.inertance,
                });
            }
        }
        for i in &self.integrators {
            self.check_integrator(i)?;
        }
        for b in &self.bodies {
            let ok = b.mass_kg.is_finite()
                && b.mass_kg > 0.0
                && b.inertia_kgm2.iter().all(|v| v.is_finite())
                && b.inertia_kgm2.symmetric_eigenvalues().min() > 0.0;
            if !ok {
                return Err(LinearError::BadBody {
                    name: b.name.clone(),
                    mass_kg: b.mass_kg,
                });
            }
        }
        let n = self.bodies.len();
        let ends = self
            .springs
            .iter()
            .map(|s| (&s.name, [s.body1, s.body2]))
            .chain(
                self.constraints
                    .iter()
                    .map(|c| (&c.name, [c.body1, c.body2])),
            )
            .chain([&self.platform, &self.structure].map(|p| (&p.name, [p.body, None])));
        for (name, e) in ends {
            if let Some(&index) = e.iter().flatten().find(|&&i| i >= n) {
                return Err(LinearError::BadIndex {
                    name: name.clone(),
                    index,
                    count: n,
                });
            }
        }
        Ok(())
    }

    fn check_integrator(&self, i: &Integrator) -> Result<(), LinearError> {
        let bad = |field, found: String, expected: String| LinearError::BadIntegrator {
            name: i.name.clone(),
            field,
            found,
            expected,
        };
        let lengths = [
            ("deformation_row", i.deformation_row.len(), self.dof()),
            ("input_row", i.input_row.len(), self.input_count),
            ("force", i.force.len(), self.dof()),
        ];
        for (field, len, want) in lengths {
            if len != want {
                return Err(bad(field, format!("{len} values"), format!("{want}")));
            }
        }
        let all = i.deformation_row.iter().chain(&i.input_row).chain(&i.force);
        if let Some(v) = all.copied().find(|v| !v.is_finite()) {
            return Err(bad("a value", v.to_string(), "finite".into()));
        }
        if !(i.leak_per_s.is_finite() && i.leak_per_s >= 0.0) {
            return Err(bad(
                "leak_per_s",
                i.leak_per_s.to_string(),
                "finite, ≥ 0".into(),
            ));
        }
        if let Some(o) = i.output
            && (o.spring >= self.springs.len() || o.axis >= 6 || !o.gain.is_finite())
        {
            let found = format!("spring {} axis {} gain {}", o.spring, o.axis, o.gain);
            let expected = format!(
                "a spring < {}, an axis < 6, a finite gain",
                self.springs.len()
            );
            return Err(bad("output", found, expected));
        }
        Ok(())
    }

    /// An integrator on axis `axis` of spring `spring` with force `−gain · y` on that axis
    /// (through the spring's force rows, rerouted as the spring is) and its deformation (the
    /// spring's input subtracted) as `d`: a PI servo loop's integral.
    pub fn spring_axis_integrator(
        &self,
        name: impl Into<String>,
        spring: usize,
        axis: usize,
        gain: f64,
    ) -> Result<Integrator, LinearError> {
        let name = name.into();
        let Some(sp) = self.springs.get(spring).filter(|_| axis < 6) else {
            return Err(LinearError::BadIntegrator {
                name,
                field: "spring axis",
                found: format!("spring {spring} axis {axis}"),
                expected: format!("a spring < {}, an axis < 6", self.springs.len()),
            });
        };
        let t = self.relative_rows(sp.body1, sp.body2, &sp.frame);
        let tf = match sp.reroute_body1 {
            Some(r) => self.relative_rows(r.body, sp.body2, &sp.frame),
            None => t.clone(),
        };
        let mut input_row = vec![0.0; self.input_count];
        if let Some(inp) = sp.input
            && inp.index < self.input_count
            && axis < 3
        {
            input_row[inp.index] = (sp.frame.axes.transpose() * inp.direction)[axis];
        }
        Ok(Integrator {
            name,
            deformation_row: t.row(axis).iter().copied().collect(),
            input_row,
            force: tf.row(axis).iter().map(|v| -gain * v).collect(),
            leak_per_s: 0.0,
            output: Some(SpringAxisGain { spring, axis, gain }),
        })
    }

    /// Full coordinate count.
    pub fn dof(&self) -> usize {
        6 * self.bodies.len()
    }

    /// Rows mapping the full coordinates to the motion (translation, rotation) of the frame
    /// attached to `body` at `frame`, in the frame's axes: `Tᵢ` of the module doc.
    pub fn frame_rows(&self, body: Option<usize>, frame: &JointFrame) -> DMatrix<f64> {
        let mut t = DMatrix::zeros(6, self.dof());
        if let Some(b) = body {
            let ft = frame.axes.transpose();
            let r = frame.anchor_m - self.bodies[b].com_m;
            let lin_rot = -ft * skew(&r);
            for i in 0..3 {
                for j in 0..3 {
                    t[(i, 6 * b + j)] = ft[(i, j)];
                    t[(i, 6 * b + 3 + j)] = lin_rot[(i, j)];
                    t[(3 + i, 6 * b + 3 + j)] = ft[(i, j)];
                }
            }
        }
        t
    }

    /// The relative displacement map `T = T₂ − T₁` of a joint.
    pub fn relative_rows(
        &self,
        body1: Option<usize>,
        body2: Option<usize>,
        frame: &JointFrame,
    ) -> DMatrix<f64> {
        self.frame_rows(body2, frame) - self.frame_rows(body1, frame)
    }

    /// Rows of a point's translation (world axes) on the full coordinates.
    pub fn point_rows(&self, body: Option<usize>, point_m: &Vector3<f64>) -> DMatrix<f64> {
        let f = JointFrame {
            anchor_m: *point_m,
            axes: Matrix3::identity(),
        };
        self.frame_rows(body, &f).rows(0, 3).into_owned()
    }

    /// Generalised force of a force `force_n` (world) applied at `point_m` on `body`.
    pub fn point_force(
        &self,
        body: Option<usize>,
        point_m: &Vector3<f64>,
        force_n: &Vector3<f64>,
    ) -> DVector<f64> {
        self.point_rows(body, point_m).transpose() * force_n
    }
}

/// The 12 rigid-body coordinates as rows: platform TCP translation and rotation, structure
/// reference translation and rotation.
fn coordinate_rows(s: &Structure) -> DMatrix<f64> {
    let mut c = DMatrix::zeros(12, s.dof());
    for (k, p) in [&s.platform, &s.structure].iter().enumerate() {
        let f = JointFrame {
            anchor_m: p.point_m,
            axes: Matrix3::identity(),
        };
        c.rows_mut(6 * k, 6).copy_from(&s.frame_rows(p.body, &f));
    }
    c
}

/// Orthonormal basis of the null space of `g` (columns), from the SVD of `gᵀg`, checked:
/// nalgebra 0.35's SVD can return a wrong decomposition when vectors are requested
/// (dimforge/nalgebra#1172, open; seen here on a rank-deficient complex 6 × 3 matrix, whose
/// reconstruction was 1.5e-3 off), so a basis that `g` does not annihilate to 1e-5 of its norm
/// (the rank cut below admits directions with `|g n|` up to 1e-6 of it), or that is not
/// orthonormal to 1e-9, is refused rather than used.
fn null_space(g: &DMatrix<f64>, n: usize) -> Result<DMatrix<f64>, LinearError> {
    let basis = null_space_unchecked(g, n);
    let scale = g.norm().max(1e-300);
    let residual = (g * &basis).norm() / scale;
    let orthogonality =
        (basis.transpose() * &basis - DMatrix::identity(basis.ncols(), basis.ncols())).norm();
    if residual > 1e-5 || orthogonality > 1e-9 {
        return Err(LinearError::NullSpaceInaccurate {
            residual,
            orthogonality,
        });
    }
    Ok(basis)
}

fn null_space_unchecked(g: &DMatrix<f64>, n: usize) -> DMatrix<f64> {
    if g.nrows() == 0 {
        return DMatrix::identity(n, n);
    }
    let gtg = g.transpose() * g;
    let svd = gtg.svd(false, true);
    let vt = svd.v_t.expect("v_t requested");
    let smax = svd.singular_values.max().max(1e-300);
    let keep: Vec<usize> = (0..n)
        .filter(|&i| svd.singular_values[i] <= 1e-12 * smax)
        .collect();
    let mut basis = DMatrix::zeros(n, keep.len());
    for (c, &i) in keep.iter().enumerate() {
        basis.set_column(c, &vt.row(i).transpose());
    }
    basis
}

/// Assemble M, C, K, the constraint null space and the reduced matrices.
pub fn assemble(structure: &Structure, options: LinearOptions) -> Result<LinearModel, LinearError> {
    structure.check()?;
    let n = structure.dof();
    let mut mass = DMatrix::zeros(n, n);
    for (b, body) in structure.bodies.iter().enumerate() {
        for i in 0..3 {
            mass[(6 * b + i, 6 * b + i)] = body.mass_kg;
            for j in 0..3 {
                mass[(6 * b + 3 + i, 6 * b + 3 + j)] = body.inertia_kgm2[(i, j)];
            }
        }
    }
    let h = options.numerical_damping_step_s.unwrap_or(0.0);
    let nu = structure.input_count;
    let mut stiffness = DMatrix::zeros(n, n);
    let mut damping = DMatrix::zeros(n, n);
    let mut input_stiffness = DMatrix::zeros(n, nu);
    let mut input_damping = DMatrix::zeros(n, nu);
    let mut input_mass = DMatrix::zeros(n, nu);
    for s in &structure.springs {
        let t = structure.relative_rows(s.body1, s.body2, &s.frame);
        // The rows that take the spring's force: body 1's end on the reroute body if any.
        let tf = match s.reroute_body1 {
            Some(r) => structure.relative_rows(r.body, s.body2, &s.frame),
            None => t.clone(),
        };
        let k = DMatrix::from_diagonal(&DVector::from_row_slice(&s.stiffness));
        let c_axes: Vec<f64> = (0..6)
            .map(|a| s.damping[a] + s.numerical_stiffness[a] * h)
            .collect();
        let c = DMatrix::from_diagonal(&DVector::from_vec(c_axes));
        stiffness += tf.transpose() * &k * &t;
        damping += tf.transpose() * &c * &t;
        if s.inertance.iter().any(|&b| b != 0.0) {
            // An inerter is not rerouted: its reaction is on its own ends.
            let b = DMatrix::from_diagonal(&DVector::from_row_slice(&s.inertance));
            mass += t.transpose() * &b * &t;
        }
        if let Some(inp) = s.input
            && inp.index < nu
        {
            // Body 1's end moves by u·dir: d = T q − D u, D = [Fᵀ dir; 0].
            let mut d = DVector::zeros(6);
            d.rows_mut(0, 3)
                .copy_from(&(s.frame.axes.transpose() * inp.direction));
            let ku = tf.transpose() * (&k * &d);
            let cu = tf.transpose() * (&c * &d);
            let mu = t.transpose() * (&d * s.input_inertia_kg);
            let mut col = input_stiffness.column_mut(inp.index);
            col += ku;
            let mut col = input_damping.column_mut(inp.index);
            col += cu;
            let mut col = input_mass.column_mut(inp.index);
            col += mu;
        }
    }
    let rows: Vec<DMatrix<f64>> = structure
        .constraints
        .iter()
        .flat_map(|c| {
            let t = structure.relative_rows(c.body1, c.body2, &c.frame);
            (0..6)
                .filter(|&a| c.locked[a])
                .map(|a| t.rows(a, 1).into_owned())
                .collect::<Vec<_>>()
        })
        .collect();
    let mut g = DMatrix::zeros(rows.len(), n);
    for (i, r) in rows.iter().enumerate() {
        g.set_row(i, &r.row(0));
    }
    let basis = null_space(&g, n)?;
    if basis.ncols() == 0 {
        return Err(LinearError::NoFreedom);
    }
    let bt = basis.transpose();
    let mass_r = &bt * &mass * &basis;
    let stiffness_r = &bt * &stiffness * &basis;
    let damping_r = &bt * &damping * &basis;
    let coordinates = coordinate_rows(structure);
    let (integrator_force, integrator_rows, integrator_input) = integrator_blocks(structure);
    Ok(LinearModel {
        structure: structure.clone(),
        options,
        mass,
        stiffness,
        damping,
        basis,
        mass_r,
        stiffness_r,
        damping_r,
        input_stiffness,
        input_damping,
        input_mass,
        symmetric: structure.springs.iter().all(|s| s.reroute_body1.is_none()),
        coordinates,
        integrator_force,
        integrator_rows,
        integrator_input,
        integrator_leak: DVector::from_iterator(
            structure.integrators.len(),
            structure.integrators.iter().map(|i| i.leak_per_s),
        ),
    })
}

/// The integrators' force columns, deformation rows and input rows (see
/// [`LinearModel::integrator_force`]), on the full coordinates.
fn integrator_blocks(s: &Structure) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
    let (n, p) = (s.dof(), s.integrators.len());
    let mut force = DMatrix::zeros(n, p);
    let mut rows = DMatrix::zeros(p, n);
    let mut input = DMatrix::zeros(p, s.input_count);
    for (j, i) in s.integrators.iter().enumerate() {
        force.set_column(j, &DVector::from_row_slice(&i.force));
        rows.set_row(j, &DVector::from_row_slice(&i.deformation_row).transpose());
        input.set_row(j, &DVector::from_row_slice(&i.input_row).transpose());
    }
    (force, rows, input)
}

impl LinearModel {
    /// Reduced coordinate count.
    pub fn dof_r(&self) -> usize {
        self.basis.ncols()
    }

    /// Number of integrator states.
    pub fn integrator_count(&self) -> usize {
        self.integrator_leak.len()
    }

    /// The integrators on the reduced coordinates: force columns `Nᵀ F` (n × p), deformation
    /// rows `R N` (p × n).
    pub fn integrators_r(&self) -> (DMatrix<f64>, DMatrix<f64>) {
        (
            self.basis.transpose() * &self.integrator_force,
            &self.integrator_rows * &self.basis,
        )
    }

    /// Static response (full coordinates) to a generalised force `f` (full) and input
    /// displacements `u`.
    pub fn static_response(
        &self,
        f: &DVector<f64>,
        u: &[f64],
    ) -> Result<DVector<f64>, LinearError> {
        self.static_state(f, u).map(|(q, _)| q)
    }

    /// Static state: the full displacement and the integrators' states. At rest `ẏ = 0`, so
    /// `R N z − λ y = D u` joins `K z − F y = Nᵀ (f + Bk u)`: a pure integrator (λ = 0) holds its
    /// axis's deformation at zero and carries the load in its state.
    pub fn static_state(
        &self,
        f: &DVector<f64>,
        u: &[f64],
    ) -> Result<(DVector<f64>, DVector<f64>), LinearError> {
        let mut rhs = f.clone();
        let mut du = DVector::zeros(self.integrator_count());
        for (i, ui) in u.iter().enumerate().take(self.input_stiffness.ncols()) {
            rhs += self.input_stiffness.column(i) * *ui;
            du += self.integrator_input.column(i) * *ui;
        }
        let (n, p) = (self.dof_r(), self.integrator_count());
        let (fy, ty) = self.integrators_r();
        let mut a = DMatrix::zeros(n + p, n + p);
        a.view_mut((0, 0), (n, n)).copy_from(&self.stiffness_r);
        a.view_mut((0, n), (n, p)).copy_from(&(-fy));
        a.view_mut((n, 0), (p, n)).copy_from(&ty);
        for j in 0..p {
            a[(n + j, n + j)] = -self.integrator_leak[j];
        }
        let mut b = DVector::zeros(n + p);
        b.rows_mut(0, n).copy_from(&(self.basis.transpose() * rhs));
        b.rows_mut(n, p).copy_from(&du);
        let x = a
            .lu()
            .solve(&b)
            .ok_or(LinearError::Singular { freq_hz: 0.0 })?;
        Ok((&self.basis * x.rows(0, n), x.rows(n, p).into_owned()))
    }

    /// Force in each spring per axis for the full displacement `q` and inputs `u` (joint frame;
    /// the force of body 1 on body 2 is `−k d`), N or N·m: the springs' part alone, without
    /// any integrator's force (a PI loop's integral, which at rest carries the servo's load).
    pub fn spring_forces(&self, q: &DVector<f64>, u: &[f64]) -> Vec<[f64; 6]> {
        self.structure
            .springs
            .iter()
            .map(|s| {
                let t = self.structure.relative_rows(s.body1, s.body2, &s.frame);
                let mut d = t * q;
                if let Some(inp) = s.input
                    && let Some(ui) = u.get(inp.index)
                {
                    let dl = s.frame.axes.transpose() * inp.direction * *ui;
                    for a in 0..3 {
                        d[a] -= dl[a];
                    }
                }
                std::array::from_fn(|a| -s.stiffness[a] * d[a])
            })
            .collect()
    }
}
