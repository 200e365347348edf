//! The 7-DOF planar foot-ankle model of thesis Ch. IV: four rigid foot segments S1..S4, the rest
//! of the body as Matsumoto & Griffin's model 2a (M1, M2), eight Kelvin–Voigt elements a..h, and
//! the ground y_in as the constrained coordinate.
//!
//! Owns: the linearised equations of motion at static equilibrium (eqs 4.2–4.6, assembled as
//! `M = Σ m JᵀJ + Σ I`, `C = Σ c JᵀJ`, `K = Σ k JᵀJ` from the exact geometry's Jacobians), the
//! partition of eqs 4.7–4.10, the transmissibility of eq 4.11, the outputs of eqs 4.12–4.16
//! (T1..T5), the normalised apparent mass (4.3.1), the insole what-if (4.5), and the discrete
//! time stepper for coupling ([`stepper`]). Submodules: [`params`] (the TOML file),
//! [`geometry`] (the reconstructed geometry and every choice behind it), [`nonlinear`] (the exact
//! energies the assembly is checked against), [`fit`] (4.3), [`sensitivity`] (4.4).
//!
//! May use: nalgebra, serde, thiserror, rand_chacha (seeded Monte Carlo / evolution). Pure
//! math: nothing of rapier or rerun.
//!
//! # Conventions
//! - Harmonic quantities are complex amplitudes of `e^{iΩt}`; displacement input `y_in`.
//! - `T_k(Ω) = Y_k / Y_in` (displacement transmissibility, equal to the velocity and acceleration
//!   transmissibilities); phase in radians, positive = output leads the ground.
//! - Normalised apparent mass `am(Ω) = F(Ω) / (m_static · A_in(Ω))`, where `F` is the upward force
//!   the ground exerts on the model through e, f and g, `A_in = −Ω² Y_in` the ground acceleration,
//!   and the **static mass** `m_static = M1 + M2 + Σ m_j` is the whole mass the ground carries at
//!   rest (what a force plate weighs), so `am → 1` as `Ω → 0` exactly (4.3.1 "divided by the
//!   static mass of the model"; the nominal 35 kg would give 0.993, since M1 + M2 = 96.8 % of it).

mod assembly;
pub mod fit;
pub mod geometry;
pub mod nonlinear;
pub mod params;
pub mod sensitivity;
pub mod stepper;
pub mod whatif;

use nalgebra::{Complex, SMatrix, SVector};
use serde::{Deserialize, Serialize};

pub use assembly::{
    deformation, deformation_hessian, deformation_jacobian, gravity_gradient, static_mass_kg,
    static_preloads,
};
use assembly::{geometric_stiffness, mass_matrix};
use geometry::{Coords, Geometry, N_COORDS, Y_A, Y_IN};
pub use params::{ElementParams, FootAnkleConfig, FootAnkleFile, ParamsError};
pub use stepper::{FootAnkleStepper, GroundMotion, StepOutput, StepperError};

/// Complex scalar.
pub type C64 = Complex<f64>;
/// 8 × 8 real matrix over the coordinates of eq 4.1.
pub type Mat8 = SMatrix<f64, N_COORDS, N_COORDS>;
/// 7 × 7 real matrix over the free coordinates.
pub type Mat7 = SMatrix<f64, 7, 7>;
/// Vector over the free coordinates.
pub type Vec7 = SVector<f64, 7>;

/// Number of free coordinates.
pub const N_FREE: usize = 7;

/// Element names in index order.
pub const ELEMENT_NAMES: [&str; 8] = ["a", "b", "c", "d", "e", "f", "g", "h"];
/// Indices of the ground elements e (heel), f (forefoot), g (toe tip).
pub const GROUND_ELEMENTS: [usize; 3] = [4, 5, 6];
/// Output names, eqs 4.12–4.16.
pub const OUTPUT_NAMES: [&str; 5] = ["T1 toe", "T2 forefoot", "T3 midfoot", "T4 heel", "T5 ankle"];

/// How the relative rotations of the angular elements b (S3–S4) and c (S1–S2) are written in
/// terms of the absolute angles, whose senses differ (θ1 anticlockwise, θ2 and θ3 clockwise,
/// θ4 as in eq 4.12, see [`geometry`]). This is the single switch behind which the defensible
/// readings of the text are kept.
///
/// Which reproduces the thesis (measured, `deltatwin foot frf --set table25 --convention …`,
/// apparent-mass peak of Table 25 over 0.5–30 Hz): `geometric` 6.24 Hz |am| 1.42;
/// `subtracted` 4.83 Hz 1.30; `subtracted-ankle` 4.92 Hz 1.31; `subtracted-toe` 6.19 Hz 1.40.
/// The thesis reports the main resonance "at about 5 Hz" (4.3.2) — the ankle slip moves it there,
/// the toe sign hardly matters for the peak. Of the two readings with the ankle slip,
/// `subtracted-ankle` also reproduces the Monte Carlo COVs of 4.4 best (see
/// [`sensitivity`]), so it is the **default**: the published parameter sets (Tables 25, 27) are
/// only meaningful with the kinematics they were fitted with. `geometric` is the faithful
/// reading of the text and the one to use for new fits.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum RelativeAngleConvention {
    /// The rotations the geometry implies: `Δb = Δθ1 + Δθ2` (the included angle at the ankle,
    /// both angles opening away from the vertical) and `Δc = Δθ3 + Δθ4` (with eq 4.12's toe
    /// sign, a rigid S1–S2 pair keeps `θ3 + θ4` constant).
    Geometric,
    /// Angles subtracted as if all were measured in one sense: `Δb = Δθ1 − Δθ2`,
    /// `Δc = Δθ4 − Δθ3` — the easy slip the issue warns about, kept to compare.
    Subtracted,
    /// Only the ankle element slipped: `Δb = Δθ1 − Δθ2`, `Δc = Δθ3 + Δθ4`. Reproduces the
    /// thesis (default, see above).
    #[default]
    SubtractedAnkle,
    /// Only the toe element slipped: `Δb = Δθ1 + Δθ2`, `Δc = Δθ4 − Δθ3`.
    SubtractedToe,
}

impl RelativeAngleConvention {
    pub const ALL: [RelativeAngleConvention; 4] = [
        RelativeAngleConvention::Geometric,
        RelativeAngleConvention::Subtracted,
        RelativeAngleConvention::SubtractedAnkle,
        RelativeAngleConvention::SubtractedToe,
    ];
    /// Coefficients `(of θ1, of θ2)` in Δb and `(of θ3, of θ4)` in Δc.
    fn coefficients(self) -> ((f64, f64), (f64, f64)) {
        match self {
            RelativeAngleConvention::Geometric => ((1.0, 1.0), (1.0, 1.0)),
            RelativeAngleConvention::Subtracted => ((1.0, -1.0), (-1.0, 1.0)),
            RelativeAngleConvention::SubtractedAnkle => ((1.0, -1.0), (1.0, 1.0)),
            RelativeAngleConvention::SubtractedToe => ((1.0, 1.0), (-1.0, 1.0)),
        }
    }
    /// Parse the kebab-case name.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|c| c.name() == name)
    }
    pub fn name(self) -> &'static str {
        match self {
            RelativeAngleConvention::Geometric => "geometric",
            RelativeAngleConvention::Subtracted => "subtracted",
            RelativeAngleConvention::SubtractedAnkle => "subtracted-ankle",
            RelativeAngleConvention::SubtractedToe => "subtracted-toe",
        }
    }
}

/// Whether the stiffness matrix includes the geometric stiffness of the static preloads and of
/// gravity (second derivatives of the deformations and heights times the static forces).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum GeometricStiffness {
    /// As the thesis: deformations linearised first, then squared (eqs 4.3–4.4), so
    /// `K = Σ k JᵀJ` — exact for small motion about an unstressed reference.
    #[default]
    Neglected,
    /// Adds `Σ F_n ∂²Δ_n/∂v² + g Σ m ∂²y/∂v²` with the static forces of [`static_preloads`]
    /// (**assumption**: the toe element c carries no static moment, which makes them unique).
    /// It softens the arch: the Table 25 apparent-mass peak moves from 4.92 to 4.19 Hz
    /// (`subtracted-ankle`) and from 6.24 to 5.10 Hz (`geometric`).
    Included,
}

/// An insole (thesis 4.5): a Kelvin–Voigt element in series between the ground and each of the
/// ground elements e, f, g (same k, c under each; the node between them is massless).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Insole {
    pub stiffness_n_per_m: f64,
    pub damping_n_s_per_m: f64,
}

/// Options of the model.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub struct ModelOptions {
    pub convention: RelativeAngleConvention,
    pub geometric_stiffness: GeometricStiffness,
    pub insole: Option<Insole>,
}

/// Errors of building or evaluating the model.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ModelError {
    #[error("`{name}` = {value} is invalid: {reason}")]
    InvalidParameter {
        name: &'static str,
        value: f64,
        reason: &'static str,
    },
    #[error("the dynamic stiffness is singular at {freq_hz} Hz")]
    Singular { freq_hz: f64 },
    #[error("frequency {freq_hz} Hz must be finite and > 0")]
    BadFrequency { freq_hz: f64 },
    #[error("the static forces cannot be solved from the posture (singular equilibrium system)")]
    SingularEquilibrium,
}

/// The assembled linear model.
#[derive(Debug, Clone)]
pub struct FootAnkleModel {
    pub config: FootAnkleConfig,
    pub elements: ElementParams,
    pub options: ModelOptions,
    geometry: Geometry,
    mass: Mat8,
    damping: Mat8,
    stiffness: Mat8,
    /// Geometric stiffness (zero when neglected); independent of the element parameters since
    /// the static forces follow from statics alone.
    geometric: Mat8,
    /// Jacobians ∂Δ_n/∂v of the eight elements at equilibrium.
    element_jacobians: [Coords; 8],
    /// Rows ∂y_k/∂v of the five outputs (eqs 4.12–4.16 linearised).
    output_rows: [Coords; 5],
}

/// One frequency of the response.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FrfPoint {
    pub freq_hz: f64,
    /// T1..T5 (eqs 4.12–4.16 over eq 4.11).
    pub transmissibility: [C64; 5],
    /// Normalised apparent mass.
    pub apparent_mass: C64,
    /// Upward force of each ground element (e, f, g) on the body per unit ground displacement,
    /// N/m.
    pub ground_force_per_m: [C64; 3],
}

/// The matrices of eqs 4.7–4.9 split into free (F) and constrained (C) parts.
#[derive(Debug, Clone, PartialEq)]
pub struct Partition {
    pub m_ff: Mat7,
    pub m_fc: Vec7,
    pub c_ff: Mat7,
    pub c_fc: Vec7,
    pub k_ff: Mat7,
    pub k_fc: Vec7,
}

impl FootAnkleModel {
    /// Assemble the model at static equilibrium.
    pub fn new(
        config: &FootAnkleConfig,
        elements: &ElementParams,
        options: ModelOptions,
    ) -> Result<Self, ModelError> {
        for (name, v) in params::ELEMENT_PARAM_NAMES.iter().zip(elements.to_array()) {
            if !v.is_finite() || v < 0.0 {
                return Err(ModelError::InvalidParameter {
                    name,
                    value: v,
                    reason: "must be finite and not negative",
                });
            }
        }
        if let Some(ins) = options.insole {
            for (name, v) in [
                ("insole k", ins.stiffness_n_per_m),
                ("insole c", ins.damping_n_s_per_m),
            ] {
                if !v.is_finite() || v < 0.0 {
                    return Err(ModelError::InvalidParameter {
                        name,
                        value: v,
                        reason: "must be finite and not negative",
                    });
                }
            }
            if ins.stiffness_n_per_m == 0.0 && ins.damping_n_s_per_m == 0.0 {
                return Err(ModelError::InvalidParameter {
                    name: "insole",
                    value: 0.0,
                    reason: "an insole with k = 0 and c = 0 carries no load",
                });
            }
        }
        let geometry = Geometry::new(config);
        let q0 = geometry.q0;
        let element_jacobians =
            std::array::from_fn(|n| deformation_jacobian(&geometry, n, &q0, options.convention));
        let mass = mass_matrix(config, &geometry, &q0);
        let geometric = if options.geometric_stiffness == GeometricStiffness::Included {
            let f = static_preloads(config, options.convention)?;
            geometric_stiffness(config, &geometry, &f)
        } else {
            Mat8::zeros()
        };
        let output_rows = [
            geometry.toe.jacobian(&q0),
            geometry.forefoot.jacobian(&q0),
            geometry.midfoot.jacobian(&q0),
            geometry.s4_mid.jacobian(&q0),
            {
                let mut r = [nalgebra::Vector2::zeros(); N_COORDS];
                r[Y_A] = nalgebra::Vector2::new(0.0, 1.0);
                r
            },
        ]
        .map(|j| Coords::from_fn(|i, _| j[i].y));
        let mut model = FootAnkleModel {
            config: *config,
            elements: *elements,
            options,
            geometry,
            mass,
            damping: Mat8::zeros(),
            stiffness: Mat8::zeros(),
            geometric,
            element_jacobians,
            output_rows,
        };
        model.assemble_elements();
        Ok(model)
    }

    /// The same model with other element parameters (reuses geometry, M and the geometric
    /// stiffness; used by the fit and the Monte Carlo). Values must be finite and ≥ 0.
    pub fn with_elements(&self, elements: &ElementParams) -> Result<Self, ModelError> {
        for (name, v) in params::ELEMENT_PARAM_NAMES.iter().zip(elements.to_array()) {
            if !v.is_finite() || v < 0.0 {
                return Err(ModelError::InvalidParameter {
                    name,
                    value: v,
                    reason: "must be finite and not negative",
                });
            }
        }
        let mut m = self.clone();
        m.elements = *elements;
        m.assemble_elements();
        Ok(m)
    }

    /// `C = Σ c JJᵀ`, `K = Σ k JJᵀ + K_geo`.
    fn assemble_elements(&mut self) {
        let ks = self.elements.stiffness();
        let cs = self.elements.damping();
        let mut stiffness = self.geometric;
        let mut damping = Mat8::zeros();
        for n in 0..8 {
            let jj = self.element_jacobians[n] * self.element_jacobians[n].transpose();
            stiffness += jj * ks[n];
            damping += jj * cs[n];
        }
        self.stiffness = stiffness;
        self.damping = damping;
    }

    /// M of eq 4.6 over `v` of eq 4.1, kg or kg·m² (mixed units by coordinate).
    pub fn mass_matrix(&self) -> &Mat8 {
        &self.mass
    }
    /// C of eq 4.6 (without insole), N·s/m etc.
    pub fn damping_matrix(&self) -> &Mat8 {
        &self.damping
    }
    /// K of eq 4.6 (without insole), N/m etc.
    pub fn stiffness_matrix(&self) -> &Mat8 {
        &self.stiffness
    }
    /// The geometry (exact points) the model was linearised on.
    pub fn geometry(&self) -> &Geometry {
        &self.geometry
    }
    /// ∂Δ_n/∂v of element n (a..h = 0..7).
    pub fn element_jacobian(&self, n: usize) -> &Coords {
        &self.element_jacobians[n]
    }
    /// ∂y_k/∂v of output k (y1..y5 = 0..4).
    pub fn output_row(&self, k: usize) -> &Coords {
        &self.output_rows[k]
    }

    /// Static mass (see the module doc), kg.
    pub fn static_mass_kg(&self) -> f64 {
        static_mass_kg(&self.config)
    }

    /// Partition of eqs 4.7–4.9: free = the first seven coordinates, constrained = y_in.
    pub fn partition(&self) -> Partition {
        let ff = |m: &Mat8| m.fixed_view::<7, 7>(0, 0).into_owned();
        let fc = |m: &Mat8| m.fixed_view::<7, 1>(0, Y_IN).into_owned();
        Partition {
            m_ff: ff(&self.mass),
            m_fc: fc(&self.mass),
            c_ff: ff(&self.damping),
            c_fc: fc(&self.damping),
            k_ff: ff(&self.stiffness),
            k_fc: fc(&self.stiffness),
        }
    }

    /// Complex stiffness of element n at Ω, including the insole in series for e, f, g.
    fn element_impedance(&self, n: usize, omega: f64) -> C64 {
        let z = C64::new(
            self.elements.stiffness()[n],
            omega * self.elements.damping()[n],
        );
        match self.options.insole {
            Some(ins) if GROUND_ELEMENTS.contains(&n) => {
                let zi = C64::new(ins.stiffness_n_per_m, omega * ins.damping_n_s_per_m);
                let sum = z + zi;
                // Two elements in series share the force: 1/z = 1/z1 + 1/z2.
                if sum.norm() == 0.0 {
                    C64::new(0.0, 0.0)
                } else {
                    z * zi / sum
                }
            }
            _ => z,
        }
    }

    /// The response at one frequency: eq 4.11 for the free coordinates, then eqs 4.12–4.16 and
    /// the apparent mass.
    pub fn frf(&self, freq_hz: f64) -> Result<FrfPoint, ModelError> {
        if !freq_hz.is_finite() || freq_hz <= 0.0 {
            return Err(ModelError::BadFrequency { freq_hz });
        }
        let omega = 2.0 * std::f64::consts::PI * freq_hz;
        // Dynamic stiffness −Ω²M + iΩC + K, element by element so that the insole's
        // frequency-dependent series impedance fits in.
        let mut z = self.mass.map(|m| C64::new(-omega * omega * m, 0.0));
        for n in 0..8 {
            let jj = self.element_jacobians[n] * self.element_jacobians[n].transpose();
            z += jj.map(|v| v * self.element_impedance(n, omega));
        }
        z += self.geometric.map(|v| C64::new(v, 0.0));
        let z_ff: SMatrix<C64, 7, 7> = z.fixed_view::<7, 7>(0, 0).into_owned();
        let z_fc: SVector<C64, 7> = z.fixed_view::<7, 1>(0, Y_IN).into_owned();
        // Eq 4.11: T_dof = −Z_FF⁻¹ Z_FC.
        let t_dof = z_ff
            .lu()
            .solve(&(-z_fc))
            .ok_or(ModelError::Singular { freq_hz })?;
        if t_dof.iter().any(|c| !c.re.is_finite() || !c.im.is_finite()) {
            return Err(ModelError::Singular { freq_hz });
        }
        let mut v = SVector::<C64, N_COORDS>::zeros();
        v.fixed_rows_mut::<7>(0).copy_from(&t_dof);
        v[Y_IN] = C64::new(1.0, 0.0);
        let dot = |row: &Coords| -> C64 { row.iter().zip(v.iter()).map(|(r, x)| *x * *r).sum() };
        let transmissibility = std::array::from_fn(|k| dot(&self.output_rows[k]));
        let mut ground_force_per_m = [C64::new(0.0, 0.0); 3];
        for (slot, &n) in GROUND_ELEMENTS.iter().enumerate() {
            // Upward force on the body = −z Δ (a compressed ground element pushes up).
            ground_force_per_m[slot] =
                -self.element_impedance(n, omega) * dot(&self.element_jacobians[n]);
        }
        let total: C64 = ground_force_per_m.iter().sum();
        let accel_per_m = -omega * omega;
        let apparent_mass = total / (accel_per_m * self.static_mass_kg());
        Ok(FrfPoint {
            freq_hz,
            transmissibility,
            apparent_mass,
            ground_force_per_m,
        })
    }

    /// [`Self::frf`] over a list of frequencies.
    pub fn frf_sweep(&self, freqs_hz: &[f64]) -> Result<Vec<FrfPoint>, ModelError> {
        freqs_hz.iter().map(|&f| self.frf(f)).collect()
    }
}

/// Frequencies `fmin, fmin + step, …, ≤ fmax` (inclusive within 1e-9 of a step).
pub fn frequency_grid(fmin_hz: f64, fmax_hz: f64, step_hz: f64) -> Vec<f64> {
    let n = ((fmax_hz - fmin_hz) / step_hz + 1e-9).floor() as usize;
    (0..=n).map(|i| fmin_hz + i as f64 * step_hz).collect()
}

/// Peak of |am| over a fine grid on [fmin, fmax]: `(freq_hz, modulus)`.
pub fn apparent_mass_peak(
    model: &FootAnkleModel,
    fmin_hz: f64,
    fmax_hz: f64,
) -> Result<(f64, f64), ModelError> {
    let mut best = (fmin_hz, 0.0);
    for f in frequency_grid(fmin_hz, fmax_hz, 0.01) {
        let am = model.frf(f)?.apparent_mass.norm();
        if am > best.1 {
            best = (f, am);
        }
    }
    Ok(best)
}
