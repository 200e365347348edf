//! The drive-FRF test (thesis 3.1.2, Fig. 46): independent band-limited white noise on the three
//! axes; per axis the H1 modulus, phase and coherence from the commanded to the measured
//! platform acceleration, and the frequency of the largest |H1| above the resonance search's
//! lower edge (the horizontal axes' 47 Hz resonance).

use super::stage::{Ctx, chain_forces, periods_in, scaled, slice3};
use super::{Plant, RESONANCE_MIN_GAIN, Results, RunError, RunOptions};
use crate::analysis::{self, Averaging, Window};
use crate::record::Recorder;
use crate::scenario::{Axis as SAxis, WhiteNoiseSpec};
use crate::signal::{self, DriveTrajectory, seeded_rng};
use crate::thesis::{self, Comparison};

/// The resonance search starts above this frequency: below it |H1| is the controller-free
/// drive's near-unity gain and the structure's 25–30 Hz modes on its feet, not the platform's
/// resonance that Fig. 46 shows at 47 Hz.
pub const RESONANCE_SEARCH_FROM_HZ: f64 = 20.0;

/// The drive-FRF test (3.1.2): band-limited white noise on the three axes, H1 per axis.
pub(crate) fn run(
    ctx: &mut Ctx,
    plant: &mut dyn Plant,
    spec: &WhiteNoiseSpec,
    opts: &RunOptions,
    rec: Option<&Recorder>,
) -> Result<(Results, Vec<Comparison>), RunError> {
    let s = &ctx.scenario.scenario;
    let fs = ctx.fs;
    let seg_s = s.analysis.segment_s;
    let dur = seg_s * periods_in(scaled(spec.duration_s, opts), seg_s) as f64;
    let mut noise: [Vec<f64>; 3] = std::array::from_fn(|_| Vec::new());
    for a in SAxis::ALL {
        noise[a.index()] = if spec.axes.contains(&a) {
            signal::band_limited_white_noise(
                &signal::WhiteNoiseSpec {
                    f_lo_hz: spec.band_hz[0],
                    f_hi_hz: spec.band_hz[1],
                    duration_s: dur,
                    fs_hz: fs,
                    rms_mps2: spec.rms_mps2,
                },
                &mut seeded_rng(s.scenario.seed, a.index() as u64),
            )?
        } else {
            vec![0.0; signal::sample_count(dur, fs)?]
        };
    }
    let traj = DriveTrajectory::with_lead_in(&noise, fs, fs.round() as usize, 1)?;
    let ch = ctx.sim_logged(plant, "white noise", &traj, rec)?;
    let seg = (seg_s * fs).round() as usize;
    let done = ch.samples.min(traj.len());
    let steady = done.saturating_sub(traj.lead_in_len) / seg * seg;
    if steady < seg && ctx.interrupted {
        // Stopped before one analysis segment: an incomplete report without FRF.
        return Ok((
            Results::WhiteNoise {
                freq_hz: Vec::new(),
                h1_modulus: Default::default(),
                h1_phase_deg: Default::default(),
                coherence: Default::default(),
                peak_freq_hz: [f64::NAN; 3],
                forces: Default::default(),
            },
            Vec::new(),
        ));
    }
    if steady < seg {
        return Err(RunError::TooShort {
            simulated_s: steady as f64 / fs,
            segment_s: s.analysis.segment_s,
        });
    }
    let cmd = slice3(
        &traj.accel_mps2,
        traj.lead_in_len,
        traj.lead_in_len + steady,
    );
    let resp = slice3(
        &ch.platform_accel_mps2,
        traj.lead_in_len,
        traj.lead_in_len + steady,
    );
    let avg = Averaging::new(seg, Window::Hann);
    let mut h1_modulus: [Vec<f64>; 3] = Default::default();
    let mut h1_phase_deg: [Vec<f64>; 3] = Default::default();
    let mut coherence: [Vec<f64>; 3] = Default::default();
    let mut freq_hz = Vec::new();
    let mut peak = [f64::NAN; 3];
    for a in &spec.axes {
        let i = a.index();
        let f = analysis::frf_h1(&cmd[i], &resp[i], fs, &avg)?;
        freq_hz = f.freq_hz.clone();
        h1_modulus[i] = f.h1_magnitude();
        h1_phase_deg[i] = f.h1_phase_deg();
        coherence[i] = f.coherence.clone();
        let mut best = (0.0, f64::NAN);
        for (k, fr) in f.freq_hz.iter().enumerate() {
            if *fr > RESONANCE_SEARCH_FROM_HZ && *fr <= spec.band_hz[1] && h1_modulus[i][k] > best.0
            {
                best = (h1_modulus[i][k], *fr);
            }
        }
        // A resonance is a peak that rises clearly above the flat (ideal) response; a twin that
        // tracks ideally has none, and its largest |H1| is then just numerical noise.
        peak[i] = if best.0 > RESONANCE_MIN_GAIN {
            best.1
        } else {
            f64::NAN
        };
        if let Some(rec) = rec {
            rec.log_spectrum(
                &format!("spectra/frf/h1_modulus_{}", a.lower()),
                &freq_hz,
                &h1_modulus[i],
            )?;
            rec.log_spectrum(
                &format!("spectra/frf/coherence_{}", a.lower()),
                &freq_hz,
                &coherence[i],
            )?;
        }
    }
    let mut comparisons = Vec::new();
    for a in [SAxis::X, SAxis::Y] {
        if spec.axes.contains(&a) {
            comparisons.push(Comparison::reported(
                format!(
                    "Fig. 46 horizontal resonance ({})",
                    a.lower().to_uppercase()
                ),
                "Hz",
                thesis::DRIVE_FRF_HORIZONTAL_RESONANCE_HZ,
                peak[a.index()],
            ));
        }
    }
    comparisons.extend(fig46_features(
        &spec.axes,
        &freq_hz,
        &h1_modulus,
        spec.band_hz[1],
    ));
    Ok((
        Results::WhiteNoise {
            freq_hz,
            h1_modulus,
            h1_phase_deg,
            coherence,
            peak_freq_hz: peak,
            forces: chain_forces(&ch, traj.lead_in_len, traj.lead_in_len + steady),
        },
        comparisons,
    ))
}

/// The extreme of `|H1|` over the lines in `band_hz` (`max` or `min`); NaN if no line is in it.
fn band_extreme(freq_hz: &[f64], modulus: &[f64], band_hz: [f64; 2], max: bool) -> f64 {
    let pick = |a: f64, b: f64| if max { a.max(b) } else { a.min(b) };
    let start = if max {
        f64::NEG_INFINITY
    } else {
        f64::INFINITY
    };
    let v = freq_hz
        .iter()
        .zip(modulus)
        .filter(|(f, _)| **f >= band_hz[0] && **f <= band_hz[1])
        .fold(start, |acc, (_, m)| pick(acc, *m));
    if v.is_finite() { v } else { f64::NAN }
}

/// The largest `|1 − mean |H1||` over the 1 Hz bands [c − ½, c + ½) centred on 1, 2, … 15 Hz: band means,
/// because a single line of an estimate averaged over few windows scatters by several percent
/// where the coherence is high (measured: ±8 % at 14 Hz on a ¼-length run, coherence 0.998).
fn near_ideal_deviation(freq_hz: &[f64], modulus: &[f64]) -> f64 {
    let [lo, hi] = thesis::DRIVE_FRF_NEAR_IDEAL_BAND_HZ;
    let mut worst = f64::NAN;
    let mut centre = lo;
    while centre <= hi {
        let lines: Vec<f64> = freq_hz
            .iter()
            .zip(modulus)
            .filter(|(f, _)| (-0.5..0.5).contains(&(**f - centre)))
            .map(|(_, m)| *m)
            .collect();
        if !lines.is_empty() {
            let mean = lines.iter().sum::<f64>() / lines.len() as f64;
            worst = worst.max((1.0 - mean).abs());
        }
        centre += 1.0;
    }
    worst
}

/// Fig. 46's shape, feature by feature (issue 14's reading of the figure): near ideal to 15 Hz
/// (the largest |1 − |H1|| there, every driven axis), the horizontal dip in 27–37 Hz (the
/// smallest |H1|), the vertical rise above 37 Hz up to the drive's band top `top_hz` (the largest
/// |H1|; beyond the band the drive has no power and H1 is noise). Reported, not claimed.
pub fn fig46_features(
    axes: &[SAxis],
    freq_hz: &[f64],
    h1_modulus: &[Vec<f64>; 3],
    top_hz: f64,
) -> Vec<Comparison> {
    let mut out = Vec::new();
    for &a in axes {
        let m = &h1_modulus[a.index()];
        let name = a.lower().to_uppercase();
        out.push(Comparison::reported(
            format!(
                "Fig. 46 largest |1 − |H1|| of the 1 Hz bands 1–15 Hz ({name}; thesis \"near ideal\", read as ≤ 0.10)"
            ),
            "",
            thesis::DRIVE_FRF_NEAR_IDEAL_DEVIATION,
            near_ideal_deviation(freq_hz, m),
        ));
        if a == SAxis::Z {
            let top = [thesis::DRIVE_FRF_VERTICAL_RISE_FROM_HZ, top_hz];
            out.push(Comparison::reported(
                "Fig. 46 largest |H1| above 37 Hz (Z; thesis: rises above 1)",
                "",
                1.0,
                band_extreme(freq_hz, m, top, true),
            ));
        } else {
            out.push(Comparison::reported(
                format!("Fig. 46 smallest |H1| 27–37 Hz ({name}; thesis: dips below 1)"),
                "",
                1.0,
                band_extreme(freq_hz, m, thesis::DRIVE_FRF_HORIZONTAL_DIP_BAND_HZ, false),
            ));
        }
    }
    out
}
