//! # signal: excitation signals for the twin (thesis 2.2, 3.1, 3.2)
//!
//! Owns the time histories the lab fed to the shaker, built as the dissertation describes:
//!
//! - [`multisine`]: the pseudo-random multisine of 2.2 (equal amplitudes `A / N_harmonics`,
//!   random or Schroeder phases, frequency step `Δf = 1/T` so every component has an integer
//!   number of periods in the record, optional RMS scaling "divide by own RMS, multiply by the
//!   target"), sampled;
//! - [`analytic`]: the same signals as analytic three-axis line sums with exact integrals, and
//!   the one 25-set design recipe of 2.2 ([`analytic::Multisine::design_set`], sampled by
//!   [`design_signal_sets`]) the twin's design-force study runs;
//! - [`noise`]: band-limited Gaussian white noise (drive FRF, 3.1.2);
//! - [`sine`]: sine, stepped sine with the thesis's low-frequency amplitude reductions (3.2.2b),
//!   half-sine hammer pulse (EMA, 3.1.3);
//! - [`integrate`]: acceleration → velocity → position, drift-free for periodic records
//!   (exact spectral division by `iω`) and detrended time-domain integration otherwise;
//! - [`triaxial`]: a three-axis signal (X, Y, Z platform axes) sharing one sampling rate;
//! - [`rng`]: the seeded, portable random source (ChaCha8).
//!
//! It may use: `rustfft`, `rand_chacha`/`rand_core`, `nalgebra`, `serde`, `thiserror`. It is
//! pure math: it knows nothing of rapier or rerun, and imports no other module of the crate
//! (drive compensation, which needs cross spectra, is [`crate::compensate`]).
//!
//! Conventions: SI units (s, Hz, m/s², m/s, m); samples are taken at `t_n = n / fs_hz`,
//! `n = 0..len`; a record of duration `T` has `len = T · fs_hz` samples (must be an integer)
//! and is treated as **one period** of a periodic signal wherever that matters
//! (multisine, noise, periodic integration). Harmonic components are written
//! `a(t) = amplitude · cos(2π f t + phase)` with `amplitude` the peak value.
//!
//! Determinism: every random draw comes from [`rand_chacha::ChaCha8Rng`] seeded with
//! `seed_from_u64`, which is specified bit for bit by the ChaCha algorithm and does not depend on
//! platform, pointer width or thread count. Uniform and normal deviates are derived from the raw
//! `u64` stream here (see [`rng`]), not by a `rand` distribution, so a `rand` upgrade cannot change
//! a signal. Transcendental functions (`cos`, `ln`) come from the platform's libm through `std`;
//! on the usual targets they agree to the last bit in practice, but Rust does not guarantee it.

pub mod analytic;
pub mod drive;
pub mod error;
pub mod integrate;
pub mod multisine;
pub mod noise;
pub mod resample;
pub mod rng;
pub mod sine;
pub mod triaxial;

pub use analytic::DesignSignalSpec;
pub use drive::DriveTrajectory;
pub use error::SignalError;
pub use integrate::{Integrated, integrate_detrended, integrate_periodic};
pub use multisine::{Harmonic, Multisine, MultisineSpec, PhaseKind, design_signal_sets, multisine};
pub use noise::{WhiteNoiseSpec, band_limited_white_noise};
pub use rng::{seeded_rng, standard_normal, uniform01};
pub use sine::{
    SineStep, SteppedSine, half_sine_pulse, sine, stepped_sine, thesis_stepped_sine_amplitude_mps2,
    thesis_stepped_sine_plan,
};
pub use triaxial::{Axis, ThreeAxisSignal};

/// Number of samples of a record of `duration_s` at `fs_hz`, which must be a positive integer
/// (within 1e-9 samples) because the records are treated as exact periods.
pub fn sample_count(duration_s: f64, fs_hz: f64) -> Result<usize, SignalError> {
    error::check_positive("duration_s", duration_s)?;
    error::check_positive("fs_hz", fs_hz)?;
    let n = duration_s * fs_hz;
    let rounded = n.round();
    if (n - rounded).abs() > 1e-9 * n.max(1.0) || rounded < 1.0 {
        return Err(SignalError::NonIntegerSampleCount {
            duration_s,
            fs_hz,
            samples: n,
        });
    }
    Ok(rounded as usize)
}

/// RMS of a sampled signal, `sqrt(mean(x²))`; 0 for an empty slice.
pub fn rms(x: &[f64]) -> f64 {
    if x.is_empty() {
        return 0.0;
    }
    (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt()
}
