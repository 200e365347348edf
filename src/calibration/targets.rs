//! The targets file of `deltatwin calibrate` (`calibration/targets.toml`): the model file, the
//! named parameters with their bounds, the modal targets (frequency and template shape), and
//! the validation figures that are computed after the fit and never enter the objective.
//!
//! Every number is checked before anything runs; an error names the file and the key
//! (`parameter[2].lower`), what was expected and what was found.

use super::CalibrationError;
use crate::linear::TEMPLATES;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The parsed targets file.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct TargetsFile {
    /// The model file calibrated, relative to the targets file.
    pub model: String,
    /// Where the targets come from (written into the calibrated file's provenance).
    pub source: String,
    /// Modes above this are not paired, Hz.
    pub max_freq_hz: f64,
    /// Number of deterministic starts (the first is the model file's values).
    pub starts: usize,
    /// Relative standard deviation assumed for each target frequency: scales the covariance.
    pub frequency_rel_sd: f64,
    /// Relative standard deviation assumed for each target damping ratio (needed when a target
    /// has one): its residual `ln(ζ / ζ_target)` is weighted by `frequency_rel_sd /
    /// damping_rel_sd`, so that every residual has the same standard deviation.
    #[serde(default)]
    pub damping_rel_sd: Option<f64>,
    /// Relative standard deviation of a MAC floor's reading (needed when a target has
    /// `min_mac`): its hinge residual `max(0, ln(min_mac / MAC))` is weighted by
    /// `frequency_rel_sd / mac_rel_sd`.
    #[serde(default)]
    pub mac_rel_sd: Option<f64>,
    #[serde(rename = "parameter")]
    pub parameters: Vec<ParameterSpec>,
    #[serde(rename = "target")]
    pub targets: Vec<ModeTarget>,
    #[serde(rename = "validation", default)]
    pub validations: Vec<Validation>,
}

/// A named model-file parameter and its bounds (log-scaled: both bounds > 0).
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ParameterSpec {
    /// Dotted key in the model file, e.g. `compliance.feet.circle_radius_m`.
    pub key: String,
    pub lower: f64,
    pub upper: f64,
    /// Why it is free (printed; written beside the calibrated value).
    pub why: String,
}

/// A measured mode: frequency and the template (a [`TEMPLATES`] label) it is paired by.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ModeTarget {
    pub name: String,
    pub template: String,
    pub freq_hz: f64,
    /// The mode's damping ratio, when the thesis gives it (a second residual of this target).
    #[serde(default)]
    pub damping_ratio: Option<f64>,
    /// A floor on the paired mode's [`crate::calibration::objective::template_mac`] (the
    /// thesis's EMA table gives each mode's MAC against the FEM's shape, 0.86–0.99): a hinge
    /// residual, zero at or above the floor, `ln(min_mac / MAC)` below it.
    #[serde(default)]
    pub min_mac: Option<f64>,
    #[serde(default = "one")]
    pub weight: f64,
    /// How the figure is read from the thesis.
    pub note: String,
}

impl TargetsFile {
    /// The weight of a damping residual relative to a frequency residual (1 without damping
    /// targets: unused).
    pub fn damping_weight(&self) -> f64 {
        self.damping_rel_sd
            .map_or(1.0, |sd| self.frequency_rel_sd / sd)
    }

    /// The weight of a MAC floor's residual relative to a frequency residual (1 without MAC
    /// floors: unused).
    pub fn mac_weight(&self) -> f64 {
        self.mac_rel_sd.map_or(1.0, |sd| self.frequency_rel_sd / sd)
    }
}

/// A figure checked after the fit, never fitted: the lowest mode of the machine with its base
/// as given.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Validation {
    pub name: String,
    /// `anchored` or `feet`.
    pub base: String,
    pub freq_hz: f64,
    pub note: String,
}

fn one() -> f64 {
    1.0
}

/// A loaded, checked targets file.
#[derive(Debug, Clone)]
pub struct Targets {
    pub path: PathBuf,
    pub model_path: PathBuf,
    pub file: TargetsFile,
}

impl Targets {
    /// Read and check `path` (the parameter keys are checked against the model later, when it
    /// is read: [`super::calibrate`]).
    pub fn load(path: impl AsRef<Path>) -> Result<Self, CalibrationError> {
        let path = path.as_ref();
        let text = crate::limits::read_text(path, crate::limits::Limit::TomlBytes, "targets file")?;
        Self::parse(path, &text)
    }

    /// Parse and check `text`, read from `path`.
    pub fn parse(path: &Path, text: &str) -> Result<Self, CalibrationError> {
        let path = path.to_path_buf();
        let file: TargetsFile = toml::from_str(text).map_err(|e| CalibrationError::Toml {
            path: path.clone(),
            message: e.to_string().trim_end().to_string(),
        })?;
        check(&path, &file)?;
        let model_path = path.parent().unwrap_or(Path::new(".")).join(&file.model);
        Ok(Self {
            path,
            model_path,
            file,
        })
    }
}

pub(super) fn bad(
    path: &Path,
    key: impl Into<String>,
    found: f64,
    expected: &'static str,
) -> CalibrationError {
    CalibrationError::Bad {
        path: path.to_path_buf(),
        key: key.into(),
        found,
        expected,
    }
}

/// `v` must be finite and > 0, or the error names `key`.
pub(super) fn positive(path: &Path, key: String, v: f64) -> Result<(), CalibrationError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(bad(path, key, v, "finite and > 0"))
    }
}

/// The `[[parameter]]` entries of either stage: 1 to `max` (`count` says so in an error),
/// bounds finite, > 0 and ordered, keys unique.
pub(super) fn check_parameters(
    path: &Path,
    parameters: &[ParameterSpec],
    (max, count): (usize, &'static str),
) -> Result<(), CalibrationError> {
    let positive = |key: String, v: f64| positive(path, key, v);
    if parameters.is_empty() || parameters.len() > max {
        return Err(CalibrationError::Bad {
            path: path.to_path_buf(),
            key: "parameter".into(),
            found: parameters.len() as f64,
            expected: count,
        });
    }
    for (i, p) in parameters.iter().enumerate() {
        positive(format!("parameter[{i}].lower ({})", p.key), p.lower)?;
        positive(format!("parameter[{i}].upper ({})", p.key), p.upper)?;
        if p.upper <= p.lower {
            return Err(bad(
                path,
                format!("parameter[{i}].upper ({})", p.key),
                p.upper,
                "greater than lower",
            ));
        }
        if parameters[..i].iter().any(|q| q.key == p.key) {
            return Err(CalibrationError::Duplicate {
                path: path.to_path_buf(),
                key: format!("parameter[{i}].key"),
                name: p.key.clone(),
            });
        }
    }
    Ok(())
}

fn check(path: &Path, f: &TargetsFile) -> Result<(), CalibrationError> {
    let positive = |key: String, v: f64| positive(path, key, v);
    positive("max_freq_hz".into(), f.max_freq_hz)?;
    positive("frequency_rel_sd".into(), f.frequency_rel_sd)?;
    if !(1..=64).contains(&f.starts) {
        return Err(bad(path, "starts", f.starts as f64, "1 to 64"));
    }
    check_parameters(path, &f.parameters, (32, "1 to 32 [[parameter]] entries"))?;
    if f.targets.is_empty() || f.targets.len() > 64 {
        return Err(bad(
            path,
            "target",
            f.targets.len() as f64,
            "1 to 64 [[target]] entries",
        ));
    }
    // A residual's standard deviation: checked when given, required when a target uses it.
    let sd = |key: &'static str, value: Option<f64>, used: bool, why: &'static str| match value {
        Some(v) => positive(key.into(), v),
        None if used => Err(CalibrationError::Missing {
            path: path.to_path_buf(),
            key: key.into(),
            why,
        }),
        None => Ok(()),
    };
    sd(
        "damping_rel_sd",
        f.damping_rel_sd,
        f.targets.iter().any(|t| t.damping_ratio.is_some()),
        "a target has damping_ratio: the relative standard deviation of its reading (finite and > 0)",
    )?;
    sd(
        "mac_rel_sd",
        f.mac_rel_sd,
        f.targets.iter().any(|t| t.min_mac.is_some()),
        "a target has min_mac: the relative standard deviation of a MAC reading (finite and > 0)",
    )?;
    for (i, t) in f.targets.iter().enumerate() {
        if let Some(m) = t.min_mac
            && !(m.is_finite() && m > 0.0 && m <= 1.0)
        {
            return Err(bad(
                path,
                format!("target[{i}].min_mac ({})", t.name),
                m,
                "between 0 (exclusive) and 1",
            ));
        }
        positive(format!("target[{i}].freq_hz ({})", t.name), t.freq_hz)?;
        if let Some(z) = t.damping_ratio
            && !(z.is_finite() && z > 0.0 && z < 1.0)
        {
            return Err(bad(
                path,
                format!("target[{i}].damping_ratio ({})", t.name),
                z,
                "between 0 and 1 (exclusive)",
            ));
        }
        positive(format!("target[{i}].weight ({})", t.name), t.weight)?;
        if !TEMPLATES
            .iter()
            .any(|(n, c)| *n == t.template && !c.is_empty())
        {
            return Err(CalibrationError::UnknownTemplate {
                path: path.to_path_buf(),
                key: format!("target[{i}].template"),
                name: t.template.clone(),
            });
        }
    }
    for (i, v) in f.validations.iter().enumerate() {
        positive(format!("validation[{i}].freq_hz ({})", v.name), v.freq_hz)?;
        if v.base != "anchored" && v.base != "feet" {
            return Err(CalibrationError::UnknownBase {
                path: path.to_path_buf(),
                key: format!("validation[{i}].base"),
                name: v.base.clone(),
            });
        }
    }
    Ok(())
}
