//! The CSV tables of a run's report: the numbers of each protocol's result, one row per axis,
//! frequency, channel or iteration, with the unit in each column name.

use super::{ReportError, Table};
use crate::scenario::run::{Results, RunReport};

/// The CSV tables of a report, one per protocol result (`axes`, `crosstalk`, `compensation`,
/// `frf`, `edges`, `rocking_phase`, `harmonics`).
pub fn tables(r: &RunReport) -> Result<Vec<Table>, ReportError> {
    let mut out = Vec::new();
    let f = |v: f64| format!("{v:.6}");
    match &r.results {
        Results::Multisine {
            axes,
            crosstalk,
            compensation,
            ..
        } => {
            let mut t = Table::new(
                "axes",
                &[
                    "axis",
                    "target_rms_mps2",
                    "rms_mps2",
                    "mqe_mmps2",
                    "rms_above_band_mmps2",
                    "bins_out_of_tolerance",
                ],
            );
            for a in axes {
                t.push(vec![
                    a.axis.clone(),
                    f(a.target_rms_mps2),
                    f(a.rms_mps2),
                    f(a.mqe_mmps2),
                    f(a.rms_above_band_mmps2),
                    a.bins_out_of_tolerance.to_string(),
                ])?;
            }
            out.push(t);
            if let Some(c) = crosstalk {
                let mut t = Table::new(
                    "crosstalk",
                    &[
                        "driven",
                        "reference_rms_mps2",
                        "x_rms_mps2",
                        "y_rms_mps2",
                        "z_rms_mps2",
                    ],
                );
                t.push(vec![
                    c.driven.name().into(),
                    f(c.reference_rms_mps2),
                    f(c.measured_rms_mps2[0]),
                    f(c.measured_rms_mps2[1]),
                    f(c.measured_rms_mps2[2]),
                ])?;
                out.push(t);
            }
            if !compensation.is_empty() {
                let mut t = Table::new(
                    "compensation",
                    &[
                        "iteration",
                        "x_rms_error_mps2",
                        "y_rms_error_mps2",
                        "z_rms_error_mps2",
                    ],
                );
                for c in compensation {
                    t.push(vec![
                        c.iteration.to_string(),
                        f(c.rms_error_mps2[0]),
                        f(c.rms_error_mps2[1]),
                        f(c.rms_error_mps2[2]),
                    ])?;
                }
                out.push(t);
            }
        }
        Results::WhiteNoise {
            freq_hz,
            h1_modulus,
            h1_phase_deg,
            coherence,
            ..
        } => {
            let mut t = Table::new(
                "frf",
                &[
                    "freq_hz",
                    "x_modulus",
                    "x_phase_deg",
                    "x_coherence",
                    "y_modulus",
                    "y_phase_deg",
                    "y_coherence",
                    "z_modulus",
                    "z_phase_deg",
                    "z_coherence",
                ],
            );
            for (k, fr) in freq_hz.iter().enumerate() {
                let g = |v: &Vec<f64>| v.get(k).map_or(String::new(), |x| f(*x));
                t.push(vec![
                    f(*fr),
                    g(&h1_modulus[0]),
                    g(&h1_phase_deg[0]),
                    g(&coherence[0]),
                    g(&h1_modulus[1]),
                    g(&h1_phase_deg[1]),
                    g(&coherence[1]),
                    g(&h1_modulus[2]),
                    g(&h1_phase_deg[2]),
                    g(&coherence[2]),
                ])?;
            }
            out.push(t);
        }
        Results::Sine { steps } => {
            let mut t = Table::new(
                "edges",
                &[
                    "axis",
                    "freq_hz",
                    "channel",
                    "rms_mps2",
                    "reference_rms_mps2",
                    "difference_pct",
                ],
            );
            for s in steps {
                for d in &s.rms_differences {
                    t.push(vec![
                        s.axis.clone(),
                        f(s.freq_hz),
                        d.channel.clone(),
                        f(d.rms),
                        f(d.reference_rms),
                        f(d.difference_pct),
                    ])?;
                }
            }
            out.push(t);
            let mut t = Table::new(
                "rocking_phase",
                &["axis", "freq_hz", "pair", "difference_deg"],
            );
            for s in steps {
                for (pair, p) in &s.vertical_edge_phase {
                    t.push(vec![
                        s.axis.clone(),
                        f(s.freq_hz),
                        pair.clone(),
                        f(p.difference_deg),
                    ])?;
                }
            }
            out.push(t);
        }
        Results::SteppedSine { steps } => {
            let mut t = Table::new(
                "harmonics",
                &[
                    "axis",
                    "freq_hz",
                    "amplitude_mps2",
                    "channel",
                    "1x",
                    "2x",
                    "3x",
                    "4x",
                ],
            );
            for s in steps {
                let row = |name: &str, v: &Vec<f64>| {
                    let mut r = vec![
                        s.axis.clone(),
                        f(s.freq_hz),
                        f(s.amplitude_mps2),
                        name.to_string(),
                    ];
                    for k in 0..4 {
                        r.push(v.get(k).map_or(String::new(), |x| f(*x)));
                    }
                    r
                };
                t.push(row("centre", &s.centre))?;
                for (i, a) in s.actuators.iter().enumerate() {
                    t.push(row(&format!("actuator_{}", i + 1), a))?;
                }
            }
            out.push(t);
        }
        Results::DesignForces { .. } => {}
    }
    Ok(out)
}
