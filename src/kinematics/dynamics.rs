//! Rigid inverse dynamics of the translating delta by virtual work (thesis 2.2): the actuator
//! forces that move the rigid machine along a platform trajectory `p(t)`.
//!
//! Owns: the pose of every moving part as a function of the platform position `p` (platform,
//! carriages, slider-side crosses, links, platform-side crosses), and the virtual-work balance
//! `Jᵀ f = Σ_b J_bᵀ w_b`, with `w_b = [m_b (a_b − g); I_b α_b + ω_b × I_b ω_b]` the inertia and
//! gravity wrench of body `b` at its centre of mass and `J_b = ∂(x_b, θ_b)/∂p`.
//!
//! May use: nalgebra and [`super::Geometry`] only. It is the independent check of the rapier twin
//! ([`crate::sim`]): it shares no code with it beyond the geometry.
//!
//! ## Conventions
//! - SI units; world frame z up; `p` is the platform centre (TCP), eq 2.7 conventions of
//!   [`super`].
//! - Each part is given with its centre of mass and inertia (about the CoM, world axes) **at
//!   home**, relative to its origin: the slider-side cardan centre for carriage, lower cross and
//!   link; the platform-side cardan centre for the upper cross; the TCP for the platform.
//! - Part rotations: the carriage and the platform translate only; both crosses of chain `i`
//!   rotate by `Rot(a_i, θ1)` (their outer axis `a_i` is parallel to the fixed tangential axis);
//!   the link rotates by `Rot(a_i, θ1)·Rot(b_i, θ2)` with `b_i` the link-side cross axis at home.
//!   `θ1, θ2` follow from the link direction (eq 2.21). Proof of the upper cross's rotation: the
//!   chain link → `b` → cross → `a` → wedge ends on a non-rotating wedge, and the decomposition of
//!   the link's rotation into `Rot(a, ·)·Rot(b, ·)` is unique.
//! - Actuator force `f_i` is the vertical force the screw exerts on carriage `i`, N (positive up).
//!
//! Numerics: `J_b` and the velocity-product terms are central finite differences of the exact
//! pose functions in `p` (steps [`JACOBIAN_STEP_M`], [`CURVATURE_STEP_M`]); their truncation error
//! is below 1e-6 relative for the machine's dimensions (checked in the tests against the
//! closed-form massless-link solution).

use super::{Geometry, KinematicsError};
use nalgebra::{Matrix3, Rotation3, Unit, Vector3};

/// Step of the central differences for the part Jacobians `∂(x, θ)/∂p`, m.
pub const JACOBIAN_STEP_M: f64 = 1e-6;
/// Step of the second directional differences (velocity-product terms), m.
pub const CURVATURE_STEP_M: f64 = 1e-4;

/// Mass properties of one rigid part, at home, relative to the part's origin (see module doc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigidPart {
    pub mass_kg: f64,
    /// CoM relative to the part origin, world axes at home, m.
    pub com_m: Vector3<f64>,
    /// Inertia about the CoM, world axes at home, kg·m².
    pub inertia_kgm2: Matrix3<f64>,
}

impl RigidPart {
    /// A part without mass (for a massless-link idealisation).
    pub fn massless() -> Self {
        Self {
            mass_kg: 0.0,
            com_m: Vector3::zeros(),
            inertia_kgm2: Matrix3::zeros(),
        }
    }
}

/// One chain's parts and cardan axes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChainParts {
    pub carriage: RigidPart,
    pub lower_cross: RigidPart,
    pub link: RigidPart,
    pub upper_cross: RigidPart,
    /// Outer cardan axis `a_i` (tangential, fixed in the world for the lower cardan), unit.
    pub axis_a: Vector3<f64>,
    /// Link-side cross axis `b_i` at home, unit, perpendicular to `a_i` and to the home link.
    pub axis_b: Vector3<f64>,
}

/// The rigid translating delta: geometry, parts and gravity.
#[derive(Debug, Clone, PartialEq)]
pub struct RigidDelta {
    pub geometry: Geometry,
    /// Platform centre at home, m (defines the home link directions).
    pub home_m: Vector3<f64>,
    /// Platform with everything rigidly attached (wedges, payload), relative to the TCP.
    pub platform: RigidPart,
    pub chains: [ChainParts; 3],
    /// Gravity vector, m/s² (e.g. `[0, 0, −9.81]`).
    pub gravity_mps2: Vector3<f64>,
}

/// Pose of one part: CoM position (m) and rotation from home.
#[derive(Debug, Clone, Copy)]
struct PartPose {
    com_m: Vector3<f64>,
    rotation: Rotation3<f64>,
}

/// Platform state along a trajectory: position, velocity, acceleration (m, m/s, m/s²).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlatformState {
    pub p_m: Vector3<f64>,
    pub v_mps: Vector3<f64>,
    pub a_mps2: Vector3<f64>,
}

/// Rotation vector (axis × angle) of `r`, rad.
fn log_rot(r: &Rotation3<f64>) -> Vector3<f64> {
    r.scaled_axis()
}

impl RigidDelta {
    /// Number of parts per evaluation: platform + 4 per chain.
    const PARTS: usize = 13;

    fn parts(&self) -> [&RigidPart; Self::PARTS] {
        let c = &self.chains;
        [
            &self.platform,
            &c[0].carriage,
            &c[0].lower_cross,
            &c[0].link,
            &c[0].upper_cross,
            &c[1].carriage,
            &c[1].lower_cross,
            &c[1].link,
            &c[1].upper_cross,
            &c[2].carriage,
            &c[2].lower_cross,
            &c[2].link,
            &c[2].upper_cross,
        ]
    }

    /// Cardan angles `(θ1, θ2)` of chain `i` at platform position `p`, rad (see module doc).
    pub fn cardan_angles_rad(
        &self,
        p: &Vector3<f64>,
        i: usize,
    ) -> Result<(f64, f64), KinematicsError> {
        let ch = &self.chains[i];
        let u0 = self.geometry.link_unit(&self.home_m, i)?;
        let u = self.geometry.link_unit(p, i)?;
        let a = ch.axis_a;
        let c = ch.axis_b.cross(&u0); // Rot(b, θ2) u0 = cos θ2 u0 + sin θ2 c, c = ±a
        let ca = c.dot(&a);
        let s2 = (u.dot(&a) / ca).clamp(-1.0, 1.0);
        let th2 = s2.asin();
        // Rot(a, θ1) maps u0 onto w = (u − sin θ2 c)/cos θ2, which is perpendicular to a.
        let w = (u - c * s2) / th2.cos();
        let th1 = u0.cross(&w).dot(&a).atan2(u0.dot(&w));
        Ok((th1, th2))
    }

    /// Poses of all parts at platform position `p`.
    fn poses(&self, p: &Vector3<f64>) -> Result<[PartPose; Self::PARTS], KinematicsError> {
        let q = self.geometry.inverse(p)?;
        let mut out = [PartPose {
            com_m: Vector3::zeros(),
            rotation: Rotation3::identity(),
        }; Self::PARTS];
        out[0] = PartPose {
            com_m: p + self.platform.com_m,
            rotation: Rotation3::identity(),
        };
        for i in 0..3 {
            let ch = &self.chains[i];
            let s = self.geometry.actuator_axis_xy(i);
            let lower = Vector3::new(s.x, s.y, q[i]);
            let upper = p + self.geometry.platform_joint_offset(i);
            let (th1, th2) = self.cardan_angles_rad(p, i)?;
            let r_cross = Rotation3::from_axis_angle(&Unit::new_normalize(ch.axis_a), th1);
            let r_link = r_cross * Rotation3::from_axis_angle(&Unit::new_normalize(ch.axis_b), th2);
            let k = 1 + 4 * i;
            out[k] = PartPose {
                com_m: lower + ch.carriage.com_m,
                rotation: Rotation3::identity(),
            };
            out[k + 1] = PartPose {
                com_m: lower + r_cross * ch.lower_cross.com_m,
                rotation: r_cross,
            };
            out[k + 2] = PartPose {
                com_m: lower + r_link * ch.link.com_m,
                rotation: r_link,
            };
            out[k + 3] = PartPose {
                com_m: upper + r_cross * ch.upper_cross.com_m,
                rotation: r_cross,
            };
        }
        Ok(out)
    }

    /// Part Jacobians at `p`: for each part, `(∂x/∂p, ∂θ/∂p)` (3×3 each), by central differences.
    #[allow(clippy::type_complexity)]
    fn part_jacobians(
        &self,
        p: &Vector3<f64>,
    ) -> Result<[(Matrix3<f64>, Matrix3<f64>); Self::PARTS], KinematicsError> {
        let h = JACOBIAN_STEP_M;
        let mut out = [(Matrix3::zeros(), Matrix3::zeros()); Self::PARTS];
        for k in 0..3 {
            let mut e = Vector3::zeros();
            e[k] = h;
            let plus = self.poses(&(p + e))?;
            let minus = self.poses(&(p - e))?;
            for (b, o) in out.iter_mut().enumerate() {
                let dx = (plus[b].com_m - minus[b].com_m) / (2.0 * h);
                let dth = log_rot(&(plus[b].rotation * minus[b].rotation.inverse())) / (2.0 * h);
                o.0.set_column(k, &dx);
                o.1.set_column(k, &dth);
            }
        }
        Ok(out)
    }

    /// Actuator forces `f` (N, on the carriages, positive up) for the platform state `s`:
    /// the solution of `Jᵀ f = Σ_b J_bᵀ w_b` (virtual work, all constraints ideal).
    pub fn actuator_forces_n(&self, s: &PlatformState) -> Result<Vector3<f64>, KinematicsError> {
        let p = s.p_m;
        let jac = self.part_jacobians(&p)?;
        let poses = self.poses(&p)?;
        // Velocity-product terms: the second directional derivative of the poses along ṗ gives
        // the centripetal parts of a_b; the change of the angular Jacobian along ṗ gives those of α_b.
        let speed = s.v_mps.norm();
        let (acc_v, alpha_v, omega): (Vec<_>, Vec<_>, Vec<_>) = if speed > 0.0 {
            let eps = CURVATURE_STEP_M;
            let dir = s.v_mps / speed;
            let plus = self.poses(&(p + dir * eps))?;
            let minus = self.poses(&(p - dir * eps))?;
            let jp = self.part_jacobians(&(p + dir * eps))?;
            let jm = self.part_jacobians(&(p - dir * eps))?;
            let mut acc = Vec::with_capacity(Self::PARTS);
            let mut alp = Vec::with_capacity(Self::PARTS);
            let mut om = Vec::with_capacity(Self::PARTS);
            for b in 0..Self::PARTS {
                let d2x = (plus[b].com_m - poses[b].com_m * 2.0 + minus[b].com_m) / (eps * eps);
                acc.push(d2x * speed * speed);
                let djw = (jp[b].1 - jm[b].1) / (2.0 * eps);
                alp.push(djw * s.v_mps * speed);
                om.push(jac[b].1 * s.v_mps);
            }
            (acc, alp, om)
        } else {
            (
                vec![Vector3::zeros(); Self::PARTS],
                vec![Vector3::zeros(); Self::PARTS],
                vec![Vector3::zeros(); Self::PARTS],
            )
        };
        let mut generalised_n = Vector3::zeros();
        for (b, part) in self.parts().iter().enumerate() {
            let (jx, jw) = &jac[b];
            let a = jx * s.a_mps2 + acc_v[b];
            let alpha = jw * s.a_mps2 + alpha_v[b];
            let r = poses[b].rotation;
            let inertia = r.matrix() * part.inertia_kgm2 * r.matrix().transpose();
            let force = (a - self.gravity_mps2) * part.mass_kg;
            let w = omega[b];
            let torque = inertia * alpha + w.cross(&(inertia * w));
            generalised_n += jx.transpose() * force + jw.transpose() * torque;
        }
        let jt = self.geometry.jacobian(&p)?.transpose();
        let f = jt.try_inverse().ok_or(KinematicsError::NoForwardSolution {
            q_m: [p.x, p.y, p.z],
        })? * generalised_n;
        Ok(f)
    }

    /// Link axial forces for massless links, N (tension positive): `Σ N_i u_i` balances the
    /// platform's `m (a − g)` (Newton on the translating platform). Exact only when links and
    /// crosses have no mass; used as an order-of-magnitude check of the twin's link forces.
    pub fn massless_link_axial_forces_n(
        &self,
        s: &PlatformState,
    ) -> Result<Vector3<f64>, KinematicsError> {
        let mut u = Matrix3::zeros();
        for i in 0..3 {
            u.set_column(i, &self.geometry.link_unit(&s.p_m, i)?);
        }
        let rhs = (s.a_mps2 - self.gravity_mps2) * self.platform.mass_kg;
        // The links pull the platform towards the sliders: force on the platform = −N_i u_i.
        let n = u.try_inverse().ok_or(KinematicsError::NoForwardSolution {
            q_m: [s.p_m.x, s.p_m.y, s.p_m.z],
        })? * (-rhs);
        Ok(n)
    }
}
