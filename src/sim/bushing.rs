//! Physical spring-dampers (thesis 2.3): a 6-DOF bushing is a rapier joint whose axes are free
//! and carry force-based motors `F = −k (x − 0) − c ẋ` (engine notes: implicit, exact
//! statically; frequency error like backward Euler, numerical damping ζ ≈ ωh/2). rapier's
//! joint `softness` is a regularisation, not a stiffness, and is never used for compliance.
//!
//! Also owns the derivation of the bushings from the parameter file (`[compliance]`) and a free-
//! vibration harness that measures a bushing's natural frequency (the `sqrt(k/m)` check).

use super::{SimError, SolverSettings};
use crate::model::params::{BearingCompliance, FeetParams, LinkParams, RailParams, ScrewParams};
use rapier3d_f64::math::Vector;
use rapier3d_f64::prelude::{
    GenericJoint, JointAxesMask, JointAxis, MassProperties, MotorModel, PhysicsWorld,
    RigidBodyBuilder,
};
use serde::Serialize;

/// Stiffness and damping per joint axis (x, y, z linear in N/m and N·s/m; rotations about x, y,
/// z in N·m/rad and N·m·s/rad), in the joint frame. A zero stiffness and damping leaves the
/// axis free.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Bushing {
    pub stiffness: [f64; 6],
    pub damping: [f64; 6],
}

const AXES: [JointAxis; 6] = [
    JointAxis::LinX,
    JointAxis::LinY,
    JointAxis::LinZ,
    JointAxis::AngX,
    JointAxis::AngY,
    JointAxis::AngZ,
];

impl Bushing {
    /// Rail/slider bushing of thesis 2.3 in the actuator frame (x radial, y tangential, z along
    /// the rail): four vertex springs of stiffness `k` acting normal to the rail (x and y) at
    /// `(±w/2, ±a/2)` in the (tangential, vertical) plane of the carriage plate (assumed
    /// geometry, see the parameter file). Result: `k_x = k_y = 4k`; tilts about x and y
    /// `4k (a/2)²`; rotation about the rail `4k (w/2)²` (the radial springs at ±w/2); z free
    /// (the screw's job).
    ///
    /// Deviation from the thesis FEM, which left the rotation about the vertical axis free: in
    /// the twin that rotation would free the slider-side cardan axis and with it the platform's
    /// twist path (measured: x tracking +24 % at 5 Hz with the 200 kg payload, a spurious
    /// rocking mode near 11 Hz). The vertex springs' own geometry resists it, so it is kept.
    /// Damping: `c = 2ζ sqrt(k m)` with `m` the guided mass (rotations with `j` its inertia).
    pub fn rail(p: &RailParams, mass_kg: f64, inertia_kgm2: f64) -> Self {
        let k = p.vertex_stiffness_n_per_m;
        let half_a = 0.5 * p.vertex_spacing_along_m;
        let half_w = 0.5 * p.vertex_spacing_across_m;
        let kl = 4.0 * k;
        let kt = 4.0 * k * half_a * half_a;
        let kz = 4.0 * k * half_w * half_w;
        let z = p.damping_ratio;
        let cl = 2.0 * z * (kl * mass_kg).sqrt();
        let ct = 2.0 * z * (kt * inertia_kgm2).sqrt();
        let cz = 2.0 * z * (kz * inertia_kgm2).sqrt();
        Self {
            stiffness: [kl, kl, 0.0, kt, kt, kz],
            damping: [cl, cl, 0.0, ct, ct, cz],
        }
    }

    /// Ball-screw axial spring on z only.
    pub fn screw(p: &ScrewParams, mass_kg: f64) -> Self {
        let k = p.axial_stiffness_n_per_m;
        Self {
            stiffness: [0.0, 0.0, k, 0.0, 0.0, 0.0],
            damping: [
                0.0,
                0.0,
                2.0 * p.damping_ratio * (k * mass_kg).sqrt(),
                0.0,
                0.0,
                0.0,
            ],
        }
    }

    /// One rubber foot: shear on x, y, vertical on z; damping from the loss factor,
    /// `c = η k / (2π f_ref)`; rotations free (a foot is a point support).
    pub fn foot(p: &FeetParams) -> Self {
        let w = std::f64::consts::TAU * p.reference_frequency_hz;
        let (ks, kv) = (p.shear_stiffness_n_per_m, p.vertical_stiffness_n_per_m);
        Self {
            stiffness: [ks, ks, kv, 0.0, 0.0, 0.0],
            damping: [
                p.loss_factor * ks / w,
                p.loss_factor * ks / w,
                p.loss_factor * kv / w,
                0.0,
                0.0,
                0.0,
            ],
        }
    }

    /// The rapier joint: no locked axis; a force-based motor towards 0 on every axis with a
    /// stiffness or damping.
    pub fn joint(&self, anchor1_m: Vector, anchor2_m: Vector) -> GenericJoint {
        let mut j = GenericJoint::new(JointAxesMask::empty());
        j.set_local_anchor1(anchor1_m);
        j.set_local_anchor2(anchor2_m);
        for (k, axis) in AXES.iter().enumerate() {
            if self.stiffness[k] > 0.0 || self.damping[k] > 0.0 {
                j.set_motor(*axis, 0.0, 0.0, self.stiffness[k], self.damping[k]);
                j.set_motor_model(*axis, MotorModel::ForceBased);
            }
        }
        j
    }
}

/// One chain's link compliance (digest §3 "twist path"; thesis 2.3 bearing deflections, 2.4
/// cardan and link design), lumped into one cylindrical spring on the link axis.
///
/// Why it matters: at home the three link lines meet on the platform axis, so the platform can
/// pitch or yaw about that point without stretching a link or moving a screw. What holds those
/// rotations is the torsion each link carries through its two cardans: a cardan passes a moment
/// about the link axis as a *tilt* moment through both of its bearing pairs (the BEP 7200 pair
/// of the link pin and the 32912 pair of the cross shaft; the link axis is perpendicular to both
/// revolute axes at home), so the path is the bar's torsion in series with four pair tilts
/// (`1/k = 1/k_bar + 2/k_ball + 2/k_tapered`), then the carriage's rotation on its rail (the rail
/// bushing). The axial load goes through the bar and, radially, through the two bearings of
/// each pair per cardan (`1/k = L/EA + 2 (1/2k_r,ball + 1/2k_r,tapered)`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LinkSpring {
    pub bar_torsion_nm_per_rad: f64,
    pub ball_pair_tilt_nm_per_rad: f64,
    pub tapered_pair_tilt_nm_per_rad: f64,
    /// The series twist stiffness about the link axis, N·m/rad.
    pub twist_nm_per_rad: f64,
    pub bar_axial_n_per_m: f64,
    /// The series axial stiffness along the link, N/m.
    pub axial_n_per_m: f64,
    pub damping_ratio: f64,
}

impl LinkSpring {
    pub fn new(link: &LinkParams, bearings: &BearingCompliance) -> Self {
        let bar_torsion = link.torsion_stiffness_nm_per_rad();
        let ball = bearings.ball_pair_tilt_stiffness_nm_per_rad();
        let tapered = bearings.tapered_pair_tilt_stiffness_nm_per_rad();
        let twist = 1.0 / (1.0 / bar_torsion + 2.0 / ball + 2.0 / tapered);
        let bar_axial = link.axial_stiffness_n_per_m();
        let per_cardan = 0.5 / bearings.ball_radial_stiffness_n_per_m()
            + 0.5 / bearings.tapered_radial_stiffness_n_per_m();
        let axial = 1.0 / (1.0 / bar_axial + 2.0 * per_cardan);
        Self {
            bar_torsion_nm_per_rad: bar_torsion,
            ball_pair_tilt_nm_per_rad: ball,
            tapered_pair_tilt_nm_per_rad: tapered,
            twist_nm_per_rad: twist,
            bar_axial_n_per_m: bar_axial,
            axial_n_per_m: axial,
            damping_ratio: link.damping_ratio,
        }
    }

    /// The spring between the two halves of a link (joint x axis = link axis): axial on x,
    /// twist about x; damping `2ζ sqrt(k m)` with `m`, `j` the mass and axial inertia of one half.
    pub fn bushing(&self, half_mass_kg: f64, half_twist_inertia_kgm2: f64) -> Bushing {
        let z = self.damping_ratio;
        let mut b = Bushing {
            stiffness: [0.0; 6],
            damping: [0.0; 6],
        };
        b.stiffness[0] = self.axial_n_per_m;
        b.damping[0] = 2.0 * z * (self.axial_n_per_m * half_mass_kg).sqrt();
        b.stiffness[3] = self.twist_nm_per_rad;
        b.damping[3] = 2.0 * z * (self.twist_nm_per_rad * half_twist_inertia_kgm2).sqrt();
        b
    }
}

/// Result of a free-vibration run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FreeVibration {
    pub solver: SolverSettings,
    /// Measured frequency (mean period between upward zero crossings), Hz.
    pub measured_hz: f64,
    /// Damped analytic frequency `sqrt(k/m − (c/2m)²)/2π`, Hz.
    pub analytic_hz: f64,
    pub relative_error: f64,
}

/// Free vibration of one rigid body (mass `mass_kg`, isotropic inertia `inertia_kgm2`) on
/// `bushing` to the ground, released from `x0` on `axis` (0..6) without gravity; all other axes
/// locked so the mode is the single-DOF `sqrt(k/m)` (or `sqrt(k/J)` for rotations).
pub fn free_vibration(
    bushing: &Bushing,
    axis: usize,
    mass_kg: f64,
    inertia_kgm2: f64,
    x0: f64,
    solver: &SolverSettings,
    periods: usize,
) -> Result<FreeVibration, SimError> {
    solver.validate()?;
    if axis >= 6 || bushing.stiffness[axis] <= 0.0 || !(mass_kg > 0.0 && inertia_kgm2 > 0.0) {
        return Err(SimError::InvalidConfig {
            what: format!(
                "free vibration needs an axis 0..6 with stiffness > 0 and positive mass/inertia (axis {axis})"
            ),
        });
    }
    let m = if axis < 3 { mass_kg } else { inertia_kgm2 };
    let (k, c) = (bushing.stiffness[axis], bushing.damping[axis]);
    let wn2 = k / m - (c / (2.0 * m)).powi(2);
    if wn2 <= 0.0 {
        return Err(SimError::InvalidConfig {
            what: "over-damped bushing: no natural frequency".into(),
        });
    }
    let analytic_hz = wn2.sqrt() / std::f64::consts::TAU;
    let mut world = PhysicsWorld::new();
    world.gravity = Vector::ZERO;
    let ip = &mut world.integration_parameters;
    ip.dt = solver.dt_s;
    ip.num_solver_iterations = solver.substeps;
    ip.num_internal_pgs_iterations = solver.pgs_iterations;
    ip.num_internal_stabilization_iterations = solver.stabilization_iterations;
    let ground = world.insert_body(RigidBodyBuilder::fixed());
    let mut start = Vector::ZERO;
    let mut ang = Vector::ZERO;
    if axis < 3 {
        start[axis] = x0;
    } else {
        ang[axis - 3] = x0;
    }
    let body = world.insert_body(
        RigidBodyBuilder::dynamic()
            .translation(start)
            .rotation(ang)
            .can_sleep(false)
            .additional_mass_properties(MassProperties::new(
                Vector::ZERO,
                mass_kg,
                Vector::splat(inertia_kgm2),
            )),
    );
    let mut single = *bushing;
    for a in 0..6 {
        if a != axis {
            single.stiffness[a] = 0.0;
            single.damping[a] = 0.0;
        }
    }
    let mut joint = single.joint(Vector::ZERO, Vector::ZERO);
    let mut lock = JointAxesMask::all();
    lock.remove(JointAxesMask::from_bits_truncate(1 << axis));
    joint.lock_axes(lock);
    world.insert_impulse_joint(ground, body, joint);
    let steps = ((periods as f64 + 0.5) / analytic_hz / solver.dt_s).ceil() as usize;
    let read = |w: &PhysicsWorld| -> f64 {
        let b = &w.bodies[body];
        if axis < 3 {
            b.translation()[axis]
        } else {
            let (a, angle) = b.rotation().to_axis_angle();
            a[axis - 3] * angle
        }
    };
    let mut prev = read(&world);
    let mut crossings = Vec::new();
    for n in 1..=steps {
        world.step();
        let x = read(&world);
        if prev < 0.0 && x >= 0.0 {
            // Linear interpolation of the crossing time.
            let t = (n as f64 - 1.0 + prev / (prev - x)) * solver.dt_s;
            crossings.push(t);
        }
        prev = x;
    }
    if crossings.len() < 2 {
        return Err(SimError::InvalidConfig {
            what: "free vibration: fewer than two zero crossings".into(),
        });
    }
    let period = (crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as f64;
    let measured_hz = 1.0 / period;
    Ok(FreeVibration {
        solver: *solver,
        measured_hz,
        analytic_hz,
        relative_error: measured_hz / analytic_hz - 1.0,
    })
}
