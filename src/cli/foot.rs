//! `deltatwin foot …`: the foot-ankle model of thesis Ch. IV — `frf` (T1–T5 and the apparent
//! mass, with an optional insole), `fit` (the two-stage identification of 4.3) and
//! `sensitivity` (the Monte Carlo of 4.4). Only translates arguments into
//! [`deltatwin::body::foot_ankle`] calls and prints.

use deltatwin::limits::Limit;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, anyhow};
use clap::{Args, Subcommand};
use serde::Serialize;

use deltatwin::body::foot_ankle::fit::{self, FitSettings, MeasuredData, Objective, Weighting};
use deltatwin::body::foot_ankle::params::{DEFAULT_PARAMS_NAME, ELEMENT_PARAM_NAMES};
use deltatwin::body::foot_ankle::sensitivity::{self, MonteCarloSettings};
use deltatwin::body::foot_ankle::whatif::InsoleWhatIf;
use deltatwin::body::foot_ankle::{
    C64, ElementParams, FootAnkleFile, FootAnkleModel, FrfPoint, GeometricStiffness, Insole,
    ModelOptions, OUTPUT_NAMES, RelativeAngleConvention, apparent_mass_peak, frequency_grid,
};
use deltatwin::report::plot::{AxisScale, Figure, Panel, Series, render_png};

use super::{CliError, CliResult, emit};

#[derive(Args, Debug)]
pub struct FootArgs {
    #[command(subcommand)]
    pub command: FootCommand,
}

#[derive(Subcommand, Debug)]
pub enum FootCommand {
    /// Transmissibilities T1–T5 and normalised apparent mass (modulus, phase) of a parameter set.
    Frf(FrfArgs),
    /// Identify the 16 element parameters from measured curves (eq 4.17; GA-like DE then LM).
    Fit(FitArgs),
    /// Monte Carlo sensitivity of 4.4: COV of eq 4.19 with each parameter ~ N(value, 20 %).
    Sensitivity(SensitivityArgs),
}

/// Options shared by the commands: which model.
#[derive(Args, Debug, Clone)]
pub struct ModelArgs {
    /// Parameter file (default: the built-in models/foot_ankle.toml).
    #[arg(long, value_name = "FILE")]
    pub params: Option<PathBuf>,
    /// Element set in the parameter file.
    #[arg(long, default_value = "table25")]
    pub set: String,
    /// Relative-angle reading: subtracted-ankle (reproduces the thesis), geometric, subtracted,
    /// subtracted-toe.
    #[arg(long, default_value = "subtracted-ankle")]
    pub convention: String,
    /// Include the geometric stiffness of gravity and the static preloads (the thesis does not).
    #[arg(long)]
    pub geometric_stiffness: bool,
    /// Print one JSON document instead of the human text.
    #[arg(long)]
    pub json: bool,
}

#[derive(Args, Debug)]
pub struct FrfArgs {
    #[command(flatten)]
    pub model: ModelArgs,
    /// Lowest frequency, Hz.
    #[arg(long, default_value_t = 1.0)]
    pub fmin: f64,
    /// Highest frequency, Hz.
    #[arg(long, default_value_t = 100.0)]
    pub fmax: f64,
    /// Frequency step, Hz.
    #[arg(long, default_value_t = 1.0)]
    pub step: f64,
    /// Insole in series under e, f, g: `k=<N/m>,c=<N·s/m>`.
    #[arg(long, value_name = "k=..,c=..")]
    pub insole: Option<String>,
    /// Insole what-if scenario file (sets params, set, convention, insole and sweep).
    #[arg(long, value_name = "FILE", conflicts_with = "insole")]
    pub scenario: Option<PathBuf>,
    /// Write the curves as CSV (the `foot fit` data format).
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// Write a PNG plot in the style of Fig. 65.
    #[arg(long, value_name = "FILE")]
    pub png: Option<PathBuf>,
}

#[derive(Args, Debug)]
pub struct FitArgs {
    /// Measured-data CSV (format: `function,freq_hz,` then `re,im` or `modulus,phase_rad`).
    pub data: PathBuf,
    /// The set whose values start the local stage when `--generations 0`; the file's segments
    /// and masses are always used.
    #[command(flatten)]
    pub model: ModelArgs,
    /// Fit only the transmissibilities (w_am = 0, w_T = 1), as for Table 27.
    #[arg(long)]
    pub transmissibility_only: bool,
    /// Differential-evolution population.
    #[arg(long, default_value_t = 96)]
    pub population: usize,
    /// Differential-evolution generations (0: skip the global stage).
    #[arg(long, default_value_t = 2000)]
    pub generations: usize,
    /// Seed of the global stage.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

#[derive(Args, Debug)]
pub struct SensitivityArgs {
    #[command(flatten)]
    pub model: ModelArgs,
    /// Number of parameter sets.
    #[arg(long, default_value_t = 100)]
    pub sets: usize,
    /// Seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Relative standard deviation of each parameter.
    #[arg(long, default_value_t = 0.2)]
    pub relative_sd: f64,
}

pub fn run(args: FootArgs) -> CliResult {
    match args.command {
        FootCommand::Frf(a) => frf(a),
        FootCommand::Fit(a) => fit_cmd(a),
        FootCommand::Sensitivity(a) => sensitivity_cmd(a),
    }
}

/// Load the parameter file and build the model.
fn build_model(
    params: Option<&Path>,
    set: &str,
    convention: &str,
    geometric: bool,
    insole: Option<Insole>,
) -> Result<FootAnkleModel, CliError> {
    let (file, name) = match params {
        Some(p) => (
            FootAnkleFile::load(p).map_err(CliError::input)?,
            p.display().to_string(),
        ),
        None => (FootAnkleFile::builtin(), DEFAULT_PARAMS_NAME.to_string()),
    };
    let elements = file.set(set, &name).map_err(CliError::input)?;
    let convention = RelativeAngleConvention::from_name(convention).ok_or_else(|| {
        CliError::input(anyhow!(
            "unknown convention `{convention}` (geometric, subtracted, subtracted-ankle, subtracted-toe)"
        ))
    })?;
    let options = ModelOptions {
        convention,
        geometric_stiffness: if geometric {
            GeometricStiffness::Included
        } else {
            GeometricStiffness::Neglected
        },
        insole,
    };
    FootAnkleModel::new(&file.config(), &elements, options).map_err(CliError::input)
}

/// Parse `k=1e5,c=50`.
fn parse_insole(text: &str) -> Result<Insole, CliError> {
    let (mut k, mut c) = (None, None);
    for part in text.split(',') {
        let (key, value) = part.split_once('=').ok_or_else(|| {
            CliError::input(anyhow!("--insole `{text}`: expected k=<N/m>,c=<N·s/m>"))
        })?;
        let v: f64 = value.trim().parse().map_err(|_| {
            CliError::input(anyhow!("--insole: `{}` is not a number", value.trim()))
        })?;
        match key.trim() {
            "k" => k = Some(v),
            "c" => c = Some(v),
            other => {
                return Err(CliError::input(anyhow!(
                    "--insole: unknown key `{other}` (k, c)"
                )));
            }
        }
    }
    Ok(Insole {
        stiffness_n_per_m: k.ok_or_else(|| CliError::input(anyhow!("--insole needs k=")))?,
        damping_n_s_per_m: c.unwrap_or(0.0),
    })
}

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

fn frf(a: FrfArgs) -> CliResult {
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

#[derive(Serialize)]
struct FitJson {
    data: String,
    weighting: Weighting,
    convention: &'static str,
    seed: u64,
    population: usize,
    generations: usize,
    params: std::collections::BTreeMap<&'static str, f64>,
    error_global: f64,
    error_final: f64,
    errors: Vec<fit::FunctionError>,
    evaluations: usize,
    lm_iterations: usize,
    elapsed_s: f64,
}

fn fit_cmd(a: FitArgs) -> CliResult {
    let g = a.generations;
    Limit::Iterations
        .check("--generations", g, g as f64, "generations")
        .map_err(CliError::input)?;
    let template = build_model(
        a.model.params.as_deref(),
        &a.model.set,
        &a.model.convention,
        a.model.geometric_stiffness,
        None,
    )?;
    let data = MeasuredData::load(&a.data).map_err(CliError::input)?;
    let weighting = if a.transmissibility_only {
        Weighting::TransmissibilityOnly
    } else {
        Weighting::Balanced
    };
    let objective =
        Objective::new(&data, weighting, &a.data.display().to_string()).map_err(CliError::input)?;
    let settings = FitSettings {
        weighting,
        population: a.population,
        generations: a.generations,
        seed: a.seed,
        ..Default::default()
    };
    let t0 = Instant::now();
    let start = template.elements;
    let shown = super::progress::CountProgress::new(a.model.json, "DE generations");
    let report = fit::fit_observed(&template, &objective, &settings, Some(&start), &|d, t| {
        shown.report(d, t)
    });
    shown.finish();
    let report = report.map_err(|e| match e {
        fit::FitError::Setting { .. } => CliError::input(e),
        _ => CliError::internal(e),
    })?;
    let elapsed_s = t0.elapsed().as_secs_f64();
    let doc = FitJson {
        data: a.data.display().to_string(),
        weighting,
        convention: template.options.convention.name(),
        seed: a.seed,
        population: a.population,
        generations: a.generations,
        params: ELEMENT_PARAM_NAMES
            .iter()
            .copied()
            .zip(report.params.to_array())
            .collect(),
        error_global: report.error_global,
        error_final: report.error_final,
        errors: report.errors.clone(),
        evaluations: report.evaluations,
        lm_iterations: report.lm_iterations,
        elapsed_s,
    };
    emit(a.model.json, &doc, || {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "fit of {} ({} reading): e (eq 4.17) = {:.4e} after the global stage, {:.4e} final",
            doc.data, doc.convention, doc.error_global, doc.error_final
        );
        let _ = writeln!(
            s,
            "{} model evaluations, {} LM iterations, {:.1} s",
            doc.evaluations, doc.lm_iterations, doc.elapsed_s
        );
        let _ = writeln!(s, "\nfitted parameters (paste under [sets.<name>]):");
        for (k, v) in &doc.params {
            let _ = writeln!(s, "{k} = {v:.4e}");
        }
        let _ = writeln!(s, "\nmean quadratic error (eq 4.18):");
        let _ = writeln!(
            s,
            "  {:<4} {:>6} {:>10} {:>12}",
            "fn", "points", "modulus", "phase [rad]"
        );
        for e in &doc.errors {
            let _ = writeln!(
                s,
                "  {:<4} {:>6} {:>10.4} {:>12.4}",
                e.function, e.points, e.modulus, e.phase_rad
            );
        }
        s
    })
}

fn sensitivity_cmd(a: SensitivityArgs) -> CliResult {
    if a.sets < 2 {
        return Err(CliError::input(anyhow!("--sets must be at least 2")));
    }
    Limit::Sets
        .check("--sets", a.sets, a.sets as f64, "parameter sets")
        .map_err(CliError::input)?;
    // A spread beyond 100 % makes parameters negative: the model is then not physical (the
    // solver reports a singular stiffness, which reads as a defect).
    if a.relative_sd > 1.0 {
        return Err(CliError::input(anyhow!(
            "--relative-sd {}: expected a relative standard deviation ≤ 1 (100 %)",
            a.relative_sd
        )));
    }
    if !(a.relative_sd.is_finite() && a.relative_sd >= 0.0) {
        return Err(CliError::input(anyhow!(
            "--relative-sd must be finite and >= 0 (got {})",
            a.relative_sd
        )));
    }
    let model = build_model(
        a.model.params.as_deref(),
        &a.model.set,
        &a.model.convention,
        a.model.geometric_stiffness,
        None,
    )?;
    let settings = MonteCarloSettings {
        sets: a.sets,
        relative_sd: a.relative_sd,
        seed: a.seed,
    };
    let base: ElementParams = model.elements;
    let report = sensitivity::monte_carlo(&model.config, &base, model.options, &settings)
        .map_err(CliError::input)?;
    emit(a.model.json, &report, || {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "Monte Carlo (4.4): {} sets, sd {} %, seed {}, set {} ({} reading)",
            a.sets,
            100.0 * a.relative_sd,
            a.seed,
            a.model.set,
            model.options.convention.name()
        );
        let _ = writeln!(s, "COV (eq 4.19) [%], modulus / phase, per frequency:");
        for f in &report.functions {
            let _ = write!(s, "  {:<12}", f.function);
            for i in 0..f.freqs_hz.len() {
                let _ = write!(
                    s,
                    "  {:>3} Hz {:>5.1}/{:<5.1}",
                    f.freqs_hz[i], f.modulus_cov_pct[i], f.phase_cov_pct[i]
                );
            }
            s.push('\n');
        }
        let _ = writeln!(s, "mean ± sd (thesis 4.4.2 in brackets):");
        let _ = writeln!(
            s,
            "  T  modulus {:.1} ± {:.1} (9.2 ± 8.9)   phase {:.1} ± {:.1} (22.8 ± 14)",
            report.t_modulus.mean, report.t_modulus.sd, report.t_phase.mean, report.t_phase.sd
        );
        let _ = writeln!(
            s,
            "  AM modulus {:.1} ± {:.1} (11.8 ± 4.8)  phase {:.1} ± {:.1} (10.5 ± 5.5)",
            report.am_modulus.mean, report.am_modulus.sd, report.am_phase.mean, report.am_phase.sd
        );
        s
    })
}
