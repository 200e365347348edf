//! The twin as a [`Plant`] for the scenario runner: commanded platform motion in (lab rate),
//! measured channels out (lab rate).
//!
//! Per simulation step (`dt = 1 / (oversampling · fs_lab)`): the commanded platform displacement
//! is interpolated between lab samples with a quintic Hermite (position, velocity and
//! acceleration match at every lab sample), the slider set-points follow from the inverse
//! kinematics (eq 2.7), and the twin steps. Accelerometers are second differences of the
//! world positions of their mounting points on the simulated bodies (exact kinematics of the
//! rapier bodies; rounding contributes ~1e-8 m/s² at this step), low-passed and decimated to the
//! lab rate by [`Decimator`] — the acquisition's anti-alias filter — streamed as the twin steps
//! ([`StreamingDecimator`], bit-identical to the batch filter), so a run holds lab-rate data
//! only. Force channels go through the same filter: actuator forces, link axial forces and the
//! slider-side cardan reactions in the actuator frame (x radial, y tangential, z vertical).
//! Oversampling: 16 on the rigid machine, 8 on the compliant one ([`COMPLIANT_OVERSAMPLING`]:
//! the longest step within 1 % in band).
//!
//! Sensor positions (Fig. 48 is not in the text — **assumption**): the centre triaxial
//! accelerometer on the platform's top surface above the TCP; single-axis edge accelerometers
//! 0.28 m from the centre on the ±x and ±y axes (the platform radius is 0.30 m), named as in
//! Tables 21–23 (`X_y+` is the X-axis accelerometer at the +y edge; every edge carries X, Y and Z
//! channels so each table column exists); the actuator accelerometers on the carriages, at the
//! slider-side cardan centre, vertical.
//!
//! Payload `two_feet`: two foot-ankle models ([`super::payload::FeetPayload`], contact geometry,
//! mass split and coupling scheme documented there) stand on the platform. After every twin step
//! the feet step with the platform's pose and their contact forces are applied to the platform
//! for the next step. Their segment poses join the body poses as `payload/<foot>/<segment>`, and
//! the mean of their two ankles is the `ankle_accel_mps2` channel (second differences of the
//! ankle's world position, filtered as the accelerometers: vertically the model's `y_A`,
//! horizontally the platform's motion, which the sagittal model has no freedom to differ from).
//!
//! Payload `standing`: the 2-DOF model 2a ([`crate::body::standing::TwoDofParams::thesis_whole_body`])
//! as two rapier bodies on implicit springs, built by the twin (`TwinConfig::standing_body`);
//! recorded as `payload/standing/M1`, `payload/standing/M2`.

pub mod channels;
mod error;
pub(crate) mod setup;
pub mod step_convergence;

pub use error::PlantError;
pub(crate) use error::sim_err;
pub use setup::apply_overrides;

use super::config::{TOP_SURFACE_M, TwinConfig};
use super::design_forces::{DesignForceOptions, design_force_study};
use super::payload::FeetPayload;
use super::stepping::{ChainCheck, FeetCoupling, SliderSetpoint, step_loop};
use super::twin::Twin;
use super::{NumericalDamping, SimError};
use crate::model::Machine;
use crate::scenario::LoadedScenario;
use crate::scenario::run::{Channels, Plant, Progress, RunError};
use crate::signal::DriveTrajectory;
use crate::signal::resample::{Decimator, hermite5};
use channels::{ChannelRecorder, PoseRecorder, finish};
use nalgebra::Vector3;
use setup::{PayloadParts, compliant_config, describe, load_feet, refuse_unsupported};
use std::borrow::Cow;
use std::ops::ControlFlow;

/// Simulation steps per lab sample on the rigid machine (1024 Hz × 16 = 16384 Hz, `dt` ≈ 61 µs,
/// the step the rigid twin's checks were made at).
pub const OVERSAMPLING: usize = 16;
/// Simulation steps per lab sample on the compliant machine at the thesis's 1024 Hz
/// (× 8 = 8192 Hz, dt ≈ 122 µs): the longest step at which the drive FRF and the actuator
/// forces stay within 1 % of 1/65536 s from 1 to 100 Hz (`deltatwin bench step`; README, "The
/// runner's step") and the model's damping is the model file's (the structure's β,
/// `[compliance.structure]`, is 1/8192 s: at a longer step the lightly damped springs would
/// take rapier's `k h` instead, so the damping would follow the step). Since the feet's damper
/// is centred (`NumericalDamping::Centred`) the worst line is the ζ 0.48 pitch's, y at 44 Hz:
/// 0.60 % / 0.65 % at 8 steps, 0.52 % at 9, 0.26 % at 16; at 7 0.69 %, at 6 0.89 % (98 Hz),
/// at 5 1.41 %; loaded with two feet 8 steps read 0.61 % (x at 46 Hz). Before the centring the base's
/// heavily damped modes on the feet set the step at 16 (y at 98 Hz: 0.87 % at 16, 1.76 % at
/// 9, 2.01 % at 8). With the outer cardan axes' damper centred too (the pitch's): 0.060 % at 8
/// steps, 0.026 % at 16, 0.61 % at 6 (loaded 0.053 % at 8). Other lab rates:
/// [`compliant_oversampling`].
pub const COMPLIANT_OVERSAMPLING: usize = 8;

/// The compliant runner's step rate, Hz: the step the in-band rule admits
/// ([`COMPLIANT_OVERSAMPLING`] at 1024 Hz).
pub const COMPLIANT_STEP_RATE_HZ: f64 = COMPLIANT_OVERSAMPLING as f64 * 1024.0;

/// Simulation steps per lab sample of the compliant machine at lab rate `rate_hz`: at least
/// [`COMPLIANT_OVERSAMPLING`] and a step no longer than `1 / COMPLIANT_STEP_RATE_HZ` (a slower
/// lab rate would otherwise stretch the step beyond the one the rule admits, and beyond the
/// structure's β). The anti-alias decimator's cut-off is the lab rate's Nyquist frequency
/// whatever the factor, so any factor ≥ 2 leaves it its margin.
pub fn compliant_oversampling(rate_hz: f64) -> usize {
    ((COMPLIANT_STEP_RATE_HZ / rate_hz).ceil() as usize).max(COMPLIANT_OVERSAMPLING)
}
/// Distance of the edge accelerometers from the centre, m (assumption, see the module doc).
pub const EDGE_RADIUS_M: f64 = 0.28;
/// Body poses are recorded at this rate, Hz.
pub const POSE_RATE_HZ: f64 = 64.0;
/// Lab samples between two chain checks and progress reports (a quarter second at 1024 Hz:
/// often enough for a responsive progress bar and Ctrl-C, rare enough to cost nothing).
const CHECK_EVERY_LAB_SAMPLES: usize = 256;

/// The rapier twin behind the runner.
pub struct TwinPlant<'m> {
    /// The scenario's machine: borrowed, or a modified copy when the scenario scales a
    /// compliance (`rail_stiffness_factor`, `screw_stiffness_factor`).
    machine: Cow<'m, Machine>,
    config: TwinConfig,
    /// Seed-independent name of what was built, for the report.
    description: serde_json::Value,
    sets_override: Option<usize>,
    /// The two feet at rest (cloned for every simulation), for `payload.kind = "two_feet"`.
    feet: Option<FeetPayload>,
    /// Simulation steps per lab sample.
    oversampling: usize,
}

impl<'m> TwinPlant<'m> {
    /// Build the twin configuration a scenario asks for. Variants the twin does not model yet
    /// are refused here, before anything runs.
    pub fn new(machine: &'m Machine, scenario: &LoadedScenario) -> Result<Self, RunError> {
        Self::build(machine, scenario, None)
    }

    /// Like [`Self::new`] with `oversampling` simulation steps per lab sample instead of the
    /// machine's default ([`OVERSAMPLING`], [`COMPLIANT_OVERSAMPLING`]) and the springs'
    /// `numerical_damping` law: the step-convergence study ([`step_convergence`]) runs the
    /// runner's exact path at several steps.
    pub fn with_step(
        machine: &'m Machine,
        scenario: &LoadedScenario,
        oversampling: usize,
        numerical_damping: NumericalDamping,
    ) -> Result<Self, RunError> {
        Self::build(machine, scenario, Some((oversampling, numerical_damping)))
    }

    fn build(
        machine: &'m Machine,
        scenario: &LoadedScenario,
        step: Option<(usize, NumericalDamping)>,
    ) -> Result<Self, RunError> {
        let s = &scenario.scenario;
        // The compliant machine (rails, screws, link springs, rubber feet, servo with friction)
        // is the default; `rigid = true` runs the 2.2 design model.
        let compliant = s.machine.overrides.compliant();
        refuse_unsupported(scenario, compliant)?;
        let payload = PayloadParts::new(scenario);
        let mut machine = Cow::Borrowed(machine);
        let mut config = if compliant {
            compliant_config(&mut machine, scenario)?
        } else {
            TwinConfig::rigid()
        };
        config.platform_mass_kg = s.machine.overrides.platform_mass_kg;
        config.payload = payload.rigid;
        config.standing_body = payload.standing;
        let oversampling = step.map_or(
            if compliant {
                compliant_oversampling(s.sensors.rate_hz)
            } else {
                OVERSAMPLING
            },
            |s| s.0,
        );
        if let Some((_, law)) = step {
            config.solver.numerical_damping = law;
        }
        config.solver.dt_s = 1.0 / (oversampling as f64 * s.sensors.rate_hz);
        config.solver.validate().map_err(sim_err)?;
        let feet = payload
            .feet
            .map(|spec| load_feet(scenario, spec, config.solver.dt_s))
            .transpose()
            .map_err(RunError::plant_input)?;
        let description = describe(&config, compliant, oversampling, feet.as_ref());
        Ok(Self {
            machine,
            config,
            description,
            sets_override: None,
            feet,
            oversampling,
        })
    }

    /// Limit the design-force study to fewer sets (tests).
    pub fn with_design_sets(mut self, sets: usize) -> Self {
        self.sets_override = Some(sets);
        self
    }
}

impl TwinPlant<'_> {
    /// Set-point of step `n` (1-based, `os` steps per lab interval): the commanded displacement
    /// by quintic Hermite between the lab samples, the IK, and the servo feedforward (slider
    /// velocity and acceleration by backward differences of the set-points: half a step of
    /// lag, corrected by the loop; the kinematic drive ignores them).
    fn setpoint(
        &self,
        drive: &DriveTrajectory,
        n: usize,
        prev: &mut ([f64; 3], [f64; 3]),
    ) -> Result<SliderSetpoint, SimError> {
        let (os, h, dt) = (
            self.oversampling,
            1.0 / drive.fs_hz,
            self.config.solver.dt_s,
        );
        let (k, s) = ((n - 1) / os, (n - 1) % os + 1);
        let tau = s as f64 / os as f64;
        let d = Vector3::from_fn(|i, _| {
            let (p, v, a) = (
                &drive.position_m[i],
                &drive.velocity_mps[i],
                &drive.accel_mps2[i],
            );
            hermite5(p[k], v[k], a[k], p[k + 1], v[k + 1], a[k + 1], h, tau).0
        });
        let m: &Machine = &self.machine;
        let q = m
            .geometry
            .inverse(&(m.home_platform_m + d))
            .map_err(|source| SimError::Trajectory {
                time_s: (k as f64 + tau) * h,
                source,
            })?;
        let q_m = [q.x, q.y, q.z];
        let v_mps: [f64; 3] = std::array::from_fn(|i| (q_m[i] - prev.0[i]) / dt);
        let a_mps2: [f64; 3] = std::array::from_fn(|i| (v_mps[i] - prev.1[i]) / dt);
        *prev = (q_m, v_mps);
        Ok(SliderSetpoint { q_m, v_mps, a_mps2 })
    }
}

impl TwinPlant<'_> {
    /// What a compliant run's report should say about the model: what is calibrated and what
    /// assumed, and whether the step is longer than the structure's damping β (then the
    /// springs' numerical damping `k h` exceeds `β k` and the damping changes with the step).
    fn compliant_warnings(&self) -> Vec<String> {
        let beta_s = self.machine.params.structural_damping_s();
        let mut w = vec![format!(
            "compliant twin: its stiffnesses are calibrated to six EMA modes and its pitch damping to the EMA pitch (thesis 3.1, pitch read as 48 Hz, ζ 0.48), not its friction levels, the feet's or the structure's damping (assumptions: feet loss factor, structural damping β = {beta_s:.3e} s, cardan and nut Dahl friction); README, modal calibration"
        )];
        let h = self.config.solver.dt_s / self.config.solver.substeps as f64;
        if h > beta_s * (1.0 + 1e-12) {
            w.push(format!(
                "compliant twin: the step {h:.3e} s is longer than the structure's damping β = {beta_s:.3e} s (`compliance.structure.stiffness_proportional_damping_s`): the springs' numerical damping k·h exceeds β·k, so the response depends on the step (README, \"The runner's step\")"
            ));
        }
        w
    }
}

impl Plant for TwinPlant<'_> {
    fn settings(&self) -> serde_json::Value {
        self.description.clone()
    }

    fn force_budget_n(&self) -> Option<[f64; 2]> {
        drive_force_budget_n(&self.machine)
    }

    fn check_limits(&self, drive: &DriveTrajectory) -> Result<Vec<String>, RunError> {
        let mut warnings = Vec::new();
        if self.config.compliant {
            warnings.extend(self.compliant_warnings());
        }
        warnings.extend(check_drive_limits(&self.machine, drive)?);
        Ok(warnings)
    }

    fn simulate(
        &mut self,
        stage: &str,
        drive: &DriveTrajectory,
        progress: &mut dyn FnMut(Progress) -> ControlFlow<()>,
    ) -> Result<Channels, RunError> {
        let m: &Machine = &self.machine;
        let mut twin = Twin::new(m, &self.config).map_err(sim_err)?;
        let mut feet = self.feet.clone();
        let os = self.oversampling;
        let h = 1.0 / drive.fs_hz;
        let n_lab = drive.len();
        let q_home: [f64; 3] = m
            .geometry
            .inverse(&m.home_platform_m)
            .map_err(|source| {
                sim_err(SimError::Trajectory {
                    time_s: 0.0,
                    source,
                })
            })?
            .into();
        let dec = Decimator::new(os).map_err(RunError::plant_failed)?;
        let mut channels =
            ChannelRecorder::new(m, &dec, self.config.solver.dt_s, os, q_home, feet.is_some());
        let pose_every = ((drive.fs_hz * os as f64 / POSE_RATE_HZ).round() as usize).max(1);
        let mut poses = PoseRecorder {
            every: pose_every,
            platform: m.roles.platform,
            links: vec![Vec::new(); m.bodies.len()],
            feet: Vec::new(),
            standing: Vec::new(),
        };
        channels.record(&twin, feet.as_ref(), q_home, 0);
        let mut done_lab = 1usize;
        let last_q = std::cell::Cell::new(q_home);
        let mut prev = (q_home, [0.0f64; 3]);
        let check = ChainCheck {
            every_steps: CHECK_EVERY_LAB_SAMPLES * os,
            phase_steps: os,
        };
        let coupling = feet.as_mut().map(|f| FeetCoupling {
            feet: f,
            platform_link: m.roles.platform,
        });
        let this = &*self;
        step_loop(
            &mut twin,
            coupling,
            n_lab.saturating_sub(1) * os,
            check,
            |n| {
                let sp = this.setpoint(drive, n, &mut prev)?;
                last_q.set(sp.q_m);
                Ok(sp)
            },
            |twin, feet, n| {
                channels.record(twin, feet, last_q.get(), n);
                poses.record(twin, feet, n);
                if !n.is_multiple_of(os) {
                    return ControlFlow::Continue(());
                }
                done_lab = n / os + 1;
                if n % check.every_steps != check.phase_steps {
                    return ControlFlow::Continue(());
                }
                progress(Progress {
                    stage,
                    sim_time_s: (n / os) as f64 * h,
                    total_s: (n_lab - 1) as f64 * h,
                })
            },
        )
        .map_err(sim_err)?;
        Ok(finish(m, channels, poses, done_lab, drive.fs_hz, os))
    }

    fn design_forces(&mut self, sets: usize, seed: u64) -> Result<serde_json::Value, RunError> {
        // The thesis study with the scenario's design variant: its platform mass, its rigid
        // payload (else the thesis's 200 kg) and its step, `1 / (OVERSAMPLING · sensors.rate_hz)`
        // (the compliant machine is refused in `new`).
        let mut opts = DesignForceOptions::thesis();
        opts.sets = self.sets_override.unwrap_or(sets);
        opts.seed = seed;
        opts.twin.platform_mass_kg = self.config.platform_mass_kg.or(opts.twin.platform_mass_kg);
        if let Some(p) = self.config.payload {
            opts.twin.payload = Some(p);
        }
        opts.twin.solver = self.config.solver;
        let r = design_force_study(&self.machine, &opts).map_err(sim_err)?;
        serde_json::to_value(&r).map_err(RunError::plant_failed)
    }
}

/// A trajectory against the machine's hard limits (stroke, swing: an error naming the time and
/// displacement) and its nominal workspace (warnings). Shared by every plant of the machine.
/// The drives' `[continuous, peak]` force per actuator, N, through an ideal screw (efficiency
/// 1, the thesis gives none): the largest force the motor's torque can give, so a flagged stage
/// is beyond the drive whatever the efficiency.
pub(crate) fn drive_force_budget_n(m: &Machine) -> Option<[f64; 2]> {
    let d = &m.drive;
    Some([
        d.force_from_torque_n(d.nominal_torque_nm),
        d.force_from_torque_n(d.peak_torque_nm),
    ])
}

pub(crate) fn check_drive_limits(
    m: &Machine,
    drive: &DriveTrajectory,
) -> Result<Vec<String>, RunError> {
    let home = m.home_platform_m;
    let mut peak = [0.0f64; 3];
    for k in 0..drive.len() {
        let d = Vector3::new(
            drive.position_m[0][k],
            drive.position_m[1][k],
            drive.position_m[2][k],
        );
        for i in 0..3 {
            peak[i] = peak[i].max(d[i].abs());
        }
        if let Err(source) = m.limits.check(&m.geometry, &(home + d)) {
            return Err(RunError::limits(PlantError::OutsideLimits {
                time_s: k as f64 / drive.fs_hz,
                displacement_m: d.into(),
                source,
            }));
        }
    }
    let mut warnings = Vec::new();
    for (i, axis) in ["x", "y", "z"].iter().enumerate() {
        if peak[i] > m.workspace_half_m[i] * (1.0 + 1e-9) {
            warnings.push(format!(
                "platform {axis} peak {:.1} mm exceeds the nominal workspace ±{:.0} mm (a requirement, not a hard limit)",
                peak[i] * 1e3,
                m.workspace_half_m[i] * 1e3
            ));
        }
    }
    Ok(warnings)
}
