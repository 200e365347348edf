//! The multisine's spectrum figure (`spectrum.png`, Fig. 47): per axis the modulus of the
//! averaged platform-centre spectrum against the reference with its ±tolerance band.
//!
//! May use [`crate::report::plot`] (drawing) and the report types of [`crate::scenario::run`];
//! every number drawn is already in the report.

use super::{BAND, FigureSettings, REFERENCE, TWIN, freq_max, series, upper};
use crate::report::plot::{Cell, Panel, Sheet};
use crate::scenario::run::{Results, RunReport};

pub(super) fn spectrum_sheet(report: &RunReport, settings: &FigureSettings) -> Sheet {
    let Results::Multisine { axes, .. } = &report.results else {
        unreachable!("spectrum_sheet is called for multisine reports only")
    };
    let up = 10f64.powf(settings.tolerance_db / 20.0);
    let cells = axes
        .iter()
        .map(|a| {
            let f = &a.spectrum_freq_hz;
            // Up to 1.5 × the band's top, so that the roll-off above it shows.
            let f_max = freq_max(settings, f, 1.5);
            let in_band = |fr: f64| settings.band_hz.is_none_or(|b| fr >= b[0] && fr <= b[1]);
            let line = |v: &[f64], k: f64, only_band: bool| -> Vec<(f64, f64)> {
                f.iter()
                    .zip(v)
                    .filter(|(fr, _)| **fr <= f_max && (!only_band || in_band(**fr)))
                    .map(|(fr, v)| (*fr, v * k))
                    .collect()
            };
            let tol = format!("±{} dB", settings.tolerance_db);
            let mut s = vec![
                series("measured", line(&a.spectrum_mps2, 1.0, false), TWIN),
                series("reference", line(&a.reference_mps2, 1.0, false), REFERENCE),
            ];
            // The band is drawn only where the reference has lines (an undriven axis has none).
            if a.reference_mps2.iter().any(|v| *v > 0.0) {
                s.push(series(&tol, line(&a.reference_mps2, up, true), BAND));
                s.push(series("", line(&a.reference_mps2, 1.0 / up, true), BAND));
            }
            // A linear modulus axis from zero, as the lab's plots: the ±3 dB band is then a
            // visible corridor and the content above the band sits near zero.
            let top = s
                .iter()
                .flat_map(|s| s.points.iter().map(|p| p.1))
                .filter(|v| v.is_finite())
                .fold(0.0f64, f64::max);
            Cell::Lines(Panel {
                title: format!(
                    "{}: RMS {:.3} m/s² (target {:.3}), {} bins out of ±{} dB",
                    upper(&a.axis),
                    a.rms_mps2,
                    a.target_rms_mps2,
                    a.bins_out_of_tolerance,
                    settings.tolerance_db
                ),
                x_label: "frequency [Hz]".into(),
                y_label: "spectrum modulus [m/s²]".into(),
                x_range: Some((0.0, f_max)),
                y_range: Some((0.0, if top > 0.0 { 1.3 * top } else { 1.0 })),
                series: s,
                ..Default::default()
            })
        })
        .collect::<Vec<_>>();
    Sheet {
        title: format!(
            "{}: platform-centre spectrum vs reference (Fig. 47)",
            report.scenario
        ),
        rows: cells.len().max(1),
        cols: 1,
        cells,
        width_px: 1000,
        height_px: 330 * axes.len().max(1) as u32,
    }
}
