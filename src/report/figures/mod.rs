//! PNG figures of a scenario run ([`RunReport`]), drawn like the thesis's figures so that the
//! twin's and the lab's can be laid side by side.
//!
//! Owns which figures a report gets and how they look. May use [`super::plot`] (drawing),
//! [`crate::thesis`] (the reported values drawn beside the twin's) and the report types of
//! [`crate::scenario::run`]; it never simulates or analyses anything itself: every number drawn is
//! already in the report.
//!
//! Figures, by excitation kind (file names in the report directory):
//! - multisine: `spectrum.png`, per axis the modulus of the averaged spectrum against the
//!   reference with its ±tolerance band (Fig. 47); `compensation.png`, the RMS error of each
//!   compensation iteration (when the drive was compensated); `crosstalk.png` with one driven
//!   axis, the RMS measured on X/Y/Z beside Tables 12–20;
//! - white noise: `frf.png`, H1 modulus, phase and coherence per driven axis (Fig. 46);
//! - sine: `edges.png`, the edge accelerometers' RMS differences (%) per frequency beside
//!   Tables 21–23, and the phase between opposite vertical edges (rocking) beside 3.2.2a's;
//! - stepped sine: `harmonics_<axis>.png`, 1X–4X (normalised by the centre's 1X) against
//!   frequency at the platform centre and on the three actuators (Figs. 56–61).
//!
//! The design-force study has no figure here (its plots belong to the design module).

use super::plot::{
    AxisScale, BarGroup, BarPanel, Cell, Panel, PlotError, Series, Sheet, render_sheet_png,
};
use super::{ReportError, write_atomic};
use crate::scenario::run::{Results, RunReport, SineStepResult, SteppedStepResult};
use crate::thesis;
use std::path::Path;

/// What the figures need from the scenario that the report does not carry.
#[derive(Debug, Clone, PartialEq)]
pub struct FigureSettings {
    /// Analysis band, Hz: the tolerance band is drawn over it and the frequency axes end a
    /// little above it. `None`: the whole computed range.
    pub band_hz: Option<[f64; 2]>,
    /// Half-width of the tolerance band around the reference spectrum, dB (thesis: 3 dB).
    pub tolerance_db: f64,
}

impl Default for FigureSettings {
    fn default() -> Self {
        Self {
            band_hz: None,
            tolerance_db: 3.0,
        }
    }
}

const TWIN: (u8, u8, u8) = (0, 90, 181);
const THESIS: (u8, u8, u8) = (230, 140, 0);
const REFERENCE: (u8, u8, u8) = (30, 30, 30);
const BAND: (u8, u8, u8) = (150, 150, 150);
const AXIS_COLORS: [(u8, u8, u8); 3] = [(0, 90, 181), (220, 50, 32), (0, 150, 70)];
const ORDER_COLORS: [(u8, u8, u8); 4] = [(0, 90, 181), (220, 50, 32), (0, 150, 70), (150, 60, 170)];

fn series(name: &str, points: Vec<(f64, f64)>, color: (u8, u8, u8)) -> Series {
    Series {
        name: name.into(),
        points,
        color: Some(color),
    }
}

fn upper(axis: &str) -> String {
    axis.to_uppercase()
}

/// Upper end of a frequency axis: `factor` × the band's top, else the last computed bin.
fn freq_max(settings: &FigureSettings, freq_hz: &[f64], factor: f64) -> f64 {
    let last = freq_hz.last().copied().unwrap_or(1.0);
    settings.band_hz.map_or(last, |b| (factor * b[1]).min(last))
}

/// `(f, v)` pairs up to `f_max_hz`: points beyond the drawn range are dropped so that they do
/// not set the automatic value range (an FRF above its excited band is noise).
fn up_to(freq_hz: &[f64], v: &[f64], f_max_hz: f64) -> Vec<(f64, f64)> {
    freq_hz
        .iter()
        .copied()
        .zip(v.iter().copied())
        .filter(|(f, _)| *f <= f_max_hz)
        .collect()
}

/// The figures of a report, by file name, without writing them.
pub fn figures(report: &RunReport, settings: &FigureSettings) -> Vec<(String, Sheet)> {
    let title = |what: &str| format!("{}: {what}", report.scenario);
    let mut out = Vec::new();
    match &report.results {
        Results::Multisine {
            axes,
            crosstalk,
            compensation,
            ..
        } => {
            if !axes.is_empty() {
                out.push(("spectrum.png".into(), spectrum_sheet(report, settings)));
            }
            if !compensation.is_empty() {
                let panel = Panel {
                    title: "RMS of (target − measured) over one steady period".into(),
                    x_label: "iteration (0 = first inverse)".into(),
                    y_label: "RMS error [m/s²]".into(),
                    y_scale: AxisScale::Log,
                    series: (0..3)
                        .map(|i| {
                            series(
                                ["X", "Y", "Z"][i],
                                compensation
                                    .iter()
                                    .map(|c| (c.iteration as f64, c.rms_error_mps2[i]))
                                    .collect(),
                                AXIS_COLORS[i],
                            )
                        })
                        .collect(),
                    ..Default::default()
                };
                out.push((
                    "compensation.png".into(),
                    Sheet {
                        title: title("drive compensation error per iteration"),
                        rows: 1,
                        cols: 1,
                        cells: vec![Cell::Lines(panel)],
                        width_px: 700,
                        height_px: 450,
                    },
                ));
            }
            if let Some(c) = crosstalk {
                let d = c.driven.index();
                let level = c.reference_rms_mps2.round();
                // The thesis measured 1, 2 and 3 m/s² only.
                let thesis_row = ((level - c.reference_rms_mps2).abs() < 1e-9
                    && (1.0..=3.0).contains(&level))
                .then(|| thesis::CROSSTALK_MPS2[d][level as usize - 1]);
                let mut groups = vec![BarGroup {
                    name: "twin".into(),
                    values: c.measured_rms_mps2.to_vec(),
                    color: Some(TWIN),
                }];
                if let Some(t) = thesis_row {
                    groups.push(BarGroup {
                        name: "thesis (Tables 12–20)".into(),
                        values: t.to_vec(),
                        color: Some(THESIS),
                    });
                }
                let panel = BarPanel {
                    title: format!(
                        "{} driven at {} m/s² RMS: RMS measured per axis",
                        upper(c.driven.name()),
                        c.reference_rms_mps2
                    ),
                    x_label: "measured axis".into(),
                    y_label: "RMS [m/s²]".into(),
                    categories: vec!["X".into(), "Y".into(), "Z".into()],
                    groups,
                    y_range: None,
                };
                out.push((
                    "crosstalk.png".into(),
                    Sheet {
                        title: title("crosstalk"),
                        rows: 1,
                        cols: 1,
                        cells: vec![Cell::Bars(panel)],
                        width_px: 700,
                        height_px: 450,
                    },
                ));
            }
        }
        Results::WhiteNoise {
            freq_hz,
            h1_modulus,
            h1_phase_deg,
            coherence,
            ..
        } => {
            let driven: Vec<usize> = (0..3).filter(|&i| !h1_modulus[i].is_empty()).collect();
            if !driven.is_empty() {
                // Fig. 46 shows the excited band only: above it H1 is noise.
                let f_max = freq_max(settings, freq_hz, 1.0);
                let x_range = Some((0.0, f_max));
                let pts = |v: &[f64]| up_to(freq_hz, v, f_max);
                let mut cells = Vec::new();
                // Rows: modulus, phase, coherence; columns: driven axes.
                for (row, (what, unit)) in [
                    ("H1 modulus", "|H1| [-]"),
                    ("H1 phase", "phase [deg]"),
                    ("coherence", "γ² [-]"),
                ]
                .iter()
                .enumerate()
                {
                    for &i in &driven {
                        let data = match row {
                            0 => &h1_modulus[i],
                            1 => &h1_phase_deg[i],
                            _ => &coherence[i],
                        };
                        cells.push(Cell::Lines(Panel {
                            title: format!("{} {what}", ["X", "Y", "Z"][i]),
                            x_label: "frequency [Hz]".into(),
                            y_label: (*unit).into(),
                            series: vec![series("", pts(data), AXIS_COLORS[i])],
                            x_range,
                            y_range: match row {
                                1 => Some((-180.0, 180.0)),
                                2 => Some((0.0, 1.05)),
                                _ => None,
                            },
                            ..Default::default()
                        }));
                    }
                }
                out.push((
                    "frf.png".into(),
                    Sheet {
                        title: title("drive FRF (H1), phase and coherence (Fig. 46)"),
                        rows: 3,
                        cols: driven.len(),
                        cells,
                        width_px: 450 * driven.len() as u32,
                        height_px: 900,
                    },
                ));
            }
        }
        Results::Sine { steps } => {
            if let Some(sheet) = edges_sheet(report, steps) {
                out.push(("edges.png".into(), sheet));
            }
        }
        Results::SteppedSine { steps } => {
            let mut axes: Vec<&str> = Vec::new();
            for s in steps {
                if !axes.contains(&s.axis.as_str()) {
                    axes.push(&s.axis);
                }
            }
            for a in axes {
                let mine: Vec<&SteppedStepResult> = steps.iter().filter(|s| s.axis == a).collect();
                out.push((
                    format!("harmonics_{a}.png"),
                    harmonics_sheet(report, a, &mine),
                ));
            }
        }
        Results::DesignForces { .. } => {}
    }
    out
}

fn spectrum_sheet(report: &RunReport, settings: &FigureSettings) -> Sheet {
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

fn edges_sheet(report: &RunReport, steps: &[SineStepResult]) -> Option<Sheet> {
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

fn harmonics_sheet(report: &RunReport, axis: &str, steps: &[&SteppedStepResult]) -> Sheet {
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

fn plot_err(dir: &Path, name: &str, e: PlotError) -> ReportError {
    ReportError::Plot {
        path: dir.join(name),
        source: e,
    }
}

/// Draw the report's figures and write them into `dir`, each atomically. Returns the file names
/// written, in a fixed order.
pub fn write_figures(
    report: &RunReport,
    settings: &FigureSettings,
    dir: &Path,
) -> Result<Vec<String>, ReportError> {
    let mut names = Vec::new();
    for (name, sheet) in figures(report, settings) {
        let bytes = render_sheet_png(&sheet).map_err(|e| plot_err(dir, &name, e))?;
        write_atomic(&dir.join(&name), &bytes)?;
        names.push(name);
    }
    Ok(names)
}
