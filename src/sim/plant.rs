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

use super::payload::{FeetLayout, FeetPayload};
use super::twin::{Payload, Twin, TwinConfig};
use super::{SimError, design_forces};
use crate::body::foot_ankle::{FootAnkleFile, ModelOptions};
use crate::body::standing::TwoDofParams;
use crate::kinematics::KinematicsError;
use crate::model::Machine;
use crate::scenario::run::{Channels, Plant, Progress, RunError};
use crate::scenario::{LoadedScenario, Payload as ScenarioPayload};
use crate::signal::DriveTrajectory;
use crate::signal::resample::{Decimator, StreamingDecimator, hermite5};
use nalgebra::{Isometry3, Point3, Vector3};
use std::ops::ControlFlow;

/// Simulation steps per lab sample on the rigid machine (1024 Hz × 16 = 16384 Hz, `dt` ≈ 61 µs,
/// the step the rigid twin's checks were made at).
pub const OVERSAMPLING: usize = 16;
/// Simulation steps per lab sample on the compliant machine (1024 Hz × 32 = 32768 Hz, at least
/// the compliant twin's rate: its stiffest spring needs it, see
/// [`SolverSettings::compliant`](super::SolverSettings::compliant)).
pub const COMPLIANT_OVERSAMPLING: usize = 32;
pub use super::twin::TOP_SURFACE_M;
/// Distance of the edge accelerometers from the centre, m (assumption, see the module doc).
pub const EDGE_RADIUS_M: f64 = 0.28;
/// Body poses are recorded at this rate, Hz.
pub const POSE_RATE_HZ: f64 = 64.0;

fn sim_err(e: SimError) -> RunError {
    match e {
        SimError::Trajectory { .. } | SimError::Kinematics(_) => RunError::limits(e),
        other => RunError::plant_failed(other),
    }
}

/// The rapier twin behind the runner.
pub struct TwinPlant<'m> {
    /// The scenario's machine: borrowed, or a modified copy when the scenario scales a
    /// compliance (`rail_stiffness_factor`, `screw_stiffness_factor`).
    machine: std::borrow::Cow<'m, Machine>,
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
        let s = &scenario.scenario;
        let o = &s.machine.overrides;
        let mut unsupported = Vec::new();
        // The compliant machine (rails, screws, link springs, rubber feet, servo with friction)
        // runs on request only: it is calibrated on one EMA mode (platform yaw 43 Hz) and its
        // damping is not (see the README's EMA table); the rigid design model stays the default.
        let compliant = o.rigid == Some(false);
        if !compliant {
            for (set, key) in [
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
            ] {
                if set {
                    unsupported.push(key);
                }
            }
            if !unsupported.is_empty() {
                return Err(RunError::Scenario(crate::scenario::ScenarioError::Invalid {
                    path: scenario.path.clone(),
                    key: unsupported.join(", "),
                    found: "set on the rigid machine".into(),
                    expected: "machine.overrides.rigid = false (the compliances and the servo exist only in the compliant twin)".into(),
                }));
            }
        }
        let mut feet_spec = None;
        let mut standing_params = None;
        let payload = match &s.payload {
            ScenarioPayload::None => None,
            ScenarioPayload::Rigid {
                mass_kg,
                com_height_m,
            } => Some(Payload::block(*mass_kg, *com_height_m)),
            ScenarioPayload::Standing { mass_kg } => {
                standing_params = Some(TwoDofParams::thesis_whole_body(*mass_kg));
                None
            }
            ScenarioPayload::TwoFeet {
                mass_kg,
                params,
                set,
            } => {
                feet_spec = Some((*mass_kg, scenario.resolve(params), set.clone()));
                None
            }
        };
        let mut machine = std::borrow::Cow::Borrowed(machine);
        let mut config = if compliant {
            if o.rail_stiffness_factor.is_some() || o.screw_stiffness_factor.is_some() {
                let m = machine.to_mut();
                let c = m.params.compliance.as_mut().ok_or_else(|| {
                    RunError::plant_input(format!(
                        "{}: machine.overrides.rigid = false needs a [compliance] section in the model file",
                        scenario.path.display()
                    ))
                })?;
                if let Some(f) = o.rail_stiffness_factor {
                    c.rail.vertex_stiffness_n_per_m *= f;
                }
                if let Some(f) = o.screw_stiffness_factor {
                    c.screw.axial_stiffness_n_per_m *= f;
                }
            }
            let mut c = TwinConfig::full(Payload::block(0.0, 0.0));
            if o.anchored_base == Some(true) {
                c.base = super::twin::BaseSupport::Anchored;
            }
            if let (Some(fc), super::twin::DriveMode::Servo(sp)) =
                (o.coulomb_friction_n, &mut c.drive)
            {
                sp.coulomb_friction_n = fc;
            }
            c
        } else {
            TwinConfig::rigid()
        };
        config.platform_mass_kg = o.platform_mass_kg;
        config.payload = payload;
        config.standing_body = standing_params;
        let oversampling = if compliant {
            COMPLIANT_OVERSAMPLING
        } else {
            OVERSAMPLING
        };
        config.solver.dt_s = 1.0 / (oversampling as f64 * s.sensors.rate_hz);
        config.solver.validate().map_err(sim_err)?;
        let feet = match feet_spec {
            None => None,
            Some((mass_kg, params, set)) => {
                let file = FootAnkleFile::load(&params).map_err(|e| {
                    RunError::plant_input(format!(
                        "{}: payload.params: {e}",
                        scenario.path.display()
                    ))
                })?;
                let label = params.display().to_string();
                let elements = file.set(&set, &label).map_err(|e| {
                    RunError::plant_input(format!("{}: payload.set: {e}", scenario.path.display()))
                })?;
                let model = FeetPayload::foot_model(
                    &file.config(),
                    &elements,
                    ModelOptions::default(),
                    mass_kg,
                )
                .and_then(|m| {
                    FeetPayload::new(m, config.solver.dt_s, FeetLayout::default_on_platform())
                })
                .map_err(|e| RunError::plant_input(format!("{}: {e}", scenario.path.display())))?;
                Some(model)
            }
        };
        let feet_description = feet.as_ref().map(|f| {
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
        let description = serde_json::json!({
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
            "standing_body": standing_params.map(|p| serde_json::json!({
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
        });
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
            if let Err(e) = m.limits.check(&m.geometry, &(home + d)) {
                let t = k as f64 / drive.fs_hz;
                let what = match e {
                    KinematicsError::OutOfStroke { .. } | KinematicsError::SwingLimit { .. } => {
                        e.to_string()
                    }
                    other => other.to_string(),
                };
                return Err(RunError::limits(format!(
                    "at t = {t:.4} s (platform displacement x {:.2} mm, y {:.2} mm, z {:.2} mm): {what}",
                    d.x * 1e3,
                    d.y * 1e3,
                    d.z * 1e3
                )));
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
        let servo = matches!(self.config.drive, super::twin::DriveMode::Servo(_));
        let mut feet = self.feet.clone();
        let dt = self.config.solver.dt_s;
        if let Some(f) = feet.as_mut() {
            let pose = twin.link_pose(m.roles.platform);
            twin.apply_platform_forces(&f.forces_on_platform(&pose));
        }
        let os = self.oversampling;
        let h = 1.0 / drive.fs_hz;
        let n_lab = drive.len();
        let home = m.home_platform_m;
        let q_home = m
            .geometry
            .inverse(&home)
            .map_err(|e| RunError::limits(e.to_string()))?;
        let platform = m.roles.platform;
        let carriages: Vec<usize> = m.roles.sliders.iter().map(|&j| m.joints[j].child).collect();
        let probe = |twin: &Twin| -> Probe {
            let pose = twin.link_pose(platform);
            let at = |x: f64, y: f64| (pose * Point3::new(x, y, TOP_SURFACE_M)).coords;
            Probe {
                centre: at(0.0, 0.0),
                edges: [
                    at(EDGE_RADIUS_M, 0.0),
                    at(-EDGE_RADIUS_M, 0.0),
                    at(0.0, EDGE_RADIUS_M),
                    at(0.0, -EDGE_RADIUS_M),
                ],
                carriages: std::array::from_fn(|i| {
                    twin.link_pose(carriages[i]).translation.vector.z
                }),
            }
        };
        // Every channel streams through its anti-alias decimator as the twin steps, so a long
        // run holds lab-rate data only. Accelerometers: second differences of the world
        // positions of their mounting points (the end samples copy their neighbours).
        let dec = Decimator::new(os).map_err(|e| RunError::plant_failed(e.to_string()))?;
        let mut centre_acc: [AccelChannel; 3] =
            std::array::from_fn(|_| AccelChannel::new(&dec, dt));
        let mut edge_acc: [[AccelChannel; 3]; 4] =
            std::array::from_fn(|_| std::array::from_fn(|_| AccelChannel::new(&dec, dt)));
        let mut carriage_acc: [AccelChannel; 3] =
            std::array::from_fn(|_| AccelChannel::new(&dec, dt));
        // Forces are averaged over each lab interval by the same anti-alias filter.
        let mut force = std::array::from_fn::<_, 3, _>(|_| StreamingDecimator::new(&dec));
        let mut link_force = std::array::from_fn::<_, 3, _>(|_| StreamingDecimator::new(&dec));
        let mut cardan: [[StreamingDecimator; 6]; 3] =
            std::array::from_fn(|_| std::array::from_fn(|_| StreamingDecimator::new(&dec)));
        let frames: [[Vector3<f64>; 3]; 3] =
            std::array::from_fn(|i| design_forces::actuator_frame(m, i));
        // Slider positions and set-points at the lab instants (every `os`-th step).
        let mut slider_position_m: [Vec<f64>; 3] = Default::default();
        let mut slider_setpoint_m: [Vec<f64>; 3] = Default::default();
        let mut poses = vec![Vec::new(); m.bodies.len()];
        let mut feet_poses: Vec<(String, Vec<Isometry3<f64>>)> = Vec::new();
        let mut standing_poses: Vec<(String, Vec<Isometry3<f64>>)> = Vec::new();
        let pose_every = ((drive.fs_hz * os as f64 / POSE_RATE_HZ).round() as usize).max(1);
        let mut record = |twin: &Twin, q: [f64; 3], step: usize| {
            let p = probe(twin);
            for i in 0..3 {
                centre_acc[i].push(p.centre[i]);
                carriage_acc[i].push(p.carriages[i]);
                for (e, ch) in edge_acc.iter_mut().enumerate() {
                    ch[i].push(p.edges[e][i]);
                }
            }
            let f = twin.actuator_forces_n();
            let rc = twin.lower_cardan_reactions();
            let fl = twin.link_axial_forces_from(&rc);
            for i in 0..3 {
                force[i].push(f[i]);
                link_force[i].push(fl[i]);
                let (fv, tv) = (Vector3::from(rc[i].force_n), Vector3::from(rc[i].torque_nm));
                for (a, axis) in frames[i].iter().enumerate() {
                    cardan[i][a].push(fv.dot(axis));
                    cardan[i][3 + a].push(tv.dot(axis));
                }
            }
            if step.is_multiple_of(os) {
                for i in 0..3 {
                    slider_position_m[i].push(p.carriages[i] - m.home_slider_m[i]);
                    slider_setpoint_m[i].push(q[i] - q_home[i]);
                }
            }
        };
        record(&twin, q_home.into(), 0);
        let mut done_lab = 1usize;
        let mut q_prev: [f64; 3] = q_home.into();
        let mut v_prev = [0.0f64; 3];
        'outer: for k in 0..n_lab - 1 {
            for s in 1..=os {
                let tau = s as f64 / os as f64;
                let d = Vector3::from_fn(|i, _| {
                    hermite5(
                        drive.position_m[i][k],
                        drive.velocity_mps[i][k],
                        drive.accel_mps2[i][k],
                        drive.position_m[i][k + 1],
                        drive.velocity_mps[i][k + 1],
                        drive.accel_mps2[i][k + 1],
                        h,
                        tau,
                    )
                    .0
                });
                let q = m.geometry.inverse(&(home + d)).map_err(|e| {
                    RunError::limits(format!("at t = {:.4} s: {e}", (k as f64 + tau) * h))
                })?;
                if servo {
                    // Servo feedforward: slider velocity and acceleration by backward
                    // differences of the set-points (half a step of lag, corrected by the loop).
                    let qn = [q.x, q.y, q.z];
                    let v: [f64; 3] = std::array::from_fn(|i| (qn[i] - q_prev[i]) / dt);
                    let a: [f64; 3] = std::array::from_fn(|i| (v[i] - v_prev[i]) / dt);
                    twin.step_with(&qn, &v, &a);
                    q_prev = qn;
                    v_prev = v;
                } else {
                    twin.step(&[q.x, q.y, q.z]);
                }
                if let Some(f) = feet.as_mut() {
                    let pose = twin.link_pose(platform);
                    f.step(&pose);
                    twin.apply_platform_forces(&f.forces_on_platform(&pose));
                }
                let step = k * os + s;
                record(&twin, [q.x, q.y, q.z], step);
                if step.is_multiple_of(pose_every) {
                    for (b, v) in poses.iter_mut().enumerate() {
                        v.push(twin.link_pose(b));
                    }
                    if let Some(sp) = twin.standing_poses() {
                        if standing_poses.is_empty() {
                            standing_poses = ["M1", "M2"]
                                .iter()
                                .map(|n| (format!("payload/standing/{n}"), Vec::new()))
                                .collect();
                        }
                        for ((_, v), p) in standing_poses.iter_mut().zip(sp) {
                            v.push(p);
                        }
                    }
                    if let Some(f) = feet.as_ref() {
                        let seg = f.segment_poses(&twin.link_pose(platform));
                        if feet_poses.is_empty() {
                            feet_poses = seg.iter().map(|(n, _)| (n.clone(), Vec::new())).collect();
                        }
                        for ((_, v), (_, p)) in feet_poses.iter_mut().zip(seg) {
                            v.push(p);
                        }
                    }
                }
            }
            done_lab = k + 2;
            if k % 256 == 0 {
                let (err, joint) = twin.max_anchor_error_m();
                if err > super::run::CHAIN_BROKEN_M {
                    return Err(sim_err(SimError::ChainBroken {
                        joint,
                        error_m: err,
                        limit_m: super::run::CHAIN_BROKEN_M,
                        step: twin.steps(),
                    }));
                }
                let flow = progress(Progress {
                    stage,
                    sim_time_s: (k + 1) as f64 * h,
                    total_s: (n_lab - 1) as f64 * h,
                });
                if flow.is_break() {
                    break 'outer;
                }
            }
        }
        let lab = |d: StreamingDecimator| -> Vec<f64> {
            let mut y = d.finish();
            y.truncate(done_lab);
            y
        };
        let platform_accel_mps2: [Vec<f64>; 3] = centre_acc.map(|c| lab(c.finish()));
        let names = ["x+", "x-", "y+", "y-"];
        let mut edge_accel_mps2 = Vec::new();
        for (edge, chans) in names.iter().zip(edge_acc) {
            for (axis, c) in ["X", "Y", "Z"].iter().zip(chans) {
                edge_accel_mps2.push((format!("{axis}_{edge}"), lab(c.finish())));
            }
        }
        let actuator_accel_mps2: [Vec<f64>; 3] = carriage_acc.map(|c| lab(c.finish()));
        let actuator_force_n: [Vec<f64>; 3] = force.map(lab);
        let link_axial_force_n: [Vec<f64>; 3] = link_force.map(lab);
        let cardan_reaction: [[Vec<f64>; 6]; 3] = cardan.map(|c| c.map(lab));
        for v in slider_position_m
            .iter_mut()
            .chain(slider_setpoint_m.iter_mut())
        {
            v.truncate(done_lab);
        }
        let body_poses = m
            .bodies
            .iter()
            .zip(poses)
            .map(|(b, p)| (b.name.clone(), p))
            .chain(feet_poses)
            .chain(standing_poses)
            .collect();
        Ok(Channels {
            platform_accel_mps2,
            edge_accel_mps2,
            actuator_accel_mps2,
            actuator_force_n,
            link_axial_force_n,
            cardan_reaction,
            slider_setpoint_m,
            slider_position_m,
            body_poses,
            pose_rate_hz: drive.fs_hz * os as f64 / pose_every as f64,
            samples: done_lab,
        })
    }

    fn design_forces(&mut self, sets: usize, seed: u64) -> Result<serde_json::Value, RunError> {
        let mut opts = design_forces::DesignForceOptions::thesis();
        opts.sets = self.sets_override.unwrap_or(sets);
        opts.seed = seed;
        opts.twin.platform_mass_kg = self.config.platform_mass_kg.or(opts.twin.platform_mass_kg);
        if let Some(p) = self.config.payload {
            opts.twin.payload = Some(p);
        }
        let r = design_forces::design_force_study(&self.machine, &opts).map_err(sim_err)?;
        serde_json::to_value(&r).map_err(|e| RunError::plant_failed(e.to_string()))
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
