//! Semantic checks of how a scenario is compensated and analysed: the drive compensation
//! (multisine only, enough whole periods to identify the 3×3 H1; 3.2.1) and the analysis
//! settings (whole-sample segments, a band inside the excited one, at least one harmonic).
//!
//! May use the scenario's schema, the compensation's identification minimum and [`super::V`]
//! (the errors).

use super::super::run::compensation::MIN_IDENTIFICATION_PERIODS;
use super::*;

impl Scenario {
    pub(super) fn validate_compensation(&self, v: &V) -> Result<(), ScenarioError> {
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

    pub(super) fn validate_analysis(&self, v: &V) -> Result<(), ScenarioError> {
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
