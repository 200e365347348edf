//! 1X–4X harmonics by complex averaging over segments of integer periods (thesis 3.2.2b:
//! 4 s of steady state cut into four 1 s segments, spectra complex-averaged, moduli of the
//! excitation frequency and of 2X, 3X, 4X normalised by the platform centre's 1X).
//!
//! With a rectangular window and an integer number of fundamental periods per segment, every
//! harmonic sits exactly on a bin (no leakage) and has the same phase at every segment start,
//! so the complex mean keeps it intact while unsynchronised noise averages down.

use rustfft::num_complex::Complex64;
use serde::Serialize;

use super::error::{AnalysisError, check_positive};
use super::spectrum::{Averaging, segment_ffts};
use super::window::Window;

/// One harmonic line of the complex-averaged spectrum.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct HarmonicLine {
    /// 1 for the fundamental (1X), 2 for 2X, …
    pub order: usize,
    /// `order · fundamental`, Hz.
    pub freq_hz: f64,
    /// Peak amplitude `2 |X̄_k| / N`, units of the signal.
    pub amplitude: f64,
    /// Phase `arg X̄_k`, rad, convention `A cos(2π f τ + φ)` from each segment start.
    pub phase_rad: f64,
}

/// The harmonic lines of one channel.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Harmonics {
    /// Fundamental, Hz.
    pub fundamental_hz: f64,
    /// Segments complex-averaged.
    pub segments: usize,
    /// Samples per segment.
    pub segment_len: usize,
    /// Lines for orders `1..=orders`.
    pub lines: Vec<HarmonicLine>,
}

impl Harmonics {
    /// Line amplitudes divided by `reference`'s 1X amplitude (the thesis divides every channel
    /// by the platform centre's 1X). Errors if that 1X is zero.
    pub fn normalised_by(&self, reference: &Harmonics) -> Result<Vec<f64>, AnalysisError> {
        let r = reference.lines.first().map(|l| l.amplitude).unwrap_or(0.0);
        if r == 0.0 {
            return Err(AnalysisError::ZeroReference {
                name: "1X amplitude",
            });
        }
        Ok(self.lines.iter().map(|l| l.amplitude / r).collect())
    }
}

/// Harmonics `1..=orders` of `fundamental_hz` in `x`: non-overlapping rectangular segments of
/// `segment_len` samples (trailing samples dropped), complex mean of their DFTs.
///
/// Errors: the segment does not hold an integer number of periods (within 1e-6 period),
/// the highest order is at or above Nyquist, the segment does not fit, bad rate/frequency.
pub fn harmonics(
    x: &[f64],
    fs_hz: f64,
    fundamental_hz: f64,
    segment_len: usize,
    orders: usize,
) -> Result<Harmonics, AnalysisError> {
    check_positive("fs_hz", fs_hz)?;
    check_positive("fundamental_hz", fundamental_hz)?;
    let segment_s = segment_len as f64 / fs_hz;
    let periods = fundamental_hz * segment_s;
    let bin = periods.round();
    if (periods - bin).abs() > 1e-6 || bin < 1.0 {
        return Err(AnalysisError::NotIntegerPeriods {
            freq_hz: fundamental_hz,
            segment_s,
            periods,
        });
    }
    let bin = bin as usize;
    let top = orders.max(1) * bin;
    if 2 * top >= segment_len {
        return Err(AnalysisError::AboveNyquist {
            freq_hz: orders.max(1) as f64 * fundamental_hz,
            nyquist_hz: fs_hz / 2.0,
        });
    }
    let s = segment_ffts(x, fs_hz, &Averaging::new(segment_len, Window::Rectangular))?;
    let m = s.ffts.len() as f64;
    let lines = (1..=orders)
        .map(|order| {
            let k = order * bin;
            let mean: Complex64 = s.ffts.iter().map(|f| f[k]).sum::<Complex64>() / m;
            HarmonicLine {
                order,
                freq_hz: order as f64 * fundamental_hz,
                amplitude: 2.0 * mean.norm() / segment_len as f64,
                phase_rad: mean.arg(),
            }
        })
        .collect();
    Ok(Harmonics {
        fundamental_hz,
        segments: s.ffts.len(),
        segment_len,
        lines,
    })
}
