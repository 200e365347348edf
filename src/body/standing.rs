//! Standing-body payload models (thesis Ch. IV context: Matsumoto & Griffin's lumped models of
//! the standing person) and the interface a foot-ankle model plugs into.
//!
//! Owns: [`GroundContact`] (ground vertical motion in → contact force out, stepped with the
//! world) and [`TwoDofBody`], the two-mass Matsumoto–Griffin-type chain: `m1` on the ground
//! through `(k1, c1)`, `m2` on `m1` through `(k2, c2)`, vertical only.
//!
//! May use: nalgebra only (pure math; [`crate::sim`] applies the force to the platform).
//!
//! Integration: trapezoidal rule on the linear state equations (A-stable, second order, no
//! artificial damping), so very stiff or very damped elements (the foot model's damping reaches
//! 3.4e6 N·s/m) stay stable at any step.

use nalgebra::{Matrix4, Vector4};

/// Gravity used for the static weight, m/s².
pub const GRAVITY_MPS2: f64 = 9.81;

/// A payload standing on the platform, stepped with the world.
pub trait GroundContact {
    /// Advance by `dt_s` to the ground (platform) vertical displacement `ground_z_m` from its
    /// static position and velocity `ground_vz_mps` at the end of the step; return the vertical
    /// force the body exerts on the ground, N, world z (negative = pushes down; at rest it is
    /// `−m g`).
    fn step(&mut self, ground_z_m: f64, ground_vz_mps: f64, dt_s: f64) -> f64;
    /// Static mass carried by the ground, kg.
    fn static_mass_kg(&self) -> f64;
}

/// Parameters of the two-mass chain (SI: kg, N/m, N·s/m).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct TwoDofParams {
    pub m1_kg: f64,
    pub m2_kg: f64,
    pub k1_npm: f64,
    pub c1_nspm: f64,
    pub k2_npm: f64,
    pub c2_nspm: f64,
}

impl TwoDofParams {
    /// One foot's share of the thesis's body (Table 25 fit with apparent mass; digest §5):
    /// M1 = 57.4 % and M2 = 39.4 % of 35 kg, M1–ankle `(ka, ca) = (1.06e6, 6.52e5)`, M2–M1
    /// `(kh, ch) = (8.4e4, 1.78e3)`. Assumption: the ankle is taken as the ground (the foot's
    /// own bodies are the foot-ankle model's job).
    pub fn thesis_half_body() -> Self {
        Self {
            m1_kg: 0.574 * 35.0,
            m2_kg: 0.394 * 35.0,
            k1_npm: 1.06e6,
            c1_nspm: 6.52e5,
            k2_npm: 8.4e4,
            c2_nspm: 1.78e3,
        }
    }

    /// The whole standing body of mass `mass_kg` on both feet, for a payload without feet
    /// models: two [`thesis_half_body`](Self::thesis_half_body) chains in parallel (elements ×2),
    /// masses in the 57.4 : 39.4 ratio of model 2a scaled so that `M1 + M2 = mass_kg` (choice:
    /// what a force plate under the person weighs; the 3.2 % the thesis leaves to the foot
    /// segments is carried by M1 and M2 here). The element values stay the Table 25 fit of a
    /// 35 kg half body, so for another body mass the resonances move accordingly.
    pub fn thesis_whole_body(mass_kg: f64) -> Self {
        let half = Self::thesis_half_body();
        let share = mass_kg / (half.m1_kg + half.m2_kg);
        Self {
            m1_kg: half.m1_kg * share,
            m2_kg: half.m2_kg * share,
            k1_npm: 2.0 * half.k1_npm,
            c1_nspm: 2.0 * half.c1_nspm,
            k2_npm: 2.0 * half.k2_npm,
            c2_nspm: 2.0 * half.c2_nspm,
        }
    }

    /// Complex apparent mass `F/a_ground` at angular frequency `w` (rad/s), as (re, im), kg.
    pub fn apparent_mass(&self, w: f64) -> (f64, f64) {
        use std::ops::{Add, Div, Mul, Sub};
        #[derive(Clone, Copy)]
        struct C(f64, f64);
        impl Add for C {
            type Output = C;
            fn add(self, o: C) -> C {
                C(self.0 + o.0, self.1 + o.1)
            }
        }
        impl Sub for C {
            type Output = C;
            fn sub(self, o: C) -> C {
                C(self.0 - o.0, self.1 - o.1)
            }
        }
        impl Mul for C {
            type Output = C;
            fn mul(self, o: C) -> C {
                C(self.0 * o.0 - self.1 * o.1, self.0 * o.1 + self.1 * o.0)
            }
        }
        impl Div for C {
            type Output = C;
            fn div(self, o: C) -> C {
                let d = o.0 * o.0 + o.1 * o.1;
                C(
                    (self.0 * o.0 + self.1 * o.1) / d,
                    (self.1 * o.0 - self.0 * o.1) / d,
                )
            }
        }
        let p = *self;
        let z1 = C(p.k1_npm, w * p.c1_nspm);
        let z2 = C(p.k2_npm, w * p.c2_nspm);
        let w2 = C(-w * w, 0.0);
        // m2 relative to m1: X2 = z2 X1 / (z2 − m2 w²); m1: X1 (z1 + z2 − m1 w²) − z2 X2 = z1 Xg.
        let t2 = z2 / (z2 + w2 * C(p.m2_kg, 0.0));
        let x1 = z1 / (z1 + z2 + w2 * C(p.m1_kg, 0.0) - z2 * t2);
        // Ground force = z1 (Xg − X1) per unit Xg; apparent mass = force / (−w² Xg).
        let f = z1 * (C(1.0, 0.0) - x1);
        let am = f / w2;
        (am.0, am.1)
    }
}

/// The two-mass standing body, state relative to static equilibrium.
#[derive(Debug, Clone, PartialEq)]
pub struct TwoDofBody {
    pub params: TwoDofParams,
    /// `[z1, v1, z2, v2]`, m and m/s, from static equilibrium.
    state: Vector4<f64>,
    last_ground: (f64, f64),
    cache: Option<(f64, Matrix4<f64>, Matrix4<f64>)>,
}

impl TwoDofBody {
    pub fn new(params: TwoDofParams) -> Self {
        Self {
            params,
            state: Vector4::zeros(),
            last_ground: (0.0, 0.0),
            cache: None,
        }
    }

    fn a_matrix(&self) -> Matrix4<f64> {
        let p = &self.params;
        let (m1, m2) = (p.m1_kg, p.m2_kg);
        #[rustfmt::skip]
        let a = Matrix4::new(
            0.0, 1.0, 0.0, 0.0,
            -(p.k1_npm + p.k2_npm) / m1, -(p.c1_nspm + p.c2_nspm) / m1, p.k2_npm / m1, p.c2_nspm / m1,
            0.0, 0.0, 0.0, 1.0,
            p.k2_npm / m2, p.c2_nspm / m2, -p.k2_npm / m2, -p.c2_nspm / m2,
        );
        a
    }

    fn input(&self, zg: f64, vg: f64) -> Vector4<f64> {
        let p = &self.params;
        Vector4::new(0.0, (p.k1_npm * zg + p.c1_nspm * vg) / p.m1_kg, 0.0, 0.0)
    }

    /// State `[z1, v1, z2, v2]` from static equilibrium.
    pub fn state(&self) -> [f64; 4] {
        [self.state[0], self.state[1], self.state[2], self.state[3]]
    }
}

impl GroundContact for TwoDofBody {
    fn step(&mut self, ground_z_m: f64, ground_vz_mps: f64, dt_s: f64) -> f64 {
        let rebuild = !matches!(self.cache, Some((h, _, _)) if h == dt_s);
        if rebuild {
            let a = self.a_matrix();
            let i = Matrix4::identity();
            let lhs = (i - a * (0.5 * dt_s))
                .try_inverse()
                .unwrap_or_else(Matrix4::zeros);
            self.cache = Some((dt_s, lhs, i + a * (0.5 * dt_s)));
        }
        let (_, lhs, rhs) = self.cache.expect("cache set");
        let u0 = self.input(self.last_ground.0, self.last_ground.1);
        let u1 = self.input(ground_z_m, ground_vz_mps);
        self.state = lhs * (rhs * self.state + (u0 + u1) * (0.5 * dt_s));
        self.last_ground = (ground_z_m, ground_vz_mps);
        let p = &self.params;
        // Spring-damper force on m1 from the ground = −(force on the ground).
        let on_body =
            p.k1_npm * (ground_z_m - self.state[0]) + p.c1_nspm * (ground_vz_mps - self.state[1]);
        -(self.static_mass_kg() * GRAVITY_MPS2) + on_body
    }

    fn static_mass_kg(&self) -> f64 {
        self.params.m1_kg + self.params.m2_kg
    }
}
