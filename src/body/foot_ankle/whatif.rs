//! The insole what-if scenario file (thesis 4.5), e.g. `scenarios/whatif/insole_foot.toml`: which
//! foot parameter set, which insole (series k, c under e, f, g) and which frequency sweep.
//! Kept small so that the future scenario runner can read the same file.
//!
//! ```toml
//! [foot]
//! params = "../models/foot_ankle.toml"  # optional; relative to the scenario file; default built in
//! set = "table25"
//! convention = "subtracted-ankle"       # optional, default the same
//! [insole]
//! stiffness_n_per_m = 1.0e5
//! damping_n_s_per_m = 50.0
//! [sweep]                               # optional, default 1..100 Hz step 1
//! fmin_hz = 1.0
//! fmax_hz = 100.0
//! step_hz = 1.0
//! ```

use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

use super::{Insole, RelativeAngleConvention};

/// Errors of reading a what-if file.
#[derive(Debug, thiserror::Error)]
pub enum WhatIfError {
    #[error(transparent)]
    File(#[from] crate::limits::InputFileError),
    #[error("{file} is not a valid insole what-if file: {message}")]
    Parse { file: String, message: String },
    #[error("{file}: `{key}` = {value} is invalid: {reason}")]
    Invalid {
        file: String,
        key: &'static str,
        value: f64,
        reason: &'static str,
    },
}

/// `[foot]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FootSection {
    pub params: Option<String>,
    pub set: String,
    #[serde(default)]
    pub convention: RelativeAngleConvention,
}

/// `[sweep]`, Hz.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sweep {
    pub fmin_hz: f64,
    pub fmax_hz: f64,
    pub step_hz: f64,
}

impl Default for Sweep {
    fn default() -> Self {
        Sweep {
            fmin_hz: 1.0,
            fmax_hz: 100.0,
            step_hz: 1.0,
        }
    }
}

/// A whole what-if file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InsoleWhatIf {
    pub foot: FootSection,
    pub insole: Insole,
    #[serde(default)]
    pub sweep: Sweep,
}

impl InsoleWhatIf {
    /// Read and validate.
    pub fn load(path: &Path) -> Result<Self, WhatIfError> {
        let file = path.display().to_string();
        let text =
            crate::limits::read_text(path, crate::limits::Limit::TomlBytes, "insole what-if file")?;
        Self::parse(&text, &file)
    }

    /// Parse and validate text; `file` names it in errors.
    pub fn parse(text: &str, file: &str) -> Result<Self, WhatIfError> {
        let w: InsoleWhatIf = toml::from_str(text).map_err(|e| WhatIfError::Parse {
            file: file.to_string(),
            message: e.to_string(),
        })?;
        let bad = |key, value, reason| WhatIfError::Invalid {
            file: file.to_string(),
            key,
            value,
            reason,
        };
        for (key, v) in [
            ("insole.stiffness_n_per_m", w.insole.stiffness_n_per_m),
            ("insole.damping_n_s_per_m", w.insole.damping_n_s_per_m),
        ] {
            if !v.is_finite() || v < 0.0 {
                return Err(bad(key, v, "must be finite and not negative"));
            }
        }
        let s = w.sweep;
        if !(s.fmin_hz.is_finite() && s.fmin_hz > 0.0) {
            return Err(bad("sweep.fmin_hz", s.fmin_hz, "must be finite and > 0"));
        }
        if !(s.fmax_hz.is_finite() && s.fmax_hz >= s.fmin_hz) {
            return Err(bad(
                "sweep.fmax_hz",
                s.fmax_hz,
                "must be finite and >= fmin_hz",
            ));
        }
        if !(s.step_hz.is_finite() && s.step_hz > 0.0) {
            return Err(bad("sweep.step_hz", s.step_hz, "must be finite and > 0"));
        }
        Ok(w)
    }

    /// The parameter file's path resolved against the scenario file's directory (None = the
    /// built-in file).
    pub fn params_path(&self, scenario_path: &Path) -> Option<PathBuf> {
        self.foot.params.as_ref().map(|p| {
            scenario_path
                .parent()
                .unwrap_or_else(|| Path::new("."))
                .join(p)
        })
    }
}
