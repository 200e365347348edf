//! Parameter file of the foot-ankle model (`models/foot_ankle.toml`): schema, loading and
//! validation. Thesis Tables 24 (segments), 25 and 27 (element sets) and section 4.2 (body
//! masses, posture).
//!
//! Loading never panics on user input: unknown keys, TOML syntax errors and non-finite or
//! negative values come back as a [`ParamsError`] naming the file, the key and the value.

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

/// The parameter file shipped with the crate (also the CLI's default).
pub const DEFAULT_PARAMS_TOML: &str = include_str!("../../../models/foot_ankle.toml");
/// Name used in error messages for [`DEFAULT_PARAMS_TOML`].
pub const DEFAULT_PARAMS_NAME: &str = "models/foot_ankle.toml (built in)";

/// Errors of loading or validating a parameter file.
#[derive(Debug, thiserror::Error)]
pub enum ParamsError {
    #[error(transparent)]
    File(#[from] crate::limits::InputFileError),
    #[error("{file} is not a valid foot-ankle parameter file: {message}")]
    Parse { file: String, message: String },
    #[error("{file}: `{key}` = {value} is invalid: {reason}")]
    Invalid {
        file: String,
        key: String,
        value: f64,
        reason: &'static str,
    },
    #[error("{file}: no parameter set `{name}` (available: {available})")]
    UnknownSet {
        file: String,
        name: String,
        available: String,
    },
}

/// One rigid segment (thesis Table 24): uniform mass, central moment of inertia.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Segment {
    pub mass_kg: f64,
    pub length_m: f64,
    /// Moment of inertia about the segment's centre of mass (see the file's comment), kg·m².
    pub inertia_kg_m2: f64,
}

/// The four segments S1 (toes), S2 (metatarsals), S3 (navicular + cuneiform), S4 (calcaneus +
/// talus).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Segments {
    pub s1: Segment,
    pub s2: Segment,
    pub s3: Segment,
    pub s4: Segment,
}

/// The rest of the body (Matsumoto & Griffin model 2a, thesis 4.2).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BodyMasses {
    /// Half of the average body mass (one foot), kg.
    pub nominal_mass_kg: f64,
    /// M1 (lower mass) as a fraction of the nominal mass.
    pub m1_fraction: f64,
    /// M2 (upper mass) as a fraction of the nominal mass.
    pub m2_fraction: f64,
    /// Gravity, m/s² (only the optional geometric stiffness uses it).
    pub gravity_m_per_s2: f64,
}

impl BodyMasses {
    pub fn m1_kg(&self) -> f64 {
        self.nominal_mass_kg * self.m1_fraction
    }
    pub fn m2_kg(&self) -> f64 {
        self.nominal_mass_kg * self.m2_fraction
    }
}

/// Static-equilibrium angles (thesis 4.2), degrees, each in its own sense (see
/// [`super::geometry`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Posture {
    pub theta1_deg: f64,
    pub theta2_deg: f64,
    pub theta3_deg: f64,
    pub theta4_deg: f64,
}

/// Stiffness and damping of the eight elements a..h (thesis Tables 25, 27).
/// k in N/m (a, d, e, f, g, h) or N·m/rad (b, c); c in N·s/m or N·m·s/rad.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ElementParams {
    pub k_a: f64,
    pub k_b: f64,
    pub k_c: f64,
    pub k_d: f64,
    pub k_e: f64,
    pub k_f: f64,
    pub k_g: f64,
    pub k_h: f64,
    pub c_a: f64,
    pub c_b: f64,
    pub c_c: f64,
    pub c_d: f64,
    pub c_e: f64,
    pub c_f: f64,
    pub c_g: f64,
    pub c_h: f64,
}

/// Names of the 16 element parameters in the order of [`ElementParams::to_array`].
pub const ELEMENT_PARAM_NAMES: [&str; 16] = [
    "k_a", "k_b", "k_c", "k_d", "k_e", "k_f", "k_g", "k_h", "c_a", "c_b", "c_c", "c_d", "c_e",
    "c_f", "c_g", "c_h",
];

impl ElementParams {
    /// `[k_a..k_h, c_a..c_h]`.
    pub fn to_array(&self) -> [f64; 16] {
        [
            self.k_a, self.k_b, self.k_c, self.k_d, self.k_e, self.k_f, self.k_g, self.k_h,
            self.c_a, self.c_b, self.c_c, self.c_d, self.c_e, self.c_f, self.c_g, self.c_h,
        ]
    }
    /// Inverse of [`Self::to_array`].
    pub fn from_array(p: &[f64; 16]) -> Self {
        ElementParams {
            k_a: p[0],
            k_b: p[1],
            k_c: p[2],
            k_d: p[3],
            k_e: p[4],
            k_f: p[5],
            k_g: p[6],
            k_h: p[7],
            c_a: p[8],
            c_b: p[9],
            c_c: p[10],
            c_d: p[11],
            c_e: p[12],
            c_f: p[13],
            c_g: p[14],
            c_h: p[15],
        }
    }
    /// Stiffness of elements a..h in that order.
    pub fn stiffness(&self) -> [f64; 8] {
        let p = self.to_array();
        [p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7]]
    }
    /// Damping of elements a..h in that order.
    pub fn damping(&self) -> [f64; 8] {
        let p = self.to_array();
        [p[8], p[9], p[10], p[11], p[12], p[13], p[14], p[15]]
    }
}

/// The inertial and geometric part of the model, common to every element set.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FootAnkleConfig {
    pub segments: Segments,
    pub body: BodyMasses,
    pub posture: Posture,
}

/// A whole parameter file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FootAnkleFile {
    pub segments: Segments,
    pub body: BodyMasses,
    pub posture: Posture,
    pub sets: BTreeMap<String, ElementParams>,
}

impl FootAnkleFile {
    /// The inertial/geometric part.
    pub fn config(&self) -> FootAnkleConfig {
        FootAnkleConfig {
            segments: self.segments,
            body: self.body,
            posture: self.posture,
        }
    }

    /// Parse and validate TOML text; `file` names the source in error messages.
    pub fn from_toml_str(text: &str, file: &str) -> Result<Self, ParamsError> {
        let parsed: FootAnkleFile = toml::from_str(text).map_err(|e| ParamsError::Parse {
            file: file.to_string(),
            message: e.to_string(),
        })?;
        parsed.validate(file)?;
        Ok(parsed)
    }

    /// Read, parse and validate a file.
    pub fn load(path: &Path) -> Result<Self, ParamsError> {
        let file = path.display().to_string();
        let text = crate::limits::read_text(
            path,
            crate::limits::Limit::TomlBytes,
            "foot-ankle parameter file",
        )?;
        Self::from_toml_str(&text, &file)
    }

    /// The built-in file (Tables 24, 25, 27).
    pub fn builtin() -> Self {
        // The shipped file is covered by tests; failing here is a build defect, not user input.
        Self::from_toml_str(DEFAULT_PARAMS_TOML, DEFAULT_PARAMS_NAME)
            .expect("the built-in models/foot_ankle.toml is valid")
    }

    /// One element set by name.
    pub fn set(&self, name: &str, file: &str) -> Result<ElementParams, ParamsError> {
        self.sets
            .get(name)
            .copied()
            .ok_or_else(|| ParamsError::UnknownSet {
                file: file.to_string(),
                name: name.to_string(),
                available: self.sets.keys().cloned().collect::<Vec<_>>().join(", "),
            })
    }

    fn validate(&self, file: &str) -> Result<(), ParamsError> {
        let mut checks: Vec<(String, f64, bool)> = Vec::new();
        for (name, s) in [
            ("s1", &self.segments.s1),
            ("s2", &self.segments.s2),
            ("s3", &self.segments.s3),
            ("s4", &self.segments.s4),
        ] {
            checks.push((format!("segments.{name}.mass_kg"), s.mass_kg, true));
            checks.push((format!("segments.{name}.length_m"), s.length_m, true));
            checks.push((
                format!("segments.{name}.inertia_kg_m2"),
                s.inertia_kg_m2,
                false,
            ));
        }
        checks.push((
            "body.nominal_mass_kg".into(),
            self.body.nominal_mass_kg,
            true,
        ));
        checks.push(("body.m1_fraction".into(), self.body.m1_fraction, true));
        checks.push(("body.m2_fraction".into(), self.body.m2_fraction, true));
        checks.push((
            "body.gravity_m_per_s2".into(),
            self.body.gravity_m_per_s2,
            false,
        ));
        // Angles may be any finite value (180 deg for theta4); only finiteness is required.
        for (key, v) in [
            ("posture.theta1_deg", self.posture.theta1_deg),
            ("posture.theta2_deg", self.posture.theta2_deg),
            ("posture.theta3_deg", self.posture.theta3_deg),
            ("posture.theta4_deg", self.posture.theta4_deg),
        ] {
            if !v.is_finite() {
                return Err(invalid(file, key, v, "must be a finite number"));
            }
        }
        for (set, p) in &self.sets {
            for (name, v) in ELEMENT_PARAM_NAMES.iter().zip(p.to_array()) {
                checks.push((format!("sets.{set}.{name}"), v, false));
            }
        }
        for (key, v, strictly_positive) in checks {
            if !v.is_finite() {
                return Err(invalid(file, &key, v, "must be a finite number"));
            }
            if v < 0.0 {
                return Err(invalid(file, &key, v, "must not be negative"));
            }
            if strictly_positive && v == 0.0 {
                return Err(invalid(file, &key, v, "must be greater than zero"));
            }
        }
        Ok(())
    }
}

fn invalid(file: &str, key: &str, value: f64, reason: &'static str) -> ParamsError {
    ParamsError::Invalid {
        file: file.to_string(),
        key: key.to_string(),
        value,
        reason,
    }
}

/// Validate one element set given outside a file (e.g. built by the fit); `origin` names it.
pub fn validate_elements(p: &ElementParams, origin: &str) -> Result<(), ParamsError> {
    for (name, v) in ELEMENT_PARAM_NAMES.iter().zip(p.to_array()) {
        if !v.is_finite() {
            return Err(invalid(origin, name, v, "must be a finite number"));
        }
        if v < 0.0 {
            return Err(invalid(origin, name, v, "must not be negative"));
        }
    }
    Ok(())
}
