//! Semantic checks of a parsed scenario: every number in range, bands and frequencies under the
//! output Nyquist frequency, durations in whole samples and periods. Each error names the key,
//! the value found and what was expected.

use super::run::compensation::MIN_IDENTIFICATION_PERIODS;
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

    fn validate_overrides(&self, v: &V) -> Result<(), ScenarioError> {
        let o = &self.machine.overrides;
        if let Some(m) = o.platform_mass_kg {
            v.within("machine.overrides.platform_mass_kg", m, MASS_KG, "kg")?;
        }
        for (key, f) in [
            (
                "machine.overrides.rail_stiffness_factor",
                o.rail_stiffness_factor,
            ),
            (
                "machine.overrides.screw_stiffness_factor",
                o.screw_stiffness_factor,
            ),
            ("machine.overrides.link_mass_factor", o.link_mass_factor),
        ] {
            if let Some(f) = f {
                v.within(key, f, FACTOR, "(a factor)")?;
            }
        }
        if let Some(f) = o.coulomb_friction_n {
            v.within("machine.overrides.coulomb_friction_n", f, FRICTION_N, "N")?;
        }
        // The range of each named parameter is the model's own check (`model::checks`), made
        // when the machine is built; here only what no parameter may be.
        for (key, value) in &self.machine.parameters {
            if !value.is_finite() {
                return Err(v.err(
                    &format!("machine.parameters.\"{key}\""),
                    format!("{value}"),
                    "a finite number",
                ));
            }
        }
        Ok(())
    }

    /// What the linear plant cannot do, refused naming the key: it is the compliant machine's
    /// linear model (no rigid machine), without friction, with rigid payloads only, and it has
    /// no design-force study.
    fn validate_plant(&self, v: &V) -> Result<(), ScenarioError> {
        if self.machine.plant != PlantKind::Linear {
            return Ok(());
        }
        let o = &self.machine.overrides;
        let linear = "with machine.plant = \"linear\"";
        if o.rigid == Some(true) {
            return Err(v.err(
                "machine.overrides.rigid",
                format!("true {linear}"),
                "unset or false: the linear plant is the compliant machine's linear model (or use plant = \"rapier\")",
            ));
        }
        if let Some(f) = o.coulomb_friction_n.filter(|&f| f != 0.0) {
            return Err(v.err(
                "machine.overrides.coulomb_friction_n",
                format!("{f} {linear}"),
                "unset or 0: the linear plant has no friction (use plant = \"rapier\")",
            ));
        }
        let kind = match self.payload {
            Payload::Standing { .. } => Some("standing"),
            Payload::TwoFeet { .. } => Some("two_feet"),
            _ => None,
        };
        if let Some(k) = kind {
            return Err(v.err(
                "payload.kind",
                format!("\"{k}\" {linear}"),
                "\"none\" or \"rigid\": the linear plant does not model a standing body or the feet (use plant = \"rapier\")",
            ));
        }
        if matches!(self.excitation, Excitation::DesignSets(_)) {
            return Err(v.err(
                "excitation.kind",
                format!("\"design_sets\" {linear}"),
                "a protocol other than design_sets: the design-force study of 2.2 runs on the rapier rigid design model",
            ));
        }
        Ok(())
    }

    fn validate_payload(&self, v: &V) -> Result<(), ScenarioError> {
        match &self.payload {
            Payload::None => {}
            Payload::Rigid {
                mass_kg,
                com_height_m,
            } => {
                v.within("payload.mass_kg", *mass_kg, MASS_KG, "kg")?;
                v.within("payload.com_height_m", *com_height_m, COM_HEIGHT_M, "m")?;
            }
            Payload::Standing { mass_kg } | Payload::TwoFeet { mass_kg, .. } => {
                v.within("payload.mass_kg", *mass_kg, MASS_KG, "kg")?;
            }
        }
        Ok(())
    }

    fn validate_excitation(&self, v: &V) -> Result<(), ScenarioError> {
        match &self.excitation {
            Excitation::Multisine(spec) => self.validate_multisine(v, spec),
            Excitation::DesignSets(spec) => self.validate_design_sets(v, spec),
            Excitation::WhiteNoise(spec) => self.validate_white_noise(v, spec),
            Excitation::Sine(spec) => self.validate_sine(v, spec),
            Excitation::SteppedSine(spec) => self.validate_stepped_sine(v, spec),
        }
    }

    fn validate_multisine(&self, v: &V, spec: &MultisineSpec) -> Result<(), ScenarioError> {
        let MultisineSpec {
            axes,
            band_hz,
            duration_s,
            rms_mps2,
            period_s,
            ..
        } = spec;
        self.validate_band_limited(v, axes, *band_hz, *duration_s, *rms_mps2)?;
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
        Ok(())
    }

    fn validate_design_sets(&self, v: &V, spec: &DesignSetsSpec) -> Result<(), ScenarioError> {
        let DesignSetsSpec { sets, .. } = spec;
        if *sets == 0 {
            return Err(v.err("excitation.sets", sets, "at least 1"));
        }
        // The design-force study of 2.2 is the rigid design model's; the compliant machine is
        // the default, so the scenario has to ask for it (`deltatwin scenario check` sees this).
        if self.machine.overrides.compliant() {
            let found = match self.machine.overrides.rigid {
                Some(r) => r.to_string(),
                None => "unset (the compliant machine, the default)".to_string(),
            };
            return Err(v.err(
                "machine.overrides.rigid",
                found,
                "true with excitation.kind = \"design_sets\" (the design-force study of 2.2 runs on the rigid design model)",
            ));
        }
        Ok(())
    }

    fn validate_white_noise(&self, v: &V, spec: &WhiteNoiseSpec) -> Result<(), ScenarioError> {
        let WhiteNoiseSpec {
            axes,
            band_hz,
            duration_s,
            rms_mps2,
            ..
        } = spec;
        self.validate_band_limited(v, axes, *band_hz, *duration_s, *rms_mps2)?;
        // The H1 averages whole analysis segments: a duration that is not a whole number of
        // them would be rounded silently (a 2 s test would run one 10 s segment).
        let seg = self.analysis.segment_s;
        let n = duration_s / seg;
        if (n - n.round()).abs() > 1e-9 * n.max(1.0) || n.round() < 1.0 {
            return Err(v.err(
                "excitation.duration_s",
                duration_s,
                &format!("a whole number (≥ 1) of analysis.segment_s = {seg} s"),
            ));
        }
        Ok(())
    }

    /// What every band-limited random excitation needs: axes, a duration, an RMS level and a
    /// band under the output Nyquist frequency.
    fn validate_band_limited(
        &self,
        v: &V,
        axes: &[Axis],
        band_hz: [f64; 2],
        duration_s: f64,
        rms_mps2: f64,
    ) -> Result<(), ScenarioError> {
        v.axes("excitation.axes", axes)?;
        v.positive("excitation.duration_s", duration_s)?;
        v.within("excitation.rms_mps2", rms_mps2, LEVEL_MPS2, "m/s²")?;
        v.band("excitation.band_hz", band_hz, 0.5 * self.sensors.rate_hz)
    }

    fn validate_sine(&self, v: &V, spec: &SineSpec) -> Result<(), ScenarioError> {
        let SineSpec {
            axes,
            freq_hz,
            rms_mps2,
            duration_s,
            ..
        } = spec;
        let nyq = 0.5 * self.sensors.rate_hz;
        v.axes("excitation.axes", axes)?;
        if freq_hz.is_empty() {
            return Err(v.err("excitation.freq_hz", "[]", "at least one frequency"));
        }
        v.whole_rate_hz(self.sensors.rate_hz)?;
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
        v.within("excitation.rms_mps2", *rms_mps2, LEVEL_MPS2, "m/s²")?;
        v.positive("excitation.duration_s", *duration_s)?;
        v.whole_seconds("excitation.duration_s", *duration_s, 1.0)
    }

    fn validate_stepped_sine(&self, v: &V, spec: &SteppedSineSpec) -> Result<(), ScenarioError> {
        let SteppedSineSpec {
            axes,
            freq_from_hz,
            freq_to_hz,
            freq_step_hz,
            amplitude_mps2,
            reductions,
            settle_s,
            measure_s,
            ..
        } = spec;
        let nyq = 0.5 * self.sensors.rate_hz;
        v.axes("excitation.axes", axes)?;
        v.positive("excitation.freq_from_hz", *freq_from_hz)?;
        v.positive("excitation.freq_step_hz", *freq_step_hz)?;
        v.whole_hz("excitation.freq_from_hz", *freq_from_hz)?;
        v.whole_hz("excitation.freq_step_hz", *freq_step_hz)?;
        v.whole_rate_hz(self.sensors.rate_hz)?;
        v.within(
            "excitation.amplitude_mps2",
            *amplitude_mps2,
            LEVEL_MPS2,
            "m/s²",
        )?;
        v.non_negative("excitation.settle_s", *settle_s)?;
        v.positive("excitation.measure_s", *measure_s)?;
        v.whole_seconds("excitation.settle_s", *settle_s, 1.0)?;
        v.whole_seconds("excitation.measure_s", *measure_s, 1.0)?;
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
        Ok(())
    }

    fn validate_compensation(&self, v: &V) -> Result<(), ScenarioError> {
        let multisine = matches!(self.excitation, Excitation::Multisine(_));
        if self.compensation.mode != CompensationMode::None && !multisine {
            // Only the multisine protocol compensates its drive: say so rather than ignore it.
            return Err(v.err(
                "compensation.mode",
                match self.compensation.mode {
                    CompensationMode::PerAxis => "\"per_axis\"",
                    _ => "\"mimo\"",
                },
                "\"none\": only multisine tests are compensated",
            ));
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
                let n = self.compensation.identification_s / period;
                if (n - n.round()).abs() > 1e-9 * n.max(1.0) {
                    return Err(v.err(
                        "compensation.identification_s",
                        self.compensation.identification_s,
                        &format!("a whole number of multisine periods ({period} s)"),
                    ));
                }
                if self.compensation.identification_s < MIN_IDENTIFICATION_PERIODS as f64 * period {
                    return Err(v.err(
                        "compensation.identification_s",
                        self.compensation.identification_s,
                        &format!(
                            "≥ {MIN_IDENTIFICATION_PERIODS} multisine periods ({} s): identification averages one period per segment",
                            MIN_IDENTIFICATION_PERIODS as f64 * period
                        ),
                    ));
                }
            }
        }
        Ok(())
    }

    fn validate_analysis(&self, v: &V) -> Result<(), ScenarioError> {
        let nyq = 0.5 * self.sensors.rate_hz;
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
            let excited = match &self.excitation {
                Excitation::Multisine(m) => Some(m.band_hz),
                Excitation::WhiteNoise(w) => Some(w.band_hz),
                _ => None,
            };
            // Outside the excited band the spectrum is the noise floor: its "error" means nothing.
            if let Some(e) = excited
                && (b[0] < e[0] - 1e-9 || b[1] > e[1] + 1e-9)
            {
                return Err(v.err(
                    "analysis.band_hz",
                    format!("[{}, {}]", b[0], b[1]),
                    &format!("a band inside excitation.band_hz = [{}, {}]", e[0], e[1]),
                ));
            }
        }
        if self.analysis.harmonics == 0 {
            return Err(v.err("analysis.harmonics", 0, "at least 1"));
        }
        Ok(())
    }
}
