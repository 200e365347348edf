//! Scalar figures of the performance tests (thesis 3.2): RMS, RMS in and above a band
//! (Tables 10, 11), mean quadratic error of a spectrum modulus (Table 9), the ±3 dB tolerance
//! check (Fig. 47), crosstalk rows (Tables 12–20), edge-accelerometer RMS differences
//! (Tables 21–23) and phase differences at the excitation frequency (rocking, 3.2.2a).

use nalgebra::{Matrix3, Vector3};
use rustfft::{FftPlanner, num_complex::Complex64};
use serde::Serialize;

use super::error::{AnalysisError, check_positive};
use super::spectrum::Spectrum;
use crate::signal::{Axis, ThreeAxisSignal};

pub use crate::signal::rms;

const EDGE_TOL: f64 = 1e-9;

fn in_band(f: f64, lo: f64, hi: f64) -> bool {
    f >= lo * (1.0 - EDGE_TOL) - EDGE_TOL && f <= hi * (1.0 + EDGE_TOL) + EDGE_TOL
}

fn check_band(f_lo_hz: f64, f_hi_hz: f64) -> Result<(), AnalysisError> {
    if f_lo_hz.is_finite() && f_hi_hz.is_finite() && f_lo_hz >= 0.0 && f_hi_hz >= f_lo_hz {
        Ok(())
    } else {
        Err(AnalysisError::InvalidBand { f_lo_hz, f_hi_hz })
    }
}

/// One-sided power per bin of the whole record (rectangular window): `p_k = c_k |X_k|² / N²`,
/// so `Σ_k p_k = mean(x²)` exactly (Parseval).
fn record_power(x: &[f64], fs_hz: f64) -> Result<(Vec<f64>, Vec<f64>), AnalysisError> {
    check_positive("fs_hz", fs_hz)?;
    let n = x.len();
    if n == 0 {
        return Err(AnalysisError::EmptySignal);
    }
    let mut buf: Vec<Complex64> = x.iter().map(|&v| Complex64::new(v, 0.0)).collect();
    FftPlanner::new().plan_fft_forward(n).process(&mut buf);
    let nn = (n as f64) * (n as f64);
    let bins = n / 2 + 1;
    let freq = (0..bins).map(|k| k as f64 * fs_hz / n as f64).collect();
    let p = (0..bins)
        .map(|k| {
            let c = if k == 0 || 2 * k == n { 1.0 } else { 2.0 };
            c * buf[k].norm_sqr() / nn
        })
        .collect();
    Ok((freq, p))
}

/// RMS of the components of `x` with `f_lo_hz <= f <= f_hi_hz`, from the DFT of the whole
/// record (resolution `fs / len`; exact for integer-period content, otherwise subject to the
/// leakage of the rectangular window). Errors: empty signal, bad band, `f_hi_hz` above Nyquist.
pub fn band_rms(x: &[f64], fs_hz: f64, f_lo_hz: f64, f_hi_hz: f64) -> Result<f64, AnalysisError> {
    check_band(f_lo_hz, f_hi_hz)?;
    if f_hi_hz > fs_hz / 2.0 * (1.0 + EDGE_TOL) {
        return Err(AnalysisError::AboveNyquist {
            freq_hz: f_hi_hz,
            nyquist_hz: fs_hz / 2.0,
        });
    }
    let (freq, p) = record_power(x, fs_hz)?;
    Ok(freq
        .iter()
        .zip(&p)
        .filter(|(f, _)| in_band(**f, f_lo_hz, f_hi_hz))
        .map(|(_, p)| p)
        .sum::<f64>()
        .sqrt())
}

/// RMS of the components strictly above `f_hz` up to Nyquist (Table 10: "RMS of the vibration
/// at frequencies higher than 100 Hz"). Errors: `f_hz` above Nyquist, empty signal.
pub fn rms_above(x: &[f64], fs_hz: f64, f_hz: f64) -> Result<f64, AnalysisError> {
    check_positive("fs_hz", fs_hz)?;
    if !(f_hz.is_finite() && f_hz >= 0.0) {
        return Err(AnalysisError::InvalidBand {
            f_lo_hz: f_hz,
            f_hi_hz: fs_hz / 2.0,
        });
    }
    if f_hz > fs_hz / 2.0 {
        return Err(AnalysisError::AboveNyquist {
            freq_hz: f_hz,
            nyquist_hz: fs_hz / 2.0,
        });
    }
    let (freq, p) = record_power(x, fs_hz)?;
    Ok(freq
        .iter()
        .zip(&p)
        .filter(|(f, _)| **f > f_hz * (1.0 + EDGE_TOL) + EDGE_TOL)
        .map(|(_, p)| p)
        .sum::<f64>()
        .sqrt())
}

fn check_same_grid(a: &Spectrum, b: &Spectrum) -> Result<(), AnalysisError> {
    if a.freq_hz.len() != b.freq_hz.len()
        || (a.resolution_hz - b.resolution_hz).abs() > EDGE_TOL * a.resolution_hz
    {
        return Err(AnalysisError::GridMismatch {
            a_bins: a.freq_hz.len(),
            a_resolution_hz: a.resolution_hz,
            b_bins: b.freq_hz.len(),
            b_resolution_hz: b.resolution_hz,
        });
    }
    Ok(())
}

fn band_indices(s: &Spectrum, f_lo_hz: f64, f_hi_hz: f64) -> Result<Vec<usize>, AnalysisError> {
    check_band(f_lo_hz, f_hi_hz)?;
    let nyquist_hz = *s.freq_hz.last().unwrap_or(&0.0);
    if f_hi_hz > nyquist_hz + s.resolution_hz {
        return Err(AnalysisError::AboveNyquist {
            freq_hz: f_hi_hz,
            nyquist_hz,
        });
    }
    let idx: Vec<usize> = (0..s.freq_hz.len())
        .filter(|&k| in_band(s.freq_hz[k], f_lo_hz, f_hi_hz))
        .collect();
    if idx.is_empty() {
        return Err(AnalysisError::NoBinInBand {
            f_lo_hz,
            f_hi_hz,
            resolution_hz: s.resolution_hz,
        });
    }
    Ok(idx)
}

/// Mean quadratic error of a spectrum modulus against a reference in a band (Table 9),
/// defined as the RMS over the bins `f_lo <= f_k <= f_hi` of `|measured_k| − |reference_k|`:
/// `sqrt(mean_k (m_k − r_k)²)`, in the units of the spectra (m/s² RMS per bin for
/// [`super::linear_spectrum`]; the thesis quotes mm/s²). Both spectra must share one grid.
pub fn mean_quadratic_error(
    measured: &Spectrum,
    reference: &Spectrum,
    f_lo_hz: f64,
    f_hi_hz: f64,
) -> Result<f64, AnalysisError> {
    check_same_grid(measured, reference)?;
    let idx = band_indices(reference, f_lo_hz, f_hi_hz)?;
    let sum: f64 = idx
        .iter()
        .map(|&k| (measured.rms[k] - reference.rms[k]).powi(2))
        .sum();
    Ok((sum / idx.len() as f64).sqrt())
}

/// A bin outside the tolerance band.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct OutOfTolerance {
    /// Bin frequency, Hz.
    pub freq_hz: f64,
    /// `|measured|`.
    pub measured: f64,
    /// `|reference|`.
    pub reference: f64,
    /// `20 log10(|measured| / |reference|)`, dB.
    pub deviation_db: f64,
}

/// Result of a ±tolerance check of a spectrum modulus against a reference.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ToleranceCheck {
    /// Half-width of the band, dB (thesis: 3).
    pub tol_db: f64,
    /// Checked band, Hz.
    pub f_lo_hz: f64,
    /// Checked band, Hz.
    pub f_hi_hz: f64,
    /// Bins compared.
    pub bins_checked: usize,
    /// Bins skipped because the reference is zero there (no tolerance band exists).
    pub bins_zero_reference: usize,
    /// The bins whose deviation exceeds `tol_db` in magnitude, in increasing frequency.
    pub out_of_tolerance: Vec<OutOfTolerance>,
}

impl ToleranceCheck {
    /// True when no bin is out of tolerance.
    pub fn all_within(&self) -> bool {
        self.out_of_tolerance.is_empty()
    }
}

/// Checks `|20 log10(m_k / r_k)| <= tol_db` for every bin in `[f_lo, f_hi]` (Fig. 47: ±3 dB
/// around the reference modulus). A measured zero against a non-zero reference is out
/// (−∞ dB).
pub fn tolerance_check(
    measured: &Spectrum,
    reference: &Spectrum,
    f_lo_hz: f64,
    f_hi_hz: f64,
    tol_db: f64,
) -> Result<ToleranceCheck, AnalysisError> {
    check_positive("tol_db", tol_db)?;
    check_same_grid(measured, reference)?;
    let idx = band_indices(reference, f_lo_hz, f_hi_hz)?;
    let mut out = Vec::new();
    let mut zero_ref = 0;
    for &k in &idx {
        let (m, r) = (measured.rms[k], reference.rms[k]);
        if r == 0.0 {
            zero_ref += 1;
            continue;
        }
        let deviation_db = 20.0 * (m / r).log10();
        if deviation_db.abs() > tol_db || deviation_db.is_nan() {
            out.push(OutOfTolerance {
                freq_hz: measured.freq_hz[k],
                measured: m,
                reference: r,
                deviation_db,
            });
        }
    }
    Ok(ToleranceCheck {
        tol_db,
        f_lo_hz,
        f_hi_hz,
        bins_checked: idx.len() - zero_ref,
        bins_zero_reference: zero_ref,
        out_of_tolerance: out,
    })
}

/// One row of a crosstalk table: one axis driven, RMS measured on all three.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CrosstalkRow {
    /// The driven axis.
    pub driven: Axis,
    /// RMS of the reference (target) signal on the driven axis, m/s².
    pub reference_rms_mps2: f64,
    /// Measured RMS on X, Y, Z, m/s².
    pub measured_rms_mps2: [f64; 3],
    /// `measured / reference` per axis (e.g. Y 12 %, Z 36 % of X drive in the thesis).
    pub ratio_to_reference: [f64; 3],
}

/// A crosstalk row (Tables 12–20): RMS of each measured axis, over the whole record
/// (`band = None`, as the thesis) or within `band = Some((f_lo, f_hi))` via [`band_rms`].
pub fn crosstalk_row(
    driven: Axis,
    reference_rms_mps2: f64,
    measured: &ThreeAxisSignal,
    band: Option<(f64, f64)>,
) -> Result<CrosstalkRow, AnalysisError> {
    check_positive("reference_rms_mps2", reference_rms_mps2)?;
    let mut m = [0.0; 3];
    for axis in Axis::ALL {
        let x = measured.axis(axis);
        m[axis.index()] = match band {
            None => {
                if x.is_empty() {
                    return Err(AnalysisError::EmptySignal);
                }
                rms(x)
            }
            Some((lo, hi)) => band_rms(x, measured.fs_hz, lo, hi)?,
        };
    }
    Ok(CrosstalkRow {
        driven,
        reference_rms_mps2,
        measured_rms_mps2: m,
        ratio_to_reference: m.map(|v| v / reference_rms_mps2),
    })
}

/// RMS of one channel against the reference channel.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RmsDifference {
    /// Channel name (e.g. "X_y+").
    pub channel: String,
    /// Its RMS, units of the signal.
    pub rms: f64,
    /// RMS of the reference (platform centre).
    pub reference_rms: f64,
    /// `100 (rms − reference_rms) / reference_rms`, % (Tables 21–23).
    pub difference_pct: f64,
}

/// RMS differences in % of each edge channel against the reference (Tables 21–23).
pub fn rms_differences_pct(
    reference: &[f64],
    channels: &[(&str, &[f64])],
) -> Result<Vec<RmsDifference>, AnalysisError> {
    if reference.is_empty() {
        return Err(AnalysisError::EmptySignal);
    }
    let r = rms(reference);
    if r == 0.0 {
        return Err(AnalysisError::ZeroReference {
            name: "reference RMS",
        });
    }
    channels
        .iter()
        .map(|(name, x)| {
            if x.is_empty() {
                return Err(AnalysisError::EmptySignal);
            }
            let v = rms(x);
            Ok(RmsDifference {
                channel: name.to_string(),
                rms: v,
                reference_rms: r,
                difference_pct: 100.0 * (v - r) / r,
            })
        })
        .collect()
}

/// A least-squares tone `offset + amplitude cos(2π f t + phase)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ToneFit {
    /// Frequency, Hz (given).
    pub freq_hz: f64,
    /// Peak amplitude, units of the signal.
    pub amplitude: f64,
    /// Phase at `t = 0` (first sample), rad.
    pub phase_rad: f64,
    /// Constant term.
    pub offset: f64,
}

/// Three-parameter least-squares sine fit (IEEE 1057) at a known frequency over the whole
/// record: unbiased for any record length (no integer-period requirement), and blind to other
/// frequencies up to their leakage into the fit.
pub fn tone_fit(x: &[f64], fs_hz: f64, freq_hz: f64) -> Result<ToneFit, AnalysisError> {
    check_positive("fs_hz", fs_hz)?;
    check_positive("freq_hz", freq_hz)?;
    if freq_hz >= fs_hz / 2.0 {
        return Err(AnalysisError::AboveNyquist {
            freq_hz,
            nyquist_hz: fs_hz / 2.0,
        });
    }
    let w = std::f64::consts::TAU * freq_hz / fs_hz;
    let mut ata = Matrix3::zeros();
    let mut atb = Vector3::zeros();
    for (i, &v) in x.iter().enumerate() {
        let (s, c) = (w * i as f64).sin_cos();
        let row = Vector3::new(1.0, c, s);
        ata += row * row.transpose();
        atb += row * v;
    }
    let sol = ata
        .lu()
        .solve(&atb)
        .filter(|s| s.iter().all(|v| v.is_finite()))
        .ok_or(AnalysisError::SingularToneFit {
            freq_hz,
            len: x.len(),
        })?;
    // a cos + b sin = A cos(wt + φ) with a = A cos φ, b = −A sin φ.
    let (a, b) = (sol[1], sol[2]);
    Ok(ToneFit {
        freq_hz,
        amplitude: a.hypot(b),
        phase_rad: (-b).atan2(a),
        offset: sol[0],
    })
}

/// Phase of channel `b` relative to channel `a` at one frequency.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PhaseDifference {
    /// Frequency, Hz.
    pub freq_hz: f64,
    /// Peak amplitude of `a` at that frequency.
    pub amplitude_a: f64,
    /// Peak amplitude of `b` at that frequency.
    pub amplitude_b: f64,
    /// `phase_b − phase_a` wrapped to `(−180, 180]`, degrees.
    pub difference_deg: f64,
}

impl PhaseDifference {
    /// `|difference_deg|` in `[0, 180]` (the thesis quotes absolute values: > 150° rocking).
    pub fn abs_deg(&self) -> f64 {
        self.difference_deg.abs()
    }
}

/// Phase difference of two channels at `freq_hz` (e.g. two vertical edge accelerometers at the
/// excitation frequency: ≈ 180° when the platform rocks, ≈ 0° when it translates), each phase
/// from [`tone_fit`].
pub fn phase_difference(
    a: &[f64],
    b: &[f64],
    fs_hz: f64,
    freq_hz: f64,
) -> Result<PhaseDifference, AnalysisError> {
    if a.len() != b.len() {
        return Err(AnalysisError::LengthMismatch {
            a_len: a.len(),
            b_len: b.len(),
        });
    }
    let fa = tone_fit(a, fs_hz, freq_hz)?;
    let fb = tone_fit(b, fs_hz, freq_hz)?;
    let mut d = (fb.phase_rad - fa.phase_rad).to_degrees() % 360.0;
    if d > 180.0 {
        d -= 360.0;
    } else if d <= -180.0 {
        d += 360.0;
    }
    Ok(PhaseDifference {
        freq_hz,
        amplitude_a: fa.amplitude,
        amplitude_b: fb.amplitude,
        difference_deg: d,
    })
}

/// Mean and sample standard deviation of absolute phase differences.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PhaseSummary {
    /// Differences kept (both amplitudes at least the threshold).
    pub count: usize,
    /// Mean of `|Δφ|`, degrees.
    pub mean_abs_deg: f64,
    /// Sample standard deviation of `|Δφ|`, degrees (0 for one value).
    pub sd_abs_deg: f64,
}

/// Summarises `|Δφ|` over the differences whose two amplitudes are at least `min_amplitude`
/// (the thesis keeps harmonics above 0.01 m/s²; it reports 150° ± 46° under horizontal drive).
/// Returns `None` when none qualifies.
pub fn summarise_phase_differences(
    diffs: &[PhaseDifference],
    min_amplitude: f64,
) -> Option<PhaseSummary> {
    let kept: Vec<f64> = diffs
        .iter()
        .filter(|d| d.amplitude_a >= min_amplitude && d.amplitude_b >= min_amplitude)
        .map(|d| d.abs_deg())
        .collect();
    if kept.is_empty() {
        return None;
    }
    let n = kept.len() as f64;
    let mean = kept.iter().sum::<f64>() / n;
    let sd = if kept.len() > 1 {
        (kept.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
    } else {
        0.0
    };
    Some(PhaseSummary {
        count: kept.len(),
        mean_abs_deg: mean,
        sd_abs_deg: sd,
    })
}
