//! Typed errors of the signal generators; every variant names the offending value.

use thiserror::Error;

/// What can be wrong with a signal request.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SignalError {
    /// A quantity that must be strictly positive and finite is not.
    #[error("{name} must be positive and finite, got {value}")]
    NotPositive { name: &'static str, value: f64 },
    /// A quantity that must be non-negative and finite is not.
    #[error("{name} must be non-negative and finite, got {value}")]
    Negative { name: &'static str, value: f64 },
    /// `duration_s · fs_hz` is not an integer number of samples.
    #[error("duration {duration_s} s at {fs_hz} Hz is {samples} samples, not an integer")]
    NonIntegerSampleCount {
        duration_s: f64,
        fs_hz: f64,
        samples: f64,
    },
    /// The band is empty or reversed.
    #[error("band [{f_lo_hz}, {f_hi_hz}] Hz is empty or reversed")]
    InvalidBand { f_lo_hz: f64, f_hi_hz: f64 },
    /// The upper band edge is at or above the Nyquist frequency of the record.
    #[error("band edge {f_hi_hz} Hz is at or above the Nyquist frequency {nyquist_hz} Hz")]
    BandAboveNyquist { f_hi_hz: f64, nyquist_hz: f64 },
    /// No multiple of `1/T` falls inside the band.
    #[error("no harmonic of 1/{duration_s} s falls in [{f_lo_hz}, {f_hi_hz}] Hz")]
    NoHarmonicInBand {
        f_lo_hz: f64,
        f_hi_hz: f64,
        duration_s: f64,
    },
    /// RMS scaling was requested for a signal whose RMS is zero.
    #[error("cannot scale a signal of zero RMS to {target_rms} RMS")]
    ZeroRms { target_rms: f64 },
    /// A signal is too short for the operation.
    #[error("signal of {len} samples is too short: need at least {min_len}")]
    TooShort { len: usize, min_len: usize },
    /// A list that must not be empty is empty.
    #[error("{name} is empty")]
    Empty { name: &'static str },
    /// Two signals that must share a length do not.
    #[error("axis lengths differ: x {x_len}, y {y_len}, z {z_len}")]
    AxisLengthMismatch {
        x_len: usize,
        y_len: usize,
        z_len: usize,
    },
}

pub(crate) fn check_positive(name: &'static str, value: f64) -> Result<f64, SignalError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(SignalError::NotPositive { name, value })
    }
}

pub(crate) fn check_non_negative(name: &'static str, value: f64) -> Result<f64, SignalError> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(SignalError::Negative { name, value })
    }
}

/// Checks `0 <= f_lo < f_hi < fs/2`.
pub(crate) fn check_band(f_lo_hz: f64, f_hi_hz: f64, fs_hz: f64) -> Result<(), SignalError> {
    if !(f_lo_hz.is_finite() && f_hi_hz.is_finite() && f_lo_hz >= 0.0 && f_hi_hz > f_lo_hz) {
        return Err(SignalError::InvalidBand { f_lo_hz, f_hi_hz });
    }
    let nyquist_hz = fs_hz / 2.0;
    if f_hi_hz >= nyquist_hz {
        return Err(SignalError::BandAboveNyquist {
            f_hi_hz,
            nyquist_hz,
        });
    }
    Ok(())
}
