//! The sine test with edge accelerometers (thesis 3.2.2a, Tables 21–23): per frequency, each
//! edge accelerometer's RMS difference from the centre reference and the phase between opposite
//! vertical edges (rocking).

use super::stage::{Ctx, chain_forces, scaled};
use super::{Plant, ROCKING_MIN_FRACTION, Results, RunError, RunOptions, SineStepResult};
use crate::analysis;
use crate::record::Recorder;
use crate::scenario::SineSpec;
use crate::signal::{self, DriveTrajectory};
use crate::thesis::{self, Comparison};

pub(crate) fn sine_period(
    fs: f64,
    freq_hz: f64,
    amp_peak: f64,
    axis: usize,
    duration_s: f64,
) -> Result<[Vec<f64>; 3], RunError> {
    let n = signal::sample_count(duration_s, fs)?;
    let mut out: [Vec<f64>; 3] = std::array::from_fn(|_| vec![0.0; n]);
    out[axis] = (0..n)
        .map(|k| amp_peak * (std::f64::consts::TAU * freq_hz * k as f64 / fs).sin())
        .collect();
    Ok(out)
}

/// The sine test (3.2.2a): one stage per frequency, edges against the centre.
pub(crate) fn run(
    ctx: &mut Ctx,
    plant: &mut dyn Plant,
    spec: &SineSpec,
    opts: &RunOptions,
    rec: Option<&Recorder>,
) -> Result<(Results, Vec<Comparison>), RunError> {
    let fs = ctx.fs;
    let mut steps = Vec::new();
    let mut comparisons = Vec::new();
    for a in &spec.axes {
        for &f in &spec.freq_hz {
            // Whole cycles in whole samples: round the duration to a whole number of seconds
            // and cycles (the thesis's 5–20 Hz in 10 s satisfy both).
            let dur = scaled(spec.duration_s, opts).round().max(1.0);
            // One 1 s period (integer cycles for integer-Hz sines), faded in over one period,
            // then repeated for the test duration.
            let per = sine_period(
                fs,
                f,
                spec.rms_mps2 * std::f64::consts::SQRT_2,
                a.index(),
                1.0,
            )?;
            let traj = DriveTrajectory::from_periodic(&per, fs, 1, dur as usize)?;
            let ch = ctx.sim_logged(plant, &format!("sine {} {f} Hz", a.lower()), &traj, rec)?;
            if ctx.interrupted {
                break;
            }
            let from = traj.lead_in_len;
            let to = ch.samples.min(traj.len());
            let centre = &ch.platform_accel_mps2[a.index()][from..to];
            let prefix = a.lower().to_uppercase();
            let chans: Vec<(&str, &[f64])> = ch
                .edge_accel_mps2
                .iter()
                .filter(|(n, _)| n.starts_with(&prefix))
                .map(|(n, v)| (n.as_str(), &v[from..to]))
                .collect();
            let diffs = if chans.is_empty() {
                Vec::new()
            } else {
                analysis::rms_differences_pct(centre, &chans)?
            };
            let mut phases = Vec::new();
            for (p, m) in [("Z_x+", "Z_x-"), ("Z_y+", "Z_y-")] {
                let get = |n: &str| {
                    ch.edge_accel_mps2
                        .iter()
                        .find(|(k, _)| k == n)
                        .map(|(_, v)| &v[from..to])
                };
                if let (Some(pa), Some(pb)) = (get(p), get(m)) {
                    let d = analysis::phase_difference(pa, pb, fs, f)?;
                    // A phase is only defined for a motion that exists: below 1e-3 of the drive
                    // amplitude (numerical noise of an ideal machine) it is not reported.
                    let floor = ROCKING_MIN_FRACTION * spec.rms_mps2 * std::f64::consts::SQRT_2;
                    if d.amplitude_a >= floor && d.amplitude_b >= floor {
                        phases.push((format!("{p} vs {m}"), d));
                    }
                }
            }
            if let Some(row) = thesis::EDGE_FREQS_HZ
                .iter()
                .position(|x| (x - f).abs() < 1e-9)
            {
                for d in &diffs {
                    if let Some(col) = thesis::EDGE_CHANNELS.iter().position(|c| *c == d.channel) {
                        comparisons.push(Comparison::reported(
                            format!("Tables 21–23 {} at {f} Hz", d.channel),
                            "%",
                            thesis::EDGE_DIFF_PCT[row][col],
                            d.difference_pct,
                        ));
                    }
                }
            }
            steps.push(SineStepResult {
                axis: a.lower().into(),
                freq_hz: f,
                platform_rms_mps2: signal::rms(centre),
                rms_differences: diffs,
                vertical_edge_phase: phases,
                forces: chain_forces(&ch, from, to),
            });
        }
    }
    Ok((Results::Sine { steps }, comparisons))
}
