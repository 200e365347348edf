//! The physical results of a run as named numbers, whatever the thesis says of them: what a
//! what-if study puts side by side (per-axis RMS and spectrum metrics, the drive FRF's
//! resonance and gains, per-frequency platform gains, edge differences and rocking phase,
//! harmonic ratios, actuator and link force RMS).

use crate::scenario::run::{ChainForces, Results, RunReport};
use serde::Serialize;

/// One named result of a run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct KeyFigure {
    pub quantity: String,
    pub unit: String,
    pub value: f64,
}

fn figure(quantity: String, unit: &str, value: f64) -> KeyFigure {
    KeyFigure {
        quantity,
        unit: unit.into(),
        value,
    }
}

/// Frequencies at which a drive FRF's |H1| is listed, Hz (the thesis's Fig. 46 reading: flat to
/// 15 Hz, the dip at 27–37 Hz, the resonance near 47 Hz, the rise above).
pub const FRF_LISTED_HZ: [f64; 8] = [5.0, 10.0, 15.0, 27.0, 37.0, 47.0, 60.0, 80.0];

/// Every key figure of `report`, in a fixed order.
pub fn key_figures(report: &RunReport) -> Vec<KeyFigure> {
    let mut out = Vec::new();
    match &report.results {
        Results::Multisine {
            axes,
            crosstalk,
            forces,
            ..
        } => {
            for a in axes {
                out.push(figure(format!("RMS {}", a.axis), "m/s²", a.rms_mps2));
                out.push(figure(format!("MQE {}", a.axis), "mm/s²", a.mqe_mmps2));
                out.push(figure(
                    format!("RMS above band {}", a.axis),
                    "mm/s²",
                    a.rms_above_band_mmps2,
                ));
                out.push(figure(
                    format!("bins out of tolerance {}", a.axis),
                    "",
                    a.bins_out_of_tolerance as f64,
                ));
            }
            if let Some(c) = crosstalk {
                for (k, v) in c.measured_rms_mps2.iter().enumerate() {
                    out.push(figure(
                        format!("crosstalk RMS on {}", ["x", "y", "z"][k]),
                        "m/s²",
                        *v,
                    ));
                }
            }
            push_forces(&mut out, "", forces);
        }
        Results::WhiteNoise {
            freq_hz,
            h1_modulus,
            peak_freq_hz,
            forces,
            ..
        } => {
            for (k, a) in ["x", "y", "z"].iter().enumerate() {
                out.push(figure(format!("resonance {a}"), "Hz", peak_freq_hz[k]));
                for f in FRF_LISTED_HZ {
                    if let Some(i) = nearest_bin(freq_hz, f) {
                        out.push(figure(format!("|H1| {a} at {f} Hz"), "", h1_modulus[k][i]));
                    }
                }
            }
            push_forces(&mut out, "", forces);
        }
        Results::Sine { steps } => {
            for s in steps {
                let at = format!("{} at {} Hz", s.axis, s.freq_hz);
                out.push(figure(
                    format!("platform RMS {at}"),
                    "m/s²",
                    s.platform_rms_mps2,
                ));
                for d in &s.rms_differences {
                    out.push(figure(
                        format!("edge {} ({at})", d.channel),
                        "%",
                        d.difference_pct,
                    ));
                }
                for (pair, p) in &s.vertical_edge_phase {
                    out.push(figure(
                        format!("rocking {pair} ({at})"),
                        "°",
                        p.difference_deg,
                    ));
                }
                push_forces(&mut out, &format!(" ({at})"), &s.forces);
            }
        }
        Results::SteppedSine { steps } => {
            for s in steps {
                let at = format!("{} at {} Hz", s.axis, s.freq_hz);
                for (k, v) in s.centre.iter().enumerate().skip(1) {
                    out.push(figure(format!("{}X/1X centre ({at})", k + 1), "", *v));
                }
                push_forces(&mut out, &format!(" ({at})"), &s.forces);
            }
        }
        Results::DesignForces { .. } => {}
    }
    out
}

fn push_forces(out: &mut Vec<KeyFigure>, suffix: &str, f: &ChainForces) {
    for (name, v) in [
        ("actuator", f.actuator_rms_n),
        ("link axial", f.link_axial_rms_n),
    ] {
        if let Some(v) = v {
            for (k, x) in v.iter().enumerate() {
                out.push(figure(
                    format!("{name} force RMS {}{suffix}", k + 1),
                    "N",
                    *x,
                ));
            }
        }
    }
}

/// The bin of `freq_hz` nearest to `f`, if `f` lies within the grid.
fn nearest_bin(freq_hz: &[f64], f: f64) -> Option<usize> {
    let (first, last) = (*freq_hz.first()?, *freq_hz.last()?);
    if f < first || f > last {
        return None;
    }
    freq_hz
        .iter()
        .enumerate()
        .min_by(|a, b| (a.1 - f).abs().total_cmp(&(b.1 - f).abs()))
        .map(|(i, _)| i)
}
