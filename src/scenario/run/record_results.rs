//! The protocol's own result into the recording, from the run's [`Results`] once the protocol
//! has ended: the ±tolerance band beside the multisine spectra (Fig. 47), the crosstalk per
//! driven axis (Tables 12–20), the edge-accelerometer differences (Tables 21–23) and the rocking
//! phase of the sine test, the 1X–4X harmonics of the stepped sine (3.2.2b). All static bar
//! charts with their abscissa (Hz where it is a frequency), units in the entity names; the
//! views that show them are [`crate::record::blueprint`]'s.
//!
//! Why bars and not line series on a frequency axis: a Rerun time-series view plots against the
//! timeline selected in the time panel, one for all views (rerun issue #6828), so a frequency
//! "timeline" would empty every time plot of the recording while it is selected. Bar charts carry
//! their own abscissa and several of them share one bar-chart view.

use super::{Results, RunError, SineStepResult, SteppedStepResult};
use crate::record::Recorder;
use crate::scenario::Axis as SAxis;

/// Colour of the upper and lower tolerance limits (red, orange; half transparent so that the
/// measured bars stay visible).
const UPPER_RGBA: [f64; 4] = [0.85, 0.15, 0.15, 0.5];
const LOWER_RGBA: [f64; 4] = [0.95, 0.6, 0.1, 0.5];

/// What the multisine's tolerance band needs from the scenario: the driven axes, the analysis
/// band (Hz) and the tolerance (dB).
pub(crate) struct ToleranceBand<'a> {
    pub driven: &'a [SAxis],
    pub band_hz: [f64; 2],
    pub tolerance_db: f64,
}

/// Log the result views of `results`.
pub(crate) fn log_results(
    rec: &Recorder,
    results: &Results,
    band: Option<ToleranceBand>,
) -> Result<(), RunError> {
    match results {
        Results::Multisine {
            axes, crosstalk, ..
        } => {
            if let Some(b) = band {
                for fig in axes
                    .iter()
                    .filter(|f| b.driven.iter().any(|a| a.lower() == f.axis))
                {
                    log_band(rec, fig, &b)?;
                }
            }
            if let Some(row) = crosstalk {
                let driven = ["x", "y", "z"][row.driven.index()];
                for (k, a) in ["x", "y", "z"].iter().enumerate() {
                    rec.log_bars(
                        &format!("results/crosstalk/driven_{driven}/{a}_pct_of_reference"),
                        &[k as f64],
                        &[100.0 * row.ratio_to_reference[k]],
                        Some(0.8),
                        None,
                    )?;
                }
            }
        }
        Results::Sine { steps } => log_sine(rec, steps)?,
        Results::SteppedSine { steps } => log_stepped(rec, steps)?,
        Results::WhiteNoise { .. } | Results::DesignForces { .. } => {}
    }
    Ok(())
}

/// The target ± tolerance over the analysis band, beside `spectra/platform/accel_<a>_mps2`.
fn log_band(rec: &Recorder, fig: &super::AxisFigures, b: &ToleranceBand) -> Result<(), RunError> {
    let (lo, hi) = (b.band_hz[0], b.band_hz[1]);
    let gain = 10f64.powf(b.tolerance_db / 20.0);
    let (f, r): (Vec<f64>, Vec<f64>) = fig
        .spectrum_freq_hz
        .iter()
        .zip(&fig.reference_mps2)
        .filter(|(f, _)| **f >= lo && **f <= hi)
        .map(|(f, r)| (*f, *r))
        .unzip();
    let upper: Vec<f64> = r.iter().map(|r| r * gain).collect();
    let lower: Vec<f64> = r.iter().map(|r| r / gain).collect();
    let a = &fig.axis;
    rec.log_bars(
        &format!("spectra/tolerance/accel_{a}_upper_mps2"),
        &f,
        &upper,
        None,
        Some(UPPER_RGBA),
    )?;
    rec.log_bars(
        &format!("spectra/tolerance/accel_{a}_lower_mps2"),
        &f,
        &lower,
        None,
        Some(LOWER_RGBA),
    )?;
    Ok(())
}

/// An entity-path part from a channel name (`X_y+` → `x_y_pos`).
fn part(name: &str) -> String {
    name.to_lowercase()
        .replace('+', "_pos")
        .replace('-', "_neg")
        .replace(' ', "_")
}

/// `m` bar charts side by side at each of the frequencies `freq_hz`: the abscissa of member
/// `k` and the common bar width (80 % of the smallest spacing, 1 Hz for a single frequency).
pub(crate) fn grouped(freq_hz: &[f64], k: usize, m: usize) -> (Vec<f64>, f64) {
    let spacing = freq_hz
        .windows(2)
        .map(|w| (w[1] - w[0]).abs())
        .filter(|d| *d > 0.0)
        .fold(f64::INFINITY, f64::min);
    let spacing = if spacing.is_finite() { spacing } else { 1.0 };
    let w = 0.8 * spacing / m as f64;
    let offset = (k as f64 - (m as f64 - 1.0) / 2.0) * w;
    (freq_hz.iter().map(|f| f + offset).collect(), w)
}

/// Per driven axis: each edge channel's RMS difference (%) and each opposite vertical pair's
/// phase (deg), over the test frequencies.
fn log_sine(rec: &Recorder, steps: &[SineStepResult]) -> Result<(), RunError> {
    for axis in ["x", "y", "z"] {
        let on: Vec<&SineStepResult> = steps.iter().filter(|s| s.axis == axis).collect();
        let Some(first) = on.first() else { continue };
        let channels: Vec<&str> = first
            .rms_differences
            .iter()
            .map(|d| d.channel.as_str())
            .collect();
        let per_channel = |name: &str| -> (Vec<f64>, Vec<f64>) {
            on.iter()
                .filter_map(|s| {
                    let d = s.rms_differences.iter().find(|d| d.channel == name)?;
                    Some((s.freq_hz, d.difference_pct))
                })
                .unzip()
        };
        let freqs: Vec<f64> = on.iter().map(|s| s.freq_hz).collect();
        for (k, name) in channels.iter().enumerate() {
            let (f, v) = per_channel(name);
            let (x, w) = grouped(&f, k, channels.len());
            rec.log_bars(
                &format!("results/edges/{axis}/{}_difference_pct", part(name)),
                &x,
                &v,
                Some(w),
                None,
            )?;
        }
        let pairs = ["Z_x+ vs Z_x-", "Z_y+ vs Z_y-"];
        for (k, pair) in pairs.iter().enumerate() {
            let (f, v): (Vec<f64>, Vec<f64>) = on
                .iter()
                .filter_map(|s| {
                    let (_, d) = s.vertical_edge_phase.iter().find(|(p, _)| p == pair)?;
                    Some((s.freq_hz, d.difference_deg))
                })
                .unzip();
            if f.is_empty() {
                continue;
            }
            let (x, w) = grouped_at(&freqs, &f, k, pairs.len());
            let name = pair.split(" vs ").next().map(part).unwrap_or_default();
            rec.log_bars(
                &format!("results/rocking/{axis}/{name}_vs_opposite_phase_deg"),
                &x,
                &v,
                Some(w),
                None,
            )?;
        }
    }
    Ok(())
}

/// [`grouped`] with the spacing of all test frequencies `all_hz`, for a member present at only
/// some of them (`f_hz`).
fn grouped_at(all_hz: &[f64], f_hz: &[f64], k: usize, m: usize) -> (Vec<f64>, f64) {
    let (x_all, w) = grouped(all_hz, k, m);
    let offset = x_all
        .first()
        .zip(all_hz.first())
        .map_or(0.0, |(x, f)| x - f);
    (f_hz.iter().map(|f| f + offset).collect(), w)
}

/// Per driven axis, for the centre (driven axis) and each actuator (vertical): 1X..nX over the
/// step frequencies, each divided by the centre's 1X.
fn log_stepped(rec: &Recorder, steps: &[SteppedStepResult]) -> Result<(), RunError> {
    for axis in ["x", "y", "z"] {
        let on: Vec<&SteppedStepResult> = steps.iter().filter(|s| s.axis == axis).collect();
        if on.is_empty() {
            continue;
        }
        let freqs: Vec<f64> = on.iter().map(|s| s.freq_hz).collect();
        let places = ["centre", "actuator_1", "actuator_2", "actuator_3"];
        // Place 0 is the centre (driven axis), places 1–3 the actuators (vertical).
        let get = |s: &'_ SteppedStepResult, p: usize| -> Vec<f64> {
            if p == 0 {
                s.centre.clone()
            } else {
                s.actuators[p - 1].clone()
            }
        };
        for (p, place) in places.iter().enumerate() {
            let orders = on.iter().map(|s| get(s, p).len()).max().unwrap_or(0);
            for h in 0..orders {
                let v: Vec<f64> = on
                    .iter()
                    .map(|s| get(s, p).get(h).copied().unwrap_or(f64::NAN))
                    .collect();
                let (x, w) = grouped(&freqs, h, orders);
                rec.log_bars(
                    &format!("results/harmonics/{axis}/{place}/{}x_per_centre_1x", h + 1),
                    &x,
                    &v,
                    Some(w),
                    None,
                )?;
            }
        }
    }
    Ok(())
}
