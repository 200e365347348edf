//! The stepped sine (thesis 3.2.2b): per step, 1X–4X at the platform centre (driven axis) and
//! vertical on the three actuators, complex-averaged over 1 s segments and normalised by the
//! centre's 1X; the maximum 3X/1X and its frequency against the thesis.

use super::sine::sine_period;
use super::stage::{Ctx, chain_forces, scaled};
use super::{Plant, Results, RunError, RunOptions, SteppedStepResult};
use crate::analysis;
use crate::record::Recorder;
use crate::scenario::SteppedSineSpec;
use crate::signal::{DriveTrajectory, thesis_stepped_sine_amplitude_mps2};
use crate::thesis::{self, Comparison};

/// The stepped sine (3.2.2b): 1X–4X per step at the centre and on the actuators.
pub(crate) fn run(
    ctx: &mut Ctx,
    plant: &mut dyn Plant,
    spec: &SteppedSineSpec,
    opts: &RunOptions,
    rec: Option<&Recorder>,
) -> Result<(Results, Vec<Comparison>), RunError> {
    let fs = ctx.fs;
    let orders = ctx.scenario.scenario.analysis.harmonics;
    let seg = fs as usize; // 1 s segments (thesis): integer periods for integer-Hz steps
    let n_steps =
        ((spec.freq_to_hz - spec.freq_from_hz) / spec.freq_step_hz + 1e-9).floor() as usize + 1;
    let mut steps = Vec::new();
    let mut comparisons = Vec::new();
    for a in &spec.axes {
        let mut max3 = (0.0f64, f64::NAN);
        for k in 0..n_steps {
            let f = spec.freq_from_hz + k as f64 * spec.freq_step_hz;
            let mut amp = spec.amplitude_mps2;
            for r in &spec.reductions {
                if (r[0] - f).abs() < 1e-9 {
                    amp = amp.min(r[1]);
                }
            }
            if spec.reductions.is_empty() {
                amp = thesis_stepped_sine_amplitude_mps2(f, amp);
            }
            let settle = scaled(spec.settle_s, opts).ceil().max(1.0) as usize;
            let measure = scaled(spec.measure_s, opts).round().max(1.0) as usize;
            // The thesis's stepped-sine levels are amplitudes (peak), as in `signal::sine`.
            let per = sine_period(fs, f, amp, a.index(), 1.0)?;
            let traj = DriveTrajectory::from_periodic(&per, fs, settle, measure)?;
            let ch = ctx.sim_logged(
                plant,
                &format!("stepped sine {} {f} Hz", a.lower()),
                &traj,
                rec,
            )?;
            if ctx.interrupted {
                break;
            }
            let from = traj.lead_in_len;
            let to = from + (ch.samples.min(traj.len()) - from) / seg * seg;
            let centre = analysis::harmonics(
                &ch.platform_accel_mps2[a.index()][from..to],
                fs,
                f,
                seg,
                orders,
            )?;
            let c = centre.normalised_by(&centre)?;
            let mut act: [Vec<f64>; 3] = Default::default();
            for (i, a_i) in act.iter_mut().enumerate() {
                *a_i =
                    analysis::harmonics(&ch.actuator_accel_mps2[i][from..to], fs, f, seg, orders)?
                        .normalised_by(&centre)?;
            }
            if c.len() >= 3 && c[2] > max3.0 {
                max3 = (c[2], f);
            }
            steps.push(SteppedStepResult {
                axis: a.lower().into(),
                freq_hz: f,
                amplitude_mps2: amp,
                centre: c,
                actuators: act,
                forces: chain_forces(&ch, from, to),
            });
        }
        let level = if (spec.amplitude_mps2 - 1.0).abs() < 1e-9 {
            Some(0)
        } else if (spec.amplitude_mps2 - 5.0).abs() < 1e-9 {
            Some(1)
        } else {
            None
        };
        if let Some(l) = level {
            let (r, fr) = thesis::STEPPED_SINE_MAX_3X[a.index()][l];
            comparisons.push(Comparison::reported(
                format!(
                    "3.2.2b max 3X/1X {} at {} m/s²",
                    a.lower().to_uppercase(),
                    spec.amplitude_mps2
                ),
                "",
                r,
                max3.0,
            ));
            comparisons.push(Comparison::reported(
                format!(
                    "3.2.2b frequency of max 3X {} at {} m/s²",
                    a.lower().to_uppercase(),
                    spec.amplitude_mps2
                ),
                "Hz",
                fr,
                max3.1,
            ));
        }
    }
    Ok((Results::SteppedSine { steps }, comparisons))
}
