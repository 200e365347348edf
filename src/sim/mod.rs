//! The rapier3d-f64 twin of the delta shaker (thesis 2.2, 2.3, 3.1): the world built from a
//! [`Machine`](crate::model::Machine), the stepping loop, the trajectory (acceleration → double
//! integration → IK → slider set-points) and the design-force study of 2.2.
//!
//! Owns: everything that talks to rapier (this is the only module that does); the solver
//! settings ([`SolverSettings`]: one place for `dt`, substeps and iterations, copied into every
//! result); the conversion between rapier's glam types and nalgebra (`convert.rs`, the only
//! place, at the boundary).
//!
//! May use: rapier3d-f64, nalgebra, [`crate::model`], [`crate::kinematics`] (IK, the actuator
//! frames and the independent rigid inverse dynamics [`crate::kinematics::dynamics`], used as a
//! check only), [`crate::signal`] (the excitation signals, resampling), [`crate::body`] (the
//! payload models), [`crate::analysis`] (impact FRFs of the EMA) and, in [`plant`] only, the
//! runner's `Plant` interface ([`crate::scenario::run`]) and the scenario schema.
//!
//! Structure of the world (built by [`build`], stepped and read back by [`twin`]):
//! - URDF links joined by `fixed` joints are merged into one rigid body (platform + wedges;
//!   base + actuator axes); mass, CoM and inertia come from the model (parallel-axis sums);
//! - default topology [`Topology::Multibody`]: the platform is a free multibody root and the
//!   three chains (crosses, links, carriages; every cardan is two revolutes through its cross
//!   body, as in the URDF) hang from it in reduced coordinates; the model's two loop closures
//!   become tree joints. Only the carriage–nut joints (and, on the compliant machine, the
//!   springs to the base and ground) are impulse joints, solved by PGS. The all-impulse
//!   alternative ([`Topology::ImpulseJoints`]: every revolute and loop closure an
//!   `ImpulseJoint`) is kept for comparison: with the 220 kg design platform on 0.25 kg crosses
//!   its PGS converges so slowly that the horizontal tracking error reaches +450 % at 100 Hz (a
//!   spurious mode near 130 Hz) and its statics under-read by 26 % at 4 iterations (measured;
//!   see `tests/sim_tracking.rs`). A multibody joint with two free angular DOFs panics in
//!   rapier 0.36 (`docs/engine.md`), which is why each cardan is two single-DOF revolutes;
//! - rigid design model (2.2): each carriage is held by a fixed joint to a kinematic "nut" body
//!   that follows the slider set-point; the actuator force is that joint's vertical impulse / dt
//!   (substeps = 1, because rapier only writes back the last substep's impulses);
//! - compliant machine ([`SolverSettings::compliant`]: dt 1/32000 s, 6 PGS iterations): rail
//!   bushings and screw springs between base, nuts and carriages, seven rubber feet, servo nuts
//!   with the reflected rotor inertia, each link's spring (twist, axial) folded into the drive
//!   ([`LinkCompliance::Folded`]: in series with the rail's rotation about the link axis and
//!   with the screw) or, as before issue 13 item 2, each link split in two halves joined by it
//!   ([`LinkCompliance::Split`]; see [`build`] and [`bushing`]);
//! - standing body (model 2a): M1 and M2 as multibody children of the platform on implicit
//!   force-based motor springs (an explicit co-simulation diverged on the compliant machine).
//!
//! Files: [`config`] (what is built), [`build`] (the world builder in parts), [`twin`] (stepping
//! and read-backs), [`stepping`] (the one stepping loop, shared by the runner's [`plant`] and
//! the design-force study's [`periodic`] runs), [`convert`] (nalgebra ↔ rapier, the only place),
//! [`trajectory`] (set-points and the pre-check), [`design_forces`] (2.2), [`modal`] (3.1.3),
//! [`payload`] (the feet's co-simulation), [`pose`] (the twin moved to a pose of its workspace), [`bushing`] (spring-dampers), [`bench`] (the speed
//! workload of `cargo bench --bench twin` and `deltatwin bench twin`), [`linear_plant`] (the
//! linear model as the runner's plant, `machine.plant = "linear"`).

pub mod bench;
mod build;
pub mod bushing;
pub mod config;
mod convert;
pub mod design_forces;
pub mod friction;
pub mod hysteretic;
pub mod linear;
pub mod linear_plant;
mod loads;
pub mod modal;
pub mod payload;
pub mod periodic;
pub mod plant;
pub mod pose;
pub mod stepping;
pub mod trajectory;
pub mod twin;

pub use config::{
    BaseSupport, DriveMode, LinkCompliance, RigidPayload, ServoParams, TOP_SURFACE_M, Topology,
    TwinConfig,
};
pub use design_forces::{DesignForceOptions, DesignForceReport, design_force_study};
pub use linear_plant::LinearPlant;
pub use payload::{FeetLayout, FeetPayload, PayloadError, PointForce};
pub use periodic::{PeriodicRecord, record_periodic, record_periodic_at};
pub use plant::PlantError;
pub use trajectory::{Multisine, SliderTrajectory};
pub use twin::{JointReaction, Twin};

use serde::Serialize;
use thiserror::Error;

/// The plant a scenario asks for (`machine.plant`): the rapier twin or its linear model.
pub fn scenario_plant<'m>(
    machine: &'m crate::model::Machine,
    scenario: &crate::scenario::LoadedScenario,
) -> Result<Box<dyn crate::scenario::run::Plant + 'm>, crate::scenario::run::RunError> {
    Ok(match scenario.scenario.machine.plant {
        crate::scenario::PlantKind::Rapier => Box::new(plant::TwinPlant::new(machine, scenario)?),
        crate::scenario::PlantKind::Linear => Box::new(LinearPlant::new(machine, scenario)?),
    })
}

/// Standard gravity used by the twin and its checks, m/s² (magnitude; the world's z is up).
pub const GRAVITY_MPS2: f64 = 9.81;

/// Errors of the simulation module.
#[derive(Debug, Error)]
pub enum SimError {
    #[error("invalid solver setting {name} = {value}: {expected}")]
    InvalidSetting {
        name: &'static str,
        value: f64,
        expected: &'static str,
    },
    /// A plant built for one lab rate was given a trajectory at another.
    #[error("plant built for {built_hz} Hz, trajectory at {trajectory_hz} Hz")]
    RateMismatch { built_hz: f64, trajectory_hz: f64 },
    /// The free-vibration oscillator of [`bushing`] cannot vibrate on the asked axis.
    #[error(
        "free vibration needs an axis 0..6 with stiffness > 0 and positive mass and inertia (axis {axis}, stiffness {stiffness}, mass {mass_kg} kg, inertia {inertia_kgm2} kg·m²)"
    )]
    InvalidOscillator {
        axis: usize,
        stiffness: f64,
        mass_kg: f64,
        inertia_kgm2: f64,
    },
    /// The oscillator is over-damped (no natural frequency to measure).
    #[error("over-damped bushing (k {stiffness}, c {damping}): no natural frequency")]
    OverDamped { stiffness: f64, damping: f64 },
    /// The free vibration decayed before two periods could be measured.
    #[error("free vibration: {found} zero crossings, at least two needed")]
    TooFewCrossings { found: usize },
    /// A body of the twin has no explicit mass properties (the linear model reads them).
    #[error("the feet's hysteretic damping: {source}")]
    FeetDamping {
        #[source]
        source: crate::model::rubber::RubberError,
    },
    #[error("linear model: {source}")]
    LinearModel {
        #[source]
        source: crate::linear::LinearError,
    },
    #[error("linear model: twin body `{body}` has no explicit mass properties")]
    NoMassProperties { body: String },
    #[error("invalid platform mass {mass_kg} kg: must be finite and > 0")]
    InvalidPlatformMass { mass_kg: f64 },
    #[error(
        "invalid rigid payload (mass {mass_kg} kg, CoM height {com_height_m} m, inertia {inertia_kgm2:?} kg·m²): mass and inertia must be finite and ≥ 0"
    )]
    InvalidPayload {
        mass_kg: f64,
        com_height_m: f64,
        inertia_kgm2: [f64; 3],
    },
    #[error("invalid link twist inertia {inertia_kgm2} kg·m²: must be finite and > 0")]
    InvalidLinkTwistInertia { inertia_kgm2: f64 },
    #[error("compliant twin requested but the parameter file has no [compliance] section")]
    MissingCompliance,
    #[error("{feature} needs the multibody topology")]
    NeedsMultibody { feature: &'static str },
    #[error("joint `{joint}`: kind {kind:?} is not supported")]
    UnsupportedJoint {
        joint: String,
        kind: crate::model::JointKind,
    },
    #[error("rapier refused the multibody joint {joint}")]
    MultibodyJointRefused { joint: String },
    #[error("joint `{joint}` closes a loop that does not pass through the base")]
    LoopNotThroughBase { joint: String },
    #[error("joint `{joint}` is not reachable from the platform")]
    JointUnreachable { joint: String },
    #[error(
        "design-force study needs sets ≥ 1, duration > 0 and f_max > f_min (got {sets} sets, {duration_s} s, {f_min_hz}–{f_max_hz} Hz)"
    )]
    InvalidStudy {
        sets: usize,
        duration_s: f64,
        f_min_hz: f64,
        f_max_hz: f64,
    },
    #[error("virtual EMA needs {hits} > 0 hits and positive, ordered options ({options:?})")]
    InvalidModalOptions {
        hits: usize,
        options: Box<modal::ModalOptions>,
    },
    #[error("modal fit of the virtual EMA: {source}")]
    ModalFit {
        #[source]
        source: crate::analysis::modal_fit::ModalFitError,
    },
    #[error("impact FRF: {source}")]
    ImpactFrf {
        #[source]
        source: crate::analysis::AnalysisError,
    },
    #[error("trajectory leaves the machine at t = {time_s:.4} s: {source}")]
    Trajectory {
        time_s: f64,
        #[source]
        source: crate::kinematics::KinematicsError,
    },
    #[error(
        "actuator {actuator} needs {torque_nm:.1} N·m at t = {time_s:.4} s, beyond the motor's peak torque {limit_nm:.1} N·m"
    )]
    TorqueLimit {
        time_s: f64,
        actuator: usize,
        torque_nm: f64,
        limit_nm: f64,
    },
    #[error(
        "pose {axis} = {offset_m} m from home is outside the nominal workspace ±{half_m} m (model file `limits.workspace_half_m`)"
    )]
    PoseOutsideWorkspace {
        axis: &'static str,
        offset_m: f64,
        half_m: f64,
    },
    #[error("move to a pose (ramp {ramp_s} s, rest {hold_s} s): {reason}")]
    InvalidPoseMove {
        ramp_s: f64,
        hold_s: f64,
        reason: &'static str,
    },
    #[error("kinematics: {0}")]
    Kinematics(#[from] crate::kinematics::KinematicsError),
    #[error(
        "the closed chain came apart: joint `{joint}` anchor error {error_m:.3e} m > {limit_m:.1e} m at step {step}"
    )]
    ChainBroken {
        joint: String,
        error_m: f64,
        limit_m: f64,
        step: u64,
    },
}

/// Solver settings: the one place that owns the fixed step and iteration counts. Every result
/// of this module carries a copy.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SolverSettings {
    /// Fixed time step, s.
    pub dt_s: f64,
    /// rapier substeps per step (`num_solver_iterations`). Must be 1 when forces are read back:
    /// only the last substep's impulses are written back.
    pub substeps: usize,
    /// PGS iterations per substep (`num_internal_pgs_iterations`).
    pub pgs_iterations: usize,
    /// Stabilisation iterations per substep (`num_internal_stabilization_iterations`).
    pub stabilization_iterations: usize,
    /// Joint constraint regularisation, Hz (rapier `softness`; not a physical stiffness).
    pub joint_natural_frequency_hz: f64,
    /// Joint constraint regularisation damping ratio.
    pub joint_damping_ratio: f64,
    /// Warm-start the joint impulses from the previous step (rapier `warmstart_joints`).
    pub warmstart_joints: bool,
    /// What the motor springs' numerical damping `k h` does to the stated damping.
    pub numerical_damping: NumericalDamping,
}

/// rapier's force-based motor springs are implicit: `f = −k x − (c + k h) v⁺` with `h` the
/// substep (`dynamics/joint/motor_model.rs`), a stiffness-proportional numerical damping that
/// adds `ζ = π f h` to every mode (0.43 % at 43 Hz at 1/32000 s, 1.7 % at 1/8192 s). Which of
/// three laws the twin's springs follow:
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum NumericalDamping {
    /// As rapier integrates it: the stated `c` plus `k h` (the damping changes with the step).
    #[default]
    Added,
    /// Taken out of the stated damping where it fits: the spring acts with `max(c, k h)`, so a
    /// spring whose stated damping exceeds `k h` is damped as stated at any step, and one whose
    /// stated damping is smaller keeps the least damping the implicit step has (`k h`: the
    /// plain backward Euler spring, unconditionally stable). The remaining step dependence is
    /// what `bench step` measures.
    Compensated,
    /// [`Compensated`](Self::Compensated), and the damping of the rubber feet and of the outer
    /// cardan axes centred: half of it in rapier's implicit row (which acts on the step's end
    /// velocity, half a step late, `docs/engine.md` "The damper leads by half a step"), half an
    /// explicit force (torque) on the step's start velocity (`Twin`'s foot and axis dampers),
    /// so the damper is the central difference of the two, second order. Why these: they carry
    /// the machine's heavily damped modes (the feet the base's, ζ 0.2–0.3 at 85–148 Hz, which
    /// set the runner's step before; the outer axes the ζ 0.48 pitch pair, the worst line
    /// after), whose first-order damper error is `ζ ω h / 2`, and both move slowly for the step
    /// (the base on its feet ω h ≈ 0.08 at 1/8192 s; an outer axis turns the link with its
    /// cross), where an explicit damper is stable; the stiff local springs (ω h ≈ 1–3) keep
    /// backward Euler.
    Centred,
}

/// The damping to hand to rapier's law `−k x − (c′ + k h) v⁺` for a spring of stiffness `k`
/// and stated damping `c` under `solver` (see [`NumericalDamping`]).
pub fn scheme_damping(k: f64, c: f64, solver: &SolverSettings) -> f64 {
    match solver.numerical_damping {
        NumericalDamping::Added => c,
        NumericalDamping::Compensated | NumericalDamping::Centred => {
            c - c.min(k * solver.dt_s / solver.substeps as f64)
        }
    }
}

/// The part of a centred spring's stated damping `c` (stiffness `k`: a rubber foot, an outer
/// cardan axis) applied as an explicit force on the step's start velocity under `solver` (see
/// [`NumericalDamping::Centred`]): `c/2`, or what the implicit row leaves above its own `k h`
/// when that is less (`c − k h`, never below 0); 0 under the other laws and with substeps (the
/// force would be held over the step). The row keeps `c` less this, compensated.
pub fn explicit_damping_share(k: f64, c: f64, solver: &SolverSettings) -> f64 {
    match solver.numerical_damping {
        // With substeps the explicit force would be held over the step: not centred.
        NumericalDamping::Centred if solver.substeps == 1 => {
            let kh = k * solver.dt_s;
            (0.5 * c).min(c - kh).max(0.0)
        }
        _ => 0.0,
    }
}

impl Default for SolverSettings {
    /// `dt = 1/16000 s`, 1 substep, 64 PGS iterations; joint softness at rapier's default
    /// (1e6 Hz, ζ = 1: effectively rigid); no joint warm-starting (rapier's default; turning it
    /// on changed nothing measurable).
    ///
    /// Why 64 iterations: with the multibody topology the only PGS rows are the three nut
    /// joints, and their convergence sets the platform's horizontal tracking error (200 kg
    /// payload, CoM 0.5 m, x at 100 Hz: 4 it. −27.6 %, 16 it. −3.9 %, 64 it. −0.89 %; measured
    /// by `tests/sim_tracking.rs`). The cost is ~100 µs/step instead of ~70 µs/step.
    fn default() -> Self {
        Self {
            dt_s: 1.0 / 16000.0,
            substeps: 1,
            pgs_iterations: 64,
            stabilization_iterations: 1,
            joint_natural_frequency_hz: 1.0e6,
            joint_damping_ratio: 1.0,
            warmstart_joints: false,
            numerical_damping: NumericalDamping::Added,
        }
    }
}

impl SolverSettings {
    /// PGS iterations of the compliant twin ([`SolverSettings::compliant`]): 6 since the
    /// runner's step became 1/9216 s (4 before; the docs of [`SolverSettings::compliant`]);
    /// kept at the runner's 1/16384 s since the rotor inerter (issue 14) and at its 1/8192 s
    /// since the feet's centred damper (measured there: `sim::servo::compliant_twin_is_
    /// converged_at_its_pgs_iterations`).
    pub const COMPLIANT_PGS_ITERATIONS: usize = 6;

    /// Step of the compliant twin, s.
    pub const COMPLIANT_DT_S: f64 = 1.0 / 32000.0;

    /// The compliant twin's settings: step [`COMPLIANT_DT_S`](Self::COMPLIANT_DT_S),
    /// [`COMPLIANT_PGS_ITERATIONS`](Self::COMPLIANT_PGS_ITERATIONS) PGS iterations.
    ///
    /// Why 1/32000 s: the twin's own checks (EMA, linear model, bench) were made at it; the
    /// runner takes 1/8192 s ([`crate::sim::plant::COMPLIANT_OVERSAMPLING`], chosen by the
    /// in-band rule of `deltatwin bench step`; 1/16384 s with the rotor inerter before the feet's
    /// damper was centred, 1/9216 s before the rotor inerter) once the structure's damping β ≥ the step made
    /// the model's damping step-independent). Before that, the platform modes' damping was
    /// mostly the springs' numerical π f h and no step met the rule. The earlier rule, pick the step for the stiffest spring: the carriage's
    /// tilt on its rail (929 Hz) is within 1 % of `sqrt(k/m)` at 1/32000 (−0.02 %) and not at
    /// 1/16000 (−3.2 %; `tests/sim_bushing.rs`). In band it halves the step error as well: the
    /// implicit springs' numerical damping ζ ≈ π f dt is 0.4 % at 40 Hz instead of 0.8 %, and
    /// the actuator forces of the bench's run differ from dt = 1/64000 by 1.0 % RMS instead of
    /// 3.0 % (README, step convergence).
    ///
    /// Why fewer than the rigid twin's 64: on the compliant machine the PGS rows (nut guides,
    /// rail and screw springs, feet, friction) are springs or light guides, not the rigid
    /// nut-to-carriage locks whose slow convergence sets the rigid twin's count. Measured on the
    /// full twin (200 kg payload at 0.5 m, the bench's three-axis multisine, 1 s at 1/16000 s),
    /// relative RMS difference from 64 iterations in platform position and actuator force:
    /// 4 it. ≤ 1e-8 and ≤ 5e-7, 2 it. ≤ 7e-6 and ≤ 2.5e-4, 1 it. ≤ 4.8e-3 and ≤ 9.8e-3; the step
    /// cost falls from ≈ 410 to ≈ 220 µs (the rest is rapier's dense multibody mass matrix).
    /// The convergence is slower at longer steps: re-measured at the runner's 1/9216 s (the
    /// test's 200 kg block, against 32 iterations), 4 it. 2.0e-5 and 4.1e-4, 5 it. 3.1e-6 and
    /// 5.8e-5, 6 it. 3.2e-7 and 4.3e-6, 8 it. 3.3e-8 and 5.8e-7 (at 1/16384 s 4 it. 1.9e-6 and
    /// 3.8e-5; all with split links): 6, so that the solver's residue stays two orders below
    /// the step's in-band 0.9 %; an iteration costs ≈ 1.5 % of the step. With the links folded
    /// into the drive it converges faster (6 against 48 it.: 1.4e-9 and 8.5e-8; with the light
    /// nut bodies of the rotor inerter 1.2e-7 and 3.8e-6 at 1/9216 s). Guarded by
    /// `sim::servo::compliant_twin_is_converged_at_its_pgs_iterations`.
    ///
    /// Numerical damping [`NumericalDamping::Centred`] (ENGINE-NOTES: subtract `k h` where
    /// `c ≥ k h`): the springs whose stated damping exceeds the step's numerical part (the rubber
    /// feet, damped by their loss factor; the standing body; a few others) act as stated at any
    /// step; the others keep backward Euler's `k h`, as before; the feet's damper is centred
    /// (half explicit), which took the runner's step from 1/16384 to 1/8192 s.
    pub fn compliant() -> Self {
        Self {
            dt_s: Self::COMPLIANT_DT_S,
            pgs_iterations: Self::COMPLIANT_PGS_ITERATIONS,
            numerical_damping: NumericalDamping::Centred,
            ..Self::default()
        }
    }

    /// Check the settings: a positive finite step, at least one substep and iteration.
    pub fn validate(&self) -> Result<(), SimError> {
        if !(self.dt_s.is_finite() && self.dt_s > 0.0 && self.dt_s <= 1e-2) {
            return Err(SimError::InvalidSetting {
                name: "dt_s",
                value: self.dt_s,
                expected: "0 < dt ≤ 0.01 s",
            });
        }
        for (name, v) in [
            ("substeps", self.substeps),
            ("pgs_iterations", self.pgs_iterations),
        ] {
            if v == 0 {
                return Err(SimError::InvalidSetting {
                    name,
                    value: 0.0,
                    expected: "at least 1",
                });
            }
        }
        // The feet's explicit halves are held over the step: with substeps they would not be
        // centred (and `explicit_damping_share` would silently give none).
        if self.numerical_damping == NumericalDamping::Centred && self.substeps > 1 {
            return Err(SimError::InvalidSetting {
                name: "substeps",
                value: self.substeps as f64,
                expected: "1 with the centred numerical-damping law (use `compensated` with substeps)",
            });
        }
        if !(self.joint_natural_frequency_hz > 0.0 && self.joint_damping_ratio >= 0.0) {
            return Err(SimError::InvalidSetting {
                name: "joint_natural_frequency_hz",
                value: self.joint_natural_frequency_hz,
                expected: "> 0 Hz with damping ratio ≥ 0",
            });
        }
        Ok(())
    }
}
