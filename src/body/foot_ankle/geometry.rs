//! Exact (non-linear) planar geometry of the foot-ankle model, reconstructed from the text of
//! thesis 4.2–4.3 (Fig. 64 itself is not in the text). Every choice is stated here.
//!
//! # Frame and senses
//! Plane x–y, y vertical up. The foot faces −x (toes at −x, heel at +x): this is the only view in
//! which the senses the thesis gives are all consistent with the output equations 4.12–4.16
//! (θ1 of the heel segment "anticlockwise" from the vertical and θ2, θ3 of the forefoot
//! segments "clockwise" from the vertical both open away from the vertical through the ankle).
//! Each angle is the absolute angle of its segment (eq 4.2 adds `I_j θ̇_j²`, which is right only
//! for absolute angles).
//!
//! # Chain (choices)
//! - **Ankle A** = `(0, y_A)`: the hinge where S3 and S4 meet; it moves vertically only
//!   (the thesis has no horizontal DOF; the leg is assumed to hold it horizontally).
//! - **S4** (calcaneus + talus) hangs from A to the heel `P4 = A + l4 (sin θ1, −cos θ1)`
//!   (eq 4.15: `y4 = y_A − l4/2 cos θ1` is its midpoint).
//! - **S3** (navicular + cuneiform) hangs from A to the midfoot `P3 = A + l3 (−sin θ2, −cos θ2)`
//!   (eq 4.14).
//! - **S2** (metatarsals) from P3 to the forefoot `P2 = P3 + l2 (−sin θ3, −cos θ3)` (eq 4.13).
//! - **S1** (toes) from P2 to the toe tip `P1 = P2 + l1 (cos θ4, sin θ4)`: at θ4 = 180° the toes
//!   point forward (−x) and eq 4.12 (`+ l1 sin θ4`) holds literally. (The text calls θ4
//!   clockwise; with eq 4.12's sign it is anticlockwise from the backward horizontal — the sign
//!   only fixes the sense of the toe relative rotation, see [`super::RelativeAngleConvention`].)
//! - **Hinges**: S3–S4 at A with the angular element b; S1–S2 at P2 with the angular element c;
//!   the S2–S3 hinge at P3 is **free** (no element: the arch is held by the fascia d).
//! - **d** (plantar fascia): a linear element along the straight line P4–P2 (distal ends of S4
//!   and S2); its deformation is the change of the distance |P2 − P4|.
//! - **e, f, g**: vertical elements from the heel P4 (e), forefoot P2 (f) and toe tip P1 (g) to
//!   the ground, with a roller at the ground, so their deformation is exactly
//!   `y_point − y_in` minus the rest value, whatever the horizontal motion.
//! - **a** between M1 and A, **h** between M2 and M1: vertical.
//! - Segment centres of mass at mid-length (uniform mass, thesis 4.2).
//!
//! Generalised coordinates, in the order of eq 4.1: `v = [y_A, y_B, y_C, θ1, θ2, θ3, θ4, y_in]`
//! (y_B is M1, y_C is M2; angles in radians).

use nalgebra::{SVector, Vector2};

use super::params::FootAnkleConfig;

/// Number of coordinates of eq 4.1 (7 free + 1 constrained).
pub const N_COORDS: usize = 8;
/// Index of y_A (ankle, m).
pub const Y_A: usize = 0;
/// Index of y_B (M1, m).
pub const Y_B: usize = 1;
/// Index of y_C (M2, m).
pub const Y_C: usize = 2;
/// Index of θ1 (S4, rad).
pub const TH1: usize = 3;
/// Index of θ2 (S3, rad).
pub const TH2: usize = 4;
/// Index of θ3 (S2, rad).
pub const TH3: usize = 5;
/// Index of θ4 (S1, rad).
pub const TH4: usize = 6;
/// Index of y_in (ground, m): the constrained coordinate.
pub const Y_IN: usize = 7;

/// Coordinate vector of eq 4.1.
pub type Coords = SVector<f64, N_COORDS>;

/// Reference ankle height above the ground's reference, m. **Assumption**: it has no effect on
/// the model (the ground elements are vertical and absorb it in their rest length); 0.1 m keeps
/// every point above the ground.
pub const ANKLE_HEIGHT_M: f64 = 0.1;

/// Direction function of a segment: the unit vector from its proximal to its distal end as a
/// function of its angle (each has `u'' = −u`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    /// S4: `(sin θ, −cos θ)`.
    Heel,
    /// S3, S2: `(−sin θ, −cos θ)`.
    Forward,
    /// S1: `(cos θ, sin θ)`.
    Toe,
}

impl Direction {
    pub fn unit(self, th: f64) -> Vector2<f64> {
        let (s, c) = th.sin_cos();
        match self {
            Direction::Heel => Vector2::new(s, -c),
            Direction::Forward => Vector2::new(-s, -c),
            Direction::Toe => Vector2::new(c, s),
        }
    }
    pub fn derivative(self, th: f64) -> Vector2<f64> {
        let (s, c) = th.sin_cos();
        match self {
            Direction::Heel => Vector2::new(c, s),
            Direction::Forward => Vector2::new(-c, s),
            Direction::Toe => Vector2::new(-s, c),
        }
    }
}

/// A point of the chain: `A + Σ length · u(θ_dof)`.
#[derive(Debug, Clone, PartialEq)]
pub struct ChainPoint {
    pub terms: Vec<(usize, f64, Direction)>,
}

impl ChainPoint {
    /// Position at `q`, m.
    pub fn position(&self, q: &Coords) -> Vector2<f64> {
        let mut p = Vector2::new(0.0, q[Y_A]);
        for &(dof, l, dir) in &self.terms {
            p += dir.unit(q[dof]) * l;
        }
        p
    }
    /// Jacobian ∂p/∂v (2 × 8) at `q`.
    pub fn jacobian(&self, q: &Coords) -> [Vector2<f64>; N_COORDS] {
        let mut j = [Vector2::zeros(); N_COORDS];
        j[Y_A] = Vector2::new(0.0, 1.0);
        for &(dof, l, dir) in &self.terms {
            j[dof] += dir.derivative(q[dof]) * l;
        }
        j
    }
    /// The non-zero second derivatives ∂²p/∂θ² (diagonal, one per term): `−l u(θ)`.
    pub fn hessian_diagonal(&self, q: &Coords) -> Vec<(usize, Vector2<f64>)> {
        self.terms
            .iter()
            .map(|&(dof, l, dir)| (dof, -dir.unit(q[dof]) * l))
            .collect()
    }
}

/// The named points of the model.
#[derive(Debug, Clone, PartialEq)]
pub struct Geometry {
    /// Heel, distal end of S4 (element e).
    pub heel: ChainPoint,
    /// Midpoint of S4 (output y4, eq 4.15) — also the S4 centre of mass.
    pub s4_mid: ChainPoint,
    /// Midfoot, distal end of S3 (output y3, eq 4.14).
    pub midfoot: ChainPoint,
    pub s3_mid: ChainPoint,
    /// Forefoot, distal end of S2 (output y2, eq 4.13; elements d, f).
    pub forefoot: ChainPoint,
    pub s2_mid: ChainPoint,
    /// Toe tip, distal end of S1 (output y1, eq 4.12; element g).
    pub toe: ChainPoint,
    pub s1_mid: ChainPoint,
    /// Reference (static-equilibrium) coordinates.
    pub q0: Coords,
}

impl Geometry {
    pub fn new(cfg: &FootAnkleConfig) -> Self {
        let s = &cfg.segments;
        let (l1, l2, l3, l4) = (s.s1.length_m, s.s2.length_m, s.s3.length_m, s.s4.length_m);
        let p = &cfg.posture;
        let mut q0 = Coords::zeros();
        q0[Y_A] = ANKLE_HEIGHT_M;
        q0[TH1] = p.theta1_deg.to_radians();
        q0[TH2] = p.theta2_deg.to_radians();
        q0[TH3] = p.theta3_deg.to_radians();
        q0[TH4] = p.theta4_deg.to_radians();
        let heel_t = |l| vec![(TH1, l, Direction::Heel)];
        let mid_t = |l| vec![(TH2, l, Direction::Forward)];
        let fore_t = |l| vec![(TH2, l3, Direction::Forward), (TH3, l, Direction::Forward)];
        let toe_t = |l| {
            vec![
                (TH2, l3, Direction::Forward),
                (TH3, l2, Direction::Forward),
                (TH4, l, Direction::Toe),
            ]
        };
        Geometry {
            heel: ChainPoint { terms: heel_t(l4) },
            s4_mid: ChainPoint {
                terms: heel_t(l4 / 2.0),
            },
            midfoot: ChainPoint { terms: mid_t(l3) },
            s3_mid: ChainPoint {
                terms: mid_t(l3 / 2.0),
            },
            forefoot: ChainPoint { terms: fore_t(l2) },
            s2_mid: ChainPoint {
                terms: fore_t(l2 / 2.0),
            },
            toe: ChainPoint { terms: toe_t(l1) },
            s1_mid: ChainPoint {
                terms: toe_t(l1 / 2.0),
            },
            q0,
        }
    }
}
