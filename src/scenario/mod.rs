//! Scenario files: the schema of a test run (TOML, serde) and its validation.
//!
//! Owns what a scenario may say and the messages for what it may not. May use serde/toml and the
//! [`crate::model`] loader (to resolve the machine and check limits); knows nothing of rapier or
//! rerun. Files: [`schema`] (the serde types), [`validate`] (the semantic checks), [`run`] (the
//! runner that executes a scenario on a plant, one file per thesis protocol).
//!
//! A scenario says: which machine (model file + variant overrides), which payload, which
//! excitation (thesis recipes of 2.2, 3.1, 3.2), whether and how the drive is compensated, the
//! sensors' output rate, which analyses to run, and where the outputs go. Unknown keys are refused
//! with their line and column; every semantic check names the key, the value and what was
//! expected; nothing is simulated before the whole file is valid. A scenario fixes its seed.
//!
//! Paths in a scenario are relative to the scenario file.

pub mod budget;
pub mod run;
pub mod schema;
mod validate;

pub use schema::*;

use std::path::{Path, PathBuf};
use thiserror::Error;

/// Errors of scenario loading and validation. Each names the file.
#[derive(Debug, Error)]
pub enum ScenarioError {
    #[error(transparent)]
    File(#[from] crate::limits::InputFileError),
    #[error("{path}: {message}")]
    Parse { path: PathBuf, message: String },
    /// The scenario asks for more than a documented resource limit.
    #[error("{path}: {source}")]
    TooLarge {
        path: PathBuf,
        source: crate::limits::LimitExceeded,
    },
    #[error("{path}: `{key}` = {found}: expected {expected}")]
    Invalid {
        path: PathBuf,
        key: String,
        found: String,
        expected: String,
    },
}

/// A scenario with its file's location, validated.
#[derive(Debug, Clone)]
pub struct LoadedScenario {
    pub path: PathBuf,
    pub scenario: Scenario,
}

impl Scenario {
    /// Parse and validate a scenario file.
    pub fn load(path: impl AsRef<Path>) -> Result<LoadedScenario, ScenarioError> {
        let path = path.as_ref();
        let text =
            crate::limits::read_text(path, crate::limits::Limit::TomlBytes, "scenario file")?;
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

    /// The same scenario on another plant (`--plant`), re-validated: the linear plant refuses
    /// what it cannot do, naming the key.
    pub fn with_plant(mut self, plant: PlantKind) -> Result<Self, ScenarioError> {
        self.scenario.machine.plant = plant;
        self.scenario.validate(&self.path)?;
        Ok(self)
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
