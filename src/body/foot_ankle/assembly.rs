//! The assembly behind [`super::FootAnkleModel`] (eqs 4.2–4.6): the mass matrix from the
//! segments' Jacobians, the elements' deformations with their Jacobians and Hessians on the exact
//! geometry, gravity's gradient, the static preloads and the geometric stiffness they give.
//!
//! May use: nalgebra and the geometry of [`super::geometry`]. Pure math.

use super::geometry::{self, Coords, Geometry, N_COORDS, TH1, TH2, TH3, TH4, Y_A, Y_B, Y_C, Y_IN};
use super::{FootAnkleConfig, Mat7, Mat8, ModelError, RelativeAngleConvention, Vec7};

/// Total mass carried by the ground at rest, kg (see the module doc).
pub fn static_mass_kg(cfg: &FootAnkleConfig) -> f64 {
    let s = &cfg.segments;
    cfg.body.m1_kg() + cfg.body.m2_kg() + s.s1.mass_kg + s.s2.mass_kg + s.s3.mass_kg + s.s4.mass_kg
}

/// Segment list: (mass, central inertia, centre-of-mass point, angle coordinate).
pub(super) fn segment_list<'a>(
    cfg: &'a FootAnkleConfig,
    g: &'a Geometry,
) -> [(f64, f64, &'a geometry::ChainPoint, usize); 4] {
    let s = &cfg.segments;
    [
        (s.s1.mass_kg, s.s1.inertia_kg_m2, &g.s1_mid, TH4),
        (s.s2.mass_kg, s.s2.inertia_kg_m2, &g.s2_mid, TH3),
        (s.s3.mass_kg, s.s3.inertia_kg_m2, &g.s3_mid, TH2),
        (s.s4.mass_kg, s.s4.inertia_kg_m2, &g.s4_mid, TH1),
    ]
}

/// M from eq 4.2 at `q`: `M1 e_B e_Bᵀ + M2 e_C e_Cᵀ + Σ m_j J_jᵀ J_j + Σ I_j e_θj e_θjᵀ`.
pub(super) fn mass_matrix(cfg: &FootAnkleConfig, g: &Geometry, q: &Coords) -> Mat8 {
    let mut m = Mat8::zeros();
    m[(Y_B, Y_B)] += cfg.body.m1_kg();
    m[(Y_C, Y_C)] += cfg.body.m2_kg();
    for (mass, inertia, point, th) in segment_list(cfg, g) {
        let j = point.jacobian(q);
        for a in 0..N_COORDS {
            for b in 0..N_COORDS {
                m[(a, b)] += mass * j[a].dot(&j[b]);
            }
        }
        m[(th, th)] += inertia;
    }
    m
}

/// Exact deformation of element n at `q`, measured from the reference `q0` (so 0 there).
/// Units: m for a, d, e, f, g, h; rad for b, c.
pub fn deformation(g: &Geometry, n: usize, q: &Coords, conv: RelativeAngleConvention) -> f64 {
    let q0 = &g.q0;
    let ((b1, b2), (c3, c4)) = conv.coefficients();
    let value = |q: &Coords| -> f64 {
        match n {
            0 => q[Y_B] - q[Y_A],
            1 => b1 * q[TH1] + b2 * q[TH2],
            2 => c3 * q[TH3] + c4 * q[TH4],
            3 => (g.forefoot.position(q) - g.heel.position(q)).norm(),
            4 => g.heel.position(q).y - q[Y_IN],
            5 => g.forefoot.position(q).y - q[Y_IN],
            6 => g.toe.position(q).y - q[Y_IN],
            7 => q[Y_C] - q[Y_B],
            _ => panic!("element index {n} out of 0..8"),
        }
    };
    value(q) - value(q0)
}

/// Analytic ∂Δ_n/∂v at `q`.
pub fn deformation_jacobian(
    g: &Geometry,
    n: usize,
    q: &Coords,
    conv: RelativeAngleConvention,
) -> Coords {
    let ((b1, b2), (c3, c4)) = conv.coefficients();
    let mut j = Coords::zeros();
    let ycol = |p: &geometry::ChainPoint| Coords::from_fn(|i, _| p.jacobian(q)[i].y);
    match n {
        0 => {
            j[Y_B] = 1.0;
            j[Y_A] = -1.0;
        }
        1 => {
            j[TH1] = b1;
            j[TH2] = b2;
        }
        2 => {
            j[TH3] = c3;
            j[TH4] = c4;
        }
        3 => {
            let r = g.forefoot.position(q) - g.heel.position(q);
            let unit = r / r.norm();
            let jf = g.forefoot.jacobian(q);
            let jh = g.heel.jacobian(q);
            for i in 0..N_COORDS {
                j[i] = unit.dot(&(jf[i] - jh[i]));
            }
        }
        4 => {
            j = ycol(&g.heel);
            j[Y_IN] = -1.0;
        }
        5 => {
            j = ycol(&g.forefoot);
            j[Y_IN] = -1.0;
        }
        6 => {
            j = ycol(&g.toe);
            j[Y_IN] = -1.0;
        }
        7 => {
            j[Y_C] = 1.0;
            j[Y_B] = -1.0;
        }
        _ => panic!("element index {n} out of 0..8"),
    }
    j
}

/// Analytic ∂²Δ_n/∂v² at `q`.
pub fn deformation_hessian(g: &Geometry, n: usize, q: &Coords) -> Mat8 {
    let mut h = Mat8::zeros();
    let ydiag = |h: &mut Mat8, p: &geometry::ChainPoint| {
        for (dof, v) in p.hessian_diagonal(q) {
            h[(dof, dof)] += v.y;
        }
    };
    match n {
        3 => {
            // s = |r|: ∂²s = (∂r·∂r − (n·∂r)(n·∂r))/s + n·∂²r.
            let r = g.forefoot.position(q) - g.heel.position(q);
            let s = r.norm();
            let unit = r / s;
            let jf = g.forefoot.jacobian(q);
            let jh = g.heel.jacobian(q);
            let dr: Vec<_> = (0..N_COORDS).map(|i| jf[i] - jh[i]).collect();
            for a in 0..N_COORDS {
                for b in 0..N_COORDS {
                    h[(a, b)] += (dr[a].dot(&dr[b]) - unit.dot(&dr[a]) * unit.dot(&dr[b])) / s;
                }
            }
            for (dof, v) in g.forefoot.hessian_diagonal(q) {
                h[(dof, dof)] += unit.dot(&v);
            }
            for (dof, v) in g.heel.hessian_diagonal(q) {
                h[(dof, dof)] -= unit.dot(&v);
            }
        }
        4 => ydiag(&mut h, &g.heel),
        5 => ydiag(&mut h, &g.forefoot),
        6 => ydiag(&mut h, &g.toe),
        _ => {}
    }
    h
}

/// Generalised gravity force `∂V_g/∂v` at the reference, N or N·m.
pub fn gravity_gradient(cfg: &FootAnkleConfig, g: &Geometry) -> Coords {
    let grav = cfg.body.gravity_m_per_s2;
    let q0 = &g.q0;
    let mut out = Coords::zeros();
    out[Y_B] += grav * cfg.body.m1_kg();
    out[Y_C] += grav * cfg.body.m2_kg();
    for (mass, _, point, _) in segment_list(cfg, g) {
        let j = point.jacobian(q0);
        for i in 0..N_COORDS {
            out[i] += grav * mass * j[i].y;
        }
    }
    out
}

/// Static element forces `F_n = ∂U/∂Δ_n` at the reference posture that balance gravity on the
/// seven free coordinates (N for linear elements — positive = tension/extension — and N·m for
/// angular ones). Eight unknowns, seven equations: **assumption** F_c = 0 (the toe joint carries
/// no static moment, the toes rest on the ground under their own weight), which leaves a square
/// system. (The alternative F_b = 0 puts the toe element g in tension, pulling the toes down —
/// not a contact.)
pub fn static_preloads(
    cfg: &FootAnkleConfig,
    conv: RelativeAngleConvention,
) -> Result<[f64; 8], ModelError> {
    let g = Geometry::new(cfg);
    let q0 = g.q0;
    let jac: [Coords; 8] = std::array::from_fn(|n| deformation_jacobian(&g, n, &q0, conv));
    let grav = gravity_gradient(cfg, &g);
    let unknowns = [0usize, 1, 3, 4, 5, 6, 7];
    let a = Mat7::from_fn(|i, col| jac[unknowns[col]][i]);
    let rhs = Vec7::from_fn(|i, _| -grav[i]);
    let sol = a.lu().solve(&rhs).ok_or(ModelError::SingularEquilibrium)?;
    let mut f = [0.0; 8];
    for (col, &n) in unknowns.iter().enumerate() {
        f[n] = sol[col];
    }
    Ok(f)
}

/// `Σ F_n ∂²Δ_n/∂v² + g Σ m ∂²y/∂v²` at the reference.
pub(super) fn geometric_stiffness(
    cfg: &FootAnkleConfig,
    g: &Geometry,
    preloads: &[f64; 8],
) -> Mat8 {
    let q0 = g.q0;
    let mut k = Mat8::zeros();
    for (n, f) in preloads.iter().enumerate() {
        k += deformation_hessian(g, n, &q0) * *f;
    }
    let grav = cfg.body.gravity_m_per_s2;
    for (mass, _, point, _) in segment_list(cfg, g) {
        for (dof, v) in point.hessian_diagonal(&q0) {
            k[(dof, dof)] += grav * mass * v.y;
        }
    }
    k
}
