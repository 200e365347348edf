//! # analysis::exposure: whole-body vibration exposure of a standing person (thesis Ch. I)
//!
//! Owns the ISO 2631-1:1997 frequency weightings (Annex A analogue definition), their digital
//! realisation at a signal's sampling rate, the exposure metrics computed from weighted
//! accelerations (weighted RMS, crest factor, running RMS and MTVV, VDV, vector sum) and the
//! daily exposure A(8) compared with Directive 2002/44/EC's action and limit values. The thesis
//! frames the machine with exactly these quantities (Ch. I: "Acceleration signals are then
//! filtered through proper frequency weighting curves … The acceleration level is obtained by
//! computing the RMS of the filtered signals and choosing the worst axis or the vector sum",
//! then "compared to the thresholds, commonly referred to as Exposure Action Value and Exposure
//! Limit Value"; digest §6).
//!
//! It may use `nalgebra` (its complex type), `serde` and `thiserror`; nothing of sim,
//! scenario, record or report. Pure math on slices of samples.
//!
//! ## Analogue definition (ISO 2631-1:1997 Annex A; the same in ISO 8041)
//! With `s = j 2π f`, `ωi = 2π fi`, every weighting is the product of
//! - band-limiting high-pass (2nd-order Butterworth, `Q1 = 1/√2`):
//!   `Hh = s² / (s² + √2 ω1 s + ω1²)`;
//! - band-limiting low-pass (Butterworth, `Q2 = 1/√2`): `Hl = ω2² / (s² + √2 ω2 s + ω2²)`;
//! - acceleration–velocity transition: `Ht = (1 + s/ω3) / (1 + s/(Q4 ω4) + s²/ω4²)`
//!   (`f3 = ∞`: numerator 1; `f4 = ∞`: `Ht = 1`);
//! - upward step: `Hs = (1 + s/(Q5 ω5) + s²/ω5²) / (1 + s/(Q6 ω6) + s²/ω6²) · (ω5/ω6)²`
//!   (`f5 = f6 = ∞`: `Hs = 1`).
//!
//! Parameters ([`Weighting::params`]), as tabulated by ISO 2631-1:1997 Annex A and repeated in
//! ISO 8041's parameter table (reproduced in the Larson Davis HVM200 Reference Manual, Table 3.1,
//! "source: ISO 8041"), all gains K = 1:
//!
//! | W  | f1 Hz | f2 Hz | f3 Hz | f4 Hz | Q4   | f5 Hz  | Q5   | f6 Hz | Q6   | use |
//! |----|-------|-------|-------|-------|------|--------|------|-------|------|-----|
//! | Wk | 0.4   | 100   | 12.5  | 12.5  | 0.63 | 2.37   | 0.91 | 3.35  | 0.91 | z, seated/standing/recumbent |
//! | Wd | 0.4   | 100   | 2     | 2     | 0.63 | ∞      |      | ∞     |      | x, y, seated/standing |
//! | Wc | 0.4   | 100   | 8     | 8     | 0.63 | ∞      |      | ∞     |      | seat back x |
//! | We | 0.4   | 100   | 1     | 1     | 0.63 | ∞      |      | ∞     |      | rotational |
//! | Wf | 0.08  | 0.63  | ∞     | 0.25  | 0.86 | 0.0625 | 0.80 | 0.10  | 0.80 | motion sickness |
//! | Wj | 0.4   | 100   | ∞     | ∞     |      | 3.75   | 0.91 | 5.32  | 0.91 | head, recumbent |
//!
//! ## Digital realisation: exact poles, magnitude-matched numerators
//! No Rust crate implements ISO 2631 weightings, so the filters are designed here; each factor
//! above becomes one second-order section (direct form II transposed) at the signal's rate.
//! The design rule, per section:
//! - **poles**: matched exactly, `z = e^{sT}` (the analogue resonances land where they are);
//! - **finite zeros** (the high-pass's double zero at `s = 0`, the upward step's pair): matched
//!   exactly too, gain set where the section is flat (high-pass at Nyquist, step at DC);
//! - **zeros at infinity** (low-pass: two; transition: one, or two with `f3 = ∞`) have no image
//!   under `z = e^{sT}`. Their numerator `b0 + b1 z⁻¹ + b2 z⁻²` is chosen so that
//!   `|Hd|² = |Ha|²` exactly at three frequencies: DC, the section's pole frequency `f0`
//!   (clipped to 0.002–0.4 fs) and a third `fm` — the top of the weighting's nominal range `0.8 f2`
//!   (80 Hz; 0.5 Hz for Wf) for sections below it, `0.45 fs` for the band-limiting low-pass
//!   itself, Nyquist when the top lies below 0.01 fs (the conditions would become singular to
//!   `(2π fm/fs)²` there). This is the magnitude-matching of M. Vicanek, "Matched second order digital
//!   filters" (2016), with the match points chosen for the nominal band. Writing
//!   `|B(e^{jω})|² = B0 cos²(ω/2) + B1 sin²(ω/2) + B2 sin²ω`, the three conditions are linear
//!   in `B0, B1, B2`, and `b0 = (S + √(S² + B2))/2`, `b1 = (√B0 − √B1)/2`, `b2 = −B2/(4 b0)` with
//!   `S = (√B0 + √B1)/2` is the minimum-phase factor.
//!
//! **Phase**: the digital phase is the analogue phase plus a constant time *advance* of about
//! one sample (1.09 samples for Wk at 1024 Hz; residual after removing it 0.06° from 0.5 to
//! 80 Hz, 2.3° at 250 Hz). A constant shift changes none of the metrics below (RMS, peak,
//! running RMS, VDV are shift-invariant), so the weighted history is the analogue one, shifted.
//!
//! Why not the alternatives (measured, see the README and `tests/analysis_exposure.rs`): the
//! bilinear transform pre-warped at each section's corner stays 0.12 dB off at 80 Hz with
//! 1024 Hz sampling (the transition's 1/f slope is compressed by `tan(πf/fs)/(πf/fs)`), and
//! plain pole-zero matching (zeros at infinity put at `z = −1`) is 0.56 dB off; the design above
//! is within 0.001 dB from 0.5 to 80 Hz at 1024 Hz, 0.05 dB at 400 Hz and 0.5 dB at 250 Hz.
//!
//! **Lowest sampling rate**: [`min_sample_rate_hz`] `= 2.5 f2` (250 Hz for the band-limited
//! weightings): the Nyquist frequency must lie above the band limit `f2` (at 2 f2 the low-pass
//! corner would sit on Nyquist and no second-order section can shape it); 1.25 f2 leaves the
//! low-pass corner at 0.8 Nyquist, where the design above still holds 0.5 dB in the nominal range.
//!
//! ## Metrics (ISO 2631-1:1997 clause 6; Directive 2002/44/EC Annex B)
//! - weighted RMS `a_w = [1/T ∫ a_w²(t) dt]^½` (eq. 1), discretely the mean over all samples;
//! - crest factor: `max |a_w(t)| / a_w` (6.2.1; the basic method suffices up to 9);
//! - running RMS with **linear integration** (eq. 5), `τ = 1 s`:
//!   `a_w(t0) = [1/τ ∫_{t0−τ}^{t0} a_w²(t) dt]^½`, evaluated at every sample with a full window;
//!   MTVV = its maximum (eq. 7);
//! - VDV `= [∫ a_w⁴(t) dt]^¼` in m/s^1.75 (eq. 8), the integral by the rectangle rule;
//! - vector sum `a_v = (kx² a_wx² + ky² a_wy² + kz² a_wz²)^½` (eq. 10) with the health factors
//!   `kx = ky = 1.4, kz = 1` (7.2.3, which the directive also uses) and with the comfort factors
//!   of a standing person on the floor `k = 1, 1, 1` (8.2.2); both are reported;
//! - daily exposure (directive, Annex B, seated or standing worker): `A(8) = max(1.4 a_wx,
//!   1.4 a_wy, a_wz) · √(T / 8 h)` against the action value 0.5 m/s² and the limit value
//!   1.15 m/s²; the daily VDV is `max(1.4 VDVx, 1.4 VDVy, VDVz)` extrapolated from the measured
//!   duration `Tm` to the exposure `T` as `VDV · (T / Tm)^¼` (the fourth-power dose adds over
//!   repeated periods like the one measured), against 9.1 and 21 m/s^1.75.
//!
//! ```
//! use deltatwin::analysis::exposure::{DigitalWeighting, Weighting};
//! let w = DigitalWeighting::design(Weighting::Wk, 1024.0).unwrap();
//! let exact = Weighting::Wk.analogue_gain(8.0);
//! assert!((w.gain(8.0) / exact - 1.0).abs() < 1e-3);
//! assert!((exact - 1.036).abs() < 0.001); // ISO 2631-1 Table 3: Wk(8 Hz) = 1036/1000
//! ```

mod metrics;
mod weighting;

pub use metrics::{crest_factor, mtvv, rms, running_rms, vdv};
pub use weighting::{
    AnalogueSection, Biquad, DigitalWeighting, SectionKind, Weighting, WeightingParams,
    min_sample_rate_hz,
};

use serde::Serialize;

/// Running-RMS integration time of ISO 2631-1 eq. 5 for the MTVV, s.
pub const RUNNING_RMS_TAU_S: f64 = 1.0;
/// Multiplying factor of the horizontal axes for health (ISO 2631-1 7.2.3; Directive
/// 2002/44/EC Annex B for a seated or standing worker).
pub const K_HORIZONTAL_HEALTH: f64 = 1.4;
/// Directive 2002/44/EC Art. 3: daily exposure action value, A(8), m/s².
pub const ACTION_VALUE_A8_MPS2: f64 = 0.5;
/// Directive 2002/44/EC Art. 3: daily exposure limit value, A(8), m/s².
pub const LIMIT_VALUE_A8_MPS2: f64 = 1.15;
/// Directive 2002/44/EC Art. 3: action value as a vibration dose value, m/s^1.75.
pub const ACTION_VALUE_VDV_MPS1_75: f64 = 9.1;
/// Directive 2002/44/EC Art. 3: limit value as a vibration dose value, m/s^1.75.
pub const LIMIT_VALUE_VDV_MPS1_75: f64 = 21.0;
/// Reference duration of the daily exposure A(8), h.
pub const REFERENCE_DURATION_H: f64 = 8.0;
/// Ratio of the lowest accepted sampling rate to the band limit f2 (see the module doc).
pub const MIN_RATE_OVER_F2: f64 = 2.5;

/// Errors of the exposure computations: each names the offending value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ExposureError {
    #[error(
        "sampling rate {fs_hz} Hz is too low for weighting {weighting:?}: at least {min_hz} Hz \
         (2.5 × its band limit {f2_hz} Hz) is needed"
    )]
    SampleRateTooLow {
        weighting: Weighting,
        fs_hz: f64,
        min_hz: f64,
        f2_hz: f64,
    },
    #[error("sampling rate {fs_hz} Hz is not a finite positive number")]
    BadSampleRate { fs_hz: f64 },
    #[error(
        "{samples} samples at {fs_hz} Hz ({duration_s} s) are shorter than the {needed_s} s \
         running-RMS window"
    )]
    TooShort {
        samples: usize,
        fs_hz: f64,
        duration_s: f64,
        needed_s: f64,
    },
    #[error("sample {index} of axis {axis} is {value}, not a finite number")]
    NonFiniteSample {
        axis: &'static str,
        index: usize,
        value: f64,
    },
    #[error("the axes differ in length: x {x}, y {y}, z {z} samples")]
    LengthMismatch { x: usize, y: usize, z: usize },
    #[error("exposure time {hours} h is not a finite positive number")]
    BadExposureTime { hours: f64 },
    #[error("measured duration {seconds} s is not a finite positive number")]
    BadMeasuredDuration { seconds: f64 },
    #[error(
        "the {section} section of {weighting:?} has no real magnitude-matched numerator at \
         {fs_hz} Hz"
    )]
    DesignFailed {
        weighting: Weighting,
        section: &'static str,
        fs_hz: f64,
    },
}

/// Exposure metrics of one axis.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AxisExposure {
    pub axis: &'static str,
    pub weighting: Weighting,
    /// Multiplying factor for health and the directive (1.4 horizontal, 1 vertical).
    pub k_health: f64,
    pub unweighted_rms_mps2: f64,
    pub weighted_rms_mps2: f64,
    pub weighted_peak_mps2: f64,
    pub crest_factor: f64,
    pub mtvv_mps2: f64,
    pub vdv_mps1_75: f64,
}

impl AxisExposure {
    /// Weights `accel_mps2` with `weighting` at `fs_hz` and computes every metric.
    pub fn compute(
        axis: &'static str,
        weighting: Weighting,
        k_health: f64,
        accel_mps2: &[f64],
        fs_hz: f64,
    ) -> Result<(Self, Vec<f64>), ExposureError> {
        check_samples(axis, accel_mps2, fs_hz)?;
        let w = DigitalWeighting::design(weighting, fs_hz)?.filter(accel_mps2);
        let e = AxisExposure {
            axis,
            weighting,
            k_health,
            unweighted_rms_mps2: rms(accel_mps2),
            weighted_rms_mps2: rms(&w),
            weighted_peak_mps2: w.iter().fold(0.0f64, |m, v| m.max(v.abs())),
            crest_factor: crest_factor(&w),
            mtvv_mps2: mtvv(&w, fs_hz, RUNNING_RMS_TAU_S),
            vdv_mps1_75: vdv(&w, fs_hz),
        };
        Ok((e, w))
    }
}

fn check_samples(axis: &'static str, x: &[f64], fs_hz: f64) -> Result<(), ExposureError> {
    if !(fs_hz.is_finite() && fs_hz > 0.0) {
        return Err(ExposureError::BadSampleRate { fs_hz });
    }
    let needed = (RUNNING_RMS_TAU_S * fs_hz).round() as usize;
    if x.len() < needed.max(1) {
        return Err(ExposureError::TooShort {
            samples: x.len(),
            fs_hz,
            duration_s: x.len() as f64 / fs_hz,
            needed_s: RUNNING_RMS_TAU_S,
        });
    }
    if let Some((index, &value)) = x.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(ExposureError::NonFiniteSample { axis, index, value });
    }
    Ok(())
}

/// Daily exposure by the directive's rule for a seated or standing worker.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DailyExposure {
    pub exposure_h: f64,
    pub measured_s: f64,
    /// The axis whose `k · a_w` is the highest.
    pub governing_axis: &'static str,
    /// `max(1.4 a_wx, 1.4 a_wy, a_wz)`, m/s².
    pub governing_weighted_rms_mps2: f64,
    /// `A(8) = governing a_w · √(T / 8 h)`, m/s².
    pub a8_mps2: f64,
    pub action_value_a8_mps2: f64,
    pub limit_value_a8_mps2: f64,
    pub a8_above_action: bool,
    pub a8_above_limit: bool,
    /// Axis of `max(1.4 VDVx, 1.4 VDVy, VDVz)`.
    pub vdv_governing_axis: &'static str,
    /// `max(1.4 VDVx, 1.4 VDVy, VDVz)` over the measured duration, m/s^1.75.
    pub vdv_measured_mps1_75: f64,
    /// The measured VDV extrapolated to the exposure time, `VDV (T / Tm)^¼`, m/s^1.75.
    pub vdv_daily_mps1_75: f64,
    pub action_value_vdv_mps1_75: f64,
    pub limit_value_vdv_mps1_75: f64,
    pub vdv_above_action: bool,
    pub vdv_above_limit: bool,
}

/// `A(8) = a_w √(T / 8 h)` for an exposure of `exposure_h` hours.
pub fn a8_mps2(weighted_rms_mps2: f64, exposure_h: f64) -> Result<f64, ExposureError> {
    check_hours(exposure_h)?;
    Ok(weighted_rms_mps2 * (exposure_h / REFERENCE_DURATION_H).sqrt())
}

fn check_hours(hours: f64) -> Result<(), ExposureError> {
    if hours.is_finite() && hours > 0.0 {
        Ok(())
    } else {
        Err(ExposureError::BadExposureTime { hours })
    }
}

fn governing(axes: &[AxisExposure], value: impl Fn(&AxisExposure) -> f64) -> (&'static str, f64) {
    axes.iter()
        .map(|a| (a.axis, a.k_health * value(a)))
        .fold(
            ("z", f64::NEG_INFINITY),
            |m, c| if c.1 > m.1 { c } else { m },
        )
}

impl DailyExposure {
    /// The directive's daily values from per-axis metrics over `measured_s`.
    pub fn from_axes(
        axes: &[AxisExposure],
        measured_s: f64,
        exposure_h: f64,
    ) -> Result<Self, ExposureError> {
        check_hours(exposure_h)?;
        if !(measured_s.is_finite() && measured_s > 0.0) {
            return Err(ExposureError::BadMeasuredDuration {
                seconds: measured_s,
            });
        }
        let (governing_axis, aw) = governing(axes, |a| a.weighted_rms_mps2);
        let (vdv_governing_axis, vdv_m) = governing(axes, |a| a.vdv_mps1_75);
        let a8 = a8_mps2(aw, exposure_h)?;
        let vdv_daily = vdv_m * (exposure_h * 3600.0 / measured_s).powf(0.25);
        Ok(DailyExposure {
            exposure_h,
            measured_s,
            governing_axis,
            governing_weighted_rms_mps2: aw,
            a8_mps2: a8,
            action_value_a8_mps2: ACTION_VALUE_A8_MPS2,
            limit_value_a8_mps2: LIMIT_VALUE_A8_MPS2,
            a8_above_action: a8 > ACTION_VALUE_A8_MPS2,
            a8_above_limit: a8 > LIMIT_VALUE_A8_MPS2,
            vdv_governing_axis,
            vdv_measured_mps1_75: vdv_m,
            vdv_daily_mps1_75: vdv_daily,
            action_value_vdv_mps1_75: ACTION_VALUE_VDV_MPS1_75,
            limit_value_vdv_mps1_75: LIMIT_VALUE_VDV_MPS1_75,
            vdv_above_action: vdv_daily > ACTION_VALUE_VDV_MPS1_75,
            vdv_above_limit: vdv_daily > LIMIT_VALUE_VDV_MPS1_75,
        })
    }
}

/// Whole-body exposure of a person standing on the measured surface.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StandingExposure {
    pub fs_hz: f64,
    pub samples: usize,
    pub duration_s: f64,
    pub running_rms_tau_s: f64,
    /// x, y (Wd, k = 1.4) and z (Wk, k = 1).
    pub axes: Vec<AxisExposure>,
    /// `(1.4² a_wx² + 1.4² a_wy² + a_wz²)^½` (ISO 2631-1 eq. 10, health factors), m/s².
    pub vector_sum_health_mps2: f64,
    /// `(a_wx² + a_wy² + a_wz²)^½` (eq. 10, comfort factors of a standing person), m/s².
    pub vector_sum_comfort_mps2: f64,
    pub daily: DailyExposure,
}

/// Weighted time histories of the three axes (m/s²), as [`assess_standing`] computed them.
#[derive(Clone, Debug, PartialEq)]
pub struct WeightedHistories {
    pub x_mps2: Vec<f64>,
    pub y_mps2: Vec<f64>,
    pub z_mps2: Vec<f64>,
}

/// ISO 2631-1 exposure of a standing person from the floor accelerations (x, y horizontal, z
/// vertical, m/s²) sampled at `fs_hz`, with the directive's daily values for `exposure_h` hours.
pub fn assess_standing(
    x_mps2: &[f64],
    y_mps2: &[f64],
    z_mps2: &[f64],
    fs_hz: f64,
    exposure_h: f64,
) -> Result<(StandingExposure, WeightedHistories), ExposureError> {
    if x_mps2.len() != y_mps2.len() || x_mps2.len() != z_mps2.len() {
        return Err(ExposureError::LengthMismatch {
            x: x_mps2.len(),
            y: y_mps2.len(),
            z: z_mps2.len(),
        });
    }
    check_hours(exposure_h)?;
    let k = K_HORIZONTAL_HEALTH;
    let (ex, wx) = AxisExposure::compute("x", Weighting::Wd, k, x_mps2, fs_hz)?;
    let (ey, wy) = AxisExposure::compute("y", Weighting::Wd, k, y_mps2, fs_hz)?;
    let (ez, wz) = AxisExposure::compute("z", Weighting::Wk, 1.0, z_mps2, fs_hz)?;
    let axes = vec![ex, ey, ez];
    let sum = |k: [f64; 3]| {
        axes.iter()
            .zip(k)
            .map(|(a, k)| (k * a.weighted_rms_mps2).powi(2))
            .sum::<f64>()
            .sqrt()
    };
    let duration_s = x_mps2.len() as f64 / fs_hz;
    let daily = DailyExposure::from_axes(&axes, duration_s, exposure_h)?;
    let e = StandingExposure {
        fs_hz,
        samples: x_mps2.len(),
        duration_s,
        running_rms_tau_s: RUNNING_RMS_TAU_S,
        vector_sum_health_mps2: sum([k, k, 1.0]),
        vector_sum_comfort_mps2: sum([1.0, 1.0, 1.0]),
        axes,
        daily,
    };
    Ok((
        e,
        WeightedHistories {
            x_mps2: wx,
            y_mps2: wy,
            z_mps2: wz,
        },
    ))
}
