//! The exposure of a person standing on the platform through each recorded stage (ISO 2631-1,
//! Directive 2002/44/EC; thesis Ch. I): the platform-centre accelerations weighted (Wd on x and
//! y, Wk on z), weighted RMS, crest factor, MTVV, VDV, vector sums and the daily A(8) and VDV
//! against the action and limit values. The numerics are [`crate::analysis::exposure`]'s.
//!
//! Assumptions (said in the report's settings): the feet stand at the platform centre and the
//! platform is rigid, so the top surface above the centre moves with the centre accelerometer
//! (the rotational terms at the 0.1 m lever of the top surface are left out); the daily values
//! take [`EXPOSURE_HOURS`] of the stage's vibration, the directive's reference day. With a
//! foot-ankle payload the exposure at the ankle is not assessed (the plant records no ankle
//! acceleration).

use super::RunError;
use crate::analysis::exposure::{self, StandingExposure};
use crate::record::Recorder;
use serde::Serialize;

/// Hours of the stage's vibration a day: the directive's 8 h reference day.
pub const EXPOSURE_HOURS: f64 = 8.0;

/// The exposure through one stage.
#[derive(Debug, Clone, Serialize)]
pub struct StageExposure {
    pub stage: String,
    /// At the platform centre (the feet), x/y/z.
    pub platform: StandingExposure,
}

/// Assess the stage's platform accelerations (`accel_mps2`, at `fs_hz`, starting at `t0_s` on
/// the recording's timeline) and log the weighted series and their running RMS. `Ok(None)`
/// with the reason where the record cannot be assessed (shorter than the running RMS's 1 s, a
/// rate too low for the weightings' 100 Hz band): a warning, not a failure of the run.
pub(crate) fn assess_stage(
    stage: &str,
    accel_mps2: [&[f64]; 3],
    fs_hz: f64,
    t0_s: f64,
    rec: Option<&Recorder>,
) -> Result<Result<StageExposure, String>, RunError> {
    let [x, y, z] = accel_mps2;
    let (platform, weighted) = match exposure::assess_standing(x, y, z, fs_hz, EXPOSURE_HOURS) {
        Ok(r) => r,
        Err(e) => {
            return Ok(Err(format!(
                "exposure not assessed for stage `{stage}`: {e}"
            )));
        }
    };
    if let Some(rec) = rec {
        let t: Vec<f64> = (0..x.len()).map(|k| t0_s + k as f64 / fs_hz).collect();
        let w = [
            &weighted.x_mps2[..],
            &weighted.y_mps2[..],
            &weighted.z_mps2[..],
        ];
        rec.log_series_group(
            "signals/exposure/weighted_mps2",
            &["x (Wd)", "y (Wd)", "z (Wk)"],
            &t,
            &w,
        )?;
        let tau = platform.running_rms_tau_s;
        let running: Vec<Vec<f64>> = w
            .iter()
            .map(|v| exposure::running_rms(v, fs_hz, tau))
            .collect();
        // A running RMS value covers the τ before its time: it is placed at the window's end.
        let lag = x.len() - running[0].len();
        let tr: Vec<f64> = t[lag..].to_vec();
        let refs: Vec<&[f64]> = running.iter().map(Vec::as_slice).collect();
        rec.log_series_group(
            "signals/exposure/running_rms_mps2",
            &["x", "y", "z"],
            &tr,
            &refs,
        )?;
    }
    Ok(Ok(StageExposure {
        stage: stage.to_string(),
        platform,
    }))
}
