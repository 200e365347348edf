//! The linear plant (issue 13 item 3): the compliant twin's linear model ([`crate::linear`],
//! read from the same world by [`super::linear::twin_linear`]) as a [`Plant`] for the scenario
//! runner, discretised exactly ([`DiscreteModel`]), a hundred-odd times faster than rapier.
//!
//! Per simulation step (`dt = 1 / (LINEAR_OVERSAMPLING · fs_lab)`): the commanded platform
//! displacement `d` by the same quintic Hermite between lab samples as the rapier plant, with
//! its velocity and acceleration; the model's inputs are the linearised set-point deviations
//! `u = J(home) d` (and `u̇`, `ü`), while the exact set-points of the inverse kinematics
//! ([`crate::kinematics::Geometry::inverse_rates`]) are recorded and their excess over `u`
//! added to the carriages' channels (see [`Kinematics`] for why); one exact step of the state
//! with a quintic hold on the inputs; the outputs (the platform's six accelerations, the
//! carriages', the screw and link forces) streamed through the rapier plant's anti-alias
//! decimator ([`crate::signal::resample::StreamingDecimator`]). Accelerations are the model's
//! own (not second differences): exact at each step.
//!
//! The model is the rapier twin's, the one `deltatwin modal` tabulates: every body, spring and
//! ideal joint of the compliant world; the servo nuts with their loop, acceleration feedforward
//! and, if the model file's servo has it, load feedforward ([`DriveModel::Servo`]); the numerical damping `k h` rapier adds at the rapier
//! plant's step for the same scenario, so both plants integrate the same equations. Not
//! modelled (refused by the scenario's validation): friction, the standing body and the feet,
//! the rigid machine, the design-force study. Its state is the deviation from the static
//! equilibrium under gravity (the rapier twin starts undeflected and settles in its lead-in);
//! forces and positions add the static part (the weight carried), accelerations do not need it.
//!
//! Channels it cannot give: the cardan reactions (the ideal joints are eliminated by the
//! null-space reduction, so their constraint forces are not computed): left empty. The link
//! axial force: with folded links (the default) Newton on the carriage and the slider-side
//! cross projected on the link axis, where the rapier plant reads it; with split links the link
//! spring's (mid-link), which differs from the rapier plant's by the inertia of the lower
//! half-link and cross.
//!
//! Why the step is long: the discretisation is exact at any step, so the oversampling serves
//! the decimator only; 2 (2048 Hz at 1024 Hz) keeps everything the model does below 1 kHz
//! clear of aliasing before the 70 dB anti-alias filter.

mod outputs;

use super::config::{DriveMode, TwinConfig};
use super::linear::{CardanFriction, DriveModel, LinearBuild, twin_linear};
use super::plant::setup::{PayloadParts, compliant_config};
use super::plant::{POSE_RATE_HZ, check_drive_limits, compliant_oversampling, sim_err};
use super::{GRAVITY_MPS2, SimError};
use crate::linear::{DiscreteModel, LinearModel, LinearOptions, assemble, sample_len};
use crate::model::Machine;
use crate::scenario::run::{Channels, Plant, Progress, RunError};
use crate::scenario::{LoadedScenario, PlantKind};
use crate::signal::DriveTrajectory;
use crate::signal::resample::{Decimator, hermite5};
use nalgebra::{DVector, Vector3};
use outputs::{Probes, Recorder};
use std::borrow::Cow;
use std::ops::ControlFlow;

/// Simulation steps per lab sample of the linear plant (see the module doc).
pub const LINEAR_OVERSAMPLING: usize = 2;
/// Lab samples between two progress reports (as the rapier plant).
const PROGRESS_EVERY_LAB_SAMPLES: usize = 256;

/// The linear model behind the runner.
pub struct LinearPlant<'m> {
    machine: Cow<'m, Machine>,
    model: LinearModel,
    discrete: DiscreteModel,
    probes: Probes,
    /// Static displacement under gravity (full coordinates).
    static_q: DVector<f64>,
    q_home: Vector3<f64>,
    /// The inverse kinematics' Jacobian at home (`u = J d`).
    jacobian_home: nalgebra::Matrix3<f64>,
    oversampling: usize,
    fs_hz: f64,
    description: serde_json::Value,
}

impl<'m> LinearPlant<'m> {
    /// Build the linear model the scenario asks for (its rigid payload, platform mass and
    /// compliance overrides); what the linear plant cannot do is refused naming the key.
    pub fn new(machine: &'m Machine, scenario: &LoadedScenario) -> Result<Self, RunError> {
        let scenario = scenario.clone().with_plant(PlantKind::Linear)?;
        let s = &scenario.scenario;
        let mut machine = Cow::Borrowed(machine);
        let mut config = compliant_config(&mut machine, &scenario)?;
        config.platform_mass_kg = s.machine.overrides.platform_mass_kg;
        config.payload = PayloadParts::new(&scenario).rigid;
        if let DriveMode::Servo(sp) = &mut config.drive {
            sp.coulomb_friction_n = 0.0;
        }
        let fs_hz = s.sensors.rate_hz;
        // The rapier plant's step for this scenario: its numerical damping is in the model.
        let rapier_dt_s = 1.0 / (compliant_oversampling(fs_hz) as f64 * fs_hz);
        config.solver.dt_s = rapier_dt_s;
        config.solver.validate().map_err(sim_err)?;
        // The drive swings the cardans by milliradians, far beyond their pre-sliding range:
        // their friction slides and, like the nuts' friction, is off in the linear plant.
        let build = LinearBuild {
            drive: DriveModel::Servo,
            cardan_friction: CardanFriction::Sliding,
        };
        let tl = twin_linear(&machine, &config, build).map_err(sim_err)?;
        let opts = LinearOptions {
            numerical_damping_step_s: Some(rapier_dt_s),
        };
        let model = assemble(&tl.structure, opts).map_err(RunError::plant_failed)?;
        let oversampling = LINEAR_OVERSAMPLING;
        let step_s = 1.0 / (oversampling as f64 * fs_hz);
        let discrete = DiscreteModel::new(&model, step_s).map_err(RunError::plant_failed)?;
        let (static_q, static_iota) = gravity_sag(&model)?;
        let probes = Probes::new(&machine, &model, &discrete, &tl, (&static_q, &static_iota));
        let q_home = machine
            .geometry
            .inverse(&machine.home_platform_m)
            .map_err(|source| {
                sim_err(SimError::Trajectory {
                    time_s: 0.0,
                    source,
                })
            })?;
        let jacobian_home = machine
            .geometry
            .jacobian(&machine.home_platform_m)
            .map_err(|source| {
                sim_err(SimError::Trajectory {
                    time_s: 0.0,
                    source,
                })
            })?;
        let description = describe(&config, &model, &discrete, oversampling, rapier_dt_s);
        Ok(Self {
            machine,
            model,
            discrete,
            probes,
            static_q,
            q_home,
            jacobian_home,
            oversampling,
            fs_hz,
            description,
        })
    }

    /// The assembled linear model (for checks against [`crate::linear::frf`]).
    pub fn model(&self) -> &LinearModel {
        &self.model
    }

    /// The input sample `[u; u̇; ü]` at simulation node `n` (`os` nodes per lab interval) into
    /// `out`, and the exact slider kinematics there (see [`Kinematics`]).
    fn sample(
        &self,
        drive: &DriveTrajectory,
        n: usize,
        out: &mut DVector<f64>,
    ) -> Result<Kinematics, RunError> {
        let os = self.oversampling;
        let h = 1.0 / drive.fs_hz;
        let last = drive.len() - 1;
        let (k, tau) = if n / os >= last {
            (last.saturating_sub(1), if last == 0 { 0.0 } else { 1.0 })
        } else {
            (n / os, (n % os) as f64 / os as f64)
        };
        let k1 = (k + 1).min(last);
        let hermite: [(f64, f64, f64); 3] = std::array::from_fn(|i| {
            let (p, v, a) = (
                &drive.position_m[i],
                &drive.velocity_mps[i],
                &drive.accel_mps2[i],
            );
            hermite5(p[k], v[k], a[k], p[k1], v[k1], a[k1], h, tau)
        });
        let pva = [
            Vector3::from_fn(|i, _| hermite[i].0),
            Vector3::from_fn(|i, _| hermite[i].1),
            Vector3::from_fn(|i, _| hermite[i].2),
        ];
        let m: &Machine = &self.machine;
        let [q, _, qdd] = m
            .geometry
            .inverse_rates(&(m.home_platform_m + pva[0]), &pva[1], &pva[2])
            .map_err(|source| {
                sim_err(SimError::Trajectory {
                    time_s: (k as f64 + tau) * h,
                    source,
                })
            })?;
        let [u, ud, udd] = pva.map(|x| self.jacobian_home * x);
        for i in 0..3 {
            out[i] = u[i];
            out[3 + i] = ud[i];
            out[6 + i] = udd[i];
        }
        let setpoint = q - self.q_home;
        Ok(Kinematics {
            setpoint_m: setpoint.into(),
            position_excess_m: (setpoint - u).into(),
            accel_excess_mps2: (qdd - udd).into(),
        })
    }
}

/// The exact slider kinematics at one node: the set-points of the inverse kinematics, and how
/// far they (and their accelerations) exceed the linearised set-points `J(home) d` the model is
/// driven with. Why the model is driven with `J d`: its platform then follows the commanded
/// displacement `d` exactly where the structure is rigid, as the rapier twin's does; driven with
/// the exact set-points, the model (linearised about home) would move the platform by
/// `J⁻¹ (IK(home + d) − IK(home))`, wrong at second order in `d` (2–5 % at the drive-FRF
/// scenario's centimetre strokes). The carriages do move by the exact set-points: their
/// channels add the excess (rigid kinematics, exact) to the model's compliant response.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Kinematics {
    pub(crate) setpoint_m: [f64; 3],
    pub(crate) position_excess_m: [f64; 3],
    pub(crate) accel_excess_mps2: [f64; 3],
}

/// Static displacement under gravity (every body but the nuts, which the twin builds without
/// gravity: the servo carries their weight in the rapier twin too) and the integrators' static
/// states (a PI servo's integral holds the load).
fn gravity_sag(model: &LinearModel) -> Result<(DVector<f64>, DVector<f64>), RunError> {
    let s = &model.structure;
    let mut f = DVector::zeros(s.dof());
    for (b, body) in s.bodies.iter().enumerate() {
        if body.name.starts_with("nut ") {
            continue;
        }
        let w = Vector3::new(0.0, 0.0, -body.mass_kg * GRAVITY_MPS2);
        f += s.point_force(Some(b), &body.com_m, &w);
    }
    model
        .static_state(&f, &[0.0; 3])
        .map_err(RunError::plant_failed)
}

fn describe(
    config: &TwinConfig,
    model: &LinearModel,
    discrete: &DiscreteModel,
    oversampling: usize,
    rapier_dt_s: f64,
) -> serde_json::Value {
    serde_json::json!({
        "plant": "linear",
        "twin": "linear model of the compliant rapier twin (same world: bodies, springs, ideal joints, servo nuts with their loop and feedforward as in the model file), exact discretisation (matrix exponential, quintic hold on the set-points); friction off",
        "dof_reduced": model.dof_r(),
        "state_len": discrete.state_len(),
        "step_s": discrete.step_s,
        "oversampling": oversampling,
        "numerical_damping_step_s": rapier_dt_s,
        "drive": serde_json::to_value(config.drive).ok(),
        "base": config.base,
        "platform_mass_kg": config.platform_mass_kg,
        "payload": config.payload,
        "channels_not_modelled": ["cardan_reaction", "cardan_friction_torque_nm"],
        "links": config.links,
        "link_axial_force": match config.links {
            crate::sim::LinkCompliance::Split => "the link spring's force (mid-link), not at the slider-side cardan",
            crate::sim::LinkCompliance::Folded => "Newton on the carriage and the slider-side cross, projected on the link axis (at the slider-side cardan, as the rapier plant reads it)",
        },
        "sensors": {
            "centre_height_above_tcp_m": crate::sim::TOP_SURFACE_M,
            "edge_radius_m": super::plant::EDGE_RADIUS_M,
            "anti_alias": "windowed-sinc (Blackman) FIR, cut-off 0.5 fs_lab, zero phase",
        },
    })
}

impl Plant for LinearPlant<'_> {
    fn settings(&self) -> serde_json::Value {
        self.description.clone()
    }

    fn force_budget_n(&self) -> Option<[f64; 2]> {
        super::plant::drive_force_budget_n(&self.machine)
    }

    fn check_limits(&self, drive: &DriveTrajectory) -> Result<Vec<String>, RunError> {
        let mut warnings = vec![
            "linear plant: the compliant twin's linear model, friction off (the nuts' and the cardans' Dahl friction, which slide under the drive); stiffnesses calibrated to six EMA modes and the pitch's damping to its ζ 0.48, the other damping not (README, modal calibration)".to_string(),
        ];
        warnings.extend(check_drive_limits(&self.machine, drive)?);
        Ok(warnings)
    }

    fn simulate(
        &mut self,
        stage: &str,
        drive: &DriveTrajectory,
        progress: &mut dyn FnMut(Progress) -> ControlFlow<()>,
    ) -> Result<Channels, RunError> {
        let os = self.oversampling;
        let n_lab = drive.len();
        if n_lab == 0 {
            return Ok(Channels::default());
        }
        if (drive.fs_hz - self.fs_hz).abs() > 1e-9 * self.fs_hz {
            return Err(RunError::plant_failed(SimError::RateMismatch {
                built_hz: self.fs_hz,
                trajectory_hz: drive.fs_hz,
            }));
        }
        let h = 1.0 / drive.fs_hz;
        let dec = Decimator::new(os).map_err(RunError::plant_failed)?;
        let pose_every = ((drive.fs_hz * os as f64 / POSE_RATE_HZ).round() as usize).max(1);
        let mut rec = Recorder::new(&dec, self.machine.bodies.len(), pose_every);
        let dm = &self.discrete;
        let ns = sample_len(dm.inputs);
        let (mut s0, mut s1) = (DVector::zeros(ns), DVector::zeros(ns));
        let k0 = self.sample(drive, 0, &mut s0)?;
        let mut x = dm.state_at_rest(
            &DVector::zeros(self.static_q.len()),
            &DVector::zeros(dm.integrators),
            &[0.0; 3],
        );
        let mut tmp = x.clone();
        self.observe(&mut rec, &x, &s0, &k0, 0);
        let steps = (n_lab - 1) * os;
        let mut done_lab = 1;
        for n in 1..=steps {
            let k1 = self.sample(drive, n, &mut s1)?;
            dm.step(&mut x, &s0, &s1, &mut tmp);
            self.observe(&mut rec, &x, &s1, &k1, n);
            std::mem::swap(&mut s0, &mut s1);
            if !n.is_multiple_of(os) {
                continue;
            }
            done_lab = n / os + 1;
            if (n / os) % PROGRESS_EVERY_LAB_SAMPLES == 1 % PROGRESS_EVERY_LAB_SAMPLES
                && progress(Progress {
                    stage,
                    sim_time_s: (n / os) as f64 * h,
                    total_s: (n_lab - 1) as f64 * h,
                })
                .is_break()
            {
                break;
            }
        }
        Ok(rec.finish(&self.machine, &self.probes, done_lab, drive.fs_hz, os))
    }
}

impl LinearPlant<'_> {
    /// Record step `n`: streamed outputs always, set-points and slider positions at the lab
    /// instants, poses every `pose_every` steps.
    fn observe(
        &self,
        rec: &mut Recorder,
        x: &DVector<f64>,
        s: &DVector<f64>,
        kin: &Kinematics,
        n: usize,
    ) {
        rec.push(&self.probes, x, s, kin);
        let lab = n.is_multiple_of(self.oversampling);
        let pose = n.is_multiple_of(rec.pose_every);
        if !(lab || pose) {
            return;
        }
        if lab {
            let mut z = std::mem::take(&mut rec.z);
            self.probes.slider_positions(x, s, &mut z);
            for i in 0..3 {
                rec.slider_position_m[i].push(z[i] + kin.position_excess_m[i]);
                rec.slider_setpoint_m[i].push(kin.setpoint_m[i]);
            }
            rec.z = z;
        }
        if pose {
            let q = self.discrete.full_displacement(x, &[s[0], s[1], s[2]]) + &self.static_q;
            for (v, p) in rec.poses.iter_mut().zip(self.probes.poses(&q)) {
                v.push(p);
            }
        }
    }
}
