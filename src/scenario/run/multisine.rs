//! The pseudo-random multisine test (thesis 3.2.1, Tables 9–20, Fig. 47): optional drive
//! compensation, then the full record; per axis the RMS (Table 11), the mean quadratic error of
//! the spectrum modulus in the band (Table 9), the RMS above the band (Table 10) and the
//! ±tolerance check (Fig. 47); with one driven axis, the crosstalk row (Tables 12–20).
//!
//! Spectra use segments of `analysis.segment_s` with the scenario's window and the RMS
//! ("power") average of the segments' linear spectra; for the twin's periodic responses this
//! equals the modulus of the complex average the thesis names.

use super::compensation::compensation;
use super::stage::{Ctx, chain_forces, periods_in, scaled, slice3, spectrum_avg};
use super::{AxisFigures, Plant, Results, RunError, RunOptions};
use crate::analysis::{
    self, SpectrumAverage, band_rms, linear_spectrum, mean_quadratic_error, tolerance_check,
};
use crate::record::Recorder;
use crate::scenario::{Axis as SAxis, LoadedScenario, MultisineSpec};
use crate::signal::{self, DriveTrajectory, PhaseKind, seeded_rng};
use crate::thesis::{self, Comparison};

/// The pseudo-random test (3.2.1): compensation, then the full record, then the figures.
pub(crate) fn run(
    ctx: &mut Ctx,
    plant: &mut dyn Plant,
    spec: &MultisineSpec,
    opts: &RunOptions,
    rec: Option<&Recorder>,
) -> Result<(Results, Vec<Comparison>), RunError> {
    let s = &ctx.scenario.scenario;
    let fs = ctx.fs;
    let target = multisine_period(spec, fs, s.scenario.seed)?;
    let (drive_period, history) = compensation(
        ctx,
        plant,
        &target,
        spec.band_hz,
        &spec.axes,
        s.scenario.seed,
        opts,
    )?;
    if ctx.interrupted {
        // Stopped before the measurement: report what exists (the compensation history).
        return Ok((
            Results::Multisine {
                axes: Vec::new(),
                crosstalk: None,
                compensation: history,
                forces: Default::default(),
            },
            Vec::new(),
        ));
    }
    let n = target[0].len();
    let period_s = n as f64 / fs;
    let repeats = periods_in(scaled(spec.duration_s, opts), period_s);
    let traj = DriveTrajectory::from_periodic(&drive_period, fs, 1, repeats)?;
    let ch = ctx.sim_logged(plant, "measurement", &traj, rec)?;
    let done = ch.samples.min(traj.len());
    let seg = (s.analysis.segment_s * fs).round() as usize;
    // Whole segments of the steady part.
    let steady_len = done.saturating_sub(traj.lead_in_len) / seg * seg;
    let measured = slice3(
        &ch.platform_accel_mps2,
        traj.lead_in_len,
        traj.lead_in_len + steady_len,
    );
    let reference: [Vec<f64>; 3] =
        std::array::from_fn(|i| target[i].iter().cycle().take(steady_len).copied().collect());
    if steady_len < seg && ctx.interrupted {
        // Stopped before one analysis segment was measured: an incomplete report with what
        // there is (the compensation history), not a failure.
        return Ok((
            Results::Multisine {
                axes: Vec::new(),
                crosstalk: None,
                compensation: history,
                forces: Default::default(),
            },
            Vec::new(),
        ));
    }
    if steady_len < seg {
        return Err(RunError::TooShort {
            simulated_s: steady_len as f64 / fs,
            segment_s: s.analysis.segment_s,
        });
    }
    let avg = spectrum_avg(fs, s.analysis.segment_s, s.analysis.window)?;
    let band = s.analysis.band_hz.unwrap_or(spec.band_hz);
    let mut axes = Vec::new();
    for a in SAxis::ALL {
        let i = a.index();
        let ms = linear_spectrum(&measured[i], fs, &avg, SpectrumAverage::Power)?;
        let rs = linear_spectrum(&reference[i], fs, &avg, SpectrumAverage::Power)?;
        let driven = spec.axes.contains(&a);
        let (mqe, tol) = if driven {
            let mqe = mean_quadratic_error(&ms, &rs, band[0], band[1])?;
            let tol = tolerance_check(&ms, &rs, band[0], band[1], s.analysis.tolerance_db)?;
            (mqe, Some(tol))
        } else {
            (f64::NAN, None)
        };
        let above = band_rms(
            &measured[i],
            fs,
            band[1] * (1.0 + 1e-9) + 0.5 * fs / seg as f64,
            0.5 * fs,
        )?;
        if let Some(rec) = rec {
            rec.log_spectrum(
                &format!("spectra/platform/accel_{}_mps2", a.lower()),
                &ms.freq_hz,
                &ms.rms,
            )?;
            rec.log_spectrum(
                &format!("spectra/target/accel_{}_mps2", a.lower()),
                &rs.freq_hz,
                &rs.rms,
            )?;
        }
        axes.push(AxisFigures {
            axis: a.lower().into(),
            target_rms_mps2: signal::rms(&reference[i]),
            rms_mps2: signal::rms(&measured[i]),
            mqe_mmps2: mqe * 1e3,
            rms_above_band_mmps2: above * 1e3,
            bins_out_of_tolerance: tol.as_ref().map_or(0, |t| t.out_of_tolerance.len()),
            out_of_tolerance_hz: tol
                .map(|t| t.out_of_tolerance.iter().map(|o| o.freq_hz).collect())
                .unwrap_or_default(),
            spectrum_freq_hz: ms.freq_hz.clone(),
            spectrum_mps2: ms.rms.clone(),
            reference_mps2: rs.rms.clone(),
        });
    }
    let crosstalk = if spec.axes.len() == 1 {
        let m = signal::ThreeAxisSignal::new(
            fs,
            measured[0].clone(),
            measured[1].clone(),
            measured[2].clone(),
        )?;
        Some(analysis::crosstalk_row(
            spec.axes[0],
            spec.rms_mps2,
            &m,
            None,
        )?)
    } else {
        None
    };
    let comparisons = multisine_comparisons(ctx.scenario, spec, &axes, crosstalk.as_ref());
    Ok((
        Results::Multisine {
            axes,
            crosstalk,
            compensation: history,
            forces: chain_forces(&ch, traj.lead_in_len, traj.lead_in_len + steady_len),
        },
        comparisons,
    ))
}

fn loaded(ls: &LoadedScenario) -> bool {
    !matches!(ls.scenario.payload, crate::scenario::Payload::None)
}

fn multisine_comparisons(
    ls: &LoadedScenario,
    spec: &MultisineSpec,
    axes: &[AxisFigures],
    crosstalk: Option<&analysis::CrosstalkRow>,
) -> Vec<Comparison> {
    let mut out = Vec::new();
    let names = ["X", "Y", "Z"];
    let band = ls.scenario.analysis.band_hz.unwrap_or(spec.band_hz);
    let all3 = spec.axes.len() == 3 && (spec.rms_mps2 - 1.0).abs() < 1e-12;
    if all3 && (band[1] - 100.0).abs() < 1e-9 {
        let (mqe, above, rms) = if loaded(ls) {
            (
                thesis::MQE_1_100_LOADED_MMPS2,
                thesis::RMS_ABOVE_100_LOADED_MMPS2,
                thesis::RMS_LOADED_MPS2,
            )
        } else {
            (
                thesis::MQE_1_100_UNLOADED_MMPS2,
                thesis::RMS_ABOVE_100_UNLOADED_MMPS2,
                thesis::RMS_UNLOADED_MPS2,
            )
        };
        for i in 0..3 {
            out.push(Comparison::reported(
                format!("Table 9 MQE 1–100 Hz {}", names[i]),
                "mm/s²",
                mqe[i],
                axes[i].mqe_mmps2,
            ));
            out.push(Comparison::reported(
                format!("Table 10 RMS > 100 Hz {}", names[i]),
                "mm/s²",
                above[i],
                axes[i].rms_above_band_mmps2,
            ));
            out.push(Comparison::reported(
                format!("Table 11 RMS {}", names[i]),
                "m/s²",
                rms[i],
                axes[i].rms_mps2,
            ));
        }
    }
    if all3 && (band[1] - 80.0).abs() < 1e-9 {
        let mean = axes.iter().map(|a| a.mqe_mmps2).sum::<f64>() / 3.0;
        out.push(Comparison {
            quantity: "MQE 1–80 Hz, mean of X, Y, Z".into(),
            unit: "mm/s²".into(),
            thesis: if loaded(ls) {
                thesis::MQE_1_80_LOADED_MEAN_MMPS2
            } else {
                thesis::MQE_1_80_UNLOADED_MEAN_MMPS2
            },
            twin: mean,
            tolerance: None,
        });
    }
    if let Some(c) = crosstalk {
        let level = spec.rms_mps2.round() as usize;
        if (1..=3).contains(&level) && (spec.rms_mps2 - level as f64).abs() < 1e-12 {
            let d = spec.axes[0].index();
            for i in 0..3 {
                out.push(Comparison::reported(
                    format!(
                        "Tables 12–20: {} driven at {level} m/s², RMS {}",
                        names[d], names[i]
                    ),
                    "m/s²",
                    thesis::CROSSTALK_MPS2[d][level - 1][i],
                    c.measured_rms_mps2[i],
                ));
            }
        }
    }
    out
}

/// One period of the target: the thesis multisine on each driven axis.
pub(crate) fn multisine_period(
    spec: &MultisineSpec,
    fs: f64,
    seed: u64,
) -> Result<[Vec<f64>; 3], RunError> {
    let period = spec.period_s.unwrap_or(spec.duration_s);
    let n = signal::sample_count(period, fs)?;
    let mut out: [Vec<f64>; 3] = std::array::from_fn(|_| vec![0.0; n]);
    for a in &spec.axes {
        let ms = signal::multisine(
            &signal::MultisineSpec {
                f_lo_hz: spec.band_hz[0],
                f_hi_hz: spec.band_hz[1],
                duration_s: period,
                fs_hz: fs,
                amplitude_mps2: 1.0,
                phases: if spec.schroeder {
                    PhaseKind::Schroeder
                } else {
                    PhaseKind::Random
                },
                target_rms_mps2: Some(spec.rms_mps2),
            },
            &mut seeded_rng(seed, a.index() as u64),
        )?;
        out[a.index()] = ms.accel_mps2;
    }
    Ok(out)
}
