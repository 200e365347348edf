//! The exposure of a person standing on the platform through each recorded stage (ISO 2631-1,
//! Directive 2002/44/EC; thesis Ch. I): the platform-centre accelerations weighted (Wd on x and
//! y, Wk on z), weighted RMS, crest factor, MTVV, VDV, vector sums and the daily A(8) and VDV
//! against the action and limit values; with a foot-ankle payload (`payload.kind = "two_feet"`,
//! thesis Ch. IV) the same at the ankle. The numerics are [`crate::analysis::exposure`]'s.
//!
//! May use the runner's [`RunError`], the analysis and the recorder; no plant.
//!
//! Assumptions: the feet stand at the platform centre and the platform is rigid, so the top
//! surface above the centre moves with the centre accelerometer (the rotational terms at the
//! 0.1 m lever of the top surface are left out); the daily values take [`EXPOSURE_HOURS`] of
//! the stage's vibration, the directive's reference day.
//!
//! # At the ankle
//! The ankle is the plant's `ankle_accel_mps2` channel: the mean of the two feet's ankles (the
//! model's point A, whose vertical motion is output y5 of eq 4.16, transmissibility T5). The
//! sagittal model moves it vertically only, so its x and y are the platform's under it and only
//! z differs from the platform's exposure. It is weighted with the same Wd / Wk and k factors:
//! the standard defines them for the supporting surface, so at the ankle the numbers say what of
//! the platform's vibration reaches the leg, not a directive-valid exposure — a what-if of the
//! model, as its transmissibility is.
//!
//! Recording: the platform's weighted series and 1 s running RMS as
//! `signals/exposure/weighted_mps2` and `signals/exposure/running_rms_mps2`, the ankle's as
//! `signals/exposure/ankle/weighted_mps2` and `signals/exposure/ankle/running_rms_mps2`.

use super::RunError;
use crate::analysis::exposure::{self, StandingExposure, WeightedHistories};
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
    /// At the ankle of a foot-ankle payload (the mean of both feet), x/y/z; `None` without one.
    pub ankle: Option<StandingExposure>,
}

/// A stage's accelerations to assess, x/y/z in m/s², at the runner's sampling rate.
pub(crate) struct StageAccels<'a> {
    /// Platform centre (top surface).
    pub(crate) platform: [&'a [f64]; 3],
    /// The feet's ankle, when the payload has feet.
    pub(crate) ankle: Option<[&'a [f64]; 3]>,
}

/// Assess the stage's accelerations (at `fs_hz`, starting at `t0_s` on the recording's
/// timeline) and log the weighted series and their running RMS. `Ok(Err(reason))` where the
/// record cannot be assessed (shorter than the running RMS's 1 s, a rate too low for the
/// weightings' 100 Hz band): a warning, not a failure of the run.
pub(crate) fn assess_stage(
    stage: &str,
    accel: StageAccels,
    fs_hz: f64,
    t0_s: f64,
    rec: Option<&Recorder>,
) -> Result<Result<StageExposure, String>, RunError> {
    let at = |name: &str, a: [&[f64]; 3]| {
        let [x, y, z] = a;
        exposure::assess_standing(x, y, z, fs_hz, EXPOSURE_HOURS)
            .map_err(|e| format!("exposure {name}not assessed for stage `{stage}`: {e}"))
    };
    let (platform, weighted) = match at("", accel.platform) {
        Ok(r) => r,
        Err(why) => return Ok(Err(why)),
    };
    let ankle = match accel.ankle.map(|a| at("at the ankle ", a)).transpose() {
        Ok(r) => r,
        Err(why) => return Ok(Err(why)),
    };
    if let Some(rec) = rec {
        log_weighted(rec, "signals/exposure", &platform, &weighted, fs_hz, t0_s)?;
        if let Some((e, w)) = &ankle {
            log_weighted(rec, "signals/exposure/ankle", e, w, fs_hz, t0_s)?;
        }
    }
    Ok(Ok(StageExposure {
        stage: stage.to_string(),
        platform,
        ankle: ankle.map(|(e, _)| e),
    }))
}

/// Log one point's weighted series and their running RMS under `path`.
fn log_weighted(
    rec: &Recorder,
    path: &str,
    e: &StandingExposure,
    weighted: &WeightedHistories,
    fs_hz: f64,
    t0_s: f64,
) -> Result<(), RunError> {
    let n = weighted.x_mps2.len();
    let t: Vec<f64> = (0..n).map(|k| t0_s + k as f64 / fs_hz).collect();
    let w = [
        &weighted.x_mps2[..],
        &weighted.y_mps2[..],
        &weighted.z_mps2[..],
    ];
    rec.log_series_group(
        &format!("{path}/weighted_mps2"),
        &["x (Wd)", "y (Wd)", "z (Wk)"],
        &t,
        &w,
    )?;
    let tau = e.running_rms_tau_s;
    let running: Vec<Vec<f64>> = w
        .iter()
        .map(|v| exposure::running_rms(v, fs_hz, tau))
        .collect();
    // A running RMS value covers the τ before its time: it is placed at the window's end.
    let lag = n - running[0].len();
    let refs: Vec<&[f64]> = running.iter().map(Vec::as_slice).collect();
    rec.log_series_group(
        &format!("{path}/running_rms_mps2"),
        &["x", "y", "z"],
        &t[lag..],
        &refs,
    )?;
    Ok(())
}
