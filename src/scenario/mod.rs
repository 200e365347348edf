//! Scenario files: the schema of a test run (TOML, serde) and its validation.
//!
//! Owns what a scenario may say and the messages for what it may not. May use serde/toml and the
//! [`crate::model`] loader (to resolve the machine and check limits); knows nothing of rapier or
//! rerun. The runner that executes a scenario lives in [`crate::study`]'s sibling
//! `crate::scenario::run` when the simulator is present.
//!
//! A scenario says: which machine (model file + variant overrides), which payload, which
//! excitation (thesis recipes of 2.2, 3.1, 3.2), whether and how the drive is compensated, the
//! sensors' output rate, which analyses to run, and where the outputs go. Unknown keys are refused
//! with their line and column; every semantic check names the key, the value and what was
//! expected; nothing is simulated before the whole file is valid. A scenario fixes its seed.
//!
//! Paths in a scenario are relative to the scenario file.

pub mod run;

use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use thiserror::Error;

/// Errors of scenario loading and validation. Each names the file.
#[derive(Debug, Error)]
pub enum ScenarioError {
    #[error("cannot read {path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path}: {message}")]
    Parse { path: PathBuf, message: String },
    #[error("{path}: `{key}` = {found}: expected {expected}")]
    Invalid {
        path: PathBuf,
        key: String,
        found: String,
        expected: String,
    },
}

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
struct RawScenario<E> {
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
    fn into_scenario(self, f: impl FnOnce(E) -> Excitation) -> Scenario {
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
    #[serde(default)]
    pub overrides: Overrides,
}

/// Variant overrides (what-if studies, thesis 2.3 and 3.1.3).
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Overrides {
    /// Ideal rigid machine of the 2.2 design model (no compliance, ideal actuators).
    pub rigid: Option<bool>,
    /// Platform + wedges mass, kg (thesis: 16.8 kg milled; 2.4 kg sandwich platform).
    pub platform_mass_kg: Option<f64>,
    /// Multiplies the rail/slider bushing stiffness (thesis: "stiffer rails").
    pub rail_stiffness_factor: Option<f64>,
    /// Multiplies the ball-screw axial stiffness.
    pub screw_stiffness_factor: Option<f64>,
    /// Base bolted to the ground instead of standing on its rubber feet (thesis 3.1: 25 → 34 Hz).
    pub anchored_base: Option<bool>,
    /// Coulomb friction force per slider, N.
    pub coulomb_friction_n: Option<f64>,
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
    #[serde(default)]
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

/// A scenario with its file's location, validated.
#[derive(Debug, Clone)]
pub struct LoadedScenario {
    pub path: PathBuf,
    pub scenario: Scenario,
}

struct V<'a> {
    path: &'a Path,
}

impl V<'_> {
    fn err(&self, key: &str, found: impl std::fmt::Display, expected: &str) -> ScenarioError {
        ScenarioError::Invalid {
            path: self.path.to_path_buf(),
            key: key.to_string(),
            found: found.to_string(),
            expected: expected.to_string(),
        }
    }
    fn positive(&self, key: &str, v: f64) -> Result<(), ScenarioError> {
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(self.err(key, v, "a finite number > 0"))
        }
    }
    fn non_negative(&self, key: &str, v: f64) -> Result<(), ScenarioError> {
        if v.is_finite() && v >= 0.0 {
            Ok(())
        } else {
            Err(self.err(key, v, "a finite number ≥ 0"))
        }
    }
    fn band(&self, key: &str, b: [f64; 2], nyquist_hz: f64) -> Result<(), ScenarioError> {
        let shown = format!("[{}, {}]", b[0], b[1]);
        if !(b[0].is_finite() && b[1].is_finite()) || b[0] < 0.0 || b[1] <= b[0] {
            return Err(self.err(key, shown, "[low, high] with 0 ≤ low < high, in Hz"));
        }
        if b[1] >= nyquist_hz {
            return Err(self.err(
                key,
                shown,
                &format!("a band below the output Nyquist frequency {nyquist_hz} Hz (sensors.rate_hz / 2)"),
            ));
        }
        Ok(())
    }
    /// `duration_s · rate_hz` must be a whole number of at least `min` samples.
    fn whole_samples(
        &self,
        key: &str,
        duration_s: f64,
        rate_hz: f64,
        min: f64,
    ) -> Result<(), ScenarioError> {
        let n = duration_s * rate_hz;
        if (n - n.round()).abs() > 1e-9 * n.max(1.0) || n.round() < min {
            return Err(self.err(
                key,
                duration_s,
                &format!("a whole number (≥ {min}) of samples at sensors.rate_hz = {rate_hz} Hz"),
            ));
        }
        Ok(())
    }
    fn whole_hz(&self, key: &str, f: f64) -> Result<(), ScenarioError> {
        if (f - f.round()).abs() > 1e-9 {
            return Err(self.err(
                key,
                f,
                "a whole number of Hz (sine tests run in 1 s periods)",
            ));
        }
        Ok(())
    }
    fn axes(&self, key: &str, a: &[Axis]) -> Result<(), ScenarioError> {
        if a.is_empty() {
            return Err(self.err(key, "[]", "at least one of \"x\", \"y\", \"z\""));
        }
        let mut s = a.to_vec();
        s.sort();
        s.dedup();
        if s.len() != a.len() {
            return Err(self.err(key, format!("{a:?}"), "each axis at most once"));
        }
        Ok(())
    }
}

impl Scenario {
    /// Parse and validate a scenario file.
    pub fn load(path: impl AsRef<Path>) -> Result<LoadedScenario, ScenarioError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let scenario = Self::parse(&text, path)?;
        Ok(LoadedScenario {
            path: path.to_path_buf(),
            scenario,
        })
    }

    /// Parse and validate scenario text (`path` is used in messages).
    pub fn parse(text: &str, path: &Path) -> Result<Self, ScenarioError> {
        let perr = |e: toml::de::Error| ScenarioError::Parse {
            path: path.to_path_buf(),
            message: e.to_string().trim_end().to_string(),
        };
        let table: toml::Table = toml::from_str(text).map_err(perr)?;
        let kind_value = table.get("excitation").and_then(|e| e.get("kind"));
        let kind = kind_value.and_then(|k| k.as_str()).map(str::to_owned);
        let s = match kind.as_deref() {
            Some("multisine") => toml::from_str::<RawScenario<MultisineSpec>>(text)
                .map_err(perr)?
                .into_scenario(Excitation::Multisine),
            Some("design_sets") => toml::from_str::<RawScenario<DesignSetsSpec>>(text)
                .map_err(perr)?
                .into_scenario(Excitation::DesignSets),
            Some("white_noise") => toml::from_str::<RawScenario<WhiteNoiseSpec>>(text)
                .map_err(perr)?
                .into_scenario(Excitation::WhiteNoise),
            Some("sine") => toml::from_str::<RawScenario<SineSpec>>(text)
                .map_err(perr)?
                .into_scenario(Excitation::Sine),
            Some("stepped_sine") => toml::from_str::<RawScenario<SteppedSineSpec>>(text)
                .map_err(perr)?
                .into_scenario(Excitation::SteppedSine),
            other => {
                return Err(ScenarioError::Invalid {
                    path: path.to_path_buf(),
                    key: "excitation.kind".into(),
                    found: match (other, kind_value) {
                        (Some(k), _) => format!("{k:?}"),
                        // Not a string (e.g. `kind = 3`): show what was written.
                        (None, Some(v)) => v.to_string(),
                        (None, None) => "nothing".into(),
                    },
                    expected: format!("one of {}", EXCITATION_KINDS.join(", ")),
                });
            }
        };
        s.validate(path)?;
        Ok(s)
    }

    /// Semantic checks: every number in range, bands under the Nyquist frequency.
    pub fn validate(&self, path: &Path) -> Result<(), ScenarioError> {
        let v = V { path };
        if self.scenario.name.trim().is_empty()
            || !self
                .scenario
                .name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
        {
            return Err(v.err(
                "scenario.name",
                format!("{:?}", self.scenario.name),
                "a non-empty name of letters, digits, '_' or '-'",
            ));
        }
        v.positive("sensors.rate_hz", self.sensors.rate_hz)?;
        let nyq = 0.5 * self.sensors.rate_hz;
        let o = &self.machine.overrides;
        if let Some(m) = o.platform_mass_kg {
            v.positive("machine.overrides.platform_mass_kg", m)?;
        }
        if let Some(f) = o.rail_stiffness_factor {
            v.positive("machine.overrides.rail_stiffness_factor", f)?;
        }
        if let Some(f) = o.screw_stiffness_factor {
            v.positive("machine.overrides.screw_stiffness_factor", f)?;
        }
        if let Some(f) = o.coulomb_friction_n {
            v.non_negative("machine.overrides.coulomb_friction_n", f)?;
        }
        match &self.payload {
            Payload::None => {}
            Payload::Rigid {
                mass_kg,
                com_height_m,
            } => {
                v.positive("payload.mass_kg", *mass_kg)?;
                v.non_negative("payload.com_height_m", *com_height_m)?;
            }
            Payload::Standing { mass_kg } | Payload::TwoFeet { mass_kg, .. } => {
                v.positive("payload.mass_kg", *mass_kg)?;
            }
        }
        match &self.excitation {
            Excitation::Multisine(MultisineSpec {
                axes,
                band_hz,
                duration_s,
                rms_mps2,
                period_s,
                ..
            }) => {
                v.axes("excitation.axes", axes)?;
                v.positive("excitation.duration_s", *duration_s)?;
                v.positive("excitation.rms_mps2", *rms_mps2)?;
                v.band("excitation.band_hz", *band_hz, nyq)?;
                if let Some(p) = period_s {
                    v.positive("excitation.period_s", *p)?;
                    v.whole_samples("excitation.period_s", *p, self.sensors.rate_hz, 2.0)?;
                    let n = duration_s / p;
                    if (n - n.round()).abs() > 1e-9 || n.round() < 1.0 {
                        return Err(v.err(
                            "excitation.period_s",
                            p,
                            "a period that divides excitation.duration_s into whole periods",
                        ));
                    }
                    if band_hz[0] > 0.0 && band_hz[0] * p < 1.0 - 1e-9 {
                        return Err(v.err(
                            "excitation.band_hz",
                            format!("[{}, {}]", band_hz[0], band_hz[1]),
                            &format!("a lower edge ≥ 1/period = {} Hz", 1.0 / p),
                        ));
                    }
                }
            }
            Excitation::DesignSets(DesignSetsSpec { sets, .. }) => {
                if *sets == 0 {
                    return Err(v.err("excitation.sets", sets, "at least 1"));
                }
            }
            Excitation::WhiteNoise(WhiteNoiseSpec {
                axes,
                band_hz,
                duration_s,
                rms_mps2,
                ..
            }) => {
                v.axes("excitation.axes", axes)?;
                v.positive("excitation.duration_s", *duration_s)?;
                v.positive("excitation.rms_mps2", *rms_mps2)?;
                v.band("excitation.band_hz", *band_hz, nyq)?;
            }
            Excitation::Sine(SineSpec {
                axes,
                freq_hz,
                rms_mps2,
                duration_s,
                ..
            }) => {
                v.axes("excitation.axes", axes)?;
                if freq_hz.is_empty() {
                    return Err(v.err("excitation.freq_hz", "[]", "at least one frequency"));
                }
                v.whole_samples("sensors.rate_hz", 1.0, self.sensors.rate_hz, 2.0)?;
                for (k, f) in freq_hz.iter().enumerate() {
                    let key = format!("excitation.freq_hz[{k}]");
                    v.positive(&key, *f)?;
                    v.whole_hz(&key, *f)?;
                    if *f >= nyq {
                        return Err(v.err(
                            &key,
                            f,
                            &format!("below the output Nyquist frequency {nyq} Hz"),
                        ));
                    }
                }
                v.positive("excitation.rms_mps2", *rms_mps2)?;
                v.positive("excitation.duration_s", *duration_s)?;
            }
            Excitation::SteppedSine(SteppedSineSpec {
                axes,
                freq_from_hz,
                freq_to_hz,
                freq_step_hz,
                amplitude_mps2,
                reductions,
                settle_s,
                measure_s,
                ..
            }) => {
                v.axes("excitation.axes", axes)?;
                v.positive("excitation.freq_from_hz", *freq_from_hz)?;
                v.positive("excitation.freq_step_hz", *freq_step_hz)?;
                v.whole_hz("excitation.freq_from_hz", *freq_from_hz)?;
                v.whole_hz("excitation.freq_step_hz", *freq_step_hz)?;
                v.whole_samples("sensors.rate_hz", 1.0, self.sensors.rate_hz, 2.0)?;
                v.positive("excitation.amplitude_mps2", *amplitude_mps2)?;
                v.non_negative("excitation.settle_s", *settle_s)?;
                v.positive("excitation.measure_s", *measure_s)?;
                if !(freq_to_hz.is_finite() && freq_to_hz >= freq_from_hz) {
                    return Err(v.err(
                        "excitation.freq_to_hz",
                        freq_to_hz,
                        "≥ excitation.freq_from_hz",
                    ));
                }
                if freq_to_hz * (1.0 + self.analysis.harmonics as f64) >= nyq {
                    // The highest harmonic analysed must stay below Nyquist.
                    return Err(v.err(
                        "excitation.freq_to_hz",
                        freq_to_hz,
                        &format!(
                            "a top frequency whose {}th harmonic stays below the output Nyquist frequency {nyq} Hz",
                            self.analysis.harmonics
                        ),
                    ));
                }
                for (k, r) in reductions.iter().enumerate() {
                    v.positive(&format!("excitation.reductions[{k}][0]"), r[0])?;
                    v.positive(&format!("excitation.reductions[{k}][1]"), r[1])?;
                }
            }
        }
        if self.compensation.mode != CompensationMode::None {
            v.positive(
                "compensation.regularisation",
                self.compensation.regularisation,
            )?;
            v.positive(
                "compensation.identification_s",
                self.compensation.identification_s,
            )?;
            if let Excitation::Multisine(m) = &self.excitation {
                // The 3×3 H1 averages one multisine period per segment: it needs several.
                let period = m.period_s.unwrap_or(m.duration_s);
                if self.compensation.identification_s < 8.0 * period {
                    return Err(v.err(
                        "compensation.identification_s",
                        self.compensation.identification_s,
                        &format!(
                            "≥ 8 multisine periods ({} s): identification averages one period per segment",
                            8.0 * period
                        ),
                    ));
                }
            }
        }
        v.positive("analysis.segment_s", self.analysis.segment_s)?;
        v.whole_samples(
            "analysis.segment_s",
            self.analysis.segment_s,
            self.sensors.rate_hz,
            2.0,
        )?;
        v.positive("analysis.tolerance_db", self.analysis.tolerance_db)?;
        if let Some(b) = self.analysis.band_hz {
            v.band("analysis.band_hz", b, nyq)?;
        }
        if self.analysis.harmonics == 0 {
            return Err(v.err("analysis.harmonics", 0, "at least 1"));
        }
        Ok(())
    }
}

impl LoadedScenario {
    /// Resolve a path written in the scenario relative to the scenario file.
    pub fn resolve(&self, p: &Path) -> PathBuf {
        if p.is_absolute() {
            p.to_path_buf()
        } else {
            self.path.parent().unwrap_or(Path::new(".")).join(p)
        }
    }

    /// The report directory.
    pub fn output_dir(&self) -> PathBuf {
        self.scenario
            .output
            .dir
            .clone()
            .unwrap_or_else(|| PathBuf::from("out").join(&self.scenario.scenario.name))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = r#"
[scenario]
name = "pr3"
seed = 7
[machine]
model = "../models/delta_shaker.toml"
[excitation]
kind = "multisine"
axes = ["x", "y", "z"]
band_hz = [1.0, 100.0]
duration_s = 120.0
rms_mps2 = 1.0
period_s = 1.0
"#;

    fn parse(t: &str) -> Result<Scenario, ScenarioError> {
        Scenario::parse(t, Path::new("s.toml"))
    }

    #[test]
    fn a_good_scenario_parses_with_defaults() {
        let s = parse(GOOD).unwrap();
        assert_eq!(s.sensors.rate_hz, 1024.0);
        assert_eq!(s.payload, Payload::None);
        assert_eq!(s.compensation.mode, CompensationMode::None);
    }

    #[test]
    fn regression_unknown_key_is_refused_with_line_and_column() {
        let e = parse(&GOOD.replace("rms_mps2 = 1.0", "rms_mps = 1.0")).unwrap_err();
        let m = e.to_string();
        assert!(m.contains("rms_mps") && m.contains("line"), "{m}");
    }

    #[test]
    fn regression_wrong_type_is_refused() {
        let e = parse(&GOOD.replace("duration_s = 120.0", "duration_s = \"long\"")).unwrap_err();
        assert!(e.to_string().contains("duration_s"), "{e}");
    }

    #[test]
    fn regression_negative_duration_is_refused_with_key_and_value() {
        let e = parse(&GOOD.replace("duration_s = 120.0", "duration_s = -1.0")).unwrap_err();
        let m = e.to_string();
        assert!(
            m.contains("excitation.duration_s") && m.contains("-1"),
            "{m}"
        );
    }

    #[test]
    fn regression_band_above_nyquist_is_refused() {
        let e = parse(&GOOD.replace("[1.0, 100.0]", "[1.0, 600.0]")).unwrap_err();
        let m = e.to_string();
        assert!(m.contains("excitation.band_hz") && m.contains("512"), "{m}");
    }

    #[test]
    fn regression_fractional_segment_is_refused_before_running() {
        let e = parse(&format!("{GOOD}[analysis]\nsegment_s = 0.0001\n")).unwrap_err();
        assert!(e.to_string().contains("analysis.segment_s"), "{e}");
    }

    #[test]
    fn regression_identification_needs_several_periods() {
        let t = GOOD.replace("period_s = 1.0", "period_s = 30.0")
            + "[compensation]\nmode = \"per_axis\"\nidentification_s = 60.0\n";
        let e = parse(&t).unwrap_err();
        assert!(
            e.to_string().contains("compensation.identification_s"),
            "{e}"
        );
    }

    #[test]
    fn regression_non_integer_sine_frequency_is_refused() {
        let t = r#"
[scenario]
name = "s"
seed = 1
[machine]
model = "m.toml"
[excitation]
kind = "sine"
axes = ["x"]
freq_hz = [12.5]
rms_mps2 = 1.0
duration_s = 4.0
"#;
        let e = parse(t).unwrap_err();
        assert!(e.to_string().contains("excitation.freq_hz[0]"), "{e}");
    }

    #[test]
    fn period_must_divide_the_duration() {
        let e = parse(&GOOD.replace("period_s = 1.0", "period_s = 0.7")).unwrap_err();
        assert!(e.to_string().contains("excitation.period_s"), "{e}");
    }
}
