//! The measured-data file of the fit (format in the parent module's doc): parsing with line
//! numbers in every error, writing, synthetic curves from a model, and seeded noise for tests.

use std::collections::BTreeMap;
use std::path::Path;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use super::super::{C64, FootAnkleModel, ModelError, frequency_grid};
use super::{AM, AM_BAND_HZ, DataError, FUNCTION_NAMES, T_BAND_HZ};

/// One measured point.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MeasuredPoint {
    /// Index into [`FUNCTION_NAMES`].
    pub function: usize,
    pub freq_hz: f64,
    pub value: C64,
    pub sd_modulus: Option<f64>,
    pub sd_phase_rad: Option<f64>,
}

/// A measured-data file.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MeasuredData {
    pub points: Vec<MeasuredPoint>,
}

impl MeasuredData {
    /// Read a CSV file (format in the module doc).
    pub fn load(path: &Path) -> Result<Self, DataError> {
        let file = path.display().to_string();
        let text =
            crate::limits::read_text(path, crate::limits::Limit::CsvBytes, "measured-data CSV")?;
        Self::parse(&text, &file)
    }

    /// Parse CSV text; `file` names it in errors.
    pub fn parse(text: &str, file: &str) -> Result<Self, DataError> {
        let mut lines = text
            .lines()
            .enumerate()
            .map(|(i, l)| (i + 1, l.trim()))
            .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
        let header_err = |message: String| DataError::Header {
            file: file.to_string(),
            message,
        };
        let (_, header) = lines
            .next()
            .ok_or_else(|| header_err("the file has no header line".into()))?;
        let cols: Vec<String> = header
            .split(',')
            .map(|c| c.trim().to_ascii_lowercase())
            .collect();
        let mut index = BTreeMap::new();
        for (i, c) in cols.iter().enumerate() {
            let known = [
                "function",
                "freq_hz",
                "re",
                "im",
                "modulus",
                "phase_rad",
                "phase_deg",
                "sd_modulus",
                "sd_phase_rad",
            ];
            if !known.contains(&c.as_str()) {
                return Err(header_err(format!(
                    "unknown column `{c}` (known: {})",
                    known.join(", ")
                )));
            }
            if index.insert(c.clone(), i).is_some() {
                return Err(header_err(format!("column `{c}` appears twice")));
            }
        }
        let col = |name: &str| index.get(name).copied();
        let (Some(c_fn), Some(c_f)) = (col("function"), col("freq_hz")) else {
            return Err(header_err("needs columns `function` and `freq_hz`".into()));
        };
        let complex_cols = match (col("re"), col("im")) {
            (Some(r), Some(i)) => Some((r, i)),
            (None, None) => None,
            _ => return Err(header_err("`re` and `im` must come together".into())),
        };
        let polar_cols = match (col("modulus"), col("phase_rad"), col("phase_deg")) {
            (Some(m), Some(p), _) => Some((m, p, false)),
            (Some(m), None, Some(p)) => Some((m, p, true)),
            _ => None,
        };
        if complex_cols.is_none() && polar_cols.is_none() {
            return Err(header_err(
                "needs `re,im` or `modulus` with `phase_rad` or `phase_deg`".into(),
            ));
        }
        let mut points = Vec::new();
        for (line, text) in lines {
            let row_err = |message: String| DataError::Row {
                file: file.to_string(),
                line,
                message,
            };
            let fields: Vec<&str> = text.split(',').map(|f| f.trim()).collect();
            if fields.len() != cols.len() {
                return Err(row_err(format!(
                    "{} fields, the header has {}",
                    fields.len(),
                    cols.len()
                )));
            }
            let name = fields[c_fn].to_ascii_uppercase();
            let function = FUNCTION_NAMES
                .iter()
                .position(|n| *n == name)
                .ok_or_else(|| {
                    row_err(format!("unknown function `{}` (AM, T1..T5)", fields[c_fn]))
                })?;
            let num = |c: usize, what: &str| -> Result<f64, DataError> {
                let v: f64 = fields[c]
                    .parse()
                    .map_err(|_| row_err(format!("`{what}` = `{}` is not a number", fields[c])))?;
                if !v.is_finite() {
                    return Err(row_err(format!("`{what}` = {v} is not finite")));
                }
                Ok(v)
            };
            let opt = |name: &str| -> Result<Option<f64>, DataError> {
                match col(name) {
                    Some(c) if !fields[c].is_empty() => {
                        let v = num(c, name)?;
                        if v < 0.0 {
                            return Err(row_err(format!("`{name}` = {v} must not be negative")));
                        }
                        Ok(Some(v))
                    }
                    _ => Ok(None),
                }
            };
            let freq_hz = num(c_f, "freq_hz")?;
            if freq_hz <= 0.0 {
                return Err(row_err(format!("`freq_hz` = {freq_hz} must be > 0")));
            }
            let value = if let Some((r, i)) = complex_cols {
                C64::new(num(r, "re")?, num(i, "im")?)
            } else if let Some((m, p, deg)) = polar_cols {
                let modulus = num(m, "modulus")?;
                if modulus < 0.0 {
                    return Err(row_err(format!(
                        "`modulus` = {modulus} must not be negative"
                    )));
                }
                let mut phase = num(p, if deg { "phase_deg" } else { "phase_rad" })?;
                if deg {
                    phase = phase.to_radians();
                }
                C64::from_polar(modulus, phase)
            } else {
                unreachable!("checked with the header")
            };
            // Transmissibilities and the normalised apparent mass are ratios of order 1 (the
            // thesis's curves stay below 10): a value beyond 1e3 is a unit or column mix-up, and
            // 1e308 overflowed the fit's error to infinity.
            if value.norm().is_nan() || value.norm() > MAX_MODULUS {
                return Err(row_err(format!(
                    "|value| = {:e} is beyond {MAX_MODULUS:e} (a transmissibility or normalised apparent mass is of order 1)",
                    value.norm()
                )));
            }
            points.push(MeasuredPoint {
                function,
                freq_hz,
                value,
                sd_modulus: opt("sd_modulus")?,
                sd_phase_rad: opt("sd_phase_rad")?,
            });
        }
        Ok(MeasuredData { points })
    }

    /// Write in the file format (`function,freq_hz,modulus,phase_rad`).
    pub fn to_csv(&self) -> String {
        let mut s = String::from("function,freq_hz,modulus,phase_rad,sd_modulus,sd_phase_rad\n");
        for p in &self.points {
            let opt = |v: Option<f64>| v.map(|x| format!("{x:e}")).unwrap_or_default();
            s.push_str(&format!(
                "{},{},{:e},{:e},{},{}\n",
                FUNCTION_NAMES[p.function],
                p.freq_hz,
                p.value.norm(),
                p.value.arg(),
                opt(p.sd_modulus),
                opt(p.sd_phase_rad)
            ));
        }
        s
    }

    /// The curves `model` produces on the thesis's fit grid (AM 2–20 Hz, T 10–100 Hz, 1 Hz).
    pub fn synthetic(model: &FootAnkleModel) -> Result<Self, ModelError> {
        let mut points = Vec::new();
        for k in 0..6 {
            let (lo, hi) = if k == AM { AM_BAND_HZ } else { T_BAND_HZ };
            for f in frequency_grid(lo, hi, 1.0) {
                let r = model.frf(f)?;
                let value = if k == AM {
                    r.apparent_mass
                } else {
                    r.transmissibility[k]
                };
                points.push(MeasuredPoint {
                    function: k,
                    freq_hz: f,
                    value,
                    sd_modulus: None,
                    sd_phase_rad: None,
                });
            }
        }
        Ok(MeasuredData { points })
    }
}

/// Add seeded complex Gaussian noise of relative size `rel` (per component, relative to the
/// modulus) to every point — for tests and demonstrations on synthetic curves.
/// The largest modulus a measured point may have (see [`MeasuredData::parse`]).
pub const MAX_MODULUS: f64 = 1e3;

pub fn add_noise(data: &MeasuredData, rel: f64, seed: u64) -> MeasuredData {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut normal = || {
        let u1: f64 = 1.0 - rng.random::<f64>();
        let u2: f64 = rng.random::<f64>();
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    };
    MeasuredData {
        points: data
            .points
            .iter()
            .map(|p| {
                let s = rel * p.value.norm();
                MeasuredPoint {
                    value: p.value + C64::new(s * normal(), s * normal()),
                    ..*p
                }
            })
            .collect(),
    }
}
