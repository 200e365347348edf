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
//!
//! Files: [`spectrum`] (Fig. 47), [`edges`] (Tables 21–23 and the rocking phase of 3.2.2a),
//! [`harmonics`] (Figs. 56–61); here the choice of figures per excitation (with the small
//! compensation, crosstalk and FRF sheets), the shared colours and helpers, and the writing.

mod edges;
mod harmonics;
mod spectrum;

use super::plot::{
    AxisScale, BarGroup, BarPanel, Cell, Panel, PlotError, Series, Sheet, render_sheet_png,
};
use super::{ReportError, write_atomic};
use crate::scenario::run::{Results, RunReport, SteppedStepResult};
use crate::thesis;
use edges::edges_sheet;
use harmonics::harmonics_sheet;
use spectrum::spectrum_sheet;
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
