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
//! Oversampling: 16 on the rigid machine, 32 on the compliant one (its stiffest spring).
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
//! for the next step. Their segment poses join the body poses as `payload/<foot>/<segment>`.
//!
//! Payload `standing`: the 2-DOF model 2a ([`crate::body::standing::TwoDofParams::thesis_whole_body`])
//! as two rapier bodies on implicit springs, built by the twin (`TwinConfig::standing_body`);
//! recorded as `payload/standing/M1`, `payload/standing/M2`.

use super::SimError;
use super::config::{BaseSupport, DriveMode, RigidPayload, TOP_SURFACE_M, TwinConfig};
use super::design_forces::{DesignForceOptions, design_force_study};
use super::payload::{FeetLayout, FeetPayload, PayloadError};
use super::stepping::{ChainCheck, FeetCoupling, SliderSetpoint, step_loop};
use super::twin::Twin;
use crate::body::foot_ankle::{FootAnkleFile, ModelOptions, ParamsError};
use crate::body::standing::TwoDofParams;
use crate::kinematics::KinematicsError;
use crate::model::Machine;
use crate::scenario::run::{Channels, Plant, Progress, RunError};
use crate::scenario::{
    Excitation, LoadedScenario, Overrides, Payload as ScenarioPayload, ScenarioError,
};
use crate::signal::DriveTrajectory;
use crate::signal::resample::{Decimator, StreamingDecimator, hermite5};
use nalgebra::{Isometry3, Point3, Vector3};
use std::borrow::Cow;
use std::ops::ControlFlow;
use std::path::PathBuf;
use thiserror::Error;

/// Simulation steps per lab sample on the rigid machine (1024 Hz × 16 = 16384 Hz, `dt` ≈ 61 µs,
/// the step the rigid twin's checks were made at).
pub const OVERSAMPLING: usize = 16;
/// Simulation steps per lab sample on the compliant machine (1024 Hz × 32 = 32768 Hz, at least
/// the compliant twin's rate: its stiffest spring needs it, see
/// [`SolverSettings::compliant`](super::SolverSettings::compliant)).
pub const COMPLIANT_OVERSAMPLING: usize = 32;
/// Distance of the edge accelerometers from the centre, m (assumption, see the module doc).
pub const EDGE_RADIUS_M: f64 = 0.28;
/// Body poses are recorded at this rate, Hz.
pub const POSE_RATE_HZ: f64 = 64.0;
/// Lab samples between two chain checks and progress reports (a quarter second at 1024 Hz:
/// often enough for a responsive progress bar and Ctrl-C, rare enough to cost nothing).
const CHECK_EVERY_LAB_SAMPLES: usize = 256;

/// What the plant refuses or fails on, with the scenario file, key and value at fault.
#[derive(Debug, Error)]
pub enum PlantError {
    #[error("{}: {key} = {value} needs a [compliance] section in the model file", file.display())]
    MissingCompliance {
        file: PathBuf,
        key: &'static str,
        value: String,
    },
    #[error("{}: {key} = {value:?}: {source}", file.display())]
    FeetParams {
        file: PathBuf,
        key: &'static str,
        value: String,
        #[source]
        source: ParamsError,
    },
    #[error("{}: {key}: {source}", file.display())]
    FeetModel {
        file: PathBuf,
        key: &'static str,
        #[source]
        source: PayloadError,
    },
    #[error(
        "at t = {time_s:.4} s (platform displacement x {:.2} mm, y {:.2} mm, z {:.2} mm): {source}",
        .displacement_m[0] * 1e3, .displacement_m[1] * 1e3, .displacement_m[2] * 1e3
    )]
    OutsideLimits {
        time_s: f64,
        displacement_m: [f64; 3],
        #[source]
        source: KinematicsError,
    },
}

/// A twin error as the runner's: leaving the machine is a limits error, an invalid twin
/// configuration (from the scenario's values) bad input, anything else a failure.
fn sim_err(e: SimError) -> RunError {
    match e {
        SimError::Trajectory { .. } | SimError::Kinematics(_) => RunError::limits(e),
        SimError::MissingCompliance
        | SimError::InvalidSetting { .. }
        | SimError::InvalidPlatformMass { .. }
        | SimError::InvalidPayload { .. } => RunError::plant_input(e),
        other => RunError::plant_failed(other),
    }
}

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

/// A scenario-file error naming the key (exit 2).
fn invalid(scenario: &LoadedScenario, key: String, found: &str, expected: &str) -> RunError {
    RunError::Scenario(ScenarioError::Invalid {
        path: scenario.path.clone(),
        key,
        found: found.into(),
        expected: expected.into(),
    })
}

/// Refuse the overrides the chosen machine cannot honour: the compliances and the servo exist
/// only in the compliant twin, and the design-force study (2.2) is the rigid design model.
fn refuse_unsupported(scenario: &LoadedScenario, compliant: bool) -> Result<(), RunError> {
    let s = &scenario.scenario;
    let o = &s.machine.overrides;
    if compliant {
        if matches!(s.excitation, Excitation::DesignSets(_)) {
            return Err(invalid(
                scenario,
                "machine.overrides.rigid".into(),
                "false with excitation.kind = \"design_sets\"",
                "true: the design-force study of 2.2 runs on the rigid design model",
            ));
        }
        return Ok(());
    }
    let unsupported: Vec<&str> = [
        (
            o.rail_stiffness_factor.is_some(),
            "machine.overrides.rail_stiffness_factor",
        ),
        (
            o.screw_stiffness_factor.is_some(),
            "machine.overrides.screw_stiffness_factor",
        ),
        (o.anchored_base.is_some(), "machine.overrides.anchored_base"),
        (
            o.coulomb_friction_n.is_some(),
            "machine.overrides.coulomb_friction_n",
        ),
    ]
    .into_iter()
    .filter_map(|(set, key)| set.then_some(key))
    .collect();
    if unsupported.is_empty() {
        return Ok(());
    }
    Err(invalid(
        scenario,
        unsupported.join(", "),
        "set on the rigid machine",
        "machine.overrides.rigid = false (the compliances and the servo exist only in the compliant twin)",
    ))
}

/// The scenario's payload as the twin's runtime parts: a rigid block in the platform's mass
/// group, the standing body built into the world, or the feet (mass, parameter file, set)
/// co-simulated by the plant.
struct PayloadParts {
    rigid: Option<RigidPayload>,
    standing: Option<TwoDofParams>,
    feet: Option<(f64, PathBuf, String)>,
}

impl PayloadParts {
    fn new(scenario: &LoadedScenario) -> Self {
        let mut parts = Self {
            rigid: None,
            standing: None,
            feet: None,
        };
        match &scenario.scenario.payload {
            ScenarioPayload::None => {}
            ScenarioPayload::Rigid {
                mass_kg,
                com_height_m,
            } => parts.rigid = Some(RigidPayload::block(*mass_kg, *com_height_m)),
            ScenarioPayload::Standing { mass_kg } => {
                parts.standing = Some(TwoDofParams::thesis_whole_body(*mass_kg));
            }
            ScenarioPayload::TwoFeet {
                mass_kg,
                params,
                set,
            } => parts.feet = Some((*mass_kg, scenario.resolve(params), set.clone())),
        }
        parts
    }
}

/// The compliant machine with the scenario's overrides: scaled compliances (on a copy of the
/// machine), anchored base, Coulomb friction.
fn compliant_config(
    machine: &mut Cow<'_, Machine>,
    scenario: &LoadedScenario,
) -> Result<TwinConfig, RunError> {
    let o: &Overrides = &scenario.scenario.machine.overrides;
    if machine.params.compliance.is_none() {
        return Err(RunError::plant_input(PlantError::MissingCompliance {
            file: scenario.path.clone(),
            key: "machine.overrides.rigid",
            value: "false".into(),
        }));
    }
    if o.rail_stiffness_factor.is_some() || o.screw_stiffness_factor.is_some() {
        let c = machine.to_mut().params.compliance.as_mut();
        let c = c.expect("checked above");
        if let Some(f) = o.rail_stiffness_factor {
            c.rail.vertex_stiffness_n_per_m *= f;
        }
        if let Some(f) = o.screw_stiffness_factor {
            c.screw.axial_stiffness_n_per_m *= f;
        }
    }
    let mut c = TwinConfig::full(RigidPayload::block(0.0, 0.0));
    if o.anchored_base == Some(true) {
        c.base = BaseSupport::Anchored;
    }
    if let (Some(fc), DriveMode::Servo(sp)) = (o.coulomb_friction_n, &mut c.drive) {
        sp.coulomb_friction_n = fc;
    }
    Ok(c)
}

/// The feet at rest from their parameter file (`payload.params`, `payload.set`).
fn load_feet(
    scenario: &LoadedScenario,
    (mass_kg, params, set): (f64, PathBuf, String),
    dt_s: f64,
) -> Result<FeetPayload, PlantError> {
    let file = scenario.path.clone();
    let label = params.display().to_string();
    let loaded = FootAnkleFile::load(&params).map_err(|source| PlantError::FeetParams {
        file: file.clone(),
        key: "payload.params",
        value: label.clone(),
        source,
    })?;
    let elements = loaded
        .set(&set, &label)
        .map_err(|source| PlantError::FeetParams {
            file: file.clone(),
            key: "payload.set",
            value: set.clone(),
            source,
        })?;
    FeetPayload::foot_model(
        &loaded.config(),
        &elements,
        ModelOptions::default(),
        mass_kg,
    )
    .and_then(|m| FeetPayload::new(m, dt_s, FeetLayout::default_on_platform()))
    .map_err(|source| PlantError::FeetModel {
        file,
        key: "payload",
        source,
    })
}

impl<'m> TwinPlant<'m> {
    /// Build the twin configuration a scenario asks for. Variants the twin does not model yet
    /// are refused here, before anything runs.
    pub fn new(machine: &'m Machine, scenario: &LoadedScenario) -> Result<Self, RunError> {
        let s = &scenario.scenario;
        // The compliant machine (rails, screws, link springs, rubber feet, servo with friction)
        // runs on request only: it is calibrated on one EMA mode (platform yaw 43 Hz) and its
        // damping is not (see the README's EMA table); the rigid design model stays the default.
        let compliant = s.machine.overrides.rigid == Some(false);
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
        let oversampling = if compliant {
            COMPLIANT_OVERSAMPLING
        } else {
            OVERSAMPLING
        };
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

/// The seed-independent description of the plant for the report.
fn describe(
    config: &TwinConfig,
    compliant: bool,
    oversampling: usize,
    feet: Option<&FeetPayload>,
) -> serde_json::Value {
    let feet_description = feet.map(|f| {
        let contacts: Vec<[[f64; 3]; 3]> = (0..2)
            .map(|i| f.contacts_local_m(i).map(|c| [c.x, c.y, c.z]))
            .collect();
        serde_json::json!({
            "model": "linear 7-DOF foot-ankle (thesis Ch. IV), one per foot, exact discretisation",
            "static_mass_per_foot_kg": f.model().static_mass_kg(),
            "options": f.model().options,
            "layout": f.layout(),
            "contacts_platform_frame_m": {"left_foot": contacts[0], "right_foot": contacts[1], "order": ["heel e", "forefoot f", "toe g"]},
            "coupling": "explicit co-simulation, forces of t_n applied over [t_n, t_n+1]",
            "design_forces": "the design-force study (2.2) runs without the feet",
        })
    });
    serde_json::json!({
        "twin": if compliant {
            "rapier3d-f64 0.36, compliant machine (rail vertex springs, ball screws, link springs, rubber feet or anchored base, servo actuators with reflected inertia and friction); calibrated on the EMA platform yaw only, damping not calibrated"
        } else {
            "rapier3d-f64 0.36, rigid machine (ideal joints, position-driven sliders)"
        },
        "drive": serde_json::to_value(config.drive).ok(),
        "base": config.base,
        "solver": config.solver,
        "oversampling": oversampling,
        "platform_mass_kg": config.platform_mass_kg,
        "payload": config.payload,
        "feet": feet_description,
        "standing_body": config.standing_body.map(|p| serde_json::json!({
            "model": "Matsumoto–Griffin model 2a (2-DOF, vertical only): two Table 25 half bodies in parallel, ankle taken as the ground",
            "params": p,
            "contact": "platform top-surface centre, vertical force only (M1 free horizontally)",
            "coupling": "M1 and M2 are rapier bodies on implicit force-based motor springs",
            "recorded_as": "payload/standing/M1, payload/standing/M2",
            "design_forces": "the design-force study (2.2) runs without the body",
        })),
        "sensors": {
            "centre_height_above_tcp_m": TOP_SURFACE_M,
            "edge_radius_m": EDGE_RADIUS_M,
            "anti_alias": "windowed-sinc (Blackman) FIR, cut-off 0.5 fs_lab, zero phase",
        },
    })
}
/// An accelerometer channel: second differences of a position sampled every step, streamed
/// into the anti-alias decimator. As in a batch second difference, the first sample is 0 and
/// the last copies its neighbour.
struct AccelChannel {
    dt: f64,
    /// The two previous positions (older first) and how many were pushed.
    prev: [f64; 2],
    n: usize,
    last_accel: f64,
    out: StreamingDecimator,
}

impl AccelChannel {
    fn new(dec: &Decimator, dt: f64) -> Self {
        Self {
            dt,
            prev: [0.0; 2],
            n: 0,
            last_accel: 0.0,
            out: StreamingDecimator::new(dec),
        }
    }

    fn push(&mut self, x: f64) {
        if self.n == 0 {
            self.out.push(0.0);
        } else if self.n >= 2 {
            let a = (x - 2.0 * self.prev[1] + self.prev[0]) / (self.dt * self.dt);
            self.out.push(a);
            self.last_accel = a;
        }
        self.prev = [self.prev[1], x];
        self.n += 1;
    }

    fn finish(mut self) -> StreamingDecimator {
        if self.n >= 2 {
            // Sample n − 1 copies n − 2 (0 when only two samples exist).
            self.out
                .push(if self.n >= 3 { self.last_accel } else { 0.0 });
        }
        self.out
    }
}

/// World positions of the accelerometer mounting points at one step.
struct Probe {
    centre: Vector3<f64>,
    /// (+x, −x, +y, −y) edges.
    edges: [Vector3<f64>; 4],
    carriages: [f64; 3],
}

impl Probe {
    /// Read the mounting points: centre and edges on the platform's top surface, carriages at
    /// their link frames.
    fn read(twin: &Twin, platform: usize, carriages: &[usize; 3]) -> Self {
        let pose = twin.link_pose(platform);
        let at = |x: f64, y: f64| (pose * Point3::new(x, y, TOP_SURFACE_M)).coords;
        Self {
            centre: at(0.0, 0.0),
            edges: [
                at(EDGE_RADIUS_M, 0.0),
                at(-EDGE_RADIUS_M, 0.0),
                at(0.0, EDGE_RADIUS_M),
                at(0.0, -EDGE_RADIUS_M),
            ],
            carriages: std::array::from_fn(|i| twin.link_pose(carriages[i]).translation.vector.z),
        }
    }
}

/// The lab-rate channels, streamed through the anti-alias decimator as the twin steps, so a
/// long run holds lab-rate data only. Accelerometers: second differences of the world positions
/// of their mounting points (the end samples copy their neighbours); forces are averaged over
/// each lab interval by the same filter.
struct ChannelRecorder {
    centre_acc: [AccelChannel; 3],
    edge_acc: [[AccelChannel; 3]; 4],
    carriage_acc: [AccelChannel; 3],
    force: [StreamingDecimator; 3],
    link_force: [StreamingDecimator; 3],
    cardan: [[StreamingDecimator; 6]; 3],
    /// Actuator frame of each chain (x radial, y tangential, z vertical).
    frames: [[Vector3<f64>; 3]; 3],
    /// Slider positions and set-points at the lab instants (every `os`-th step).
    slider_position_m: [Vec<f64>; 3],
    slider_setpoint_m: [Vec<f64>; 3],
    os: usize,
    q_home: [f64; 3],
    home_slider_m: [f64; 3],
    platform: usize,
    carriages: [usize; 3],
}

impl ChannelRecorder {
    fn new(m: &Machine, dec: &Decimator, dt: f64, os: usize, q_home: [f64; 3]) -> Self {
        let acc = || AccelChannel::new(dec, dt);
        let dec3 = || std::array::from_fn::<_, 3, _>(|_| StreamingDecimator::new(dec));
        Self {
            centre_acc: std::array::from_fn(|_| acc()),
            edge_acc: std::array::from_fn(|_| std::array::from_fn(|_| acc())),
            carriage_acc: std::array::from_fn(|_| acc()),
            force: dec3(),
            link_force: dec3(),
            cardan: std::array::from_fn(|_| std::array::from_fn(|_| StreamingDecimator::new(dec))),
            frames: std::array::from_fn(|i| m.geometry.actuator_frame(i)),
            slider_position_m: Default::default(),
            slider_setpoint_m: Default::default(),
            os,
            q_home,
            home_slider_m: m.home_slider_m,
            platform: m.roles.platform,
            carriages: std::array::from_fn(|i| m.joints[m.roles.sliders[i]].child),
        }
    }

    /// Record step `step` (set-points `q`).
    fn record(&mut self, twin: &Twin, q: [f64; 3], step: usize) {
        let p = Probe::read(twin, self.platform, &self.carriages);
        for i in 0..3 {
            self.centre_acc[i].push(p.centre[i]);
            self.carriage_acc[i].push(p.carriages[i]);
            for (e, ch) in self.edge_acc.iter_mut().enumerate() {
                ch[i].push(p.edges[e][i]);
            }
        }
        let f = twin.actuator_forces_n();
        let rc = twin.lower_cardan_reactions();
        let fl = twin.link_axial_forces_from(&rc);
        for i in 0..3 {
            self.force[i].push(f[i]);
            self.link_force[i].push(fl[i]);
            let (fv, tv) = (Vector3::from(rc[i].force_n), Vector3::from(rc[i].torque_nm));
            for (a, axis) in self.frames[i].iter().enumerate() {
                self.cardan[i][a].push(fv.dot(axis));
                self.cardan[i][3 + a].push(tv.dot(axis));
            }
        }
        if step.is_multiple_of(self.os) {
            for i in 0..3 {
                self.slider_position_m[i].push(p.carriages[i] - self.home_slider_m[i]);
                self.slider_setpoint_m[i].push(q[i] - self.q_home[i]);
            }
        }
    }
}

/// Body poses (model links, the feet's segments, the standing body) every `every` steps.
struct PoseRecorder {
    every: usize,
    platform: usize,
    links: Vec<Vec<Isometry3<f64>>>,
    feet: Vec<(String, Vec<Isometry3<f64>>)>,
    standing: Vec<(String, Vec<Isometry3<f64>>)>,
}

impl PoseRecorder {
    fn record(&mut self, twin: &Twin, feet: Option<&FeetPayload>, step: usize) {
        if !step.is_multiple_of(self.every) {
            return;
        }
        for (b, v) in self.links.iter_mut().enumerate() {
            v.push(twin.link_pose(b));
        }
        if let Some(sp) = twin.standing_poses() {
            if self.standing.is_empty() {
                self.standing = ["M1", "M2"]
                    .iter()
                    .map(|n| (format!("payload/standing/{n}"), Vec::new()))
                    .collect();
            }
            for ((_, v), p) in self.standing.iter_mut().zip(sp) {
                v.push(p);
            }
        }
        if let Some(f) = feet {
            let seg = f.segment_poses(&twin.link_pose(self.platform));
            if self.feet.is_empty() {
                self.feet = seg.iter().map(|(n, _)| (n.clone(), Vec::new())).collect();
            }
            for ((_, v), (_, p)) in self.feet.iter_mut().zip(seg) {
                v.push(p);
            }
        }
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

impl Plant for TwinPlant<'_> {
    fn settings(&self) -> serde_json::Value {
        self.description.clone()
    }

    fn check_limits(&self, drive: &DriveTrajectory) -> Result<Vec<String>, RunError> {
        let m: &Machine = &self.machine;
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
        if self.config.compliant {
            warnings.push(
                "compliant twin: calibrated on the EMA platform yaw (43 Hz) only; its pitch (41 vs 65 Hz), the other structure modes and all damping are not reproduced (README, EMA table)".to_string(),
            );
        }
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
        let mut channels = ChannelRecorder::new(m, &dec, self.config.solver.dt_s, os, q_home);
        let pose_every = ((drive.fs_hz * os as f64 / POSE_RATE_HZ).round() as usize).max(1);
        let mut poses = PoseRecorder {
            every: pose_every,
            platform: m.roles.platform,
            links: vec![Vec::new(); m.bodies.len()],
            feet: Vec::new(),
            standing: Vec::new(),
        };
        channels.record(&twin, q_home, 0);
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
                channels.record(twin, last_q.get(), n);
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

/// The lab-rate channels of a finished (or stopped) simulation, `done_lab` samples.
fn finish(
    m: &Machine,
    channels: ChannelRecorder,
    poses: PoseRecorder,
    done_lab: usize,
    fs_hz: f64,
    os: usize,
) -> Channels {
    let lab = |d: StreamingDecimator| -> Vec<f64> {
        let mut y = d.finish();
        y.truncate(done_lab);
        y
    };
    let c = channels;
    let names = ["x+", "x-", "y+", "y-"];
    let mut edge_accel_mps2 = Vec::new();
    for (edge, chans) in names.iter().zip(c.edge_acc) {
        for (axis, ch) in ["X", "Y", "Z"].iter().zip(chans) {
            edge_accel_mps2.push((format!("{axis}_{edge}"), lab(ch.finish())));
        }
    }
    let (mut slider_position_m, mut slider_setpoint_m) = (c.slider_position_m, c.slider_setpoint_m);
    for v in slider_position_m
        .iter_mut()
        .chain(slider_setpoint_m.iter_mut())
    {
        v.truncate(done_lab);
    }
    let body_poses = m
        .bodies
        .iter()
        .zip(poses.links)
        .map(|(b, p)| (b.name.clone(), p))
        .chain(poses.feet)
        .chain(poses.standing)
        .collect();
    Channels {
        platform_accel_mps2: c.centre_acc.map(|ch| lab(ch.finish())),
        edge_accel_mps2,
        actuator_accel_mps2: c.carriage_acc.map(|ch| lab(ch.finish())),
        actuator_force_n: c.force.map(lab),
        link_axial_force_n: c.link_force.map(lab),
        cardan_reaction: c.cardan.map(|x| x.map(lab)),
        slider_setpoint_m,
        slider_position_m,
        body_poses,
        pose_rate_hz: fs_hz * os as f64 / poses.every as f64,
        samples: done_lab,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The streamed accelerometer equals the batch computation (second differences of the whole
    /// record, end samples copied, then decimated) bit for bit.
    #[test]
    fn accel_channel_equals_batch_second_difference() {
        let dt = 1.0 / 16384.0;
        let dec = Decimator::new(16).unwrap();
        for n in [1usize, 2, 3, 17, 1000, 4097] {
            let x: Vec<f64> = (0..n)
                .map(|i| (i as f64 * dt * 37.0).sin() * 1e-3 + 1e-9 * (i % 5) as f64)
                .collect();
            let mut a = vec![0.0; n];
            for j in 1..n.saturating_sub(1) {
                a[j] = (x[j + 1] - 2.0 * x[j] + x[j - 1]) / (dt * dt);
            }
            if n >= 3 {
                a[n - 1] = a[n - 2];
            }
            let batch = dec.apply(&a);
            let mut ch = AccelChannel::new(&dec, dt);
            x.iter().for_each(|&v| ch.push(v));
            let streamed = ch.finish().finish();
            assert_eq!(batch.len(), streamed.len(), "n = {n}");
            for (u, v) in batch.iter().zip(&streamed) {
                assert_eq!(u.to_bits(), v.to_bits(), "n = {n}");
            }
        }
    }
}
