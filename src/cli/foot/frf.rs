//! `deltatwin foot frf`: the foot-ankle model's FRFs T1–T5 and the apparent mass (thesis 4.2),
//! with an optional insole what-if: JSON rows, CSV and figures.

use std::fmt::Write as _;

use anyhow::{Context, anyhow};
use serde::Serialize;

use deltatwin::body::foot_ankle::fit::{self, MeasuredData};
use deltatwin::body::foot_ankle::params::DEFAULT_PARAMS_NAME;
use deltatwin::body::foot_ankle::whatif::InsoleWhatIf;
use deltatwin::body::foot_ankle::{
    C64, FrfPoint, Insole, OUTPUT_NAMES, apparent_mass_peak, frequency_grid,
};
use deltatwin::report::plot::{AxisScale, Figure, Panel, Series, render_png};

use super::super::{CliError, CliResult, emit};
use super::*;

#[derive(Serialize)]
struct PolarJson {
    modulus: f64,
    phase_rad: f64,
}

fn polar(c: C64) -> PolarJson {
    PolarJson {
        modulus: c.norm(),
        phase_rad: c.arg(),
    }
}

#[derive(Serialize)]
struct FrfRowJson {
    freq_hz: f64,
    t: Vec<PolarJson>,
    apparent_mass: PolarJson,
}

fn rows_json(points: &[FrfPoint]) -> Vec<FrfRowJson> {
    points
        .iter()
        .map(|p| FrfRowJson {
            freq_hz: p.freq_hz,
            t: p.transmissibility.iter().map(|c| polar(*c)).collect(),
            apparent_mass: polar(p.apparent_mass),
        })
        .collect()
}

#[derive(Serialize)]
struct InsoleChangeJson {
    function: String,
    /// `|T_insole| / |T|` at each frequency.
    modulus_ratio: Vec<f64>,
    /// `arg(T_insole / T)`, rad.
    phase_change_rad: Vec<f64>,
    mean_modulus_ratio: f64,
}

#[derive(Serialize)]
struct FrfJson {
    params: String,
    set: String,
    convention: &'static str,
    geometric_stiffness: bool,
    static_mass_kg: f64,
    am_peak_freq_hz: f64,
    am_peak_modulus: f64,
    functions: Vec<&'static str>,
    points: Vec<FrfRowJson>,
    insole: Option<Insole>,
    insole_points: Option<Vec<FrfRowJson>>,
    insole_change: Option<Vec<InsoleChangeJson>>,
}

pub(super) fn frf(a: FrfArgs) -> CliResult {
    let mut model_args = a.model.clone();
    let (mut fmin, mut fmax, mut step) = (a.fmin, a.fmax, a.step);
    let mut params = model_args.params.clone();
    let insole = match (&a.insole, &a.scenario) {
        (Some(s), _) => Some(parse_insole(s)?),
        (None, Some(path)) => {
            let w = InsoleWhatIf::load(path).map_err(CliError::input)?;
            params = w.params_path(path);
            model_args.set = w.foot.set.clone();
            model_args.convention = w.foot.convention.name().to_string();
            fmin = w.sweep.fmin_hz;
            fmax = w.sweep.fmax_hz;
            step = w.sweep.step_hz;
            Some(w.insole)
        }
        (None, None) => None,
    };
    if !(fmin.is_finite() && fmin > 0.0 && fmax.is_finite() && fmax >= fmin) {
        return Err(CliError::input(anyhow!(
            "need 0 < --fmin <= --fmax (got {fmin}, {fmax})"
        )));
    }
    if !(step.is_finite() && step > 0.0) || (fmax - fmin) / step > 1e6 {
        return Err(CliError::input(anyhow!(
            "--step must be > 0 and give at most a million points (got {step})"
        )));
    }
    let build = |ins| {
        build_model(
            params.as_deref(),
            &model_args.set,
            &model_args.convention,
            model_args.geometric_stiffness,
            ins,
        )
    };
    let model = build(None)?;
    let freqs = frequency_grid(fmin, fmax, step);
    let points = model.frf_sweep(&freqs).map_err(CliError::input)?;
    let (pk_f, pk_a) = apparent_mass_peak(&model, 0.5, 30.0).map_err(CliError::internal)?;
    let with_insole = match insole {
        Some(ins) => {
            let m = build(Some(ins))?;
            Some(m.frf_sweep(&freqs).map_err(CliError::input)?)
        }
        None => None,
    };
    let names = [
        "T1 toe",
        "T2 forefoot",
        "T3 midfoot",
        "T4 heel",
        "T5 ankle",
        "AM",
    ];
    let value = |p: &FrfPoint, k: usize| {
        if k < 5 {
            p.transmissibility[k]
        } else {
            p.apparent_mass
        }
    };
    let insole_change = with_insole.as_ref().map(|ins| {
        (0..6)
            .map(|k| {
                let ratio: Vec<f64> = points
                    .iter()
                    .zip(ins)
                    .map(|(p, q)| value(q, k).norm() / value(p, k).norm())
                    .collect();
                let phase: Vec<f64> = points
                    .iter()
                    .zip(ins)
                    .map(|(p, q)| (value(q, k) / value(p, k)).arg())
                    .collect();
                let mean = ratio.iter().sum::<f64>() / ratio.len() as f64;
                InsoleChangeJson {
                    function: names[k].to_string(),
                    modulus_ratio: ratio,
                    phase_change_rad: phase,
                    mean_modulus_ratio: mean,
                }
            })
            .collect::<Vec<_>>()
    });
    let shown = with_insole.as_ref().unwrap_or(&points);
    if let Some(path) = &a.csv {
        let data = MeasuredData {
            points: shown
                .iter()
                .flat_map(|p| {
                    (0..6).map(move |k| fit::MeasuredPoint {
                        function: k,
                        freq_hz: p.freq_hz,
                        value: value(p, k),
                        sd_modulus: None,
                        sd_phase_rad: None,
                    })
                })
                .collect(),
        };
        std::fs::write(path, data.to_csv())
            .with_context(|| format!("cannot write {}", path.display()))
            .map_err(CliError::Input)?;
    }
    if let Some(path) = &a.png {
        let label = format!("model ({})", model_args.set);
        let mut panels = Vec::new();
        for block in [0..3, 3..6] {
            for (is_phase, ylab) in [(false, "modulus"), (true, "phase [deg]")] {
                for k in block.clone() {
                    let series_of = |pts: &[FrfPoint], name: &str, color| Series {
                        name: name.to_string(),
                        points: pts
                            .iter()
                            .map(|p| {
                                let v = value(p, k);
                                (
                                    p.freq_hz,
                                    if is_phase {
                                        v.arg().to_degrees()
                                    } else {
                                        v.norm()
                                    },
                                )
                            })
                            .collect(),
                        color: Some(color),
                    };
                    let mut series = vec![series_of(&points, &label, (0, 90, 181))];
                    if let Some(ins) = &with_insole {
                        series.push(series_of(ins, "with insole", (220, 50, 32)));
                    }
                    panels.push(Panel {
                        title: format!(
                            "{} {}",
                            if k < 5 {
                                OUTPUT_NAMES[k]
                            } else {
                                "normalised apparent mass"
                            },
                            if is_phase { "phase" } else { "modulus" }
                        ),
                        x_label: "frequency [Hz]".into(),
                        y_label: ylab.into(),
                        x_scale: AxisScale::Linear,
                        y_scale: AxisScale::Linear,
                        series,
                        x_range: None,
                        y_range: None,
                    });
                }
            }
        }
        let fig = Figure {
            title: format!(
                "Foot-ankle model, {} ({} reading): transmissibility and apparent mass",
                model_args.set,
                model.options.convention.name()
            ),
            rows: 4,
            cols: 3,
            panels,
            width_px: 1500,
            height_px: 1200,
        };
        render_png(&fig, path).map_err(|e| match e {
            deltatwin::report::plot::PlotError::Draw { .. } => CliError::input(e),
            _ => CliError::internal(e),
        })?;
    }
    let doc = FrfJson {
        params: params
            .as_ref()
            .map(|p| p.display().to_string())
            .unwrap_or_else(|| DEFAULT_PARAMS_NAME.to_string()),
        set: model_args.set.clone(),
        convention: model.options.convention.name(),
        geometric_stiffness: model_args.geometric_stiffness,
        static_mass_kg: model.static_mass_kg(),
        am_peak_freq_hz: pk_f,
        am_peak_modulus: pk_a,
        functions: names.to_vec(),
        points: rows_json(&points),
        insole,
        insole_points: with_insole.as_deref().map(rows_json),
        insole_change,
    };
    emit(model_args.json, &doc, || {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "foot-ankle model: set {} ({}), {} reading, static mass {:.3} kg",
            doc.set, doc.params, doc.convention, doc.static_mass_kg
        );
        let _ = writeln!(
            s,
            "apparent-mass peak: {:.2} Hz, |am| = {:.3}",
            doc.am_peak_freq_hz, doc.am_peak_modulus
        );
        let _ = write!(s, "{:>8}", "f [Hz]");
        for n in ["T1", "T2", "T3", "T4", "T5", "AM"] {
            let _ = write!(s, " {:>7} {:>7}", format!("|{n}|"), "ph[deg]");
        }
        s.push('\n');
        let table = |s: &mut String, pts: &[FrfPoint]| {
            for p in pts {
                let _ = write!(s, "{:>8.2}", p.freq_hz);
                for k in 0..6 {
                    let v = value(p, k);
                    let _ = write!(s, " {:>7.3} {:>7.1}", v.norm(), v.arg().to_degrees());
                }
                s.push('\n');
            }
        };
        table(&mut s, &points);
        if let (Some(ins), Some(ch), Some(pts)) = (&doc.insole, &doc.insole_change, &with_insole) {
            let _ = writeln!(
                s,
                "\nwith insole k = {} N/m, c = {} N·s/m in series under e, f, g:",
                ins.stiffness_n_per_m, ins.damping_n_s_per_m
            );
            table(&mut s, pts);
            let _ = writeln!(
                s,
                "\nchange |with insole| / |without|, mean over the sweep:"
            );
            for c in ch {
                let _ = writeln!(s, "  {:<12} {:.3}", c.function, c.mean_modulus_ratio);
            }
        }
        s
    })
}
