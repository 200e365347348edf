//! Physical spring-dampers (thesis 2.3): a 6-DOF bushing is a rapier joint whose axes are free
//! and carry force-based motors, `f = −k x − (c + k h) v⁺` (docs/engine.md "Force-based motor
//! springs": implicit, exact statically; frequency error like backward Euler, numerical damping
//! ζ ≈ ωh/2). rapier's joint `softness` is a regularisation, not a stiffness, and is never used
//! for compliance. A bushing on an impulse joint that touches a multibody link is built for
//! rapier's generic solver path ([`SolverPath`]), whose angular springs would otherwise act at
//! half stiffness (docs/engine.md "Generic path").
//!
//! Also owns the derivation of the bushings from the parameter file (`[compliance]`), the
//! explicit halves of the centred dampers ([`ExplicitDamper`] at a point of a body,
//! [`ExplicitAxisDamper`] about a multibody revolute's axis; docs/engine.md "Centring the
//! damper") and a free-vibration harness that measures a bushing's natural frequency and
//! damping (the `sqrt(k/m)` check), on a plain rigid body or on a multibody link ([`Mount`]).

use super::{SimError, SolverSettings};
use crate::model::params::{BearingCompliance, FeetParams, LinkParams, RailParams, ScrewParams};
use rapier3d_f64::math::Vector;
use rapier3d_f64::prelude::{
    FixedJointBuilder, GenericJoint, JointAxesMask, JointAxis, MassProperties, MotorModel,
    PhysicsWorld, RigidBodyBuilder, RigidBodyHandle,
};
use serde::Serialize;

/// The explicit half of a centred damper between a fixed point and a point of a rigid body
/// (the rubber feet under [`NumericalDamping::Centred`](super::NumericalDamping::Centred)):
/// a force `−c v` on the body at `point_in_body_m`, per world axis, from the velocity there at
/// the step's start. The joint `joint` holds the spring and the rest of the damping.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExplicitDamper {
    pub joint: rapier3d_f64::prelude::ImpulseJointHandle,
    /// The damper's point in the body's frame, m.
    pub point_in_body_m: Vector,
    /// Damping along world x, y, z, N·s/m.
    pub damping_nspm: [f64; 3],
}

impl ExplicitDamper {
    /// The damper's force on `body` for the coming step and its point (world), N and m.
    pub fn force_on(&self, body: &rapier3d_f64::prelude::RigidBody) -> (Vector, Vector) {
        let point = body.position() * self.point_in_body_m;
        let v = body.velocity_at_point(point);
        let c = self.damping_nspm;
        (Vector::new(-c[0] * v.x, -c[1] * v.y, -c[2] * v.z), point)
    }
}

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

    /// One rubber foot's springs alone (shear on x, y, vertical on z; no damping): the
    /// stiffnesses the hysteretic law's series scales.
    pub fn foot_spring(p: &FeetParams) -> Self {
        let (ks, kv) = (p.shear_stiffness_n_per_m, p.vertical_stiffness_n_per_m);
        Self {
            stiffness: [ks, ks, kv, 0.0, 0.0, 0.0],
            damping: [0.0; 6],
        }
    }

    /// The bushing whose damping rapier's motors get under `solver`'s
    /// [`NumericalDamping`](super::NumericalDamping) (see [`super::scheme_damping`]), before the
    /// solver path's own correction ([`Self::motor_coefficients`]).
    pub fn for_scheme(&self, solver: &SolverSettings) -> Self {
        Self {
            stiffness: self.stiffness,
            damping: std::array::from_fn(|a| {
                super::scheme_damping(self.stiffness[a], self.damping[a], solver)
            }),
        }
    }

    /// The same bushing with the structure's stiffness-proportional damping `beta_s` added on
    /// every axis (`c += β k`; `[compliance.structure]`).
    pub fn with_structural_damping(&self, beta_s: f64) -> Self {
        Self {
            stiffness: self.stiffness,
            damping: std::array::from_fn(|a| self.damping[a] + beta_s * self.stiffness[a]),
        }
    }

    /// The same bushing with stiffness and damping times `factor`.
    pub fn scaled(&self, factor: f64) -> Self {
        Self {
            stiffness: self.stiffness.map(|k| k * factor),
            damping: self.damping.map(|c| c * factor),
        }
    }

    /// The rapier joint between two plain rigid bodies (rapier's rigid–rigid solver path): no
    /// locked axis; a force-based motor towards 0 on every axis with a stiffness or damping.
    pub fn joint(&self, anchor1_m: Vector, anchor2_m: Vector) -> GenericJoint {
        self.joint_on(anchor1_m, anchor2_m, SolverPath::RigidBodies)
    }

    /// The rapier joint for the solver path it will take (see [`SolverPath`]): the motor
    /// coefficients of [`Bushing::motor_coefficients`], so that every axis acts as
    /// `f = −k x − (c + k h) v` with the stated `k` and `c` whichever path solves it.
    pub fn joint_on(&self, anchor1_m: Vector, anchor2_m: Vector, path: SolverPath) -> GenericJoint {
        let (stiffness, damping) = self.motor_coefficients(path);
        let mut j = GenericJoint::new(JointAxesMask::empty());
        j.set_local_anchor1(anchor1_m);
        j.set_local_anchor2(anchor2_m);
        for (k, axis) in AXES.iter().enumerate() {
            if self.stiffness[k] > 0.0 || self.damping[k] > 0.0 {
                j.set_motor(*axis, 0.0, 0.0, stiffness[k], damping[k]);
                j.set_motor_model(*axis, MotorModel::ForceBased);
            }
        }
        j
    }

    /// The (stiffness, damping) per axis given to rapier's motors on `path`.
    ///
    /// Rigid–rigid path: the stated values. Generic path (the joint touches a multibody link):
    /// rapier 0.36.1 measures an angular motor's error as the relative quaternion's imaginary
    /// part, `sin(θ/2)` (`dynamics/solver/joint_constraint/generic_joint_constraint_builder.rs`
    /// lines 767–771, `s_ang_dist`), where the rigid–rigid path uses `2 asin` of it
    /// (`joint_constraint_helper.rs` lines 590–597): the angular stiffness acts at `k/2` for
    /// small angles. The velocity error is the full relative angular velocity on both paths
    /// (the row's Jacobian is the joint axis), and the force-based motor turns `(k, c)` into
    /// `erp_inv_dt = k/(h k + c)`, `cfm_gain = 1/(h (h k + c))` (`dynamics/joint/motor_model.rs`
    /// lines 49–53), i.e. `f = −k e − (c + k h) v`. With `k' = 2k` and `c' = c − k h` the generic
    /// row gives `−2k sin(θ/2) − (c + k h) v = −k θ − (c + k h) v` (to `θ²/24`, µrad here): the
    /// rigid path's law exactly, numerical damping `k h` included. `c'` may be negative; only
    /// `h k' + c' = h k + c > 0` enters rapier. Linear axes are right on both paths.
    pub fn motor_coefficients(&self, path: SolverPath) -> ([f64; 6], [f64; 6]) {
        let (mut k, mut c) = (self.stiffness, self.damping);
        if let SolverPath::TouchesMultibody { substep_s } = path {
            for a in 3..6 {
                k[a] = 2.0 * self.stiffness[a];
                c[a] = self.damping[a] - self.stiffness[a] * substep_s;
            }
        }
        (k, c)
    }
}

/// Which of rapier's joint solvers takes an impulse joint: an impulse joint with a multibody
/// link on either side goes to the generic (reduced-coordinate) builder, any other to the
/// rigid–rigid one (`dynamics/solver/categorization.rs` lines 14–19). The two measure angular
/// motor errors differently (see [`Bushing::motor_coefficients`]); multibody joints themselves
/// use their joint coordinate and need nothing.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum SolverPath {
    /// Both bodies are plain rigid bodies (or the fixed ground).
    RigidBodies,
    /// One body is a multibody link; `substep_s` is rapier's substep `dt / substeps`.
    TouchesMultibody { substep_s: f64 },
}

impl SolverPath {
    /// The generic path at the substep of `solver`.
    pub fn touching_multibody(solver: &SolverSettings) -> Self {
        Self::TouchesMultibody {
            substep_s: solver.dt_s / solver.substeps as f64,
        }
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
/// bushing). That series value with the bearings' secant stiffness under the 1.85 kN design load
/// is kept as `secant_twist_nm_per_rad` for comparison; the spring acts with the model file's
/// `link.twist_stiffness_nm_per_rad` (calibrated: the lightly loaded preloaded pairs are stiffer
/// than their secant). The axial load goes through the bar and, radially, through the two bearings of
/// each pair per cardan (`1/k = L/EA + 2 (1/2k_r,ball + 1/2k_r,tapered)`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LinkSpring {
    pub bar_torsion_nm_per_rad: f64,
    pub ball_pair_tilt_nm_per_rad: f64,
    pub tapered_pair_tilt_nm_per_rad: f64,
    /// The series twist stiffness of bar and secant bearing tilts, N·m/rad (for comparison).
    pub secant_twist_nm_per_rad: f64,
    /// The twist stiffness the spring acts with (`link.twist_stiffness_nm_per_rad`), N·m/rad.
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
        let secant_twist = 1.0 / (1.0 / bar_torsion + 2.0 / ball + 2.0 / tapered);
        let bar_axial = link.axial_stiffness_n_per_m();
        let per_cardan = 0.5 / bearings.ball_radial_stiffness_n_per_m()
            + 0.5 / bearings.tapered_radial_stiffness_n_per_m();
        let axial = 1.0 / (1.0 / bar_axial + 2.0 * per_cardan);
        Self {
            bar_torsion_nm_per_rad: bar_torsion,
            ball_pair_tilt_nm_per_rad: ball,
            tapered_pair_tilt_nm_per_rad: tapered,
            secant_twist_nm_per_rad: secant_twist,
            twist_nm_per_rad: link.twist_stiffness_nm_per_rad,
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
    /// Measured damping ratio (logarithmic decrement of the first positive peaks).
    pub measured_damping_ratio: f64,
    /// Damping ratio of rapier's scheme for the stated `k`, `c`: the pole of the implicit
    /// (backward Euler) step `f = −k x − (c + k h) v⁺`, `x⁺ = x + h v⁺`, `ζ ≈ c/2√(km) + ωh/2`.
    pub scheme_damping_ratio: f64,
}

/// How the vibrating body is held in a free-vibration run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Mount {
    /// A plain rigid body on the bushing to the fixed ground (rapier's rigid–rigid path).
    RigidBody,
    /// The body is a multibody link (the free root of a multibody, as the twin's carriages are
    /// links of the platform's tree) on the bushing to the fixed ground: rapier's generic path,
    /// the bushing built with [`SolverPath::TouchesMultibody`].
    MultibodyLink,
}

/// One single-DOF free-vibration case: a body of mass `mass_kg` and isotropic inertia
/// `inertia_kgm2` on `bushing`, released from `x0` (m or rad) on `axis` (0..6, joint axes).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Oscillator {
    pub bushing: Bushing,
    pub axis: usize,
    pub mass_kg: f64,
    pub inertia_kgm2: f64,
    pub x0: f64,
    pub mount: Mount,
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
    let osc = Oscillator {
        bushing: *bushing,
        axis,
        mass_kg,
        inertia_kgm2,
        x0,
        mount: Mount::RigidBody,
    };
    free_vibration_of(&osc, solver, periods)
}

/// Free vibration of `osc` (see [`free_vibration`]) held as `osc.mount` says.
pub fn free_vibration_of(
    osc: &Oscillator,
    solver: &SolverSettings,
    periods: usize,
) -> Result<FreeVibration, SimError> {
    solver.validate()?;
    let (axis, bushing) = (osc.axis, &osc.bushing);
    if axis >= 6 || bushing.stiffness[axis] <= 0.0 || !(osc.mass_kg > 0.0 && osc.inertia_kgm2 > 0.0)
    {
        return Err(SimError::InvalidOscillator {
            axis,
            stiffness: bushing.stiffness.get(axis).copied().unwrap_or(f64::NAN),
            mass_kg: osc.mass_kg,
            inertia_kgm2: osc.inertia_kgm2,
        });
    }
    let m = if axis < 3 {
        osc.mass_kg
    } else {
        osc.inertia_kgm2
    };
    let (k, c) = (bushing.stiffness[axis], bushing.damping[axis]);
    let wn2 = k / m - (c / (2.0 * m)).powi(2);
    if wn2 <= 0.0 {
        return Err(SimError::OverDamped {
            stiffness: k,
            damping: c,
        });
    }
    let analytic_hz = wn2.sqrt() / std::f64::consts::TAU;
    let h = solver.dt_s / solver.substeps as f64;
    // rapier's pole for the damping the motor is given under the solver's numerical-damping law.
    let scheme_damping_ratio =
        backward_euler_damping_ratio(k, super::scheme_damping(k, c, solver), m, h);
    let (mut world, body) = oscillator_world(osc, solver);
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
    let mut history = Vec::with_capacity(steps + 1);
    history.push(read(&world));
    for _ in 0..steps {
        world.step();
        history.push(read(&world));
    }
    let crossings = upward_zero_crossings(&history, solver.dt_s);
    if crossings.len() < 2 {
        return Err(SimError::TooFewCrossings {
            found: crossings.len(),
        });
    }
    let period = (crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as f64;
    let measured_hz = 1.0 / period;
    Ok(FreeVibration {
        solver: *solver,
        measured_hz,
        analytic_hz,
        relative_error: measured_hz / analytic_hz - 1.0,
        measured_damping_ratio: log_decrement_damping_ratio(&history),
        scheme_damping_ratio,
    })
}

/// The world of a free-vibration run: the body released from `x0`, every axis but `axis`
/// locked, no gravity. Returns the world and the vibrating body.
fn oscillator_world(osc: &Oscillator, solver: &SolverSettings) -> (PhysicsWorld, RigidBodyHandle) {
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
    if osc.axis < 3 {
        start[osc.axis] = osc.x0;
    } else {
        ang[osc.axis - 3] = osc.x0;
    }
    let body = world.insert_body(
        RigidBodyBuilder::dynamic()
            .translation(start)
            .rotation(ang)
            .can_sleep(false)
            .additional_mass_properties(MassProperties::new(
                Vector::ZERO,
                osc.mass_kg,
                Vector::splat(osc.inertia_kgm2),
            )),
    );
    let path = match osc.mount {
        Mount::RigidBody => SolverPath::RigidBodies,
        Mount::MultibodyLink => {
            // The body becomes a multibody's free root by carrying a welded child; the child
            // is 1e-6 of its mass and inertia (a 5e-7 frequency shift).
            let child = world.insert_body(
                RigidBodyBuilder::dynamic()
                    .translation(start)
                    .rotation(ang)
                    .can_sleep(false)
                    .additional_mass_properties(MassProperties::new(
                        Vector::ZERO,
                        1e-6 * osc.mass_kg,
                        Vector::splat(1e-6 * osc.inertia_kgm2),
                    )),
            );
            world
                .insert_multibody_joint(body, child, FixedJointBuilder::new().build())
                .expect("a weld to a new body is a valid multibody");
            // As in the twin: no damping but the bushing's (the free root's angular DOFs carry
            // rapier's default 0.1 N·m·s/rad otherwise).
            super::build::zero_default_multibody_damping(&mut world);
            SolverPath::touching_multibody(solver)
        }
    };
    let mut single = osc.bushing;
    for a in 0..6 {
        if a != osc.axis {
            single.stiffness[a] = 0.0;
            single.damping[a] = 0.0;
        }
    }
    let mut joint = single
        .for_scheme(solver)
        .joint_on(Vector::ZERO, Vector::ZERO, path);
    let mut lock = JointAxesMask::all();
    lock.remove(JointAxesMask::from_bits_truncate(1 << osc.axis));
    joint.lock_axes(lock);
    world.insert_impulse_joint(ground, body, joint);
    (world, body)
}

/// Times of the upward zero crossings of a sampled history (step `dt_s`), linearly
/// interpolated.
fn upward_zero_crossings(history: &[f64], dt_s: f64) -> Vec<f64> {
    history
        .windows(2)
        .enumerate()
        .filter(|(_, w)| w[0] < 0.0 && w[1] >= 0.0)
        .map(|(n, w)| (n as f64 + w[0] / (w[0] - w[1])) * dt_s)
        .collect()
}

/// Damping ratio from the logarithmic decrement of the first (up to five) positive peaks, each
/// refined by a parabola through its three samples; peaks below 1e-6 of the first are noise.
fn log_decrement_damping_ratio(history: &[f64]) -> f64 {
    let mut peaks = Vec::new();
    for w in history.windows(3) {
        if w[1] > 0.0 && w[1] >= w[0] && w[1] > w[2] {
            let curvature = w[0] - 2.0 * w[1] + w[2];
            let offset = 0.5 * (w[0] - w[2]) / curvature;
            let peak = w[1] - 0.25 * (w[0] - w[2]) * offset;
            if peaks.first().is_some_and(|&p0: &f64| peak < 1e-6 * p0) {
                break;
            }
            peaks.push(peak);
            if peaks.len() == 6 {
                break;
            }
        }
    }
    if peaks.len() < 2 {
        return f64::NAN;
    }
    let delta = (peaks[0] / peaks[peaks.len() - 1]).ln() / (peaks.len() - 1) as f64;
    delta / (std::f64::consts::TAU.powi(2) + delta * delta).sqrt()
}

/// Damping ratio of the discrete pole of rapier's implicit spring step for one DOF of mass `m`:
/// `v⁺ = (v − h k x / m) / D`, `x⁺ = x + h v⁺`, `D = 1 + h c/m + h² k/m`. The step matrix has
/// determinant `1/D` and trace `1 − h² k/(m D) + 1/D`; its pole `z` gives `s = ln z / h` and
/// `ζ = −Re s / |s|` (`≈ c/2√(km) + ωh/2` for small `ωh`).
pub fn backward_euler_damping_ratio(k: f64, c: f64, m: f64, h: f64) -> f64 {
    let d = 1.0 + h * c / m + h * h * k / m;
    let trace = 1.0 - h * h * k / (m * d) + 1.0 / d;
    let det = 1.0 / d;
    let im = (det - 0.25 * trace * trace).max(0.0).sqrt();
    let phi = im.atan2(0.5 * trace);
    let re = 0.5 * det.ln();
    -re / (re * re + phi * phi).sqrt()
}

/// The explicit half of a centred damper about a multibody revolute's free axis (the outer
/// cardan axes under [`NumericalDamping::Centred`](super::NumericalDamping::Centred)): a torque
/// pair `∓c ω a` (body 2 gets `−c ω a`), `ω` the relative rate about the axis `a` over the last
/// step, read from the two bodies' positions (rapier's multibody links report the velocity of
/// the step before: `docs/engine.md` "Multibody joints"; the rate over the last step is the
/// step's start velocity of the symplectic scheme). The joint's motor holds the rest.
#[derive(Debug, Clone)]
pub struct ExplicitAxisDamper {
    /// The model joint it sits on.
    pub joint: String,
    pub body1: RigidBodyHandle,
    pub body2: RigidBodyHandle,
    /// The axis in body 1's frame (unit).
    pub axis_in_body1: nalgebra::Vector3<f64>,
    /// The joint centre in the world at home, m (where the linear model places it).
    pub anchor_home_m: nalgebra::Vector3<f64>,
    /// Damping about the axis, N·m·s/rad.
    pub damping_nms: f64,
    previous_relative: nalgebra::UnitQuaternion<f64>,
    rate_radps: f64,
}

impl ExplicitAxisDamper {
    /// A damper between `body1` and `body2` of `world` as they stand now, at rest.
    pub fn new(
        world: &PhysicsWorld,
        joint: String,
        (body1, body2): (RigidBodyHandle, RigidBodyHandle),
        axis_in_body1: nalgebra::Vector3<f64>,
        anchor_home_m: nalgebra::Vector3<f64>,
        damping_nms: f64,
    ) -> Self {
        Self {
            joint,
            body1,
            body2,
            axis_in_body1,
            anchor_home_m,
            damping_nms,
            previous_relative: super::friction::relative_rotation(world, body1, body2),
            rate_radps: 0.0,
        }
    }

    /// Read the relative rate of the step just taken (`dt_s` long) from the positions.
    pub fn update(&mut self, world: &PhysicsWorld, dt_s: f64) {
        let turn = super::friction::axis_increment(
            world,
            (self.body1, self.body2),
            &mut self.previous_relative,
            &self.axis_in_body1,
        );
        self.rate_radps = turn / dt_s;
    }

    /// Add the torque pair for the coming step; the caller clears the bodies' torques first.
    pub fn apply(&self, world: &mut PhysicsWorld) {
        let r = *world.bodies[self.body1].rotation();
        let axis = r * super::convert::to_rapier_vec(&self.axis_in_body1);
        let t = axis * (self.damping_nms * self.rate_radps);
        world.bodies[self.body2].add_torque(-t, true);
        world.bodies[self.body1].add_torque(t, true);
    }
}
