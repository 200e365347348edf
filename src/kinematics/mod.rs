//! Kinematics of the linear delta robot with vertical actuators (thesis 2.1.1, eqs 2.1–2.22).
//!
//! Owns: the geometry (base radius `s`, platform joint radius `b`, link length `l`, actuator
//! angles 0/120/240°), inverse kinematics (eq 2.7), direct kinematics (eqs 2.10–2.16, re-derived),
//! the Jacobian ∂q/∂p (eqs 2.20–2.22), the inverse condition number σmin/σmax (Olds, eq 2.23) and
//! the pose checks (workspace box, stroke, cardan swing).
//!
//! May use: nalgebra only. Knows nothing of rapier, rerun or files.
//!
//! ## Conventions
//! - SI units: metres, radians.
//! - `p` is the platform centre (TCP) in the fixed frame O, z up. The platform only translates.
//! - `q_i` is the height of the slider-side cardan centre of actuator `i`, on the same z axis as
//!   `p_z`. With eq 2.7's negative root the sliders sit **below** the platform joints:
//!   `q_i = p_z − h_i`, `h_i = sqrt(l² − |d_i,xy|²) > 0`.
//! - `d_i = p + b_i − s_i` (eq 2.2), `b_i`, `s_i` radial at angle `θ_i`; `D = s − b`.
//!
//! ## Where the printed equations slip (and what this module does instead)
//! - Eq 2.10 prints `−(b−s)²`; expanding 2.9 (`b² + s² − 2 b·s`) gives `+(b−s)²`. The direct
//!   kinematics here is derived from `|d_i − q_i ẑ|² = l²` directly, not transcribed.
//! - Eq 2.22 prints `P_x + D` where eq 2.21 gives `p_x + (b − s) = p_x − D`: the printed matrix is
//!   the mirror image `p → −p`. The Jacobian here follows 2.21. Over a workspace symmetric about
//!   the origin the ICN extremes are the same either way.
//! - Annex 2 squares `J` element-wise (`J.*J`) instead of forming `JᵀJ`; eq 2.28 takes `√Δ` with
//!   `atan`. Neither is used: singular values come from an SVD of `J`. (Element-wise squaring gives
//!   ICN 0.00–0.53 for the chosen design, not the 0.55–0.91 the thesis reports: the thesis's
//!   numbers came from true singular values.)

pub mod dynamics;

use nalgebra::{Matrix3, Vector2, Vector3};
use thiserror::Error;

/// Errors of the kinematics module. Every variant names the pose or actuator concerned.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum KinematicsError {
    #[error("invalid geometry: {name} = {value} m ({expected})")]
    InvalidGeometry {
        name: &'static str,
        value: f64,
        expected: &'static str,
    },
    #[error(
        "pose ({x_m:.4}, {y_m:.4}, {z_m:.4}) m is out of reach of link {actuator}: horizontal distance \
         {reach_m:.4} m ≥ link length {link_m:.4} m"
    )]
    Unreachable {
        x_m: f64,
        y_m: f64,
        z_m: f64,
        actuator: usize,
        reach_m: f64,
        link_m: f64,
    },
    #[error(
        "slider positions {q_m:?} m have no direct-kinematics solution with the platform above the sliders"
    )]
    NoForwardSolution { q_m: [f64; 3] },
    #[error(
        "actuator {actuator} at {position_m:.4} m leaves its stroke [{min_m:.4}, {max_m:.4}] m"
    )]
    OutOfStroke {
        actuator: usize,
        position_m: f64,
        min_m: f64,
        max_m: f64,
    },
    #[error("cardan swing of link {actuator} is {angle_deg:.2}° > limit {limit_deg:.2}°")]
    SwingLimit {
        actuator: usize,
        angle_deg: f64,
        limit_deg: f64,
    },
}

/// The defining dimensions of the delta (thesis 2.1.1: `s`, `b`, `l`).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Geometry {
    /// `s`: distance of each actuator axis from the machine axis, m.
    pub base_radius_m: f64,
    /// `b`: distance of each platform-side cardan centre from the platform centre, m.
    pub platform_radius_m: f64,
    /// `l`: cardan-centre to cardan-centre length of each link, m.
    pub link_length_m: f64,
    /// `θ_i`: azimuth of actuator `i`, rad (thesis: `2π(i−1)/3`).
    pub actuator_angles_rad: [f64; 3],
}

/// Actuator azimuths of the thesis: 0°, 120°, 240°.
pub const THESIS_ANGLES_RAD: [f64; 3] = [
    0.0,
    2.0 * std::f64::consts::PI / 3.0,
    4.0 * std::f64::consts::PI / 3.0,
];

impl Geometry {
    /// A geometry with the thesis's actuator angles. All lengths must be finite and positive and
    /// the link must be longer than `s − b` (otherwise the home pose is unreachable).
    pub fn new(
        base_radius_m: f64,
        platform_radius_m: f64,
        link_length_m: f64,
    ) -> Result<Self, KinematicsError> {
        Self::with_angles(
            base_radius_m,
            platform_radius_m,
            link_length_m,
            THESIS_ANGLES_RAD,
        )
    }

    /// A geometry with arbitrary actuator azimuths (rad).
    pub fn with_angles(
        base_radius_m: f64,
        platform_radius_m: f64,
        link_length_m: f64,
        actuator_angles_rad: [f64; 3],
    ) -> Result<Self, KinematicsError> {
        for (name, value) in [
            ("base_radius", base_radius_m),
            ("platform_radius", platform_radius_m),
            ("link_length", link_length_m),
        ] {
            if !value.is_finite() || value <= 0.0 {
                return Err(KinematicsError::InvalidGeometry {
                    name,
                    value,
                    expected: "a finite length > 0",
                });
            }
        }
        if link_length_m <= (base_radius_m - platform_radius_m).abs() {
            return Err(KinematicsError::InvalidGeometry {
                name: "link_length",
                value: link_length_m,
                expected: "longer than |s − b| so that the home pose is reachable",
            });
        }
        Ok(Self {
            base_radius_m,
            platform_radius_m,
            link_length_m,
            actuator_angles_rad,
        })
    }

    /// The design of the thesis: s = 420 mm, b = 250 mm, l = 215 mm (2.1.1).
    pub fn thesis() -> Self {
        Self::new(0.420, 0.250, 0.215).expect("thesis geometry is valid")
    }

    /// `D = s − b`, m.
    pub fn offset_m(&self) -> f64 {
        self.base_radius_m - self.platform_radius_m
    }

    /// Radial unit vector of actuator `i` (0-based), horizontal.
    pub fn radial(&self, i: usize) -> Vector2<f64> {
        let t = self.actuator_angles_rad[i];
        Vector2::new(t.cos(), t.sin())
    }

    /// The actuator frame of chain `i` (0-based): x radial (outwards), y tangential (the
    /// slider-side cardan's outer pin axis), z vertical; unit vectors in the fixed frame.
    pub fn actuator_frame(&self, i: usize) -> [Vector3<f64>; 3] {
        let r = self.radial(i);
        [
            Vector3::new(r.x, r.y, 0.0),
            Vector3::new(-r.y, r.x, 0.0),
            Vector3::z(),
        ]
    }

    /// `s_i`, the actuator axis position in the horizontal plane (m).
    pub fn actuator_axis_xy(&self, i: usize) -> Vector2<f64> {
        self.radial(i) * self.base_radius_m
    }

    /// `b_i`, the platform-side cardan centre relative to the platform centre (m, z = 0).
    pub fn platform_joint_offset(&self, i: usize) -> Vector3<f64> {
        let r = self.radial(i) * self.platform_radius_m;
        Vector3::new(r.x, r.y, 0.0)
    }

    /// Horizontal part of `d_i = p + b_i − s_i` (eq 2.2), m.
    pub fn link_xy(&self, p: &Vector3<f64>, i: usize) -> Vector2<f64> {
        Vector2::new(p.x, p.y) - self.radial(i) * self.offset_m()
    }

    /// Vertical rise `h_i = p_z − q_i = sqrt(l² − |d_i,xy|²)` of link `i`, m.
    pub fn link_rise_m(&self, p: &Vector3<f64>, i: usize) -> Result<f64, KinematicsError> {
        let dxy = self.link_xy(p, i);
        let r2 = dxy.norm_squared();
        let l2 = self.link_length_m * self.link_length_m;
        if r2 >= l2 || !r2.is_finite() {
            return Err(KinematicsError::Unreachable {
                x_m: p.x,
                y_m: p.y,
                z_m: p.z,
                actuator: i + 1,
                reach_m: r2.sqrt(),
                link_m: self.link_length_m,
            });
        }
        Ok((l2 - r2).sqrt())
    }

    /// Inverse kinematics, eq 2.7: slider heights `q_i = p_z − sqrt(l² − |d_i,xy|²)`, m.
    pub fn inverse(&self, p: &Vector3<f64>) -> Result<Vector3<f64>, KinematicsError> {
        let mut q = Vector3::zeros();
        for i in 0..3 {
            q[i] = p.z - self.link_rise_m(p, i)?;
        }
        Ok(q)
    }

    /// Direct kinematics (eqs 2.10–2.16, re-derived): the platform centre for slider heights `q`.
    ///
    /// From `|d_i − q_i ẑ|² = l²` with `d_i = p − D u_i`:
    /// `|p|² + D² − l² − 2D u_i·p_xy + q_i² − 2 p_z q_i = 0`. Differences of two of these are
    /// linear in `p_xy` for given `p_z`, so `p_xy = a + c p_z`; back-substitution gives
    /// `α p_z² + β p_z + γ = 0` (eq 2.13). The root with the platform above all sliders is taken.
    pub fn forward(&self, q: &Vector3<f64>) -> Result<Vector3<f64>, KinematicsError> {
        let d = self.offset_m();
        let u: [Vector2<f64>; 3] = [self.radial(0), self.radial(1), self.radial(2)];
        // Row k (k = 1, 2): (eq_0 − eq_k):  −2D (u_0 − u_k)·p_xy = −(q_0² − q_k²) + 2 p_z (q_0 − q_k)
        let m = nalgebra::Matrix2::new(
            -2.0 * d * (u[0].x - u[1].x),
            -2.0 * d * (u[0].y - u[1].y),
            -2.0 * d * (u[0].x - u[2].x),
            -2.0 * d * (u[0].y - u[2].y),
        );
        let inv = m.try_inverse().ok_or(KinematicsError::NoForwardSolution {
            q_m: [q.x, q.y, q.z],
        })?;
        let rhs_const = Vector2::new(-(q[0] * q[0] - q[1] * q[1]), -(q[0] * q[0] - q[2] * q[2]));
        let rhs_lin = Vector2::new(2.0 * (q[0] - q[1]), 2.0 * (q[0] - q[2]));
        let a = inv * rhs_const; // p_xy = a + c p_z
        let c = inv * rhs_lin;
        // Equation of actuator 0 written as |p_xy − D u_0|² + (p_z − q_0)² = l².
        let e = a - u[0] * d;
        let alpha = c.norm_squared() + 1.0;
        let beta = 2.0 * (e.dot(&c) - q[0]);
        let gamma = e.norm_squared() + q[0] * q[0] - self.link_length_m * self.link_length_m;
        let disc = beta * beta - 4.0 * alpha * gamma;
        if disc.is_nan() || disc < 0.0 {
            return Err(KinematicsError::NoForwardSolution {
                q_m: [q.x, q.y, q.z],
            });
        }
        // The larger root puts the platform above the sliders (eq 2.7's branch).
        let sq = disc.sqrt();
        let pz = if beta <= 0.0 {
            (-beta + sq) / (2.0 * alpha)
        } else {
            2.0 * gamma / (-beta - sq)
        };
        let pxy = a + c * pz;
        let p = Vector3::new(pxy.x, pxy.y, pz);
        for i in 0..3 {
            if p.z - q[i] <= 0.0 {
                return Err(KinematicsError::NoForwardSolution {
                    q_m: [q.x, q.y, q.z],
                });
            }
        }
        Ok(p)
    }

    /// Unit vector of link `i` from the slider cardan to the platform cardan, eq 2.21.
    pub fn link_unit(&self, p: &Vector3<f64>, i: usize) -> Result<Vector3<f64>, KinematicsError> {
        let dxy = self.link_xy(p, i);
        let h = self.link_rise_m(p, i)?;
        Ok(Vector3::new(dxy.x, dxy.y, h) / self.link_length_m)
    }

    /// The point where the three link lines meet (least squares: the point nearest to all
    /// three), world, m; `None` when the links are parallel (`b = s`). At home it lies on the
    /// platform's axis, above the platform joints (the sliders are below them): the platform can
    /// pitch or yaw about it without stretching a link or moving a screw (digest §3), so it is
    /// the centre of the platform's pitch.
    pub fn link_lines_meeting_point(
        &self,
        p: &Vector3<f64>,
    ) -> Result<Option<Vector3<f64>>, KinematicsError> {
        let mut a = Matrix3::zeros();
        let mut rhs = Vector3::zeros();
        for i in 0..3 {
            let u = self.link_unit(p, i)?;
            let normal = Matrix3::identity() - u * u.transpose();
            a += normal;
            rhs += normal * (p + self.platform_joint_offset(i));
        }
        // Parallel links make `a` rank 2 (its smallest eigenvalue 0); three distinct directions
        // give it no eigenvalue below ~ the square of their spread.
        if a.symmetric_eigenvalues().min() < 1e-9 {
            return Ok(None);
        }
        Ok(a.lu().solve(&rhs))
    }

    /// Jacobian `J = ∂q/∂p` (eqs 2.20–2.22): row `i` is `[d_x/h_i, d_y/h_i, 1]`, so that
    /// `q̇ = J ṗ`. Independent of `p_z`.
    pub fn jacobian(&self, p: &Vector3<f64>) -> Result<Matrix3<f64>, KinematicsError> {
        let mut j = Matrix3::zeros();
        for i in 0..3 {
            let dxy = self.link_xy(p, i);
            let h = self.link_rise_m(p, i)?;
            j[(i, 0)] = dxy.x / h;
            j[(i, 1)] = dxy.y / h;
            j[(i, 2)] = 1.0;
        }
        Ok(j)
    }

    /// Inverse condition number of the Jacobian at `p` (Olds): σmin/σmax ∈ (0, 1].
    pub fn icn(&self, p: &Vector3<f64>) -> Result<f64, KinematicsError> {
        Ok(inverse_condition_number(&self.jacobian(p)?))
    }

    /// Swing of each link's direction away from its home direction (platform at `home`), rad.
    /// This is the angle the cardan pair must take up relative to its neutral position.
    pub fn swing_rad(
        &self,
        p: &Vector3<f64>,
        home: &Vector3<f64>,
    ) -> Result<[f64; 3], KinematicsError> {
        let mut out = [0.0; 3];
        for (i, o) in out.iter_mut().enumerate() {
            let v = self.link_unit(p, i)?;
            let v0 = self.link_unit(home, i)?;
            *o = v.cross(&v0).norm().atan2(v.dot(&v0));
        }
        Ok(out)
    }

    /// Inverse kinematics with its time derivatives: slider heights, velocities and
    /// accelerations for the platform position `p`, velocity `v` and acceleration `a`.
    /// From `q_i = p_z − h_i`, `h_i = sqrt(l² − |d|²)`, `d = p_xy − c_i`:
    /// `q̇_i = ṗ_z + d·ḋ / h_i` (the Jacobian row) and
    /// `q̈_i = p̈_z + (ḋ·ḋ + d·d̈) / h_i + (d·ḋ)² / h_i³`.
    pub fn inverse_rates(
        &self,
        p: &Vector3<f64>,
        v: &Vector3<f64>,
        a: &Vector3<f64>,
    ) -> Result<[Vector3<f64>; 3], KinematicsError> {
        let (mut q, mut qd, mut qdd) = (Vector3::zeros(), Vector3::zeros(), Vector3::zeros());
        let (vxy, axy) = (Vector2::new(v.x, v.y), Vector2::new(a.x, a.y));
        for i in 0..3 {
            let h = self.link_rise_m(p, i)?;
            let d = self.link_xy(p, i);
            let dv = d.dot(&vxy);
            q[i] = p.z - h;
            qd[i] = v.z + dv / h;
            qdd[i] = a.z + (vxy.norm_squared() + d.dot(&axy)) / h + dv * dv / (h * h * h);
        }
        Ok([q, qd, qdd])
    }
}

/// Inverse condition number σmin/σmax of a 3×3 matrix from its singular values (eq 2.23).
/// Returns 0 for a matrix with non-finite entries or σmax = 0.
pub fn inverse_condition_number(j: &Matrix3<f64>) -> f64 {
    if !j.iter().all(|v| v.is_finite()) {
        return 0.0;
    }
    let sv = j.singular_values();
    let max = sv.max();
    if max <= 0.0 {
        return 0.0;
    }
    sv.min() / max
}

/// The hard limits of a pose: slider stroke and cardan swing.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Limits {
    /// Platform pose at home (mid-stroke), m.
    pub home_m: [f64; 3],
    /// Usable slider stroke, centred on the home slider height, m.
    pub stroke_m: f64,
    /// Maximum cardan swing from the home link direction, rad.
    pub swing_max_rad: f64,
}

/// What a checked pose looks like.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct PoseCheck {
    /// Slider heights, m.
    pub q_m: [f64; 3],
    /// Slider displacement from home, m.
    pub slider_from_home_m: [f64; 3],
    /// Cardan swing from home, rad.
    pub swing_rad: [f64; 3],
}

impl Limits {
    /// Check a pose: reachable, every slider inside its stroke, every swing inside the limit.
    pub fn check(&self, g: &Geometry, p: &Vector3<f64>) -> Result<PoseCheck, KinematicsError> {
        let home = Vector3::from(self.home_m);
        let q = g.inverse(p)?;
        let q0 = g.inverse(&home)?;
        let swing = g.swing_rad(p, &home)?;
        let half = 0.5 * self.stroke_m;
        let mut from_home = [0.0; 3];
        for i in 0..3 {
            from_home[i] = q[i] - q0[i];
            if from_home[i].abs() > half {
                return Err(KinematicsError::OutOfStroke {
                    actuator: i + 1,
                    position_m: from_home[i],
                    min_m: -half,
                    max_m: half,
                });
            }
            if swing[i] > self.swing_max_rad {
                return Err(KinematicsError::SwingLimit {
                    actuator: i + 1,
                    angle_deg: swing[i].to_degrees(),
                    limit_deg: self.swing_max_rad.to_degrees(),
                });
            }
        }
        Ok(PoseCheck {
            q_m: [q.x, q.y, q.z],
            slider_from_home_m: from_home,
            swing_rad: swing,
        })
    }
}

/// A horizontal square (or rectangular) working area sampled on a regular grid, as in 2.1.1.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct WorkArea {
    /// Half side along x, m.
    pub half_x_m: f64,
    /// Half side along y, m.
    pub half_y_m: f64,
    /// Grid step, m.
    pub step_m: f64,
}

impl WorkArea {
    /// Grid points per axis, symmetric about 0 and including both edges (rounded to the step).
    fn axis(half: f64, step: f64) -> Vec<f64> {
        let n = (half / step + 1e-9).floor() as i64;
        (-n..=n).map(|k| k as f64 * step).collect()
    }

    /// All grid points (x, y), m.
    pub fn points(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        let xs = Self::axis(self.half_x_m, self.step_m);
        let ys = Self::axis(self.half_y_m, self.step_m);
        xs.into_iter()
            .flat_map(move |x| ys.clone().into_iter().map(move |y| (x, y)))
    }
}

/// Minimum and maximum ICN over a working area, or `None` if any grid point is unreachable
/// (an "imaginary value" in the thesis's words, 2.1.1).
pub fn icn_extremes(g: &Geometry, area: &WorkArea) -> Option<(f64, f64)> {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for (x, y) in area.points() {
        let c = g.icn(&Vector3::new(x, y, 0.0)).ok()?;
        lo = lo.min(c);
        hi = hi.max(c);
    }
    Some((lo, hi))
}
