//! The scenario file's schema (serde, unknown keys refused): what a scenario may say, with each
//! key's unit and default. Validation is [`super::validate`]'s.

use super::*;
use serde::{Deserialize, Serialize};

/// A whole scenario file.
#[derive(Debug, Clone, Serialize)]
pub struct Scenario {
    pub scenario: Meta,
    pub machine: MachineSpec,
    pub payload: Payload,
    pub excitation: Excitation,
    pub compensation: Compensation,
    pub sensors: Sensors,
    pub analysis: Analysis,
    pub output: Output,
}

/// The file as parsed for one excitation type `E`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawScenario<E> {
    scenario: Meta,
    machine: MachineSpec,
    #[serde(default)]
    payload: Payload,
    excitation: E,
    #[serde(default)]
    compensation: Compensation,
    #[serde(default)]
    sensors: Sensors,
    #[serde(default)]
    analysis: Analysis,
    #[serde(default)]
    output: Output,
}

impl<E> RawScenario<E> {
    pub(super) fn into_scenario(self, f: impl FnOnce(E) -> Excitation) -> Scenario {
        Scenario {
            scenario: self.scenario,
            machine: self.machine,
            payload: self.payload,
            excitation: f(self.excitation),
            compensation: self.compensation,
            sensors: self.sensors,
            analysis: self.analysis,
            output: self.output,
        }
    }
}

/// Name, provenance and seed.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Meta {
    /// Short identifier, used for output names.
    pub name: String,
    #[serde(default)]
    pub description: String,
    /// Thesis section, tables and figures the scenario replays.
    #[serde(default)]
    pub thesis: String,
    /// RNG seed: the same scenario and seed give bit-identical results.
    pub seed: u64,
}

/// The machine and its what-if overrides.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MachineSpec {
    /// Parameter file, relative to the scenario file.
    pub model: PathBuf,
    /// Which simulator runs the scenario (`deltatwin run --plant` overrides it).
    #[serde(default)]
    pub plant: PlantKind,
    #[serde(default)]
    pub overrides: Overrides,
    /// Numbers of the parameter file replaced for this scenario, by their dotted keys in that
    /// file (`"compliance.link.twist_stiffness_nm_per_rad" = 7.0e4`): what a study varies when
    /// it spreads calibrated parameters. Each key must name a number of the file (checked when
    /// the machine is built); the machine is then checked like any loaded one.
    #[serde(default, skip_serializing_if = "std::collections::BTreeMap::is_empty")]
    pub parameters: std::collections::BTreeMap<String, f64>,
}

/// The simulator behind a run.
#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum PlantKind {
    /// The rapier twin (the compliant machine unless `overrides.rigid = true`).
    #[default]
    Rapier,
    /// The compliant machine's linear model, discretised exactly (no friction; no standing or
    /// feet payload; not the rigid machine, not the 2.2 design-force study).
    Linear,
}

impl PlantKind {
    /// The name as written in scenario files.
    pub fn name(self) -> &'static str {
        match self {
            PlantKind::Rapier => "rapier",
            PlantKind::Linear => "linear",
        }
    }
}

/// Variant overrides (what-if studies, thesis 2.3 and 3.1.3).
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Overrides {
    /// `true`: the ideal rigid machine of the 2.2 design model (no compliance, ideal
    /// actuators). Unset or `false`: the calibrated compliant machine, the default.
    pub rigid: Option<bool>,
    /// Platform + wedges mass, kg (thesis: 16.8 kg milled; 2.4 kg sandwich platform).
    pub platform_mass_kg: Option<f64>,
    /// Multiplies the rail/slider bushing stiffness (thesis: "stiffer rails").
    pub rail_stiffness_factor: Option<f64>,
    /// Multiplies the ball-screw axial stiffness.
    pub screw_stiffness_factor: Option<f64>,
    /// Base bolted to the ground instead of standing on its rubber feet (thesis 3.1: 25 → 34 Hz).
    pub anchored_base: Option<bool>,
    /// Friction level per slider, N: replaces the servo section's `coulomb_friction_n`. With a
    /// pre-sliding range in the section it is a Dahl element's level and the range is kept, so
    /// the pre-sliding stiffness `level / range` scales with it.
    pub coulomb_friction_n: Option<f64>,
    /// Multiplies the mass and inertia of the links and their cardan crosses (and the links'
    /// twist inertia): thesis 3.1.3, "lightening links/cardan parts".
    pub link_mass_factor: Option<f64>,
}

impl Overrides {
    /// Whether the scenario runs the compliant machine (the calibrated twin: rails, screws,
    /// links, cardans, rubber feet, servo with friction): the default; `rigid = true` asks for
    /// the 2.2 design model.
    pub fn compliant(&self) -> bool {
        self.rigid != Some(true)
    }
}

/// What stands on the platform.
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Payload {
    /// Nothing.
    #[default]
    None,
    /// A rigid mass with its centre of mass above the platform centre.
    Rigid { mass_kg: f64, com_height_m: f64 },
    /// Matsumoto–Griffin 2-DOF standing body (whole body, both feet).
    Standing { mass_kg: f64 },
    /// Two 7-DOF foot-ankle models (Ch. IV), each carrying half the body.
    TwoFeet {
        mass_kg: f64,
        /// Parameter file of the foot-ankle model, relative to the scenario file.
        #[serde(default = "default_foot_params")]
        params: PathBuf,
        /// Parameter set name in that file (e.g. "table25").
        #[serde(default = "default_foot_set")]
        set: String,
    },
}

fn default_foot_params() -> PathBuf {
    PathBuf::from("../models/foot_ankle.toml")
}
fn default_foot_set() -> String {
    "table25".into()
}

/// A machine axis (the platform axes of [`crate::signal`]).
pub use crate::signal::Axis;

/// The target platform acceleration. In the file, `excitation.kind` selects the variant; the
/// variant's own struct is then parsed directly (not through serde's buffered internal tagging),
/// so that a wrong value is reported with its key, line and column.
#[derive(Debug, Clone, Serialize, PartialEq)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Excitation {
    Multisine(MultisineSpec),
    DesignSets(DesignSetsSpec),
    WhiteNoise(WhiteNoiseSpec),
    Sine(SineSpec),
    SteppedSine(SteppedSineSpec),
}

/// Names accepted for `excitation.kind`.
pub const EXCITATION_KINDS: [&str; 5] = [
    "multisine",
    "design_sets",
    "white_noise",
    "sine",
    "stepped_sine",
];

/// Pseudo-random multisine of 2.2 / 3.2.1: equal amplitudes, random phases, Δf = 1/period.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MultisineSpec {
    /// The `excitation.kind` tag as written. [`Scenario::parse`] picks this struct by the tag
    /// and then parses the whole text into it (for line and column in errors), so the struct
    /// must accept the key under `deny_unknown_fields`; its value is not read again.
    #[serde(skip_serializing, default)]
    pub kind: String,
    pub axes: Vec<Axis>,
    #[serde(deserialize_with = "crate::exact_arrays::array")]
    pub band_hz: [f64; 2],
    pub duration_s: f64,
    /// RMS per driven axis, m/s² (the thesis scales each signal to its target RMS).
    pub rms_mps2: f64,
    /// Period of the multisine (frequency step 1/period), s; defaults to the duration.
    pub period_s: Option<f64>,
    /// Schroeder phases instead of random ones.
    #[serde(default)]
    pub schroeder: bool,
}

/// The 25-set design-force study of 2.2 (2 s, 0.5–30 Hz, 10 m/s²/N per harmonic, vertical ×1.5).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct DesignSetsSpec {
    /// The `excitation.kind` tag as written. [`Scenario::parse`] picks this struct by the tag
    /// and then parses the whole text into it (for line and column in errors), so the struct
    /// must accept the key under `deny_unknown_fields`; its value is not read again.
    #[serde(skip_serializing, default)]
    pub kind: String,
    #[serde(default = "default_sets")]
    pub sets: usize,
}

/// Band-limited white noise (drive FRF identification, Fig. 46).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct WhiteNoiseSpec {
    /// The `excitation.kind` tag as written. [`Scenario::parse`] picks this struct by the tag
    /// and then parses the whole text into it (for line and column in errors), so the struct
    /// must accept the key under `deny_unknown_fields`; its value is not read again.
    #[serde(skip_serializing, default)]
    pub kind: String,
    pub axes: Vec<Axis>,
    #[serde(deserialize_with = "crate::exact_arrays::array")]
    pub band_hz: [f64; 2],
    pub duration_s: f64,
    pub rms_mps2: f64,
}

/// One sine per run, one axis at a time (3.2.2a).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SineSpec {
    /// The `excitation.kind` tag as written. [`Scenario::parse`] picks this struct by the tag
    /// and then parses the whole text into it (for line and column in errors), so the struct
    /// must accept the key under `deny_unknown_fields`; its value is not read again.
    #[serde(skip_serializing, default)]
    pub kind: String,
    pub axes: Vec<Axis>,
    pub freq_hz: Vec<f64>,
    pub rms_mps2: f64,
    pub duration_s: f64,
}

/// Stepped sine, one axis at a time (3.2.2b), with low-frequency amplitude reductions.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SteppedSineSpec {
    /// The `excitation.kind` tag as written. [`Scenario::parse`] picks this struct by the tag
    /// and then parses the whole text into it (for line and column in errors), so the struct
    /// must accept the key under `deny_unknown_fields`; its value is not read again.
    #[serde(skip_serializing, default)]
    pub kind: String,
    pub axes: Vec<Axis>,
    pub freq_from_hz: f64,
    pub freq_to_hz: f64,
    pub freq_step_hz: f64,
    /// Amplitude (peak; the thesis's "amplitude" of 3.2.2b), m/s².
    pub amplitude_mps2: f64,
    /// `[freq_hz, amplitude_mps2]` pairs that cap the amplitude at low frequency.
    #[serde(default, deserialize_with = "crate::exact_arrays::vec_of_arrays")]
    pub reductions: Vec<[f64; 2]>,
    /// Settling time before measuring, s.
    pub settle_s: f64,
    /// Measured duration per step (thesis: 4 s in four 1 s segments), s.
    pub measure_s: f64,
}

fn default_sets() -> usize {
    25
}

/// Drive compensation (what the lab controller does with the drive FRF).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Compensation {
    pub mode: CompensationMode,
    /// Spectrum-error iterations after the first inverse.
    #[serde(default = "default_iterations")]
    pub iterations: usize,
    /// Tikhonov regularisation of the inverse, relative to |H|² (dimensionless).
    #[serde(default = "default_regularisation")]
    pub regularisation: f64,
    /// Identification run: white noise duration, s.
    #[serde(default = "default_ident_duration")]
    pub identification_s: f64,
}

impl Default for Compensation {
    fn default() -> Self {
        Self {
            mode: CompensationMode::None,
            iterations: default_iterations(),
            regularisation: default_regularisation(),
            identification_s: default_ident_duration(),
        }
    }
}

fn default_iterations() -> usize {
    2
}
fn default_regularisation() -> f64 {
    1e-3
}
fn default_ident_duration() -> f64 {
    60.0
}

/// How the drive signal is pre-filtered.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CompensationMode {
    None,
    /// Per axis (what the thesis's controller did).
    PerAxis,
    /// 3×3 inverse, which also attacks the crosstalk.
    Mimo,
}

/// Output channels.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Sensors {
    /// Lab output rate, Hz (the thesis's controller: 1024 Hz; EMA: 2048 Hz).
    #[serde(default = "default_rate")]
    pub rate_hz: f64,
    /// Single-axis accelerometers at the platform edges (3.2.2a).
    #[serde(default)]
    pub edge_accelerometers: bool,
}

impl Default for Sensors {
    fn default() -> Self {
        Self {
            rate_hz: default_rate(),
            edge_accelerometers: false,
        }
    }
}

fn default_rate() -> f64 {
    1024.0
}

/// Which analyses run, with their settings.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Analysis {
    /// Segment length for averaged spectra, s (thesis: 1 s, Hann, no overlap).
    #[serde(default = "default_segment")]
    pub segment_s: f64,
    /// Band in which the spectrum is compared with the reference, Hz.
    #[serde(default, deserialize_with = "crate::exact_arrays::option_array")]
    pub band_hz: Option<[f64; 2]>,
    /// ±tolerance of the spectrum modulus, dB (thesis: 3 dB).
    #[serde(default = "default_tol")]
    pub tolerance_db: f64,
    /// Harmonic orders to extract for sine tests (thesis: 1X–4X).
    #[serde(default = "default_harmonics")]
    pub harmonics: usize,
    /// Window of the averaged spectra (thesis: Hann). For a multisine whose period equals the
    /// segment, `rectangular` reads each line exactly; Hann then mixes neighbouring lines.
    #[serde(default)]
    pub window: SpectrumWindow,
}

/// Window of the averaged spectra.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SpectrumWindow {
    #[default]
    Hann,
    Rectangular,
}

impl Default for Analysis {
    fn default() -> Self {
        Self {
            segment_s: default_segment(),
            band_hz: None,
            tolerance_db: default_tol(),
            harmonics: default_harmonics(),
            window: SpectrumWindow::default(),
        }
    }
}

fn default_segment() -> f64 {
    1.0
}
fn default_tol() -> f64 {
    3.0
}
fn default_harmonics() -> usize {
    4
}

/// Where results go.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Output {
    /// Report directory, relative to the current directory (default `out/<name>`).
    pub dir: Option<PathBuf>,
    /// Write a Rerun recording.
    #[serde(default = "yes")]
    pub rrd: bool,
    /// Write PNG plots.
    #[serde(default = "yes")]
    pub plots: bool,
}

impl Default for Output {
    fn default() -> Self {
        Self {
            dir: None,
            rrd: true,
            plots: true,
        }
    }
}

fn yes() -> bool {
    true
}
