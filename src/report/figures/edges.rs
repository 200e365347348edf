//! The sine test's edge figure (`edges.png`): the edge accelerometers' RMS differences (%) per
//! frequency beside Tables 21–23, and per driven axis the phase between opposite vertical edges
//! (rocking) beside 3.2.2a's.
//!
//! May use [`crate::report::plot`] (drawing), [`crate::thesis`] (the reported values drawn beside
//! the twin's) and the report types of [`crate::scenario::run`].

use super::{AXIS_COLORS, THESIS, TWIN, upper};
use crate::report::plot::{BarGroup, BarPanel, Cell, Sheet};
use crate::scenario::run::{RunReport, SineStepResult};
use crate::thesis;

pub(super) fn edges_sheet(report: &RunReport, steps: &[SineStepResult]) -> Option<Sheet> {
    // Channels in order of appearance, frequencies likewise.
    let mut channels: Vec<String> = Vec::new();
    let mut freqs: Vec<f64> = Vec::new();
    for s in steps {
        for d in &s.rms_differences {
            if !channels.contains(&d.channel) {
                channels.push(d.channel.clone());
            }
        }
        if !freqs.contains(&s.freq_hz) {
            freqs.push(s.freq_hz);
        }
    }
    if channels.is_empty() {
        return None;
    }
    let mut cells: Vec<Cell> = channels
        .iter()
        .map(|ch| {
            let twin: Vec<f64> = freqs
                .iter()
                .map(|f| {
                    steps
                        .iter()
                        .filter(|s| s.freq_hz == *f)
                        .flat_map(|s| &s.rms_differences)
                        .find(|d| &d.channel == ch)
                        .map_or(f64::NAN, |d| d.difference_pct)
                })
                .collect();
            let col = thesis::EDGE_CHANNELS.iter().position(|c| c == ch);
            let th: Vec<f64> = freqs
                .iter()
                .map(|f| {
                    let row = thesis::EDGE_FREQS_HZ
                        .iter()
                        .position(|x| (x - f).abs() < 1e-9);
                    match (row, col) {
                        (Some(r), Some(c)) => thesis::EDGE_DIFF_PCT[r][c],
                        _ => f64::NAN,
                    }
                })
                .collect();
            let mut groups = vec![BarGroup {
                name: "twin".into(),
                values: twin,
                color: Some(TWIN),
            }];
            if th.iter().any(|v| v.is_finite()) {
                groups.push(BarGroup {
                    name: "thesis (Tables 21–23)".into(),
                    values: th,
                    color: Some(THESIS),
                });
            }
            Cell::Bars(BarPanel {
                title: format!("{ch}: RMS difference vs the centre"),
                x_label: "frequency".into(),
                y_label: "difference [%]".into(),
                categories: freqs.iter().map(|f| format!("{f} Hz")).collect(),
                groups,
                y_range: None,
            })
        })
        .collect();
    cells.extend(rocking_cells(steps, &freqs));
    let cols = cells.len().min(2);
    let rows = cells.len().div_ceil(cols);
    Some(Sheet {
        title: format!(
            "{}: edge accelerometers, RMS difference vs the centre (Tables 21–23)",
            report.scenario
        ),
        rows,
        cols,
        cells,
        width_px: 600 * cols as u32,
        height_px: 380 * rows as u32,
    })
}

/// Per driven axis: |phase difference| between opposite vertical edge accelerometers per
/// frequency (3.2.2a: > 150° on average under horizontal drive, the platform rocks; ≤ 15° under
/// vertical drive), the thesis's figure as a bar beside the twin's.
fn rocking_cells(steps: &[SineStepResult], freqs: &[f64]) -> Vec<Cell> {
    let mut axes: Vec<&str> = Vec::new();
    for s in steps {
        if !s.vertical_edge_phase.is_empty() && !axes.contains(&s.axis.as_str()) {
            axes.push(&s.axis);
        }
    }
    axes.iter()
        .map(|&axis| {
            let mut pairs: Vec<&str> = Vec::new();
            for s in steps.iter().filter(|s| s.axis == axis) {
                for (p, _) in &s.vertical_edge_phase {
                    if !pairs.contains(&p.as_str()) {
                        pairs.push(p);
                    }
                }
            }
            let mut groups: Vec<BarGroup> = pairs
                .iter()
                .enumerate()
                .map(|(k, pair)| BarGroup {
                    name: format!("twin {pair}"),
                    values: freqs
                        .iter()
                        .map(|f| {
                            steps
                                .iter()
                                .filter(|s| s.axis == axis && s.freq_hz == *f)
                                .flat_map(|s| &s.vertical_edge_phase)
                                .find(|(p, _)| p == pair)
                                .map_or(f64::NAN, |(_, d)| d.difference_deg.abs())
                        })
                        .collect(),
                    color: Some(AXIS_COLORS[k % AXIS_COLORS.len()]),
                })
                .collect();
            let (thesis_deg, what) = if axis == "z" {
                (thesis::ROCKING_PHASE_VERTICAL_MAX_DEG, "thesis max")
            } else {
                (thesis::ROCKING_PHASE_HORIZONTAL_DEG.0, "thesis mean")
            };
            groups.push(BarGroup {
                name: what.into(),
                values: vec![thesis_deg; freqs.len()],
                color: Some(THESIS),
            });
            Cell::Bars(BarPanel {
                title: format!(
                    "{} drive: |phase| between opposite vertical edges",
                    upper(axis)
                ),
                x_label: "frequency".into(),
                y_label: "|Δφ| [deg]".into(),
                categories: freqs.iter().map(|f| format!("{f} Hz")).collect(),
                groups,
                y_range: Some((0.0, 230.0)),
            })
        })
        .collect()
}
