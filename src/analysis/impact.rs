//! Impact (hammer) FRF for experimental modal analysis (thesis 3.1.3: impulse hammer, 2048 Hz,
//! 10 impacts per test, H1 averaged).
//!
//! Each hit is a pair of equally long records (force, response) starting at or just before the
//! impact. The force record is multiplied by the force window (keeps the pulse, zeroes the
//! noise after it) and both records by the same exponential window `e^{−t/τ}` (forces the
//! response to decay inside the record). Because both channels see the same exponential, the
//! ratio is the FRF of the structure with its poles shifted by `−1/τ`:
//! `H_meas(iω) = H(iω + 1/τ)`, i.e. each mode's damping ratio reads `ζ + 1/(τ ω_n)`.
//!
//! Estimators (sums over hits of the raw DFTs, no density scaling since only ratios matter):
//! `H1 = Σ conj(F) Y / Σ |F|²`, `H2 = Σ |Y|² / Σ conj(Y) F`, `γ² = |Σ conj(F) Y|² / (Σ|F|² Σ|Y|²)`.

use rustfft::{FftPlanner, num_complex::Complex64};
use serde::Serialize;

use super::error::{AnalysisError, check_positive};
use super::spectrum::Frf;
use super::window::Window;

/// Windows of an impact test.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ImpactWindows {
    /// Force-window length, s (`None`: no force window).
    pub force_width_s: Option<f64>,
    /// Exponential time constant, s, applied to force and response (`None`: none).
    pub exp_tau_s: Option<f64>,
}

/// H1, H2 and coherence averaged over `hits` (force, response) of equal length (see the module
/// doc). `resolution_hz = fs / len`; errors on no hits, unequal lengths, fewer than 2 samples.
pub fn frf_impact(
    hits: &[(&[f64], &[f64])],
    fs_hz: f64,
    windows: &ImpactWindows,
) -> Result<Frf, AnalysisError> {
    check_positive("fs_hz", fs_hz)?;
    let Some(&(f0, _)) = hits.first() else {
        return Err(AnalysisError::EmptySignal);
    };
    let n = f0.len();
    if n < 2 {
        return Err(AnalysisError::SegmentTooShort { segment_len: n });
    }
    for (f, y) in hits {
        for len in [f.len(), y.len()] {
            if len != n {
                return Err(AnalysisError::LengthMismatch {
                    a_len: n,
                    b_len: len,
                });
            }
        }
    }
    let exp = match windows.exp_tau_s {
        Some(tau_s) => Window::Exponential { tau_s }.samples(n, fs_hz)?,
        None => vec![1.0; n],
    };
    let force = match windows.force_width_s {
        Some(width_s) => Window::Force { width_s }.samples(n, fs_hz)?,
        None => vec![1.0; n],
    };
    let fft = FftPlanner::new().plan_fft_forward(n);
    let bins = n / 2 + 1;
    let mut sff = vec![0.0; bins];
    let mut syy = vec![0.0; bins];
    let mut sfy = vec![Complex64::new(0.0, 0.0); bins];
    for (f, y) in hits {
        let mut bf: Vec<Complex64> = (0..n)
            .map(|i| Complex64::new(f[i] * force[i] * exp[i], 0.0))
            .collect();
        let mut by: Vec<Complex64> = (0..n).map(|i| Complex64::new(y[i] * exp[i], 0.0)).collect();
        fft.process(&mut bf);
        fft.process(&mut by);
        for k in 0..bins {
            sff[k] += bf[k].norm_sqr();
            syy[k] += by[k].norm_sqr();
            sfy[k] += bf[k].conj() * by[k];
        }
    }
    Ok(Frf {
        freq_hz: (0..bins).map(|k| k as f64 * fs_hz / n as f64).collect(),
        h1: sfy.iter().zip(&sff).map(|(c, p)| c / p).collect(),
        h2: sfy.iter().zip(&syy).map(|(c, p)| *p / c.conj()).collect(),
        coherence: (0..bins)
            .map(|k| sfy[k].norm_sqr() / (sff[k] * syy[k]))
            .collect(),
        segments: hits.len(),
        resolution_hz: fs_hz / n as f64,
    })
}
