//! How the twin is built: the configuration types ([`TwinConfig`] and its parts) and the
//! machine facts the twin assumes beyond the model file (the platform's top surface, the
//! standing body's gyration radius, the links' twist inertia).
//!
//! Owns: the one runtime payload type of the rigid twin, [`RigidPayload`]. The scenario file's
//! `[payload]` table (`crate::scenario::Payload`) is only the schema: the runner's plant
//! (`super::plant`) turns it into a [`RigidPayload`], a standing body
//! ([`TwinConfig::standing_body`]) or the feet ([`super::payload::FeetPayload`]).
//!
//! May use: [`super::SolverSettings`], [`super::SimError`], [`crate::model`] (the servo section
//! of the machine's parameter file), [`crate::body::standing`] (the standing body's data).

use super::friction::Dahl;
use super::{SimError, SolverSettings};
use crate::model::Machine;
use serde::Serialize;

/// A rigid payload on the platform (thesis 2.2: 200 kg, the apparent mass of a 100 kg person at
/// 6 Hz). Its CoM height above the TCP is not in the thesis.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RigidPayload {
    pub mass_kg: f64,
    /// CoM height above the platform centre (TCP), m.
    pub com_height_m: f64,
    /// Inertia about the CoM (diagonal, world axes), kg·m².
    pub inertia_kgm2: [f64; 3],
}

impl RigidPayload {
    /// A rigid block of mass `mass_kg` standing on the platform with its CoM at `com_height_m`.
    /// Assumption: a uniform box 0.5 × 0.5 m in plan and `2 h` tall (its CoM at mid-height) —
    /// the inertia only enters the cardan reaction moments, never the actuator or link axial
    /// forces of the translating delta (see [`crate::kinematics::dynamics`]).
    pub fn block(mass_kg: f64, com_height_m: f64) -> Self {
        let (a, b, c) = (0.5, 0.5, (2.0 * com_height_m).max(0.05));
        let k = mass_kg / 12.0;
        Self {
            mass_kg,
            com_height_m,
            inertia_kgm2: [
                k * (b * b + c * c),
                k * (a * a + c * c),
                k * (a * a + b * b),
            ],
        }
    }
}

/// How the twin is built from the machine.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TwinConfig {
    pub solver: SolverSettings,
    /// Design variant of 2.2: replace the mass of the platform group (platform + wedges) by this
    /// value, scaling its inertia in proportion (`None`: the model's masses).
    pub platform_mass_kg: Option<f64>,
    pub payload: Option<RigidPayload>,
    /// Axial ("twist") inertia of each link about its own axis, kg·m² (`None`: the URDF value).
    ///
    /// Why: the URDF's link is a bare Ø30 mm rod (axial inertia 5.6e-5 kg·m²); the real link
    /// carries the cardan yokes and the bearing housings of its two crosses at its ends. With a
    /// tiny axial inertia the twist constraint through the two cardans converges badly in PGS
    /// and the platform's x amplitude is silently wrong (`docs/engine.md`; tested in
    /// `tests/sim_tracking.rs`). [`TwinConfig::LINK_TWIST_INERTIA_KGM2`] is the physical value
    /// assumed here.
    pub link_twist_inertia_kgm2: Option<f64>,
    pub topology: Topology,
    pub drive: DriveMode,
    /// Base support when compliant: anchored (bolted to the ground) or on its rubber feet.
    pub base: BaseSupport,
    /// Use the `[compliance]` springs of the parameter file (rail bushing carriage → base, screw
    /// spring nut → carriage). `false` is the rigid switch (design model of 2.2).
    pub compliant: bool,
    /// The Matsumoto–Griffin 2-DOF standing body (model 2a) on the platform's top-surface
    /// centre, as two rapier bodies on implicit spring-dampers (see [`super::build::payloads`]); its weight
    /// is carried by the platform. Multibody topology only.
    pub standing_body: Option<crate::body::standing::TwoDofParams>,
    /// Where the compliant links' twist and axial compliance sit (compliant machine only).
    pub links: LinkCompliance,
}

/// Where the compliant machine's link spring (`[compliance.link]`: twist about the link axis,
/// axial along it) sits in the twin (issue 13 item 2: fewer multibody DOFs where the physics
/// allows).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum LinkCompliance {
    /// Each link two rapier bodies joined by the link spring (free along and about the link
    /// axis): two multibody DOFs and one body a chain.
    Split,
    /// Each link one body; its twist compliance in series with the rail bushing's rotation about
    /// the link axis, its axial compliance in series with the screw (the vertical path it loads).
    /// Why this is allowed: with rigid cardans a twist of the link turns the carriage with it
    /// (the cardans carry torque about the link axis), so the twist spring and the rail's
    /// rotational spring act in series about that axis; only the link's own small axial inertia
    /// (≈ 1e-3 of the platform's) moves to the carriage's side of the spring. Six multibody DOFs
    /// (24 → 18) and three bodies fewer: the step costs 0.64× (README, "The runner's step").
    ///
    /// Limits: the link axis, its angle and the principal frame are taken at home, so at the
    /// workspace's edge (±20 mm) the series stiffnesses are off by up to ≈ 15 % (φ moves by
    /// ≈ 4°); the damping of the folded springs is the rail's and the screw's ratio on the
    /// series stiffness with the carriage's mass and inertia (the link's own ratio is not used):
    /// the yaw's ζ rose 0.031 → 0.036 at the same frequencies.
    Folded,
}

/// Height of the platform's top surface above the TCP, m (the URDF plate: 25 mm thick, 45 mm
/// above the joint plane). The standing body and the centre accelerometer sit on it.
pub const TOP_SURFACE_M: f64 = 0.070;

/// Radius of gyration given to each mass of the standing body, m (assumption: model 2a has no
/// rotational inertia; the masses turn with the platform, and a 0.05 m radius keeps their
/// contribution to the platform's rocking inertia small, as a point-like body would).
pub const STANDING_GYRATION_M: f64 = 0.05;

/// How the base stands (thesis 2.3, 3.1: on seven rubber feet; the bolted what-if raised the
/// first structure mode 25 → 34 Hz).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum BaseSupport {
    Anchored,
    /// Only with `compliant`; with the kinematic drive the nuts move in the world frame, so the
    /// base's motion does not reach the mechanism (use the servo drive).
    RubberFeet,
}

/// How the sliders are driven.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum DriveMode {
    /// Rigid design model of 2.2: the nuts follow the set-points exactly (kinematic bodies).
    Kinematic,
    /// Servo actuators: each nut carries the reflected motor + coupling + screw inertia
    /// `J_s (2π/p)²` (eq 2.47 data) relative to the base (a light body on a prismatic guide and
    /// the rotor's inerter, `build::drive::NUT_BODY_FRACTION`), driven by a position/velocity cascade
    /// with velocity and acceleration feedforward (and the screw force's, if the model file says
    /// so), torque-limited, with friction to the base (a Dahl element or a pure Coulomb one) and
    /// viscous friction: the model file's `[compliance.servo]`.
    Servo(ServoParams),
}

/// Servo loop and friction: the model file's `[compliance.servo]` section, used as it is (every
/// value an assumption: the thesis gives no controller data).
pub use crate::model::params::ServoSection as ServoParams;

impl ServoParams {
    /// The cascade on a nut of reflected mass `m_kg` as the spring-damper towards the
    /// set-point it is: stiffness `m Kv (Kp + 1/Ti)` (N/m; `m Kv Kp` with a P velocity loop)
    /// and damping `m Kv` (N·s/m). The PI loop's integral force is [`Self::integral_gain`].
    pub fn loop_spring(&self, m_kg: f64) -> (f64, f64) {
        let c = m_kg * self.velocity_gain_rad_per_s;
        (
            c * (self.position_gain_per_s + self.integral_rate_per_s()),
            c,
        )
    }

    /// `1/Ti`, 1/s (0 with a P velocity loop).
    fn integral_rate_per_s(&self) -> f64 {
        if self.velocity_integral_time_s > 0.0 {
            1.0 / self.velocity_integral_time_s
        } else {
            0.0
        }
    }

    /// The PI velocity loop's integral force per unit `∫ e dt` (`e` the position error),
    /// `m Kv Kp / Ti`, N/(m·s); `None` with a P velocity loop.
    pub fn integral_gain(&self, m_kg: f64) -> Option<f64> {
        let r = self.integral_rate_per_s();
        (r > 0.0).then_some(m_kg * self.velocity_gain_rad_per_s * self.position_gain_per_s * r)
    }

    /// The nut's friction as a Dahl element (level `coulomb_friction_n`, pre-sliding stiffness
    /// `coulomb_friction_n / presliding_range_m`) when both are above 0; `None` for a pure
    /// Coulomb friction (a rapier velocity motor, `sim::build::drive`) or none.
    pub fn nut_dahl(&self) -> Option<Dahl> {
        (self.coulomb_friction_n > 0.0 && self.presliding_range_m > 0.0).then(|| {
            Dahl::new(
                self.coulomb_friction_n / self.presliding_range_m,
                self.coulomb_friction_n,
            )
        })
    }

    /// The servo of `machine`'s `[compliance.servo]` section.
    pub fn of(machine: &Machine) -> Result<Self, SimError> {
        let c = machine.params.compliance.as_ref();
        c.map(|c| c.servo).ok_or(SimError::MissingCompliance)
    }
}

/// How rapier represents the mechanism.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Topology {
    /// Every revolute (and loop closure) an `ImpulseJoint`, solved by PGS.
    ImpulseJoints,
    /// The platform as a free-floating multibody root with the three chains (12 revolutes) in
    /// reduced coordinates; the carriages close the loops through impulse joints to the nuts.
    /// The model's loop closures become tree joints (the tree is rooted at the platform).
    Multibody,
}

impl TwinConfig {
    /// Assumption: axial inertia of a link with its two cardan yokes, kg·m². Each yoke holds two
    /// BEP 7200 bearings (Ø30 mm, thesis Table 5) about 40 mm off the link axis; yokes + bearings
    /// ≈ 0.25 kg per end at a radius of gyration of ≈ 40 mm → 2 × 0.25 × 0.04² = 8e-4 kg·m².
    pub const LINK_TWIST_INERTIA_KGM2: f64 = 8.0e-4;

    /// The rigid design model of 2.2 with the model's own masses, no payload.
    pub fn rigid() -> Self {
        Self {
            solver: SolverSettings::default(),
            platform_mass_kg: None,
            payload: None,
            link_twist_inertia_kgm2: Some(Self::LINK_TWIST_INERTIA_KGM2),
            topology: Topology::Multibody,
            drive: DriveMode::Kinematic,
            compliant: false,
            base: BaseSupport::Anchored,
            standing_body: None,
            // Ignored by the rigid machine; set so that a compliant machine built from any
            // constructor gets the twin's default.
            links: LinkCompliance::Folded,
        }
    }

    /// The full twin of `machine`: compliant rails and screws, servo actuators with friction
    /// (its `[compliance.servo]` section), the model's own masses, payload `payload`. Refused
    /// for a model file without a `[compliance]` section (the rigid design model only).
    pub fn full(machine: &Machine, payload: RigidPayload) -> Result<Self, SimError> {
        Ok(Self {
            solver: SolverSettings::compliant(),
            payload: Some(payload),
            drive: DriveMode::Servo(ServoParams::of(machine)?),
            compliant: true,
            base: BaseSupport::RubberFeet,
            ..Self::rigid()
        })
    }

    /// The design model of 2.2: moving parts only, rigid, platform 20 kg, payload `payload`.
    pub fn design(payload: RigidPayload) -> Self {
        Self {
            platform_mass_kg: Some(20.0),
            payload: Some(payload),
            ..Self::rigid()
        }
    }
}
