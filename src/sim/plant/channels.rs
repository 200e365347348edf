//! The lab-rate channels of a simulation, streamed as the twin steps: accelerometers (second
//! differences of mounting-point positions), forces in the actuator frames, slider positions and
//! set-points, the feet's ankle acceleration (with the `two_feet` payload) and the body poses for
//! the recording (see the module doc of [`super`]).

use super::{EDGE_RADIUS_M, TOP_SURFACE_M};
use crate::model::Machine;
use crate::scenario::run::Channels;
use crate::signal::resample::{Decimator, StreamingDecimator};
use crate::sim::payload::FeetPayload;
use crate::sim::twin::Twin;
use nalgebra::{Isometry3, Point3, Vector3};

/// An accelerometer channel: second differences of a position sampled every step, streamed
/// into the anti-alias decimator. As in a batch second difference, the first sample is 0 and
/// the last copies its neighbour.
pub struct AccelChannel {
    dt: f64,
    /// The two previous positions (older first) and how many were pushed.
    prev: [f64; 2],
    n: usize,
    last_accel: f64,
    out: StreamingDecimator,
}

impl AccelChannel {
    /// An empty channel of step `dt` (s) into `dec`.
    pub fn new(dec: &Decimator, dt: f64) -> Self {
        Self {
            dt,
            prev: [0.0; 2],
            n: 0,
            last_accel: 0.0,
            out: StreamingDecimator::new(dec),
        }
    }

    /// The position at the next step.
    pub fn push(&mut self, x: f64) {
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

    /// The last sample, and the decimator with the whole channel.
    pub fn finish(mut self) -> StreamingDecimator {
        if self.n >= 2 {
            // Sample n − 1 copies n − 2 (0 when only two samples exist).
            self.out
                .push(if self.n >= 3 { self.last_accel } else { 0.0 });
        }
        self.out
    }
}

/// A force channel read from rapier's impulses: the impulses of step `n` change the velocities
/// from `v_{n−1}` to `v_n`, i.e. they realise the acceleration `(x_n − 2 x_{n−1} + x_{n−2})/dt²`
/// at `t_{n−1}` (symplectic Euler; [`crate::sim::periodic`]), so the force read after step `n`
/// is sample `n − 1`, and the last sample copies its neighbour. (Stamping it `t_n`, as this
/// recorder did, delayed every force channel by one step against the accelerometers: 1.2 % at
/// 100 Hz at 1/32768 s, the step study.) Exact for the actuator forces (impulses only); the
/// cardan reactions and link forces add the carriages' and crosses' inertia from their
/// multibody velocities, which rapier writes a step late (`docs/engine.md`, "Multibody
/// joints"), so their inertial part keeps half a step to a step of lag.
pub struct ForceChannel {
    last: Option<f64>,
    out: StreamingDecimator,
}

impl ForceChannel {
    /// An empty channel into `dec`.
    pub fn new(dec: &Decimator) -> Self {
        Self {
            last: None,
            out: StreamingDecimator::new(dec),
        }
    }

    /// The force read after a step (sample `step − 1`).
    pub fn push_after_step(&mut self, f: f64) {
        self.out.push(f);
        self.last = Some(f);
    }

    /// The last sample (copying its neighbour; 0 when no step was taken, as the accelerometers'
    /// single sample), and the decimator with the whole channel: one sample per step and one
    /// for the start, as the accelerometers.
    pub fn finish(mut self) -> StreamingDecimator {
        self.out.push(self.last.unwrap_or(0.0));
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
pub(super) struct ChannelRecorder {
    centre_acc: [AccelChannel; 3],
    edge_acc: [[AccelChannel; 3]; 4],
    carriage_acc: [AccelChannel; 3],
    /// The mean of the two ankles, world x/y/z (with the feet only; see [`Self::record`]).
    ankle_acc: Option<[AccelChannel; 3]>,
    force: [ForceChannel; 3],
    link_force: [ForceChannel; 3],
    cardan: [[ForceChannel; 6]; 3],
    /// The cardans' friction torques by joint (empty until the first step shows which there are).
    cardan_friction: Vec<(String, StreamingDecimator)>,
    dec: Decimator,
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
    /// `feet`: the feet stand on the platform (the ankle channel is recorded).
    pub(super) fn new(
        m: &Machine,
        dec: &Decimator,
        dt: f64,
        os: usize,
        q_home: [f64; 3],
        feet: bool,
    ) -> Self {
        let acc = || AccelChannel::new(dec, dt);
        let dec3 = || std::array::from_fn::<_, 3, _>(|_| ForceChannel::new(dec));
        Self {
            centre_acc: std::array::from_fn(|_| acc()),
            edge_acc: std::array::from_fn(|_| std::array::from_fn(|_| acc())),
            carriage_acc: std::array::from_fn(|_| acc()),
            ankle_acc: feet.then(|| std::array::from_fn(|_| acc())),
            force: dec3(),
            link_force: dec3(),
            cardan: std::array::from_fn(|_| std::array::from_fn(|_| ForceChannel::new(dec))),
            cardan_friction: Vec::new(),
            dec: dec.clone(),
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

    /// Record step `step` (set-points `q`; `feet` at the same instant, stepped after the twin).
    ///
    /// The ankle channel is the **mean of the two ankles** (choice): the two feet are the same
    /// model on the same input up to the platform's rotation (~1e-6 rad in the twin; their
    /// ground inputs differ by ~1e-7 relative, see [`FeetPayload`]), so per-foot channels would
    /// repeat one number, and the mean is what a person's two ankles share. It goes through the
    /// same second difference and anti-alias filter as the platform accelerometer, so the two
    /// compare sample for sample.
    pub(super) fn record(
        &mut self,
        twin: &Twin,
        feet: Option<&FeetPayload>,
        q: [f64; 3],
        step: usize,
    ) {
        let p = Probe::read(twin, self.platform, &self.carriages);
        if let (Some(ch), Some(f)) = (self.ankle_acc.as_mut(), feet) {
            let [l, r] = f.ankle_positions_m(&twin.link_pose(self.platform));
            let mean = (l + r) / 2.0;
            for (c, v) in ch.iter_mut().zip(mean.iter()) {
                c.push(*v);
            }
        }
        for i in 0..3 {
            self.centre_acc[i].push(p.centre[i]);
            self.carriage_acc[i].push(p.carriages[i]);
            for (e, ch) in self.edge_acc.iter_mut().enumerate() {
                ch[i].push(p.edges[e][i]);
            }
        }
        if step > 0 {
            self.record_forces(twin);
        }
        // The Dahl torques are explicit forces of the positions at this step (applied over the
        // next): sample `step`.
        let axes = twin.presliding_axes();
        if self.cardan_friction.len() != axes.len() {
            self.cardan_friction = axes
                .iter()
                .map(|a| (a.joint.clone(), StreamingDecimator::new(&self.dec)))
                .collect();
        }
        for ((_, ch), a) in self.cardan_friction.iter_mut().zip(axes) {
            // The torque applied: the Dahl part and, with the LuGre law, its micro-damping.
            ch.push(a.torque_nm());
        }
        if step.is_multiple_of(self.os) {
            for (i, q_m) in q.iter().enumerate() {
                self.slider_position_m[i].push(p.carriages[i] - self.home_slider_m[i]);
                self.slider_setpoint_m[i].push(q_m - self.q_home[i]);
            }
        }
    }
}

impl ChannelRecorder {
    /// The impulse-based forces of the last step: sample `step − 1` ([`ForceChannel`]).
    fn record_forces(&mut self, twin: &Twin) {
        let f = twin.actuator_forces_n();
        let rc = twin.lower_cardan_reactions();
        let fl = twin.link_axial_forces_from(&rc);
        for i in 0..3 {
            self.force[i].push_after_step(f[i]);
            self.link_force[i].push_after_step(fl[i]);
            let (fv, tv) = (Vector3::from(rc[i].force_n), Vector3::from(rc[i].torque_nm));
            for (a, axis) in self.frames[i].iter().enumerate() {
                self.cardan[i][a].push_after_step(fv.dot(axis));
                self.cardan[i][3 + a].push_after_step(tv.dot(axis));
            }
        }
    }
}

/// Body poses (model links, the feet's segments, the standing body) every `every` steps.
pub(super) struct PoseRecorder {
    pub(super) every: usize,
    pub(super) platform: usize,
    pub(super) links: Vec<Vec<Isometry3<f64>>>,
    pub(super) feet: Vec<(String, Vec<Isometry3<f64>>)>,
    pub(super) standing: Vec<(String, Vec<Isometry3<f64>>)>,
}

impl PoseRecorder {
    pub(super) fn record(&mut self, twin: &Twin, feet: Option<&FeetPayload>, step: usize) {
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

/// The lab-rate channels of a finished (or stopped) simulation, `done_lab` samples.
pub(super) fn finish(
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
        ankle_accel_mps2: c.ankle_acc.map(|a| a.map(|ch| lab(ch.finish()))),
        actuator_force_n: c.force.map(|ch| lab(ch.finish())),
        link_axial_force_n: c.link_force.map(|ch| lab(ch.finish())),
        cardan_reaction: c.cardan.map(|x| x.map(|ch| lab(ch.finish()))),
        cardan_friction_torque_nm: c
            .cardan_friction
            .into_iter()
            .map(|(name, d)| (name, lab(d)))
            .collect(),
        slider_setpoint_m,
        slider_position_m,
        body_poses,
        pose_rate_hz: fs_hz * os as f64 / poses.every as f64,
        samples: done_lab,
    }
}
