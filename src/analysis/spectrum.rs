//! Segment-averaged spectra: linear spectrum, PSD (Welch), cross spectrum, H1/H2 and
//! coherence. The normalisation contract is in the [module doc](super).

use rustfft::{FftPlanner, num_complex::Complex64};
use serde::Serialize;

use super::error::{AnalysisError, check_positive};
use super::serde_complex;
use super::window::Window;

/// Per-segment detrending applied before the window.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Detrend {
    /// Raw samples (scipy `detrend=False`).
    None,
    /// Subtract each segment's mean (scipy `detrend='constant'`, its default).
    Mean,
}

/// How segments are cut and windowed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Averaging {
    /// Samples per segment `N` (resolution `fs / N`).
    pub segment_len: usize,
    /// Samples shared by consecutive segments (0: none, as in the thesis).
    pub overlap_len: usize,
    /// Window applied to every segment.
    pub window: Window,
    /// Per-segment detrending.
    pub detrend: Detrend,
}

impl Averaging {
    /// Segments of `segment_len` samples, no overlap, no detrending.
    pub fn new(segment_len: usize, window: Window) -> Self {
        Self {
            segment_len,
            overlap_len: 0,
            window,
            detrend: Detrend::None,
        }
    }

    /// Segments of `segment_s` seconds at `fs_hz` (must be a whole number of samples, within
    /// 1e-9), no overlap, no detrending. The thesis settings: platform spectra (3.2.1)
    /// `Averaging::from_seconds(1.0, 1024.0, Window::Hann)`; drive FRF (3.1.2, 12 windows of
    /// 10 s; the window is not stated) `Averaging::from_seconds(10.0, fs, Window::Hann)`.
    pub fn from_seconds(segment_s: f64, fs_hz: f64, window: Window) -> Result<Self, AnalysisError> {
        check_positive("segment_s", segment_s)?;
        check_positive("fs_hz", fs_hz)?;
        let n = segment_s * fs_hz;
        if (n - n.round()).abs() > 1e-9 * n.max(1.0) {
            return Err(AnalysisError::NonIntegerSegment {
                segment_s,
                fs_hz,
                samples: n,
            });
        }
        Ok(Self::new(n.round() as usize, window))
    }

    /// Sets the overlap, samples.
    pub fn with_overlap(mut self, overlap_len: usize) -> Self {
        self.overlap_len = overlap_len;
        self
    }

    /// Sets the detrending.
    pub fn with_detrend(mut self, detrend: Detrend) -> Self {
        self.detrend = detrend;
        self
    }

    /// Number of segments that fit in `signal_len` samples.
    pub fn segment_count(&self, signal_len: usize) -> Result<usize, AnalysisError> {
        self.validate(signal_len)?;
        let step = self.segment_len - self.overlap_len;
        Ok(1 + (signal_len - self.segment_len) / step)
    }

    fn validate(&self, signal_len: usize) -> Result<(), AnalysisError> {
        if signal_len == 0 {
            return Err(AnalysisError::EmptySignal);
        }
        if self.segment_len < 2 {
            return Err(AnalysisError::SegmentTooShort {
                segment_len: self.segment_len,
            });
        }
        if self.segment_len > signal_len {
            return Err(AnalysisError::SegmentLongerThanSignal {
                segment_len: self.segment_len,
                signal_len,
            });
        }
        if self.overlap_len >= self.segment_len {
            return Err(AnalysisError::OverlapTooLarge {
                overlap_len: self.overlap_len,
                segment_len: self.segment_len,
            });
        }
        Ok(())
    }
}

/// How the linear spectrum averages segments.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum SpectrumAverage {
    /// `sqrt(mean |X_k|²)`: averaged auto-spectrum (random or unsynchronised signals).
    Power,
    /// `|mean X_k|`: vector average (synchronous, integer-period signals; noise averages out).
    Complex,
}

/// Linear spectrum: RMS amplitude per bin, units of the signal (e.g. m/s²).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Spectrum {
    /// Bin frequencies `k fs / N`, Hz.
    pub freq_hz: Vec<f64>,
    /// RMS amplitude per bin, units of the signal.
    pub rms: Vec<f64>,
    /// Segments averaged.
    pub segments: usize,
    /// `fs / N`, Hz.
    pub resolution_hz: f64,
}

/// One-sided power spectral density.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Psd {
    /// Bin frequencies, Hz.
    pub freq_hz: Vec<f64>,
    /// Density, units²/Hz (e.g. (m/s²)²/Hz).
    pub density: Vec<f64>,
    /// Segments averaged.
    pub segments: usize,
    /// `fs / N`, Hz.
    pub resolution_hz: f64,
}

/// One-sided cross spectral density `P_xy` (conjugate on `x`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CrossSpectrum {
    /// Bin frequencies, Hz.
    pub freq_hz: Vec<f64>,
    /// `P_xy`, units_x·units_y/Hz, serialised as `[re, im]` pairs.
    #[serde(serialize_with = "serde_complex::vec")]
    pub pxy: Vec<Complex64>,
    /// Segments averaged.
    pub segments: usize,
    /// `fs / N`, Hz.
    pub resolution_hz: f64,
}

/// Magnitude-squared coherence.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Coherence {
    /// Bin frequencies, Hz.
    pub freq_hz: Vec<f64>,
    /// `γ² ∈ [0, 1]` (NaN where both auto-spectra vanish).
    pub coherence: Vec<f64>,
    /// Segments averaged.
    pub segments: usize,
}

/// Frequency response function estimates from input `x` to output `y`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Frf {
    /// Bin frequencies, Hz.
    pub freq_hz: Vec<f64>,
    /// `H1 = P_xy / P_xx` (noise on the output), units_y/units_x, `[re, im]` pairs.
    #[serde(serialize_with = "serde_complex::vec")]
    pub h1: Vec<Complex64>,
    /// `H2 = P_yy / conj(P_xy)` (noise on the input).
    #[serde(serialize_with = "serde_complex::vec")]
    pub h2: Vec<Complex64>,
    /// `γ² = |P_xy|² / (P_xx P_yy)`; note `γ² = H1 / H2`.
    pub coherence: Vec<f64>,
    /// Segments averaged.
    pub segments: usize,
    /// `fs / N`, Hz.
    pub resolution_hz: f64,
}

impl Frf {
    /// `|H1|` per bin.
    pub fn h1_magnitude(&self) -> Vec<f64> {
        self.h1.iter().map(|c| c.norm()).collect()
    }

    /// `arg H1` per bin, degrees in `(−180, 180]`.
    pub fn h1_phase_deg(&self) -> Vec<f64> {
        self.h1.iter().map(|c| c.arg().to_degrees()).collect()
    }
}

/// The windowed one-sided DFTs of every segment of one channel.
pub(crate) struct SegmentFfts {
    /// `ffts[s][k]`, `k = 0..=N/2`.
    pub ffts: Vec<Vec<Complex64>>,
    pub segment_len: usize,
    pub window_sum: f64,
    pub window_sq_sum: f64,
}

impl SegmentFfts {
    pub fn bins(&self) -> usize {
        self.segment_len / 2 + 1
    }

    /// One-sided fold factor `c_k`.
    pub fn fold(&self, k: usize) -> f64 {
        if k == 0 || 2 * k == self.segment_len {
            1.0
        } else {
            2.0
        }
    }

    pub fn freq_hz(&self, fs_hz: f64) -> Vec<f64> {
        (0..self.bins())
            .map(|k| k as f64 * fs_hz / self.segment_len as f64)
            .collect()
    }
}

pub(crate) fn segment_ffts(
    x: &[f64],
    fs_hz: f64,
    avg: &Averaging,
) -> Result<SegmentFfts, AnalysisError> {
    check_positive("fs_hz", fs_hz)?;
    let count = avg.segment_count(x.len())?;
    let n = avg.segment_len;
    let w = avg.window.samples(n, fs_hz)?;
    let step = n - avg.overlap_len;
    let fft = FftPlanner::new().plan_fft_forward(n);
    let mut scratch = vec![Complex64::new(0.0, 0.0); fft.get_inplace_scratch_len()];
    let mut ffts = Vec::with_capacity(count);
    for s in 0..count {
        let seg = &x[s * step..s * step + n];
        let mean = match avg.detrend {
            Detrend::None => 0.0,
            Detrend::Mean => seg.iter().sum::<f64>() / n as f64,
        };
        let mut buf: Vec<Complex64> = seg
            .iter()
            .zip(&w)
            .map(|(v, wv)| Complex64::new((v - mean) * wv, 0.0))
            .collect();
        fft.process_with_scratch(&mut buf, &mut scratch);
        buf.truncate(n / 2 + 1);
        ffts.push(buf);
    }
    Ok(SegmentFfts {
        ffts,
        segment_len: n,
        window_sum: w.iter().sum(),
        window_sq_sum: w.iter().map(|v| v * v).sum(),
    })
}

fn check_same_len(x: &[f64], y: &[f64]) -> Result<(), AnalysisError> {
    if x.len() != y.len() {
        return Err(AnalysisError::LengthMismatch {
            a_len: x.len(),
            b_len: y.len(),
        });
    }
    Ok(())
}

/// Linear spectrum (RMS amplitude per bin) of `x` sampled at `fs_hz`; see the contract.
pub fn linear_spectrum(
    x: &[f64],
    fs_hz: f64,
    avg: &Averaging,
    mode: SpectrumAverage,
) -> Result<Spectrum, AnalysisError> {
    let s = segment_ffts(x, fs_hz, avg)?;
    if s.window_sum == 0.0 {
        return Err(AnalysisError::ZeroReference { name: "window sum" });
    }
    let m = s.ffts.len() as f64;
    let rms = (0..s.bins())
        .map(|k| {
            let mag = match mode {
                SpectrumAverage::Power => {
                    (s.ffts.iter().map(|f| f[k].norm_sqr()).sum::<f64>() / m).sqrt()
                }
                SpectrumAverage::Complex => {
                    (s.ffts.iter().map(|f| f[k]).sum::<Complex64>() / m).norm()
                }
            };
            // sqrt(c_k): a peak-P sine gives |X_k| = P Σw / 2, i.e. RMS P/√2 = √2 |X_k| / Σw.
            s.fold(k).sqrt() * mag / s.window_sum
        })
        .collect();
    Ok(Spectrum {
        freq_hz: s.freq_hz(fs_hz),
        rms,
        segments: s.ffts.len(),
        resolution_hz: fs_hz / s.segment_len as f64,
    })
}

fn cross_density(a: &SegmentFfts, b: &SegmentFfts, fs_hz: f64) -> Vec<Complex64> {
    let m = a.ffts.len() as f64;
    let scale = 1.0 / (fs_hz * a.window_sq_sum * m);
    (0..a.bins())
        .map(|k| {
            let sum: Complex64 = a
                .ffts
                .iter()
                .zip(&b.ffts)
                .map(|(fa, fb)| fa[k].conj() * fb[k])
                .sum();
            sum * (a.fold(k) * scale)
        })
        .collect()
}

fn auto_density(a: &SegmentFfts, fs_hz: f64) -> Vec<f64> {
    let m = a.ffts.len() as f64;
    let scale = 1.0 / (fs_hz * a.window_sq_sum * m);
    (0..a.bins())
        .map(|k| a.ffts.iter().map(|f| f[k].norm_sqr()).sum::<f64>() * a.fold(k) * scale)
        .collect()
}

/// One-sided PSD by Welch's method (scipy `welch(..., scaling='density')`).
pub fn psd_welch(x: &[f64], fs_hz: f64, avg: &Averaging) -> Result<Psd, AnalysisError> {
    let s = segment_ffts(x, fs_hz, avg)?;
    if s.window_sq_sum == 0.0 {
        return Err(AnalysisError::ZeroReference {
            name: "window energy",
        });
    }
    Ok(Psd {
        freq_hz: s.freq_hz(fs_hz),
        density: auto_density(&s, fs_hz),
        segments: s.ffts.len(),
        resolution_hz: fs_hz / s.segment_len as f64,
    })
}

/// One-sided cross spectral density `P_xy` (scipy `csd(x, y, ...)`).
pub fn csd(
    x: &[f64],
    y: &[f64],
    fs_hz: f64,
    avg: &Averaging,
) -> Result<CrossSpectrum, AnalysisError> {
    check_same_len(x, y)?;
    let a = segment_ffts(x, fs_hz, avg)?;
    let b = segment_ffts(y, fs_hz, avg)?;
    if a.window_sq_sum == 0.0 {
        return Err(AnalysisError::ZeroReference {
            name: "window energy",
        });
    }
    Ok(CrossSpectrum {
        freq_hz: a.freq_hz(fs_hz),
        pxy: cross_density(&a, &b, fs_hz),
        segments: a.ffts.len(),
        resolution_hz: fs_hz / a.segment_len as f64,
    })
}

/// Magnitude-squared coherence (scipy `coherence(x, y, ...)`).
pub fn coherence(
    x: &[f64],
    y: &[f64],
    fs_hz: f64,
    avg: &Averaging,
) -> Result<Coherence, AnalysisError> {
    let f = frf_h1(x, y, fs_hz, avg)?;
    Ok(Coherence {
        freq_hz: f.freq_hz,
        coherence: f.coherence,
        segments: f.segments,
    })
}

/// H1, H2 and coherence from input `input` to output `output` (same length and rate).
/// Bins where the input has no power give NaN in H1 (0/0), as scipy's `Pxy/Pxx` does.
pub fn frf_h1(
    input: &[f64],
    output: &[f64],
    fs_hz: f64,
    avg: &Averaging,
) -> Result<Frf, AnalysisError> {
    check_same_len(input, output)?;
    let a = segment_ffts(input, fs_hz, avg)?;
    let b = segment_ffts(output, fs_hz, avg)?;
    if a.window_sq_sum == 0.0 {
        return Err(AnalysisError::ZeroReference {
            name: "window energy",
        });
    }
    let pxx = auto_density(&a, fs_hz);
    let pyy = auto_density(&b, fs_hz);
    let pxy = cross_density(&a, &b, fs_hz);
    let h1 = pxy.iter().zip(&pxx).map(|(c, p)| c / p).collect();
    let h2 = pxy.iter().zip(&pyy).map(|(c, p)| *p / c.conj()).collect();
    let coherence = pxy
        .iter()
        .zip(pxx.iter().zip(&pyy))
        .map(|(c, (px, py))| c.norm_sqr() / (px * py))
        .collect();
    Ok(Frf {
        freq_hz: a.freq_hz(fs_hz),
        h1,
        h2,
        coherence,
        segments: a.ffts.len(),
        resolution_hz: fs_hz / a.segment_len as f64,
    })
}
