//! The exact (non-linear) energies of the foot-ankle model — kinetic (eq 4.2), potential
//! (eq 4.3 plus gravity and the static preloads) and Rayleigh dissipation (eq 4.4) — written
//! only in terms of the exact point positions of [`super::geometry`], with velocities and
//! deformation rates obtained by differentiating positions numerically. They exist to check the
//! analytically assembled M, C, K of [`super::FootAnkleModel`] (tests below) and the static
//! equilibrium of [`super::static_preloads`]; they are not used to compute responses.

use super::geometry::{Coords, Geometry, TH1, TH2, TH3, TH4, Y_B, Y_C};
use super::{ElementParams, FootAnkleConfig, RelativeAngleConvention, deformation};

/// The exact energies for one parameter set.
#[derive(Debug, Clone)]
pub struct ExactEnergies {
    pub geometry: Geometry,
    pub config: FootAnkleConfig,
    pub elements: ElementParams,
    pub convention: RelativeAngleConvention,
    /// Static element forces F_n (N or N·m); zero for an unstressed reference.
    pub preloads: [f64; 8],
    /// Whether gravity enters the potential.
    pub gravity: bool,
}

/// Step of the central difference that turns positions into velocities (along a unit-scale
/// velocity vector, so the step is in the coordinates' own units).
const VEL_STEP: f64 = 1e-6;

impl ExactEnergies {
    /// Velocity of a point-valued function `p(q)` along `qdot` (central difference).
    fn rate<F: Fn(&Coords) -> nalgebra::Vector2<f64>>(
        p: F,
        q: &Coords,
        qdot: &Coords,
    ) -> nalgebra::Vector2<f64> {
        (p(&(q + qdot * VEL_STEP)) - p(&(q - qdot * VEL_STEP))) / (2.0 * VEL_STEP)
    }

    /// Kinetic energy, J (eq 4.2): masses M1, M2 on y_B, y_C; segments' centre-of-mass speed
    /// squared plus central inertia times the absolute angular rate squared.
    pub fn kinetic(&self, q: &Coords, qdot: &Coords) -> f64 {
        let g = &self.geometry;
        let s = &self.config.segments;
        let b = &self.config.body;
        let mut t = 0.5 * b.m1_kg() * qdot[Y_B].powi(2) + 0.5 * b.m2_kg() * qdot[Y_C].powi(2);
        for (seg, point, th) in [
            (&s.s1, &g.s1_mid, TH4),
            (&s.s2, &g.s2_mid, TH3),
            (&s.s3, &g.s3_mid, TH2),
            (&s.s4, &g.s4_mid, TH1),
        ] {
            let v = Self::rate(|x| point.position(x), q, qdot);
            t += 0.5 * seg.mass_kg * v.norm_squared() + 0.5 * seg.inertia_kg_m2 * qdot[th].powi(2);
        }
        t
    }

    /// Potential energy, J: `Σ (F_n Δ_n + ½ k_n Δ_n²)` (eq 4.3 with the static preload written
    /// out) plus gravity `g (M1 y_B + M2 y_C + Σ m_j y_j)` when enabled.
    pub fn potential(&self, q: &Coords) -> f64 {
        let ks = self.elements.stiffness();
        let mut u = 0.0;
        for (n, (k, f)) in ks.iter().zip(&self.preloads).enumerate() {
            let d = deformation(&self.geometry, n, q, self.convention);
            u += f * d + 0.5 * k * d * d;
        }
        if self.gravity {
            let g = &self.geometry;
            let s = &self.config.segments;
            let b = &self.config.body;
            let heights = b.m1_kg() * q[Y_B]
                + b.m2_kg() * q[Y_C]
                + s.s1.mass_kg * g.s1_mid.position(q).y
                + s.s2.mass_kg * g.s2_mid.position(q).y
                + s.s3.mass_kg * g.s3_mid.position(q).y
                + s.s4.mass_kg * g.s4_mid.position(q).y;
            u += b.gravity_m_per_s2 * heights;
        }
        u
    }

    /// Rayleigh dissipation function, W (eq 4.4): `½ Σ c_n Δ̇_n²`, Δ̇ by central difference of
    /// the exact deformation along `qdot`.
    pub fn dissipation(&self, q: &Coords, qdot: &Coords) -> f64 {
        let cs = self.elements.damping();
        let mut d = 0.0;
        for (n, c) in cs.iter().enumerate() {
            let rate = (deformation(&self.geometry, n, &(q + qdot * VEL_STEP), self.convention)
                - deformation(&self.geometry, n, &(q - qdot * VEL_STEP), self.convention))
                / (2.0 * VEL_STEP);
            d += 0.5 * c * rate * rate;
        }
        d
    }
}

/// Hessian of a function quadratic in its argument by polarisation:
/// `H_ab = f(e_a + e_b) − f(e_a) − f(e_b) + f(0)` (exact for a quadratic form).
pub fn quadratic_form_matrix<F: Fn(&Coords) -> f64>(f: F) -> super::Mat8 {
    let e = |i: usize| {
        let mut v = Coords::zeros();
        v[i] = 1.0;
        v
    };
    let f0 = f(&Coords::zeros());
    super::Mat8::from_fn(|a, b| f(&(e(a) + e(b))) - f(&e(a)) - f(&e(b)) + f0)
}

/// Central finite-difference Hessian of `f` at `q` with step `h`.
pub fn fd_hessian<F: Fn(&Coords) -> f64>(f: F, q: &Coords, h: f64) -> super::Mat8 {
    let e = |i: usize| {
        let mut v = Coords::zeros();
        v[i] = h;
        v
    };
    super::Mat8::from_fn(|a, b| {
        (f(&(q + e(a) + e(b))) - f(&(q + e(a) - e(b))) - f(&(q - e(a) + e(b)))
            + f(&(q - e(a) - e(b))))
            / (4.0 * h * h)
    })
}

/// Central finite-difference gradient of `f` at `q` with step `h`.
pub fn fd_gradient<F: Fn(&Coords) -> f64>(f: F, q: &Coords, h: f64) -> Coords {
    Coords::from_fn(|i, _| {
        let mut d = Coords::zeros();
        d[i] = h;
        (f(&(q + d)) - f(&(q - d))) / (2.0 * h)
    })
}
