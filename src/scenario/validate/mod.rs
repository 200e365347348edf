//! Semantic checks of a parsed scenario: every number in range, bands and frequencies under the
//! output Nyquist frequency, durations in whole samples and periods. Each error names the key,
//! the value found and what was expected.
//!
//! Files: [`machine`] (the overrides, the plant's limits and the payload), [`excitation`] (each
//! protocol's parameters), [`analysis`] (the drive compensation and the analysis settings); here
//! the order of the checks, the scenario's name and the plausible ranges, and [`V`], the
//! builder of the errors every part shares. Thesis numbers behind the ranges: the 200 kg
//! design payload, the drive's reach (eq 2.47), the sine tests' 1 s periods (3.2.2).

mod analysis;
mod excitation;
mod machine;

use super::*;

/// Plausible payload and platform masses, kg (the thesis designs for 200 kg; a what-if may go
/// to a tonne, beyond which the drive cannot move it anyway).
const MASS_KG: [f64; 2] = [0.1, 1000.0];
/// Payload CoM height above the platform, m.
const COM_HEIGHT_M: [f64; 2] = [0.0, 3.0];
/// Stiffness and mass factors of a what-if.
const FACTOR: [f64; 2] = [1e-3, 1e3];
/// Coulomb friction per slider, N (the motor's peak thrust is 14 kN).
const FRICTION_N: [f64; 2] = [0.0, 1e5];
/// Excitation levels, m/s² (RMS or amplitude): from far below the sensors' noise floor to
/// 10 g, above what the drive can reach (eq 2.47).
const LEVEL_MPS2: [f64; 2] = [1e-4, 100.0];

/// Builds the validation errors for one file.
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
    /// `v` finite and within `[lo, hi]`: physically plausible for this machine (the ranges are
    /// wide on purpose — they catch unit slips and typos, not what-ifs).
    fn within(
        &self,
        key: &str,
        v: f64,
        [lo, hi]: [f64; 2],
        unit: &str,
    ) -> Result<(), ScenarioError> {
        if v.is_finite() && (lo..=hi).contains(&v) {
            Ok(())
        } else {
            Err(self.err(key, v, &format!("a value in {lo} … {hi} {unit}")))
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
    /// The sine protocols cut records into 1 s segments: the rate must be a whole number of Hz.
    fn whole_rate_hz(&self, rate_hz: f64) -> Result<(), ScenarioError> {
        if (rate_hz - rate_hz.round()).abs() > 1e-9 * rate_hz.max(1.0) || rate_hz.round() < 2.0 {
            return Err(self.err(
                "sensors.rate_hz",
                rate_hz,
                "a whole number of Hz (≥ 2): sine tests analyse 1 s segments",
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
    /// The sine protocols run whole 1 s periods: a duration that is not a whole number of
    /// seconds ≥ `min_s` would be rounded silently.
    fn whole_seconds(&self, key: &str, d: f64, min_s: f64) -> Result<(), ScenarioError> {
        if (d - d.round()).abs() > 1e-9 * d.max(1.0) || d.round() < min_s {
            return Err(self.err(
                key,
                d,
                &format!("a whole number of seconds ≥ {min_s} (sine tests run in 1 s periods)"),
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
    /// Semantic checks: every number in range, bands under the Nyquist frequency.
    pub fn validate(&self, path: &Path) -> Result<(), ScenarioError> {
        let v = V { path };
        self.validate_meta(&v)?;
        self.validate_rate(path)?;
        self.validate_overrides(&v)?;
        self.validate_plant(&v)?;
        self.validate_payload(&v)?;
        self.validate_excitation(&v)?;
        self.validate_compensation(&v)?;
        self.validate_analysis(&v)?;
        self.validate_budget(path)
    }

    fn validate_meta(&self, v: &V) -> Result<(), ScenarioError> {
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
        v.positive("sensors.rate_hz", self.sensors.rate_hz)
    }
}
