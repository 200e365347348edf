//! The linear plant's measurement chain: which rows of the model each channel reads, their
//! streaming through the anti-alias decimator, and the assembly of the runner's [`Channels`].
//!
//! Streamed at the simulation rate (one output map, one product per step): the platform's
//! CoM acceleration and angular acceleration (world axes), the three carriages' vertical
//! accelerations, the three screw forces and the three link axial forces. The centre and edge
//! accelerometers are linear in the platform's six accelerations (`a_P = a_G + α × (P − G)`
//! for small motions, exactly what the model's point rows are), and decimation is linear, so
//! they are formed after decimation from the decimated six: the same channels, for 15 filters
//! instead of 27.

use super::super::plant::EDGE_RADIUS_M;
use crate::linear::{DiscreteModel, LinearModel, OutputMap, Structure};
use crate::model::Machine;
use crate::scenario::run::Channels;
use crate::signal::resample::{Decimator, StreamingDecimator};
use crate::sim::{LinkCompliance, TOP_SURFACE_M};
use nalgebra::{DMatrix, DVector, Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

/// A model link's structure body (index, CoM) if it has one, and its home pose.
type LinkPlacement = (Option<(usize, Vector3<f64>)>, Isometry3<f64>);

/// Streamed channels: 6 platform, 3 carriages, 3 screw forces, 3 link forces.
pub(super) const STREAMED: usize = 15;
/// First carriage channel.
const CARRIAGES: usize = 6;

/// What the plant reads and where (built once per plant).
pub(super) struct Probes {
    /// The streamed outputs (rows of [`STREAMED`]).
    pub(super) map: OutputMap,
    /// Static (gravity) part of the force outputs, added to the streamed forces.
    pub(super) static_out: DVector<f64>,
    /// Platform CoM, world, at home; the accelerometer points relative to it.
    centre_r: Vector3<f64>,
    edges_r: [Vector3<f64>; 4],
    /// Carriage heights above the sliders' home, m: the dynamic part as an output map, and the
    /// constant part (home height above the slider's home plus the static sag).
    slider: OutputMap,
    slider_const_m: DVector<f64>,
    /// Each model link: its structure body (CoM) and home pose.
    links: Vec<LinkPlacement>,
}

/// The platform's CoM translation (3) and rotation (3) rows of structure body `b`.
fn body_rows(s: &Structure, b: usize) -> DMatrix<f64> {
    let mut r = DMatrix::zeros(6, s.dof());
    for i in 0..6 {
        r[(i, 6 * b + i)] = 1.0;
    }
    r
}

/// The force a spring's body 1 applies to body 2, world axes, as rows: `−F (K d + C ḋ)` with
/// `d = T q − D u` (see [`crate::linear`]), projected on the unit `dir`. The damping is what
/// the model integrates (physical plus the numerical `k h` when the model adds it).
fn spring_force_along(
    model: &LinearModel,
    dm: &DiscreteModel,
    spring: usize,
    dir: &Vector3<f64>,
) -> OutputMap {
    let s = &model.structure.springs[spring];
    let h = model.options.numerical_damping_step_s.unwrap_or(0.0);
    let t = model.structure.relative_rows(s.body1, s.body2, &s.frame);
    // Force on body 2 along dir = Σ_a (F_a · dir) f_a, f_a = −k_a d_a − c_a ḋ_a (linear axes).
    let mut rk = DMatrix::zeros(1, model.structure.dof());
    let mut rc = DMatrix::zeros(1, model.structure.dof());
    let mut ku = DMatrix::zeros(1, dm.inputs);
    let mut cu = DMatrix::zeros(1, dm.inputs);
    for a in 0..3 {
        let w = s.frame.axes.column(a).dot(dir);
        let c = s.damping[a] + s.numerical_stiffness[a] * h;
        rk -= t.rows(a, 1) * (w * s.stiffness[a]);
        rc -= t.rows(a, 1) * (w * c);
        if let Some(inp) = s.input {
            let da = s.frame.axes.column(a).dot(&inp.direction);
            ku[(0, inp.index)] += w * s.stiffness[a] * da;
            cu[(0, inp.index)] += w * c * da;
        }
    }
    dm.position(&rk) + dm.velocity(&rc) + dm.input_terms(&ku, &cu)
}

/// The link spring of chain `i` (the one whose anchor lies in the direction of the chain's
/// actuator: the chains are 120° apart) and the unit from its body 1 to its body 2. The two
/// halves share the link's CoM, so the direction comes from the kinematics: body 1 is the
/// multibody parent, the half on the platform's side (the platform is the tree's root), so the
/// unit points from the platform cardan down to the slider cardan.
fn link_springs(s: &Structure, m: &Machine) -> [Option<(usize, Vector3<f64>)>; 3] {
    std::array::from_fn(|i| {
        let down = -m.geometry.link_unit(&m.home_platform_m, i).ok()?;
        chain_spring(s, m, i, |sp| sp.name.starts_with("link ")).map(|k| (k, down))
    })
}

/// The spring of chain `i` among those `pick` accepts: the one whose anchor lies furthest in the
/// direction of the chain's actuator (the chains are 120° apart).
fn chain_spring(
    s: &Structure,
    m: &Machine,
    i: usize,
    pick: impl Fn(&crate::linear::Spring) -> bool,
) -> Option<usize> {
    let radial = m.geometry.radial(i);
    s.springs
        .iter()
        .enumerate()
        .filter(|(_, sp)| pick(sp))
        .max_by(|(_, a), (_, b)| {
            let da = a.frame.anchor_m.xy().dot(&radial);
            let db = b.frame.anchor_m.xy().dot(&radial);
            da.total_cmp(&db)
        })
        .map(|(k, _)| k)
}

/// Tension of chain `i`'s folded link (tension positive) as an output map, its forces' part
/// alone (for the static tension: the carriage at rest) and the weight term `m g u_z`, N.
/// Newton on the carriage and the slider-side cross together (mass `m`, the carriage's
/// acceleration `a`), projected on the link's unit `u` (slider to platform, at home), as the
/// rapier twin reads its links (`Twin::link_axial_forces_from`):
/// `T = m (a − g)·u − F_screw u_z − F_rail·u`, with the screw's and the rail's forces on the
/// carriage. The projection leaves out the link's shear, which the outer cardan axes' springs
/// make (their moments over the link's length) and which a vertical balance alone would count.
fn folded_link_tension(
    m: &Machine,
    model: &LinearModel,
    dm: &DiscreteModel,
    twin: &crate::sim::linear::TwinLinear,
    i: usize,
    screw: &OutputMap,
) -> Option<(OutputMap, OutputMap, f64)> {
    let s = &model.structure;
    let carriage = m.joints[m.roles.sliders[i]].child;
    let cross = m.joints[m.roles.lower_cardans[i][0]].child;
    let mut bodies: Vec<usize> = [carriage, cross]
        .iter()
        .filter_map(|&l| twin.body_of_link(l))
        .collect();
    bodies.dedup();
    let mass: f64 = bodies.iter().map(|&b| s.bodies[b].mass_kg).sum();
    let u = m.geometry.link_unit(&m.home_platform_m, i).ok()?;
    // The rail's translations joint (its rotations joint has no linear spring).
    let rail = chain_spring(s, m, i, |sp| {
        sp.name.starts_with("rail ") && sp.stiffness[..3].iter().any(|&k| k > 0.0)
    })?;
    let f_rail = spring_force_along(model, dm, rail, &u);
    let p = twin.twin.link_pose(carriage).translation.vector;
    let rows = s.point_rows(twin.body_of_link(carriage), &p);
    let along_u = rows.rows(0, 1) * u.x + rows.rows(1, 1) * u.y + rows.rows(2, 1) * u.z;
    let a_u = dm.acceleration(&along_u);
    let forces = OutputMap {
        state: -(&screw.state * u.z) - f_rail.state,
        input: -(&screw.input * u.z) - f_rail.input,
    };
    let map = OutputMap {
        state: a_u.state * mass + &forces.state,
        input: a_u.input * mass + &forces.input,
    };
    Some((map, forces, mass * crate::sim::GRAVITY_MPS2 * u.z))
}

impl Probes {
    pub(super) fn new(
        m: &Machine,
        model: &LinearModel,
        dm: &DiscreteModel,
        twin: &crate::sim::linear::TwinLinear,
        (static_q, static_iota): (&DVector<f64>, &DVector<f64>),
    ) -> Self {
        let s = &model.structure;
        let pl = twin.body_of_link(m.roles.platform);
        let pose = twin.twin.link_pose(m.roles.platform);
        let com = pl.map_or(Vector3::zeros(), |b| s.bodies[b].com_m);
        let at = |x: f64, y: f64| (pose * Point3::new(x, y, TOP_SURFACE_M)).coords - com;
        let r = EDGE_RADIUS_M;
        let mut maps = vec![match pl {
            Some(b) => dm.acceleration(&body_rows(s, b)),
            None => dm.acceleration(&DMatrix::zeros(6, s.dof())),
        }];
        let carriages: [usize; 3] = std::array::from_fn(|i| m.joints[m.roles.sliders[i]].child);
        let mut carriage_rows = DMatrix::zeros(3, s.dof());
        let mut carriage_offset_m = [0.0; 3];
        for (i, &c) in carriages.iter().enumerate() {
            let p = twin.twin.link_pose(c).translation.vector;
            carriage_offset_m[i] = p.z - m.home_slider_m[i];
            let body = twin.body_of_link(c);
            carriage_rows
                .row_mut(i)
                .copy_from(&s.point_rows(body, &p).row(2));
        }
        let carriage_accel = dm.acceleration(&carriage_rows);
        maps.push(carriage_accel.clone());
        let screws: Vec<usize> = (0..3)
            .map(|i| {
                let name = format!("screw {}", i + 1);
                s.springs.iter().position(|sp| sp.name == name)
            })
            .map(|k| k.unwrap_or(usize::MAX))
            .collect();
        let zero = || OutputMap {
            state: DMatrix::zeros(1, dm.state_len()),
            input: DMatrix::zeros(1, 3 * dm.inputs),
        };
        let screw_maps: Vec<Option<OutputMap>> = screws
            .iter()
            .map(|&k| (k != usize::MAX).then(|| spring_force_along(model, dm, k, &Vector3::z())))
            .collect();
        for f in &screw_maps {
            maps.push(f.clone().unwrap_or_else(zero));
        }
        // Per folded chain the forces' part of its link's tension and its weight term, for the
        // static tension below.
        let mut link_weight_n: [Option<(OutputMap, f64)>; 3] = [None, None, None];
        for (i, l) in link_springs(s, m).into_iter().enumerate() {
            let folded = match (&screw_maps[i], twin.twin.config().links) {
                (Some(screw), LinkCompliance::Folded) if l.is_none() => {
                    folded_link_tension(m, model, dm, twin, i, screw)
                }
                _ => None,
            };
            maps.push(match (l, folded) {
                // Tension: the force on body 2 pulls it back towards body 1.
                (Some((k, e)), _) => {
                    let f = spring_force_along(model, dm, k, &e);
                    OutputMap {
                        state: -f.state,
                        input: -f.input,
                    }
                }
                // A folded link (no link spring): Newton on the carriage and its cross.
                (None, Some((map, forces, weight))) => {
                    link_weight_n[i] = Some((forces, weight));
                    map
                }
                (None, None) => zero(),
            });
        }
        let slider = dm.position(&carriage_rows);
        let slider_const_m =
            &carriage_rows * static_q + DVector::from_column_slice(&carriage_offset_m);
        let map = OutputMap::stack(&maps);
        // The static part of the forces: the gravity state at rest, inputs 0.
        let x_s = dm.state_at_rest(static_q, static_iota, &[0.0; 3]);
        let mut static_out = DVector::zeros(STREAMED);
        map.eval_into(&x_s, &DVector::zeros(3 * dm.inputs), &mut static_out);
        for v in static_out.rows_mut(0, 9).iter_mut() {
            *v = 0.0;
        }
        // A folded link's static tension: the carriage at rest (the acceleration rows' value at
        // the gravity state is not zero, hence left out), its forces at the gravity state plus
        // the weight term.
        for (i, w) in link_weight_n.iter().enumerate() {
            if let Some((forces, weight)) = w {
                let mut f = DVector::zeros(1);
                forces.eval_into(&x_s, &DVector::zeros(3 * dm.inputs), &mut f);
                static_out[STREAMED - 3 + i] = f[0] + weight;
            }
        }
        let links = (0..m.bodies.len())
            .map(|b| {
                let lb = twin.body_of_link(b).map(|k| (k, s.bodies[k].com_m));
                (lb, twin.twin.link_pose(b))
            })
            .collect();
        Self {
            map,
            static_out,
            centre_r: at(0.0, 0.0),
            edges_r: [at(r, 0.0), at(-r, 0.0), at(0.0, r), at(0.0, -r)],
            slider,
            slider_const_m,
            links,
        }
    }

    /// Slider positions (carriage heights above their home, m) into `out` (3).
    pub(super) fn slider_positions(
        &self,
        x: &DVector<f64>,
        s: &DVector<f64>,
        out: &mut DVector<f64>,
    ) {
        self.slider.eval_into(x, s, out);
        *out += &self.slider_const_m;
    }

    /// Every model link's pose for full displacements `q` (small motion of its body about the
    /// body's CoM, applied to the home pose).
    pub(super) fn poses(&self, q: &DVector<f64>) -> Vec<Isometry3<f64>> {
        self.links
            .iter()
            .map(|(body, home)| match body {
                Some((b, com)) => {
                    let t = Vector3::new(q[6 * b], q[6 * b + 1], q[6 * b + 2]);
                    let th = Vector3::new(q[6 * b + 3], q[6 * b + 4], q[6 * b + 5]);
                    let rot = UnitQuaternion::from_scaled_axis(th);
                    Translation3::from(com + t) * rot * Translation3::from(-com) * home
                }
                None => *home,
            })
            .collect()
    }
}

/// The streamed channels and the lab-instant samples of one simulation.
pub(super) struct Recorder {
    out: Vec<StreamingDecimator>,
    y: DVector<f64>,
    pub(super) z: DVector<f64>,
    pub(super) slider_position_m: [Vec<f64>; 3],
    pub(super) slider_setpoint_m: [Vec<f64>; 3],
    pub(super) poses: Vec<Vec<Isometry3<f64>>>,
    pub(super) pose_every: usize,
}

impl Recorder {
    pub(super) fn new(dec: &Decimator, links: usize, pose_every: usize) -> Self {
        Self {
            out: (0..STREAMED)
                .map(|_| StreamingDecimator::new(dec))
                .collect(),
            y: DVector::zeros(STREAMED),
            z: DVector::zeros(3),
            slider_position_m: Default::default(),
            slider_setpoint_m: Default::default(),
            poses: vec![Vec::new(); links],
            pose_every,
        }
    }

    /// Stream one simulation step's outputs (state `x`, input sample `s`).
    pub(super) fn push(
        &mut self,
        probes: &Probes,
        x: &DVector<f64>,
        s: &DVector<f64>,
        kin: &super::Kinematics,
    ) {
        probes.map.eval_into(x, s, &mut self.y);
        for i in 0..3 {
            self.y[CARRIAGES + i] += kin.accel_excess_mps2[i];
        }
        for (k, d) in self.out.iter_mut().enumerate() {
            d.push(self.y[k] + probes.static_out[k]);
        }
    }

    /// The runner's channels, `done_lab` lab samples.
    pub(super) fn finish(
        self,
        m: &Machine,
        probes: &Probes,
        done_lab: usize,
        fs_hz: f64,
        os: usize,
    ) -> Channels {
        let mut streamed: Vec<Vec<f64>> = self
            .out
            .into_iter()
            .map(|d| {
                let mut y = d.finish();
                y.truncate(done_lab);
                y
            })
            .collect();
        let point = |r: &Vector3<f64>, axis: usize| -> Vec<f64> {
            (0..done_lab)
                .map(|k| {
                    let a = Vector3::new(streamed[0][k], streamed[1][k], streamed[2][k]);
                    let al = Vector3::new(streamed[3][k], streamed[4][k], streamed[5][k]);
                    (a + al.cross(r))[axis]
                })
                .collect()
        };
        let platform_accel_mps2 = std::array::from_fn(|i| point(&probes.centre_r, i));
        let mut edge_accel_mps2 = Vec::new();
        for (edge, r) in ["x+", "x-", "y+", "y-"].iter().zip(&probes.edges_r) {
            for (axis, name) in ["X", "Y", "Z"].iter().enumerate() {
                edge_accel_mps2.push((format!("{name}_{edge}"), point(r, axis)));
            }
        }
        let mut take = |k: usize| std::mem::take(&mut streamed[k]);
        let actuator_accel_mps2 = [take(6), take(7), take(8)];
        let actuator_force_n = [take(9), take(10), take(11)];
        let link_axial_force_n = [take(12), take(13), take(14)];
        let (mut slider_position_m, mut slider_setpoint_m) =
            (self.slider_position_m, self.slider_setpoint_m);
        for v in slider_position_m
            .iter_mut()
            .chain(slider_setpoint_m.iter_mut())
        {
            v.truncate(done_lab);
        }
        let body_poses = m
            .bodies
            .iter()
            .zip(self.poses)
            .map(|(b, p)| (b.name.clone(), p))
            .collect();
        Channels {
            platform_accel_mps2,
            edge_accel_mps2,
            actuator_accel_mps2,
            // The linear plant carries no feet (refused by the scenario's validation).
            ankle_accel_mps2: None,
            actuator_force_n,
            link_axial_force_n,
            // The linear model has no joint reactions: its ideal joints are eliminated (the
            // null-space reduction), so the cardans' constraint forces are not computed.
            cardan_reaction: Default::default(),
            // Friction off (the cardans' Dahl elements slide under the drive: no torque here).
            cardan_friction_torque_nm: Vec::new(),
            slider_setpoint_m,
            slider_position_m,
            body_poses,
            pose_rate_hz: fs_hz * os as f64 / self.pose_every as f64,
            samples: done_lab,
        }
    }
}
