//! Drive compensation as the lab controller does it (thesis 3.2.1): white-noise identification
//! of the 3×3 FRF, the regularised inverse as a pre-filter, then iterations on one period that
//! correct the error inside the band only (per axis on the driven axes only; MIMO on all three,
//! which cancels the crosstalk). The numerics are [`crate::compensate`]'s; this file runs the
//! stages on the plant.

use super::stage::{Ctx, period_average, periods_in, scaled, slice3};
use super::{IterationError, Plant, RunError, RunOptions};
use crate::analysis::{Averaging, Window};
use crate::compensate;
use crate::scenario::{Axis as SAxis, CompensationMode};
use crate::signal::{self, DriveTrajectory, seeded_rng};

/// The identification noise's seed is the scenario's seed with these bits flipped, so that
/// the noise is independent of the multisine's random phases (same seed, other stream).
const IDENTIFICATION_SEED_SALT: u64 = 0x1de7;

/// Identification records hold at least this many target periods, even when durations are
/// scaled down: the 3×3 H1 averages one segment per period and needs several (8 periods leave
/// margin over [`compensate::MIN_IDENTIFICATION_SEGMENTS`]).
pub const MIN_IDENTIFICATION_PERIODS: usize = 8;
const _: () = assert!(MIN_IDENTIFICATION_PERIODS >= compensate::MIN_IDENTIFICATION_SEGMENTS);

/// What the compensation update may correct: `measured` with its error against `target` kept
/// only inside `band_hz` and on the axes in `correct`; elsewhere the target itself (zero error).
///
/// Why: outside the identified band the regularised inverse is the identity, so an error left
/// there (the harmonics the machine makes above the band) would be added to the drive at every
/// iteration and grow the error instead of lowering it; and in per-axis mode an undriven axis
/// must keep a zero drive (the thesis's single-axis crosstalk tests), not be driven to cancel
/// the crosstalk (that is what MIMO compensation is for).
fn correctable(
    target: &[Vec<f64>; 3],
    measured: &[Vec<f64>; 3],
    fs: f64,
    band_hz: [f64; 2],
    correct: [bool; 3],
) -> [Vec<f64>; 3] {
    use rustfft::{FftPlanner, num_complex::Complex64};
    let n = target[0].len();
    let mut planner = FftPlanner::new();
    let (fwd, inv) = (planner.plan_fft_forward(n), planner.plan_fft_inverse(n));
    std::array::from_fn(|i| {
        if !correct[i] {
            return target[i].clone();
        }
        let mut e: Vec<Complex64> = target[i]
            .iter()
            .zip(&measured[i])
            .map(|(t, m)| Complex64::new(m - t, 0.0))
            .collect();
        fwd.process(&mut e);
        for (k, c) in e.iter_mut().enumerate() {
            // Bin k and its mirror n − k share the frequency min(k, n − k) · fs / n.
            let f = k.min(n - k) as f64 * fs / n as f64;
            if k == 0 || f < band_hz[0] - 1e-9 || f > band_hz[1] + 1e-9 {
                *c = Complex64::new(0.0, 0.0);
            }
        }
        inv.process(&mut e);
        target[i]
            .iter()
            .zip(&e)
            .map(|(t, c)| t + c.re / n as f64)
            .collect()
    })
}

/// The lab controller's drive compensation (3.2.1): identify the 3×3 FRF with white noise,
/// pre-filter the target through its regularised inverse, iterate on one period. Returns the
/// drive period and the error history.
pub(crate) fn compensation(
    ctx: &mut Ctx,
    plant: &mut dyn Plant,
    target: &[Vec<f64>; 3],
    band_hz: [f64; 2],
    driven: &[SAxis],
    seed: u64,
    opts: &RunOptions,
) -> Result<([Vec<f64>; 3], Vec<IterationError>), RunError> {
    let c = &ctx.scenario.scenario.compensation;
    let mode = match c.mode {
        CompensationMode::None => return Ok((target.clone(), Vec::new())),
        CompensationMode::PerAxis => compensate::Mode::PerAxis,
        CompensationMode::Mimo => compensate::Mode::Mimo,
    };
    let fs = ctx.fs;
    let n = target[0].len();
    let period_s = n as f64 / fs;
    // Identification: independent white noise on the three axes over the band (+10 %), in
    // records of whole target periods so that the FRF's bins fall on the multisine's lines.
    // Never fewer than MIN_IDENTIFICATION_PERIODS, even when durations are scaled down.
    let ident_periods =
        periods_in(scaled(c.identification_s, opts), period_s).max(MIN_IDENTIFICATION_PERIODS);
    let ident_s = period_s * ident_periods as f64;
    let hi = (band_hz[1] * 1.1).min(0.45 * fs);
    let lo = (band_hz[0] * 0.5).max(1.0 / period_s);
    let mut noise: [Vec<f64>; 3] = Default::default();
    for (i, ch) in noise.iter_mut().enumerate() {
        *ch = signal::band_limited_white_noise(
            &signal::WhiteNoiseSpec {
                f_lo_hz: lo,
                f_hi_hz: hi,
                duration_s: ident_s,
                fs_hz: fs,
                rms_mps2: 1.0,
            },
            &mut seeded_rng(seed ^ IDENTIFICATION_SEED_SALT, i as u64),
        )?;
    }
    let drive = DriveTrajectory::with_lead_in(&noise, fs, fs.round() as usize, 1)?;
    let ch = ctx.sim(plant, "identification", &drive)?;
    if ctx.interrupted {
        return Ok((target.clone(), Vec::new()));
    }
    let cmd = slice3(&drive.accel_mps2, drive.lead_in_len, drive.len());
    let resp = slice3(&ch.platform_accel_mps2, drive.lead_in_len, drive.len());
    let frf = compensate::identify(&cmd, &resp, fs, &Averaging::new(n, Window::Hann), [lo, hi])?;
    let mut d = compensate::prefilter(target, fs, &frf, mode, c.regularisation)?;
    let correct: [bool; 3] = std::array::from_fn(|i| {
        mode == compensate::Mode::Mimo || driven.iter().any(|a| a.index() == i)
    });
    let mut history = Vec::new();
    let mut best: Option<(f64, [Vec<f64>; 3])> = None;
    for it in 0..=c.iterations {
        let traj = DriveTrajectory::from_periodic(&d, fs, 1, 2)?;
        let ch = ctx.sim(plant, &format!("compensation {it}"), &traj)?;
        if ctx.interrupted {
            break;
        }
        let m = period_average(
            &slice3(&ch.platform_accel_mps2, traj.lead_in_len + n, traj.len()),
            n,
        );
        let rms_error_mps2 = compensate::rms_error(target, &m);
        let total = rms_error_mps2.iter().map(|e| e * e).sum::<f64>();
        if best.as_ref().is_none_or(|(b, _)| total < *b) {
            best = Some((total, d.clone()));
        }
        history.push(IterationError {
            iteration: it,
            rms_error_mps2,
        });
        if it < c.iterations {
            let m = correctable(target, &m, fs, band_hz, correct);
            d = compensate::update(&d, target, &m, fs, &frf, mode, c.regularisation)?;
        }
    }
    if let Some(w) = divergence_warning(&history) {
        ctx.warn(w);
    }
    // The drive of the iteration with the smallest error (the last one when the iterations
    // converge): a lab controller whose update raised the error would not keep it.
    Ok((best.map_or(d, |(_, d)| d), history))
}

/// A warning when an iteration's error (the root sum of squares over the axes) exceeds the one
/// before: the update diverged (in per-axis mode, where crosstalk is comparable to the driven
/// axis's own response, the per-axis inverse cannot correct it). Names the iterations, the
/// errors and the one kept.
fn divergence_warning(history: &[IterationError]) -> Option<String> {
    let total = |e: &IterationError| e.rms_error_mps2.iter().map(|v| v * v).sum::<f64>().sqrt();
    let rose: Vec<String> = history
        .windows(2)
        .filter(|w| total(&w[1]) > total(&w[0]))
        .map(|w| {
            format!(
                "iteration {} {:.3} → {} {:.3} m/s²",
                w[0].iteration,
                total(&w[0]),
                w[1].iteration,
                total(&w[1])
            )
        })
        .collect();
    let best = history
        .iter()
        .min_by(|a, b| total(a).total_cmp(&total(b)))?;
    (!rose.is_empty()).then(|| {
        format!(
            "compensation: the error rose ({}); the drive of iteration {} ({:.3} m/s², the smallest) is kept. In per-axis mode crosstalk the per-axis inverse cannot correct makes the update diverge; `compensation.mode = \"mimo\"` corrects it (README, \"A PI velocity loop and hysteretic feet\")",
            rose.join(", "),
            best.iteration,
            total(best)
        )
    })
}
