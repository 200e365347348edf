//! # analysis: spectra, FRFs, harmonics and the thesis's performance figures (3.1, 3.2)
//!
//! Owns everything computed from measured (or simulated) channels: windows, segment averaging,
//! linear spectra and PSDs, cross spectra, H1/H2 and coherence (drive FRF, Fig. 46; EMA 3.1.3),
//! 1X–4X harmonics by complex averaging (3.2.2b), RMS in and above a band (Tables 10, 11), the
//! mean quadratic error of a spectrum modulus (Table 9), the ±3 dB tolerance check (Fig. 47),
//! the crosstalk table (Tables 12–20), edge-accelerometer RMS differences (Tables 21–23) and
//! phase differences (rocking, 3.2.2a), and modal parameters fitted to FRFs ([`modal_fit`]:
//! LSCF poles, stabilisation, LSFD residues, MAC; the EMA of 3.1).
//!
//! It may use: `rustfft` (every FFT), `nalgebra` (small least squares), `serde`, `thiserror`,
//! and [`crate::signal`] types ([`crate::signal::Axis`], [`crate::signal::ThreeAxisSignal`]).
//! Pure math: no rapier, no rerun.
//!
//! ## Normalisation contract
//! For one segment of `N` samples `x[n]`, window `w[n]` and rate `fs`:
//!
//! - DFT (rustfft forward, unnormalised): `X_k = Σ_{n=0}^{N−1} w[n] x[n] e^{−2πi k n / N}`.
//! - One-sided grid: `f_k = k fs / N`, `k = 0..=⌊N/2⌋`; resolution `Δf = fs / N`.
//! - `c_k = 2` for `0 < k < N/2`, `c_k = 1` at DC and (even `N`) at Nyquist: the one-sided fold.
//! - **Linear spectrum** ([`linear_spectrum`], RMS amplitude per bin, units of `x`):
//!   `L_k = sqrt(c_k) · |X_k| / Σw`. A sine of RMS `R` (peak `√2 R`) centred on bin `k` reads
//!   exactly `L_k = R` with any window (coherent-gain correction `Σw`); a constant `d` reads `d`
//!   at DC. Broadband signals read `sqrt(ENBW)` high with a tapered window (Hann: `√1.5`): use
//!   the PSD for noise, or compare like with like (the thesis compares the measured modulus with
//!   the reference's modulus computed the same way).
//!   Averaging over segments: [`SpectrumAverage::Power`] `L_k = sqrt(c_k) sqrt(mean |X_k|²)/Σw`
//!   (for unsynchronised signals; "modulus of the average spectrum" of 3.2.1 read as the averaged
//!   auto-spectrum), or [`SpectrumAverage::Complex`] `sqrt(c_k) |mean X_k| / Σw` (synchronous,
//!   integer-period signals).
//! - **PSD** ([`psd_welch`], units²/Hz): `P_k = c_k mean|X_k|² / (fs Σw²)`, identical to
//!   `scipy.signal.welch(x, fs, window, nperseg, noverlap, detrend=False|'constant',
//!   scaling='density', average='mean')`. Parseval: `Σ_k P_k Δf = mean_segments(Σ(w x)²/Σw²)`,
//!   i.e. the mean square for the rectangular window.
//! - **Cross spectrum** ([`csd`]): `P_xy,k = c_k mean(conj(X_k) Y_k) / (fs Σw²)`, identical to
//!   `scipy.signal.csd(x, y, ...)` (conjugate on the first argument).
//! - **FRF** ([`frf_h1`]): `H1 = P_xy / P_xx`, `H2 = P_yy / P_yx = P_yy / conj(P_xy)`,
//!   coherence `γ² = |P_xy|² / (P_xx P_yy)` (`scipy.signal.coherence`).
//! - **Harmonics** ([`harmonics()`]): rectangular window, segments of an integer number of
//!   fundamental periods, complex mean `X̄_k`; line peak amplitude `2 |X̄_k| / N`, phase
//!   `arg X̄_k` in the convention `A cos(2π f τ + φ)`, `τ` = time from a segment start.
//! - **Impact FRF** ([`frf_impact`]): per-hit raw DFTs, force × exponential window on the
//!   force, the same exponential on the response; ratios of sums (no density scaling).
//! - Segments start at `0, s, 2s, …` with step `s = segment_len − overlap_len`; trailing samples
//!   that do not fill a segment are dropped (as scipy does).
//! - Band edges are inclusive: a bin belongs to `[f_lo, f_hi]` when `f_lo <= f_k <= f_hi`
//!   (with a 1e-9 relative tolerance); "above `f`" means `f_k > f`.
//!
//! ```
//! use deltatwin::analysis::{Averaging, SpectrumAverage, Window, linear_spectrum, psd_welch};
//! // A 20 Hz sine of 1 m/s² RMS (peak √2), 10 s at 1024 Hz, 1 s Hann segments (thesis 3.2.1).
//! let fs_hz = 1024.0;
//! let accel_mps2: Vec<f64> = (0..10 * 1024)
//!     .map(|n| 2f64.sqrt() * (std::f64::consts::TAU * 20.0 * n as f64 / fs_hz).sin())
//!     .collect();
//! let avg = Averaging::from_seconds(1.0, fs_hz, Window::Hann).unwrap();
//! let s = linear_spectrum(&accel_mps2, fs_hz, &avg, SpectrumAverage::Power).unwrap();
//! assert!((s.rms[20] - 1.0).abs() < 1e-12); // reads its RMS in its bin
//! let p = psd_welch(&accel_mps2, fs_hz, &avg).unwrap();
//! let mean_square: f64 = p.density.iter().sum::<f64>() * p.resolution_hz;
//! assert!((mean_square - 1.0).abs() < 1e-12); // the PSD integrates to the mean square
//! ```

pub mod error;
pub mod exposure;
pub mod harmonics;
pub mod impact;
pub mod metrics;
pub mod modal_fit;
mod serde_complex;
pub mod spectrum;
pub mod window;

pub use error::AnalysisError;
pub use harmonics::{HarmonicLine, Harmonics, harmonics};
pub use impact::{ImpactWindows, frf_impact};
pub use metrics::{
    CrosstalkRow, OutOfTolerance, PhaseDifference, PhaseSummary, RmsDifference, ToleranceCheck,
    ToneFit, band_rms, crosstalk_row, mean_quadratic_error, phase_difference, rms, rms_above,
    rms_differences_pct, summarise_phase_differences, tolerance_check, tone_fit,
};
pub use spectrum::{
    Averaging, Coherence, CrossSpectrum, Detrend, Frf, Psd, Spectrum, SpectrumAverage, coherence,
    csd, frf_h1, linear_spectrum, psd_welch,
};
pub use window::{Window, WindowGains};
