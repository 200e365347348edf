//! The machine parameter file (`models/delta_shaker.toml`): the serde schema.
//!
//! Unknown keys are rejected (`deny_unknown_fields`), so a misspelt key is an error with its line
//! and column, not a silently ignored value. Numbers are checked for finiteness and physical
//! range by [`super::Machine::load`].

use crate::model::components::{Bearing, DriveTrain};
use serde::Deserialize;

/// Top level of the parameter file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Params {
    /// URDF file, relative to the parameter file.
    pub urdf: String,
    pub roles: Roles,
    #[serde(default)]
    pub loop_closure: Vec<LoopClosure>,
    pub limits: LimitsParams,
    pub drive: DriveTrain,
    pub bearings: Bearings,
    /// Physical compliances of thesis 2.3 (optional: a file without it describes only the
    /// rigid design model of 2.2).
    #[serde(default)]
    pub compliance: Option<ComplianceParams>,
}

impl Params {
    /// The structure's stiffness-proportional damping β, s (`[compliance.structure]`; 0 for the
    /// rigid design model, which has no springs).
    pub fn structural_damping_s(&self) -> f64 {
        self.compliance
            .as_ref()
            .map_or(0.0, |c| c.structure.stiffness_proportional_damping_s)
    }
}

/// URDF names of the machine's kinematic roles.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Roles {
    pub base: String,
    pub platform: String,
    /// Prismatic joints, actuator 1..3.
    pub sliders: [String; 3],
    /// Slider-side cardan revolutes, (carriage side, link side), per chain.
    pub lower_cardans: [[String; 2]; 3],
    /// Platform-side cardan revolutes, (link side, platform side), per chain.
    pub upper_cardans: [[String; 2]; 3],
}

/// Kind of a loop-closing joint.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ClosureKind {
    Revolute,
    Spherical,
    Fixed,
}

/// A joint URDF cannot express because it closes a kinematic loop.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LoopClosure {
    pub name: String,
    pub kind: ClosureKind,
    pub parent: String,
    pub child: String,
    /// Joint centre in the parent link frame, m.
    #[serde(deserialize_with = "crate::exact_arrays::array")]
    pub anchor_parent_m: [f64; 3],
    /// Joint centre in the child link frame, m.
    #[serde(deserialize_with = "crate::exact_arrays::array")]
    pub anchor_child_m: [f64; 3],
    /// Joint axis in the parent link frame (revolute), unit vector.
    #[serde(deserialize_with = "crate::exact_arrays::array")]
    pub axis: [f64; 3],
}

/// Hard limits and the nominal workspace.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LimitsParams {
    pub stroke_m: f64,
    pub swing_max_deg: f64,
    #[serde(deserialize_with = "crate::exact_arrays::array")]
    pub workspace_half_m: [f64; 3],
}

/// The two cardan bearing types.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bearings {
    pub ball: Bearing,
    pub tapered: Bearing,
}

/// Compliances of the machine (thesis 2.3): every one a spring-damper in the twin.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ComplianceParams {
    pub rail: RailParams,
    pub screw: ScrewParams,
    pub bearings: BearingCompliance,
    pub link: LinkParams,
    pub cardan: CardanParams,
    pub feet: FeetParams,
    pub servo: ServoSection,
    pub structure: StructureParams,
}

/// The structure's own damping (bolted steel and aluminium joints, bearings' rolling contacts;
/// the thesis gives none): stiffness-proportional (Rayleigh β) on every spring of the
/// structure (rails, screws, links, feet), `c += β k`, so each mode takes `ζ = π f β` from the
/// springs that carry it. Why this form: rapier's implicit springs add exactly this law with
/// `β = h` (the step); a stated `β ≥ h` lets the compensated scheme take the numerical part
/// out entirely (`sim::scheme_damping`), so the model's damping does not change with the step.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct StructureParams {
    /// β, s.
    pub stiffness_proportional_damping_s: f64,
}

/// The servo actuators of the compliant machine (thesis 2.2: Omron 1S servo motors on Rollon
/// TV-110 ball-screw axes; the thesis gives no controller or friction data, so every value is an
/// assumption or a calibration): the position/velocity cascade each nut is driven by, and the
/// friction of screw + rail per actuator. The rigid design model of 2.2 drives the nuts
/// kinematically and ignores this section.
#[derive(Debug, Clone, Copy, Deserialize, serde::Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ServoSection {
    /// Position loop gain, 1/s (velocity command per metre of position error).
    pub position_gain_per_s: f64,
    /// Velocity loop bandwidth on the nut's reflected mass, rad/s (force = reflected mass ×
    /// gain × velocity error).
    pub velocity_gain_rad_per_s: f64,
    /// Integral time of the velocity loop, s: a PI velocity loop `m Kv (e_v + ∫ e_v dt / Ti)`
    /// (with `e_v = Kp e + ė`, `e` the position error, this is a spring `m Kv (Kp + 1/Ti)`, a
    /// damper `m Kv` and an integral force `m Kv Kp/Ti ∫ e dt`). 0 (the default when absent):
    /// a P velocity loop, the nut held by the loop's spring alone.
    #[serde(default)]
    pub velocity_integral_time_s: f64,
    /// The drive's controller rate, Hz: above 0 the cascade is a digital controller that
    /// samples the nut's position and velocity at this rate and applies the force it computed
    /// one period later, held for a period (zero-order hold plus one period of computation: a
    /// lag of 1.5 periods); the acceleration feedforward stays continuous (a torque feedforward
    /// enters at the current loop). 0 (the default when absent): a continuous cascade.
    #[serde(default)]
    pub controller_rate_hz: f64,
    /// Coulomb friction of screw + rail per actuator, N (0: none).
    pub coulomb_friction_n: f64,
    /// Viscous friction of screw + rail per actuator, N·s/m.
    pub viscous_friction_nspm: f64,
    /// Pre-sliding (pre-rolling) range of the nut and its guide, m: above 0 the Coulomb level
    /// is a Dahl element's level (`sim::friction`) with pre-sliding stiffness
    /// `coulomb_friction_n / presliding_range_m`; 0 keeps a pure Coulomb friction (stick-slip).
    pub presliding_range_m: f64,
    /// Whether the servo adds the screw's measured force to its command (load feedforward):
    /// the nut is then a displacement source whatever the load. A real drive measures no
    /// screw force; without it the nut is held by the loop's stiffness and damping alone.
    pub load_feedforward: bool,
}

/// The cardans' outer axes (the cross shafts on their preloaded 32912 pairs, thesis 2.2 Table 6,
/// 2.4 Fig. 34): a rotational spring-damper, or a Dahl pre-sliding friction element (when
/// `outer_axis_friction_torque_nm` > 0), on each, slider side and platform side. An ideal
/// pin would leave them free; a preloaded pair resists small rotations (pre-rolling friction),
/// and this is what holds the platform's pitch apart from its yaw (yaw turns only the inner
/// axes; pitch also turns the outer ones of chains 2 and 3).
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CardanParams {
    /// Rotational stiffness about each outer axis, N·m/rad.
    pub outer_axis_stiffness_nm_per_rad: f64,
    /// Rotational damping about each outer axis, N·m·s/rad: a dashpot, or with a Dahl element
    /// (`outer_axis_friction_torque_nm` > 0) what [`Self::outer_axis_damping_law`] says (a
    /// dashpot beside it, or LuGre's micro-damping on its deflection).
    pub outer_axis_damping_nms_per_rad: f64,
    /// Rolling friction torque of each outer axis's preloaded pair, N·m. Above 0 the axis is
    /// a Dahl pre-sliding element (`sim::friction`): the stiffness above is its pre-sliding
    /// stiffness σ0 and this its sliding level Tc (pre-sliding range Tc / σ0); 0 keeps the
    /// stiffness as an elastic spring.
    pub outer_axis_friction_torque_nm: f64,
    /// What the outer axes' damping acts on (default: the axis's rotation rate).
    #[serde(default)]
    pub outer_axis_damping_law: AxisDampingLaw,
}

/// What the outer cardan axes' damping `c` (`outer_axis_damping_nms_per_rad`) acts on.
#[derive(Debug, Clone, Copy, Default, Deserialize, serde::Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum AxisDampingLaw {
    /// A dashpot on the axis's rotation rate, `c θ̇`, beside the Dahl element: the same damping
    /// at a hammer's micro-radians and at the drive's milliradians.
    #[default]
    Viscous,
    /// LuGre's micro-damping (Canudas de Wit et al., IEEE TAC 40(3) 1995, the σ1 term): `c ż`
    /// on the rate of the Dahl element's deflection `z = T / σ0`, `ż = θ̇ (1 − (T / Tc) sgn θ̇)`.
    /// Within the pre-sliding range `ż ≈ θ̇` (a hammer: the viscous law's damping); once the
    /// element slides `ż → 0` and the damping fades (the drive's swing: the rolling pair
    /// damps by its level Tc alone). Dissipative everywhere (`ż θ̇ ≥ 0`). Without a Dahl
    /// element (`outer_axis_friction_torque_nm` = 0) the axis is the elastic spring, whose
    /// deflection is the rotation: the law is then the dashpot.
    Lugre,
}

/// The links' own elasticity (thesis 2.4, Fig. 36: a square-section bar milled from a standard
/// rod; Table 7: aluminium). Carries the twist path's torsion and the chain's axial load.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct LinkParams {
    pub youngs_modulus_pa: f64,
    pub poisson_ratio: f64,
    /// Side of the square section, m.
    pub section_side_m: f64,
    /// Length of the bar between the two cardan pins, m.
    pub free_length_m: f64,
    /// Stiffness of the whole twist path about the link axis (bar torsion in series with the
    /// four bearing-pair tilts of its two cardans), N·m/rad: a parameter of its own, because
    /// the bearings' tilt stiffness under the real (preloaded, lightly loaded) condition is not
    /// their secant value under the 1.85 kN design load.
    pub twist_stiffness_nm_per_rad: f64,
    pub damping_ratio: f64,
}

impl LinkParams {
    /// Shear modulus `E / 2(1 + ν)`, Pa.
    pub fn shear_modulus_pa(&self) -> f64 {
        self.youngs_modulus_pa / (2.0 * (1.0 + self.poisson_ratio))
    }
    /// Torsional stiffness of the bar `G β a⁴ / L`, N·m/rad, with β = 0.1406 the torsion
    /// constant of a square section (Saint-Venant; Roark Table 10.1).
    pub fn torsion_stiffness_nm_per_rad(&self) -> f64 {
        0.1406 * self.shear_modulus_pa() * self.section_side_m.powi(4) / self.free_length_m
    }
    /// Axial stiffness of the bar `E a² / L`, N/m.
    pub fn axial_stiffness_n_per_m(&self) -> f64 {
        self.youngs_modulus_pa * self.section_side_m.powi(2) / self.free_length_m
    }
}

/// Rail/slider bushing: linear springs at the four vertices of each slider (thesis 2.3), acting
/// normal to the rail; rotation about the rail (vertical) axis free.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RailParams {
    pub vertex_stiffness_n_per_m: f64,
    /// Distance between the vertex pairs along the rail (vertical), m.
    pub vertex_spacing_along_m: f64,
    /// Distance between the vertex pairs across the rail, m.
    pub vertex_spacing_across_m: f64,
    pub damping_ratio: f64,
}

/// Ball-screw axial stiffness (screw + nut + support bearings in series).
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ScrewParams {
    pub axial_stiffness_n_per_m: f64,
    pub damping_ratio: f64,
}

/// Cardan bearing radial compliance: deflection under the expected load (thesis 2.3).
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct BearingCompliance {
    pub ball_radial_deflection_m: f64,
    pub ball_radial_load_n: f64,
    pub tapered_radial_deflection_m: f64,
    pub tapered_radial_load_n: f64,
    /// Effective spread of the BEP 7200 pair on a link pin (between pressure centres), m.
    pub ball_pair_spread_m: f64,
    /// Effective spread of the 32912 pair on the cross shaft, m.
    pub tapered_pair_spread_m: f64,
}

impl BearingCompliance {
    /// Secant radial stiffness of the ball bearing, load / deflection, N/m.
    pub fn ball_radial_stiffness_n_per_m(&self) -> f64 {
        self.ball_radial_load_n / self.ball_radial_deflection_m
    }
    /// Secant radial stiffness of the tapered bearing, load / deflection, N/m.
    pub fn tapered_radial_stiffness_n_per_m(&self) -> f64 {
        self.tapered_radial_load_n / self.tapered_radial_deflection_m
    }
    /// Tilt stiffness of a bearing pair of radial stiffness `k_r` each, spread `s`:
    /// `k_r s² / 2`, N·m/rad (a moment `M` loads the two bearings with `±M/s`).
    pub fn ball_pair_tilt_stiffness_nm_per_rad(&self) -> f64 {
        0.5 * self.ball_radial_stiffness_n_per_m() * self.ball_pair_spread_m.powi(2)
    }
    /// Tilt stiffness of the tapered pair, N·m/rad (as [`Self::ball_pair_tilt_stiffness_nm_per_rad`]).
    pub fn tapered_pair_tilt_stiffness_nm_per_rad(&self) -> f64 {
        0.5 * self.tapered_radial_stiffness_n_per_m() * self.tapered_pair_spread_m.powi(2)
    }
}

/// The base on its rubber feet (thesis 2.3: steel plate on seven adjustable rubber feet).
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct FeetParams {
    pub count: usize,
    /// Feet other than the centre one sit on a circle of this radius, m (an ellipse when
    /// [`Self::layout_aspect`] ≠ 1: semi-axes `R a` along x, `R / a` along y).
    pub circle_radius_m: f64,
    /// The ring's aspect `a` (default 1, the circle): ring foot k at angle θ_k sits at
    /// `(R a cos θ_k, R sin θ_k / a)`, 0.2 to 5. An aspect ≠ 1 keeps the layout's mirror planes
    /// (y = 0 always, x = 0 for an even ring such as the thesis's six), so the base's
    /// translations stay uncoupled from its rotation about the vertical,
    /// and makes its rocking stiffness differ about x and y: a second way to split the
    /// 25 / 30 Hz translations besides ring foot 1's factor, one that leaves the rotation's
    /// shape clean but barely splits them (23.3 / 24.0 Hz at 1.6, the y rocking then at 53 Hz:
    /// README "The shape check"). The thesis's seven feet need not be three-fold symmetric;
    /// their layout is not given.
    #[serde(default = "one")]
    pub layout_aspect: f64,
    pub shear_stiffness_n_per_m: f64,
    pub vertical_stiffness_n_per_m: f64,
    /// Stiffness factor (shear and vertical) of ring foot 1, the one on the base's +x axis:
    /// the levelling asymmetry (feet screwed down unequally carry unequal loads and stiffen
    /// unequally). 1 = all feet alike; anything else breaks the three-fold symmetry that keeps
    /// the structure's two translation modes at one frequency.
    pub foot_1_stiffness_factor: f64,
    /// Rubber loss factor η: viscous damping `c = η k / (2π f_ref)` (exact at `f_ref` only), or
    /// a constant η over the relaxation band (`damping_law = "hysteretic"`).
    pub loss_factor: f64,
    /// The frequency at which the stated stiffnesses are the rubber's storage stiffness and, with
    /// the viscous law, at which its damping matches η, Hz.
    pub reference_frequency_hz: f64,
    /// How the rubber's damping is modelled (default: viscous).
    #[serde(default)]
    pub damping_law: FeetDampingLaw,
    /// The hysteretic law's Maxwell branches' relaxation frequencies, Hz, increasing (about a
    /// decade apart: η holds between the first and the last; [`crate::model::rubber`]).
    #[serde(default)]
    pub relaxation_frequencies_hz: Vec<f64>,
}

/// The feet's damping law.
#[derive(Debug, Clone, Copy, Default, Deserialize, serde::Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum FeetDampingLaw {
    /// A dashpot beside each spring, `c = η k / (2π f_ref)`: η at `f_ref` only (η f / f_ref
    /// elsewhere: 3.4 × η at the 85 Hz rocking for a 25 Hz reference).
    #[default]
    Viscous,
    /// A constant loss factor over the relaxation band: a generalised Maxwell series
    /// ([`crate::model::rubber::MaxwellSeries`]), the stated stiffness the storage stiffness at
    /// `f_ref`.
    Hysteretic,
}

impl FeetParams {
    /// The hysteretic law's series (`None` with the viscous law).
    pub fn maxwell(
        &self,
    ) -> Result<Option<crate::model::rubber::MaxwellSeries>, crate::model::rubber::RubberError>
    {
        match self.damping_law {
            FeetDampingLaw::Viscous => Ok(None),
            FeetDampingLaw::Hysteretic => crate::model::rubber::MaxwellSeries::constant_loss(
                self.loss_factor,
                self.reference_frequency_hz,
                &self.relaxation_frequencies_hz,
            )
            .map(Some),
        }
    }
}

fn one() -> f64 {
    1.0
}
