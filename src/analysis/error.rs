//! Typed errors of the analysis routines; every variant names the offending value.

use thiserror::Error;

/// What can be wrong with an analysis request.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum AnalysisError {
    /// The signal has no samples.
    #[error("signal is empty")]
    EmptySignal,
    /// A segment does not fit in the signal.
    #[error("segment of {segment_len} samples is longer than the signal ({signal_len} samples)")]
    SegmentLongerThanSignal {
        segment_len: usize,
        signal_len: usize,
    },
    /// A segment given in seconds is not a whole number of samples.
    #[error("segment of {segment_s} s at {fs_hz} Hz is {samples} samples, not a whole number")]
    NonIntegerSegment {
        segment_s: f64,
        fs_hz: f64,
        samples: f64,
    },
    /// A segment must hold at least two samples.
    #[error("segment of {segment_len} samples is too short (need at least 2)")]
    SegmentTooShort { segment_len: usize },
    /// Overlap must be shorter than the segment.
    #[error("overlap of {overlap_len} samples must be shorter than the segment ({segment_len})")]
    OverlapTooLarge {
        overlap_len: usize,
        segment_len: usize,
    },
    /// Two channels that must have the same length do not.
    #[error("channel lengths differ: {a_len} vs {b_len} samples")]
    LengthMismatch { a_len: usize, b_len: usize },
    /// A quantity that must be positive and finite is not.
    #[error("{name} must be positive and finite, got {value}")]
    NotPositive { name: &'static str, value: f64 },
    /// The band is empty, reversed or not finite.
    #[error("band [{f_lo_hz}, {f_hi_hz}] Hz is empty or reversed")]
    InvalidBand { f_lo_hz: f64, f_hi_hz: f64 },
    /// A frequency is above the Nyquist frequency.
    #[error("frequency {freq_hz} Hz is above the Nyquist frequency {nyquist_hz} Hz")]
    AboveNyquist { freq_hz: f64, nyquist_hz: f64 },
    /// No bin of the frequency grid falls in the band.
    #[error("no frequency bin in [{f_lo_hz}, {f_hi_hz}] Hz (resolution {resolution_hz} Hz)")]
    NoBinInBand {
        f_lo_hz: f64,
        f_hi_hz: f64,
        resolution_hz: f64,
    },
    /// Two spectra to compare are not on the same frequency grid.
    #[error(
        "spectra on different grids: {a_bins} bins of {a_resolution_hz} Hz vs {b_bins} bins of {b_resolution_hz} Hz"
    )]
    GridMismatch {
        a_bins: usize,
        a_resolution_hz: f64,
        b_bins: usize,
        b_resolution_hz: f64,
    },
    /// Complex averaging needs an integer number of periods of the fundamental per segment.
    #[error("segment of {segment_s} s holds {periods} periods of {freq_hz} Hz, not an integer")]
    NotIntegerPeriods {
        freq_hz: f64,
        segment_s: f64,
        periods: f64,
    },
    /// A normalisation or reference value is zero.
    #[error("reference {name} is zero")]
    ZeroReference { name: &'static str },
    /// A least-squares tone fit is singular (frequency 0 or too few samples).
    #[error("tone fit at {freq_hz} Hz over {len} samples is singular")]
    SingularToneFit { freq_hz: f64, len: usize },
}

pub(crate) fn check_positive(name: &'static str, value: f64) -> Result<f64, AnalysisError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(AnalysisError::NotPositive { name, value })
    }
}
