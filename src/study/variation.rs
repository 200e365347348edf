//! What a variant changes: dotted keys of the scenario file set to TOML values, the result
//! re-validated as a whole scenario. A key under `machine.parameters.` names a number of the
//! model's parameter file (`machine.parameters.compliance.link.twist_stiffness_nm_per_rad`),
//! set in the scenario's `[machine.parameters]` table.

use super::StudyError;
use crate::scenario::{LoadedScenario, Scenario, ScenarioError};
use serde::{Deserialize, Serialize};

/// The prefix of study keys that name a parameter-file number.
pub const PARAMETER_PREFIX: &str = "machine.parameters.";

/// One key of the scenario file and the values it takes (one axis of a grid).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Variation {
    /// Dotted key, e.g. `machine.overrides.platform_mass_kg`.
    pub key: String,
    /// TOML values, e.g. `16.8`, `2.4`, `true`.
    pub values: Vec<String>,
}

impl Variation {
    /// Parse `KEY=V1,V2,...`.
    pub fn parse(spec: &str) -> Result<Self, StudyError> {
        let bad = || StudyError::VariationSpec {
            spec: spec.to_string(),
        };
        let (key, vals) = spec.split_once('=').ok_or_else(bad)?;
        let values: Vec<String> = vals
            .split(',')
            .map(|v| v.trim().to_string())
            .filter(|v| !v.is_empty())
            .collect();
        if key.trim().is_empty() || values.is_empty() {
            return Err(bad());
        }
        Ok(Self {
            key: key.trim().to_string(),
            values,
        })
    }
}

/// One key set to one value in a variant.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Override {
    pub key: String,
    /// A TOML value as written in the scenario file.
    pub value: String,
}

/// A float as a TOML value that reads back to the same bits (`{:?}` is Rust's shortest
/// round-trip form and always has a `.` or an exponent, so TOML reads it as a float).
pub fn toml_float(v: f64) -> String {
    format!("{v:?}")
}

/// The scenario file's text with every override in place, re-validated; the text is what a
/// variant's hash is taken of.
pub fn apply(
    base: &LoadedScenario,
    overrides: &[Override],
) -> Result<(LoadedScenario, String), ScenarioError> {
    let text =
        crate::limits::read_text(&base.path, crate::limits::Limit::TomlBytes, "scenario file")?;
    let mut doc: toml::Table = toml::from_str(&text).map_err(|e| ScenarioError::Parse {
        path: base.path.clone(),
        message: e.to_string(),
    })?;
    for o in overrides {
        set(&mut doc, base, o)?;
    }
    let new_text = toml::to_string(&doc).map_err(|e| ScenarioError::Invalid {
        path: base.path.clone(),
        key: "(study variant)".into(),
        found: e.to_string(),
        expected: "a serialisable scenario".into(),
    })?;
    let scenario = Scenario::parse(&new_text, &base.path)?;
    Ok((
        LoadedScenario {
            path: base.path.clone(),
            scenario,
        },
        new_text,
    ))
}

/// The scenario file's text with `key` set to `value` (a TOML value), re-validated.
pub fn vary(
    base: &LoadedScenario,
    key: &str,
    value: &str,
) -> Result<LoadedScenario, ScenarioError> {
    let o = Override {
        key: key.to_string(),
        value: value.to_string(),
    };
    apply(base, std::slice::from_ref(&o)).map(|(s, _)| s)
}

fn set(doc: &mut toml::Table, base: &LoadedScenario, o: &Override) -> Result<(), ScenarioError> {
    let invalid = |found: String, expected: &str| ScenarioError::Invalid {
        path: base.path.clone(),
        key: o.key.clone(),
        found,
        expected: expected.to_string(),
    };
    let parsed: toml::Value = toml::from_str::<toml::Table>(&format!("v = {}", o.value))
        .ok()
        .and_then(|mut t| t.remove("v"))
        .ok_or_else(|| {
            invalid(
                o.value.clone(),
                "a TOML value (number, true/false, \"string\")",
            )
        })?;
    // A parameter-file key is one key of the `machine.parameters` table, dots and all.
    let (path, leaf): (Vec<&str>, &str) = match o.key.strip_prefix(PARAMETER_PREFIX) {
        Some(param) if !param.is_empty() => (vec!["machine", "parameters"], param),
        _ => {
            let parts: Vec<&str> = o.key.split('.').collect();
            let (leaf, path) = parts.split_last().expect("split gives one part at least");
            (path.to_vec(), leaf)
        }
    };
    if leaf.is_empty() || path.iter().any(|p| p.is_empty()) {
        return Err(invalid(o.key.clone(), "a dotted key of the scenario file"));
    }
    let mut table = doc;
    for p in path {
        table = table
            .entry(p.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()))
            .as_table_mut()
            .ok_or_else(|| {
                invalid(
                    format!("`{p}` is not a table"),
                    "a dotted key through tables",
                )
            })?;
    }
    table.insert(leaf.to_string(), parsed);
    Ok(())
}

/// The number a scenario key holds in `base`, if any (a float or an integer).
pub fn scenario_number(base: &LoadedScenario, key: &str) -> Option<f64> {
    let text =
        crate::limits::read_text(&base.path, crate::limits::Limit::TomlBytes, "scenario file")
            .ok()?;
    let doc: toml::Table = toml::from_str(&text).ok()?;
    let value = match key.strip_prefix(PARAMETER_PREFIX) {
        Some(param) => doc.get("machine")?.get("parameters")?.get(param)?,
        None => {
            let mut it = doc.get(key.split('.').next()?)?;
            for seg in key.split('.').skip(1) {
                it = it.get(seg)?;
            }
            it
        }
    };
    value
        .as_float()
        .or_else(|| value.as_integer().map(|i| i as f64))
}
