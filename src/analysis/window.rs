//! Windows for segment spectra and impact tests.
//!
//! Gains (for a segment of `N` samples): coherent gain `CG = Σw / N` (the amplitude a sine
//! loses; the linear spectrum divides by `Σw`), energy gain `EG = Σw² / N` (the power noise
//! loses; the PSD divides by `fs Σw²`), equivalent noise bandwidth `ENBW = EG / CG²` bins.
//!
//! | window | CG | EG | ENBW (bins) |
//! |---|---|---|---|
//! | rectangular | 1 | 1 | 1 |
//! | Hann (periodic) | 0.5 | 0.375 | 1.5 |
//! | force (1 for `t <= width`) | `≈ width/T` | `≈ width/T` | `≈ T/width` |
//! | exponential `e^{−t/τ}` | `≈ τ/T (1 − e^{−T/τ})` | `≈ τ/(2T) (1 − e^{−2T/τ})` | — |
//!
//! Hann is the *periodic* (DFT-even) form `0.5 − 0.5 cos(2π n / N)`, the one
//! `scipy.signal.get_window('hann', N)` returns for spectral estimation. The force window keeps
//! the hammer pulse and zeroes the noise after it; the exponential window forces a lightly
//! damped response to decay inside the segment, adding a known damping: a mode at `ω_n`
//! measured through it shows `ζ_meas = ζ_true + 1 / (τ ω_n)`.

use serde::Serialize;

use super::error::{AnalysisError, check_positive};

/// A segment window.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum Window {
    /// All ones.
    Rectangular,
    /// Periodic Hann ("Hanning" in the thesis).
    Hann,
    /// Impact force window: 1 for `t = n/fs <= width_s`, 0 after.
    Force {
        /// Length of the pass part, s.
        width_s: f64,
    },
    /// Exponential window `e^{−t/τ}`, `t = n / fs`, for impact responses.
    Exponential {
        /// Decay time constant `τ`, s.
        tau_s: f64,
    },
}

/// Window gains (see the module table).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct WindowGains {
    /// `Σw / N`.
    pub coherent: f64,
    /// `Σw² / N`.
    pub energy: f64,
    /// `EG / CG²`, bins.
    pub enbw_bins: f64,
}

impl Window {
    /// The `len` window samples at rate `fs_hz` (the rate matters only for force and
    /// exponential windows). Errors on a non-positive width, time constant or rate.
    pub fn samples(&self, len: usize, fs_hz: f64) -> Result<Vec<f64>, AnalysisError> {
        Ok(match *self {
            Window::Rectangular => vec![1.0; len],
            Window::Hann => (0..len)
                .map(|n| 0.5 - 0.5 * (std::f64::consts::TAU * n as f64 / len as f64).cos())
                .collect(),
            Window::Force { width_s } => {
                check_positive("width_s", width_s)?;
                check_positive("fs_hz", fs_hz)?;
                (0..len)
                    .map(|n| {
                        if n as f64 / fs_hz <= width_s {
                            1.0
                        } else {
                            0.0
                        }
                    })
                    .collect()
            }
            Window::Exponential { tau_s } => {
                check_positive("tau_s", tau_s)?;
                check_positive("fs_hz", fs_hz)?;
                (0..len)
                    .map(|n| (-(n as f64) / fs_hz / tau_s).exp())
                    .collect()
            }
        })
    }

    /// Gains of the `len`-sample window at `fs_hz`.
    pub fn gains(&self, len: usize, fs_hz: f64) -> Result<WindowGains, AnalysisError> {
        let w = self.samples(len, fs_hz)?;
        let n = len as f64;
        let coherent = w.iter().sum::<f64>() / n;
        let energy = w.iter().map(|v| v * v).sum::<f64>() / n;
        Ok(WindowGains {
            coherent,
            energy,
            enbw_bins: energy / (coherent * coherent),
        })
    }
}
