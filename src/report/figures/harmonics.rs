//! The stepped sine's harmonics figures (`harmonics_<axis>.png`, Figs. 56–61): 1X–4X, normalised
//! by the centre's 1X, against frequency at the platform centre and on the three actuators.
//!
//! May use [`crate::report::plot`] (drawing) and the report types of [`crate::scenario::run`].

use super::{ORDER_COLORS, series, upper};
use crate::report::plot::{Cell, Panel, Sheet};
use crate::scenario::run::{RunReport, SteppedStepResult};

pub(super) fn harmonics_sheet(
    report: &RunReport,
    axis: &str,
    steps: &[&SteppedStepResult],
) -> Sheet {
    let orders = steps
        .iter()
        .map(|s| {
            s.centre
                .len()
                .max(s.actuators.iter().map(Vec::len).max().unwrap_or(0))
        })
        .max()
        .unwrap_or(0);
    let panel = |name: String, pick: &dyn Fn(&SteppedStepResult) -> &Vec<f64>| {
        Cell::Lines(Panel {
            title: name,
            x_label: "frequency [Hz]".into(),
            y_label: "modulus / centre 1X [-]".into(),
            series: (0..orders)
                .map(|k| {
                    series(
                        &format!("{}X", k + 1),
                        steps
                            .iter()
                            .filter_map(|s| pick(s).get(k).map(|v| (s.freq_hz, *v)))
                            .collect(),
                        ORDER_COLORS[k % ORDER_COLORS.len()],
                    )
                })
                .collect(),
            ..Default::default()
        })
    };
    let mut cells = vec![panel(
        format!("platform centre, {}", upper(axis)),
        &|s: &SteppedStepResult| &s.centre,
    )];
    for i in 0..3 {
        cells.push(panel(
            format!("actuator {}, vertical", i + 1),
            &move |s: &SteppedStepResult| &s.actuators[i],
        ));
    }
    let amp = steps
        .iter()
        .map(|s| s.amplitude_mps2)
        .fold(0.0f64, f64::max);
    Sheet {
        title: format!(
            "{}: stepped sine on {} (up to {amp} m/s²), harmonics normalised by the centre's 1X (Figs. 56–61)",
            report.scenario,
            upper(axis)
        ),
        rows: 2,
        cols: 2,
        cells,
        width_px: 1200,
        height_px: 800,
    }
}
