//! What a scenario will cost, estimated from the file alone before anything is simulated or
//! allocated: the lab-rate samples of every stage (identification, compensation iterations,
//! measurement, each sine and step), checked against [`Limit::RunSamples`]; the iteration and
//! set counts against their limits; the sensor rate against the range the plants are built
//! for (issue 16: bounded resources, `check` refuses what `run` would).
//!
//! The estimate follows the protocols' stage layout (`run/*.rs`): lead-ins are counted as the
//! protocols make them (one period, or 1 s), so the estimate is an upper bound within a period.

use super::run::compensation::MIN_IDENTIFICATION_PERIODS;
use super::*;
use crate::limits::Limit;

/// Sensor (lab) rates the plants are built for, Hz. The rapier plant steps at 16 × the lab
/// rate (the compliant machine at 8 × and at least at 8192 Hz): below 100 Hz the rigid
/// machine's step (≥ 1/1600 s) is longer than any step the twin was checked at;
/// above 16 384 Hz it is below 4 µs and a second of test costs minutes.
pub const RATE_RANGE_HZ: [f64; 2] = [100.0, 16_384.0];

impl Scenario {
    /// Simulated seconds of a run at full duration (no `--duration-scale`), an upper bound.
    pub fn simulated_s(&self) -> f64 {
        match &self.excitation {
            Excitation::Multisine(m) => {
                let period = m.period_s.unwrap_or(m.duration_s);
                self.compensation_s(period) + period + m.duration_s
            }
            // 2 s multisine sets (thesis 2.2: 0.5 Hz resolution) plus a lead-in each.
            Excitation::DesignSets(d) => d.sets as f64 * 3.0,
            Excitation::WhiteNoise(w) => 1.0 + w.duration_s,
            Excitation::Sine(s) => {
                let per = 1.0 + s.duration_s.round().max(1.0);
                (s.axes.len() * s.freq_hz.len()) as f64 * per
            }
            Excitation::SteppedSine(s) => {
                let steps = ((s.freq_to_hz - s.freq_from_hz) / s.freq_step_hz).floor() + 1.0;
                let per = s.settle_s.ceil().max(1.0) + s.measure_s.round().max(1.0);
                s.axes.len() as f64 * steps * per
            }
        }
    }

    /// Simulated seconds of the drive compensation (identification and iterations).
    fn compensation_s(&self, period_s: f64) -> f64 {
        let c = &self.compensation;
        if c.mode == CompensationMode::None {
            return 0.0;
        }
        let ident_periods = (c.identification_s / period_s)
            .round()
            .max(MIN_IDENTIFICATION_PERIODS as f64);
        // Identification with a 1 s lead-in; each iteration one lead-in period and two periods.
        1.0 + ident_periods * period_s + (c.iterations as f64 + 1.0) * 3.0 * period_s
    }

    /// The lab rate within [`RATE_RANGE_HZ`] (checked first: every frequency check depends on it).
    pub(super) fn validate_rate(&self, path: &Path) -> Result<(), ScenarioError> {
        let rate = self.sensors.rate_hz;
        if !(RATE_RANGE_HZ[0]..=RATE_RANGE_HZ[1]).contains(&rate) {
            return Err(invalid(
                path,
                "sensors.rate_hz",
                rate.to_string(),
                format!(
                    "a lab rate in {} … {} Hz (the plants step at ≥ 8 × this rate)",
                    RATE_RANGE_HZ[0], RATE_RANGE_HZ[1]
                ),
            ));
        }
        Ok(())
    }

    /// The resource checks: iteration and set counts, total samples.
    pub(super) fn validate_budget(&self, path: &Path) -> Result<(), ScenarioError> {
        let rate = self.sensors.rate_hz;
        let too_large = |e: crate::limits::LimitExceeded| ScenarioError::TooLarge {
            path: path.to_path_buf(),
            source: e,
        };
        if self.compensation.mode != CompensationMode::None {
            let it = self.compensation.iterations;
            Limit::Iterations
                .check("compensation.iterations", it, it as f64, "iterations")
                .map_err(too_large)?;
        }
        if let Excitation::DesignSets(d) = &self.excitation {
            Limit::Sets
                .check("excitation.sets", d.sets, d.sets as f64, "signal sets")
                .map_err(too_large)?;
        }
        let seconds = self.simulated_s();
        Limit::RunSamples
            .check(
                "the scenario's durations",
                format!("{seconds:.0} s simulated at {rate} Hz"),
                seconds * rate,
                "lab-rate samples",
            )
            .map_err(too_large)
    }
}

fn invalid(path: &Path, key: &str, found: String, expected: String) -> ScenarioError {
    ScenarioError::Invalid {
        path: path.to_path_buf(),
        key: key.to_string(),
        found,
        expected,
    }
}
