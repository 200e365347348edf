//! Two feet standing on the twin's platform (the `two_feet` payload of a scenario): the linear 7-DOF foot-ankle model
//! of thesis Ch. IV, one per foot, coupled to the rapier platform by explicit co-simulation.
//!
//! Owns: the contact geometry of the feet on the platform, the mass split, the coupling scheme
//! (platform motion in → foot contact forces out), the foot segments' poses for recordings and
//! the ankles' world positions (the plant's ankle channel).
//!
//! May use: [`crate::body::foot_ankle`] (the model and its exact stepper), nalgebra. Nothing of
//! rapier: the twin applies the forces ([`super::Twin::apply_platform_forces`]).
//!
//! Thesis equations: eq 4.10 stepped exactly ([`FootAnkleStepper`], Van Loan matrix
//! exponential, first-order hold), outputs eqs 4.12–4.16, ground forces of e, f, g (4.2).
//!
//! # Mass split (choice)
//! Each foot carries half the body, `m_foot = mass_kg / 2`, as its **static mass**
//! (`M1 + M2 + Σ m_Sj`, what a force plate under that foot weighs). The segments keep their
//! Table 24 masses; M1 and M2 keep the 57.4 : 39.4 ratio of model 2a and are scaled so that
//! `M1 + M2 = m_foot − Σ m_Sj` (the nominal mass of the parameter file is rewritten to
//! `(m_foot − Σ m_Sj) / (0.574 + 0.394)`). The element parameters stay those of the chosen set
//! (fitted on 35 kg half bodies): for another body mass the resonances move accordingly.
//!
//! # Contact geometry (assumption; Fig. 64 is not in the text)
//! Platform frame = the platform link frame (origin at the TCP, z up); the soles stand on the
//! top surface, `z = surface_z_m` (0.070 m, see [`super::TOP_SURFACE_M`]). The feet are
//! parallel, toes toward −x (the model's own sagittal plane is its x–y plane with toes at −x,
//! so model x = platform x, model y = platform z), left foot at y = +0.1 m, right at −0.1 m.
//! Along x each foot is centred on the platform: the ankle sits at `x = ankle_x_m`, chosen so
//! the heel–toe midpoint is at x = 0. With the default posture: heel (e) at x ≈ +0.122 m,
//! forefoot (f) at −0.062 m, toe tip (g) at −0.122 m.
//!
//! # Input (choice)
//! The model has one ground coordinate `y_in` per foot (a rigid ground under e, f, g). It is the
//! mean vertical displacement of the foot's three contact points from their initial height.
//! The delta only translates (platform rotations ~1e-6 rad in the twin), so the three points move
//! alike to ~1e-7 relative; the mean keeps the rigid-ground model exact for pure translation.
//! Velocity and acceleration of `y_in` at `t_n` are second-order backward differences of its
//! history (`(3x_n − 4x_{n−1} + x_{n−2})/(2h)`, `(2x_n − 5x_{n−1} + 4x_{n−2} − x_{n−3})/h²`):
//! a plain backward difference (which is also rapier's velocity under symplectic Euler) lags by
//! h/2, and that inconsistency between `y_in` and `ẏ_in` is not small: measured by
//! `tests/sim_feet.rs` at h = 1/16384 s, it puts T4 off by 4.3 % and T3 by 2.1 % at 100 Hz
//! (AM 0.12 % at 30 Hz); with these O(h²) differences the errors are 0.11 % and 0.004 %.
//!
//! # Coupling scheme and its stability
//! Explicit (staggered) co-simulation. After the twin's step to `t_n` the feet step to `t_n`
//! driven by the platform's pose at `t_n`; their contact forces at `t_n` (dynamic part + static
//! weight, split over e, f, g as the static preloads of
//! [`static_preloads`](crate::body::foot_ankle::static_preloads)) act on the platform during
//! the next step `[t_n, t_{n+1}]`. The lag is one step. The feet are unconditionally stable by
//! themselves (exact discretisation, so the stiff internal elements, c up to 3.4e6, are no
//! issue); what the explicit interface sees is the ground impedance of two feet, bounded by the
//! ground elements in parallel: `k ≈ 2 × 1.30e6 N/m`, `c ≈ 2 × 5.2e3 N·s/m`. On the platform
//! (≥ 17 kg moving, rigidly held by the position-driven sliders, so much stiffer still) at
//! `h = 61 µs`: `k h²/m ≈ 6e-4` and `c h/m ≈ 4e-2`, far inside the explicit limits
//! (`k h²/m < 4`, `c h/m < 2`) — the one-step lag adds a negligible (`~ c h / m`) amount of
//! energy per cycle, which the platform drive absorbs.

use crate::body::foot_ankle::{
    ElementParams, FootAnkleConfig, FootAnkleModel, FootAnkleStepper, GROUND_ELEMENTS,
    GroundMotion, ModelError, ModelOptions, StepOutput, StepperError, geometry::ChainPoint,
    geometry::Coords, geometry::TH1, geometry::TH2, geometry::TH3, geometry::TH4, geometry::Y_A,
    geometry::Y_B, geometry::Y_C, geometry::Y_IN, static_preloads,
};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use serde::Serialize;

/// Errors of building the feet payload.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum PayloadError {
    #[error(
        "two-feet payload mass {mass_kg} kg: each foot must carry more than its segments ({segments_kg:.3} kg)"
    )]
    MassTooSmall { mass_kg: f64, segments_kg: f64 },
    #[error("foot-ankle model: {0}")]
    Model(#[from] ModelError),
    #[error("foot-ankle stepper: {0}")]
    Stepper(#[from] StepperError),
}

/// Where the feet stand (see the module doc).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FeetLayout {
    /// Height of the soles (platform top surface) above the TCP, m.
    pub surface_z_m: f64,
    /// Lateral positions of the left and right foot, m (platform y).
    pub foot_y_m: [f64; 2],
    /// Ankle position along platform x, m (`None`: centre each foot heel-to-toe on x = 0).
    pub ankle_x_m: Option<f64>,
}

impl FeetLayout {
    /// The layout of the module doc: soles on the 0.070 m top surface, feet at ±0.1 m.
    pub fn default_on_platform() -> Self {
        Self {
            surface_z_m: super::config::TOP_SURFACE_M,
            foot_y_m: [0.1, -0.1],
            ankle_x_m: None,
        }
    }
}

/// A force on the platform: world application point and world force.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointForce {
    pub point_m: Vector3<f64>,
    pub force_n: Vector3<f64>,
}

/// One foot: its stepper and contact points.
#[derive(Debug, Clone)]
struct Foot {
    name: &'static str,
    stepper: FootAnkleStepper,
    /// Contact points e (heel), f (forefoot), g (toe tip) in the platform frame, m.
    contacts_local_m: [Vector3<f64>; 3],
    /// Static (rest) upward force of the ground on e, f, g, N.
    static_forces_n: [f64; 3],
    /// Initial world height of the mean contact point, m.
    z0_m: Option<f64>,
    /// `y_in` history: [x_n, x_{n−1}, x_{n−2}, x_{n−3}].
    hist_m: [f64; 4],
    last: Option<StepOutput>,
    ground: GroundMotion,
}

/// Two foot-ankle models standing on the platform (see the module doc).
#[derive(Debug, Clone)]
pub struct FeetPayload {
    model: FootAnkleModel,
    layout: FeetLayout,
    ankle_x_m: f64,
    /// Model height subtracted when drawing (the lowest contact point's reference height), m.
    draw_ground_y_m: f64,
    feet: [Foot; 2],
    steps: u64,
}

/// Per-foot values at the current instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FootState {
    /// Ground motion fed to the model at this instant.
    pub ground: GroundMotion,
    /// The model's output (dynamic force, element forces, y1..y5); zero before the first step.
    pub output: StepOutput,
    /// Static weight carried by this foot, N.
    pub static_weight_n: f64,
}

/// Foot names in index order (left, right).
pub const FOOT_NAMES: [&str; 2] = ["left_foot", "right_foot"];

impl FeetPayload {
    /// The foot model for a body of `body_mass_kg` (half per foot, see the module doc).
    pub fn foot_model(
        config: &FootAnkleConfig,
        elements: &ElementParams,
        options: ModelOptions,
        body_mass_kg: f64,
    ) -> Result<FootAnkleModel, PayloadError> {
        let s = &config.segments;
        let segments_kg = s.s1.mass_kg + s.s2.mass_kg + s.s3.mass_kg + s.s4.mass_kg;
        let half = body_mass_kg / 2.0;
        let frac = config.body.m1_fraction + config.body.m2_fraction;
        if !(half.is_finite() && half > segments_kg && frac > 0.0) {
            return Err(PayloadError::MassTooSmall {
                mass_kg: body_mass_kg,
                segments_kg,
            });
        }
        let mut cfg = *config;
        cfg.body.nominal_mass_kg = (half - segments_kg) / frac;
        Ok(FootAnkleModel::new(&cfg, elements, options)?)
    }

    /// Two copies of `model` (already scaled, e.g. by [`Self::foot_model`]) stepped at `dt_s`.
    pub fn new(model: FootAnkleModel, dt_s: f64, layout: FeetLayout) -> Result<Self, PayloadError> {
        let g = model.geometry();
        let q0 = g.q0;
        let heel = g.heel.position(&q0);
        let fore = g.forefoot.position(&q0);
        let toe = g.toe.position(&q0);
        let ankle_x_m = layout.ankle_x_m.unwrap_or(-(heel.x + toe.x) / 2.0);
        let draw_ground_y_m = heel.y.min(fore.y).min(toe.y);
        // Static ground forces from the preloads (tension positive → upward = −F).
        let pre = static_preloads(&model.config, model.options.convention)?;
        let static_forces_n = GROUND_ELEMENTS.map(|n| -pre[n]);
        let stepper = FootAnkleStepper::new(&model, dt_s)?;
        let foot = |i: usize| {
            let y = layout.foot_y_m[i];
            let pt = |x: f64| Vector3::new(ankle_x_m + x, y, layout.surface_z_m);
            Foot {
                name: FOOT_NAMES[i],
                stepper: stepper.clone(),
                contacts_local_m: [pt(heel.x), pt(fore.x), pt(toe.x)],
                static_forces_n,
                z0_m: None,
                hist_m: [0.0; 4],
                last: None,
                ground: GroundMotion::default(),
            }
        };
        Ok(Self {
            feet: [foot(0), foot(1)],
            model,
            layout,
            ankle_x_m,
            draw_ground_y_m,
            steps: 0,
        })
    }

    /// The model each foot runs (scaled masses).
    pub fn model(&self) -> &FootAnkleModel {
        &self.model
    }

    /// Where the feet stand.
    pub fn layout(&self) -> FeetLayout {
        FeetLayout {
            ankle_x_m: Some(self.ankle_x_m),
            ..self.layout
        }
    }

    /// Contact points e, f, g of foot `i` (0 left, 1 right) in the platform frame, m.
    pub fn contacts_local_m(&self, i: usize) -> [Vector3<f64>; 3] {
        self.feet[i].contacts_local_m
    }

    /// Static weight of both feet, N.
    pub fn static_weight_n(&self) -> f64 {
        self.feet.iter().map(|f| f.stepper.static_weight_n()).sum()
    }

    /// Feet steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Mean world height of foot `i`'s contact points for the platform pose `pose`.
    fn contact_height_m(&self, i: usize, pose: &Isometry3<f64>) -> f64 {
        self.feet[i]
            .contacts_local_m
            .iter()
            .map(|p| (pose * Point3::from(*p)).z)
            .sum::<f64>()
            / 3.0
    }

    /// Record the platform's initial pose (the feet's static equilibrium is at that height).
    /// Called by [`Self::forces_on_platform`] and [`Self::step`] if not called before.
    pub fn set_reference(&mut self, platform_pose: &Isometry3<f64>) {
        for i in 0..2 {
            let z = self.contact_height_m(i, platform_pose);
            self.feet[i].z0_m = Some(z);
        }
    }

    /// Advance both feet one step to the instant at which the platform link (TCP frame) has the
    /// pose `platform_pose` (the pose after the twin's step; see the module doc for the order).
    pub fn step(&mut self, platform_pose: &Isometry3<f64>) {
        if self.feet[0].z0_m.is_none() {
            self.set_reference(platform_pose);
        }
        let h = self.feet[0].stepper.dt_s();
        for i in 0..2 {
            let z = self.contact_height_m(i, platform_pose);
            let f = &mut self.feet[i];
            let y = z - f.z0_m.unwrap_or(z);
            f.hist_m = [y, f.hist_m[0], f.hist_m[1], f.hist_m[2]];
            let [x0, x1, x2, x3] = f.hist_m;
            f.ground = GroundMotion {
                disp_m: y,
                vel_m_per_s: (3.0 * x0 - 4.0 * x1 + x2) / (2.0 * h),
                acc_m_per_s2: (2.0 * x0 - 5.0 * x1 + 4.0 * x2 - x3) / (h * h),
            };
            f.last = Some(f.stepper.step(f.ground));
        }
        self.steps += 1;
    }

    /// State of foot `i` (0 left, 1 right) at the current instant.
    pub fn foot_state(&self, i: usize) -> FootState {
        let f = &self.feet[i];
        FootState {
            ground: f.ground,
            output: f.last.unwrap_or(StepOutput {
                contact_force_n: 0.0,
                element_forces_n: [0.0; 3],
                outputs_m: [0.0; 5],
            }),
            static_weight_n: f.stepper.static_weight_n(),
        }
    }

    /// Total upward force of the platform on both feet now, dynamic part only, N (the platform
    /// receives the opposite; add [`Self::static_weight_n`] for the total).
    pub fn dynamic_contact_force_n(&self) -> f64 {
        (0..2)
            .map(|i| self.foot_state(i).output.contact_force_n)
            .sum()
    }

    /// The six forces of the feet on the platform now (e, f, g of the left foot, then of the
    /// right), world points and world forces for the platform pose `platform_pose`: downward
    /// `static + dynamic` element force at each contact point.
    pub fn forces_on_platform(&mut self, platform_pose: &Isometry3<f64>) -> [PointForce; 6] {
        if self.feet[0].z0_m.is_none() {
            self.set_reference(platform_pose);
        }
        std::array::from_fn(|k| {
            let (i, e) = (k / 3, k % 3);
            let f = &self.feet[i];
            let dynamic = f.last.map_or(0.0, |o| o.element_forces_n[e]);
            let up_on_foot = f.static_forces_n[e] + dynamic;
            PointForce {
                point_m: (platform_pose * Point3::from(f.contacts_local_m[e])).coords,
                // The elements are vertical in the platform frame.
                force_n: platform_pose.rotation * Vector3::new(0.0, 0.0, -up_on_foot),
            }
        })
    }

    /// The model's coordinates of foot `i` now (static posture + deviations, ground input).
    fn coords(&self, i: usize) -> Coords {
        let f = &self.feet[i];
        let x = f.stepper.state();
        let mut q: Coords = self.model.geometry().q0;
        for (k, c) in [Y_A, Y_B, Y_C, TH1, TH2, TH3, TH4].into_iter().enumerate() {
            q[c] += x[k];
        }
        q[Y_IN] = f.ground.disp_m;
        q
    }

    /// Model point `p` (x, y of the sagittal plane) of foot `i` with coordinates `q` → platform
    /// frame: relative to the platform, which already carries y_in.
    fn model_to_platform(&self, i: usize, p: nalgebra::Vector2<f64>, q: &Coords) -> Vector3<f64> {
        Vector3::new(
            self.ankle_x_m + p.x,
            self.layout.foot_y_m[i],
            self.layout.surface_z_m + p.y - q[Y_IN] - self.draw_ground_y_m,
        )
    }

    /// World positions of the two ankles (the model's point A, left then right) now, for the
    /// platform pose `platform_pose`, m — the point [`Self::segment_poses`] draws S3 and S4
    /// from. Vertically it is the model's `y_A` (eq 4.16, T5): the platform's height cancels
    /// against `y_in`, which already carries it. The sagittal model has no horizontal degree of
    /// freedom (its input is the vertical `y_in` and its contact forces are vertical in the
    /// platform frame), so horizontally the ankle rides rigidly with the platform point under it.
    pub fn ankle_positions_m(&self, platform_pose: &Isometry3<f64>) -> [Vector3<f64>; 2] {
        let ankle = ChainPoint { terms: Vec::new() };
        std::array::from_fn(|i| {
            let q = self.coords(i);
            let local = self.model_to_platform(i, ankle.position(&q), &q);
            (platform_pose * Point3::from(local)).coords
        })
    }

    /// Poses of the foot segments and body masses in the world, for recordings: names
    /// `payload/<foot>/S1..S4` (segment frame at its centre, local x from its proximal to its
    /// distal end), `payload/<foot>/M1`, `.../M2` (drawn 0.4 m and 0.8 m above the ankle; only
    /// their vertical motion is modelled).
    pub fn segment_poses(&self, platform_pose: &Isometry3<f64>) -> Vec<(String, Isometry3<f64>)> {
        let g = self.model.geometry();
        let mut out = Vec::with_capacity(12);
        for (i, f) in self.feet.iter().enumerate() {
            let q = self.coords(i);
            let ankle = ChainPoint { terms: Vec::new() };
            let local = |p: nalgebra::Vector2<f64>| self.model_to_platform(i, p, &q);
            let segs = [
                ("S1", &g.forefoot, &g.toe),
                ("S2", &g.midfoot, &g.forefoot),
                ("S3", &ankle, &g.midfoot),
                ("S4", &ankle, &g.heel),
            ];
            for (name, a, b) in segs {
                let pa = local(a.position(&q));
                let pb = local(b.position(&q));
                let d = pb - pa;
                // Rotation about platform y by φ maps x to (cos φ, 0, −sin φ).
                let rot = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), (-d.z).atan2(d.x));
                let iso = Isometry3::from_parts(Translation3::from((pa + pb) / 2.0), rot);
                out.push((format!("payload/{}/{name}", f.name), platform_pose * iso));
            }
            let a = local(ankle.position(&q));
            for (name, c, h) in [("M1", Y_B, 0.4), ("M2", Y_C, 0.8)] {
                let p = Vector3::new(a.x, a.y, a.z + h + (q[c] - g.q0[c]) - (q[Y_A] - g.q0[Y_A]));
                out.push((
                    format!("payload/{}/{name}", f.name),
                    platform_pose * Isometry3::translation(p.x, p.y, p.z),
                ));
            }
        }
        out
    }
}
