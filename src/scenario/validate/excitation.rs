//! Semantic checks of a scenario's excitation, per protocol: multisine and white noise (axes,
//! level, band under the output Nyquist frequency, whole periods and segments), the design sets
//! (the rigid design model of 2.2), sine and stepped sine (whole Hz, whole 1 s periods, the
//! harmonics analysed under Nyquist; 3.2.2).
//!
//! May use the scenario's schema and [`super::V`] (the errors).

use super::*;

impl Scenario {
    pub(super) fn validate_excitation(&self, v: &V) -> Result<(), ScenarioError> {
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
}
