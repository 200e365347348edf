//! Sine, stepped sine (thesis 3.2.2) and the half-sine hammer pulse (EMA, 3.1.3).

use serde::Serialize;

use super::error::{SignalError, check_non_negative, check_positive};
use super::sample_count;

/// `amplitude_mps2 · sin(2π freq_hz t + phase_rad)` sampled at `t_n = n / fs_hz` for
/// `duration_s` (integer sample count). `amplitude_mps2` is the **peak**; the thesis's
/// "1 m/s² RMS" sine is `amplitude_mps2 = √2`.
pub fn sine(
    freq_hz: f64,
    amplitude_mps2: f64,
    phase_rad: f64,
    duration_s: f64,
    fs_hz: f64,
) -> Result<Vec<f64>, SignalError> {
    let n = sample_count(duration_s, fs_hz)?;
    check_positive("freq_hz", freq_hz)?;
    check_non_negative("amplitude_mps2", amplitude_mps2)?;
    if freq_hz >= fs_hz / 2.0 {
        return Err(SignalError::BandAboveNyquist {
            f_hi_hz: freq_hz,
            nyquist_hz: fs_hz / 2.0,
        });
    }
    let w = std::f64::consts::TAU * freq_hz;
    Ok((0..n)
        .map(|i| amplitude_mps2 * (w * i as f64 / fs_hz + phase_rad).sin())
        .collect())
}

/// One step of a stepped sine.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SineStep {
    /// Frequency, Hz.
    pub freq_hz: f64,
    /// Peak amplitude, m/s².
    pub amplitude_mps2: f64,
    /// Duration of the step including its ramps, s.
    pub duration_s: f64,
}

/// The thesis's low-frequency reduction (3.2.2b): the imposed amplitude is the nominal one,
/// capped at 0.5 m/s² at 1 Hz, 1 at 2 Hz, 1.5 at 3 Hz and 2 between 4 and 6 Hz (displacement
/// limits). Frequencies between the listed ones take the cap of the next listed frequency up
/// (e.g. 1.5 Hz → 1 m/s²); above 6 Hz there is no cap. The thesis calls these "amplitude" and
/// "maximum acceleration", so they are read as peak values (an interpretation).
pub fn thesis_stepped_sine_amplitude_mps2(freq_hz: f64, nominal_mps2: f64) -> f64 {
    let cap = if freq_hz <= 1.0 {
        0.5
    } else if freq_hz <= 2.0 {
        1.0
    } else if freq_hz <= 3.0 {
        1.5
    } else if freq_hz <= 6.0 {
        2.0
    } else {
        f64::INFINITY
    };
    nominal_mps2.min(cap)
}

/// The thesis stepped-sine plan: 1–30 Hz in 1 Hz steps at `nominal_mps2` (1 or 5 in the
/// thesis) with the low-frequency reductions, each step lasting `step_duration_s`.
pub fn thesis_stepped_sine_plan(nominal_mps2: f64, step_duration_s: f64) -> Vec<SineStep> {
    (1..=30)
        .map(|f| {
            let freq_hz = f as f64;
            SineStep {
                freq_hz,
                amplitude_mps2: thesis_stepped_sine_amplitude_mps2(freq_hz, nominal_mps2),
                duration_s: step_duration_s,
            }
        })
        .collect()
}

/// A stepped sine: the steps back to back in one record.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SteppedSine {
    /// Sampling rate, Hz.
    pub fs_hz: f64,
    /// The steps.
    pub steps: Vec<SineStep>,
    /// Raised-cosine ramp at each end of each step, s.
    pub ramp_s: f64,
    /// Acceleration, m/s².
    pub accel_mps2: Vec<f64>,
    /// Index of the first sample of each step.
    pub step_start: Vec<usize>,
}

impl SteppedSine {
    /// Sample range of step `i` without its two ramps: the steady-state part to analyse.
    pub fn steady_range(&self, i: usize) -> std::ops::Range<usize> {
        let ramp = (self.ramp_s * self.fs_hz).round() as usize;
        let start = self.step_start[i];
        let end = self
            .step_start
            .get(i + 1)
            .copied()
            .unwrap_or(self.accel_mps2.len());
        // `stepped_sine` guarantees 2 · ramp <= step length.
        (start + ramp)..(end - ramp)
    }
}

/// Concatenates the steps. Each step is `A sin(2π f τ)` with `τ` the time since the step start
/// (so every step starts at zero acceleration), multiplied by a raised-cosine envelope rising
/// over `ramp_s` at the start and falling over `ramp_s` at the end (`ramp_s = 0`: none). The
/// ramps keep the acceleration continuous between steps and limit the velocity offset a sudden
/// start would leave; integrate with [`super::integrate_detrended`].
pub fn stepped_sine(
    steps: &[SineStep],
    fs_hz: f64,
    ramp_s: f64,
) -> Result<SteppedSine, SignalError> {
    if steps.is_empty() {
        return Err(SignalError::Empty { name: "steps" });
    }
    check_non_negative("ramp_s", ramp_s)?;
    let ramp = (ramp_s * fs_hz).round() as usize;
    let mut accel = Vec::new();
    let mut step_start = Vec::with_capacity(steps.len());
    for step in steps {
        let mut x = sine(
            step.freq_hz,
            step.amplitude_mps2,
            0.0,
            step.duration_s,
            fs_hz,
        )?;
        if 2 * ramp > x.len() {
            return Err(SignalError::TooShort {
                len: x.len(),
                min_len: 2 * ramp,
            });
        }
        let len = x.len();
        for i in 0..ramp {
            let g = 0.5 * (1.0 - (std::f64::consts::PI * i as f64 / ramp as f64).cos());
            x[i] *= g;
            x[len - 1 - i] *= g;
        }
        step_start.push(accel.len());
        accel.extend(x);
    }
    Ok(SteppedSine {
        fs_hz,
        steps: steps.to_vec(),
        ramp_s,
        accel_mps2: accel,
        step_start,
    })
}

/// Half-sine force/acceleration pulse, the usual model of an impact-hammer hit:
/// `peak · sin(π (t − start_s) / width_s)` for `start_s <= t <= start_s + width_s`, zero
/// elsewhere, over a record of `duration_s`. Its area is `2 peak width / π` and its spectrum is
/// nearly flat up to about `1 / width_s` (a softer tip = wider pulse = lower cut-off).
pub fn half_sine_pulse(
    peak: f64,
    width_s: f64,
    start_s: f64,
    duration_s: f64,
    fs_hz: f64,
) -> Result<Vec<f64>, SignalError> {
    let n = sample_count(duration_s, fs_hz)?;
    check_positive("width_s", width_s)?;
    check_non_negative("start_s", start_s)?;
    Ok((0..n)
        .map(|i| {
            let tau = i as f64 / fs_hz - start_s;
            if (0.0..=width_s).contains(&tau) {
                peak * (std::f64::consts::PI * tau / width_s).sin()
            } else {
                0.0
            }
        })
        .collect())
}
