//! Model updating of the compliant twin to the thesis's experimental modal analysis (issue 14,
//! the modal part; thesis 3.1 EMA table, digest §3): bounded, log-scaled nonlinear least
//! squares over named model-file parameters, on the linear model, with the targets paired to
//! modes by MAC against template shapes; the identifiability (the Jacobian's singular values,
//! the parameter covariance) and the validation figures that are never fitted; the calibrated
//! model file written with its provenance.
//!
//! Owns: [`targets`] (the targets file), [`objective`] (model → paired residuals), [`lsq`] (the
//! bounded Levenberg–Marquardt), and here the starts, the statistics and the output file.
//!
//! May use: [`crate::model`] (named parameters), [`crate::sim`] (the linear model's builder),
//! [`crate::linear`], [`crate::report`] (atomic writes). Deterministic: one thread, a fixed
//! order of evaluations and deterministic starts, so the same command gives the same file.

pub mod lsq;
pub mod objective;
pub mod targets;

pub use targets::{ModeTarget, ParameterSpec, Targets, TargetsFile, Validation};

use crate::model::ModelError;
use crate::model::named::{ModelSource, NamedValue};
use crate::sim::BaseSupport;
use nalgebra::DMatrix;
use objective::{pair, residuals, twin_modes};
use serde::Serialize;
use std::cell::RefCell;
use std::path::PathBuf;
use thiserror::Error;

/// Errors of a calibration. [`CalibrationError::is_input`] tells bad input from a defect.
#[derive(Debug, Error)]
pub enum CalibrationError {
    #[error(transparent)]
    File(#[from] crate::limits::InputFileError),
    #[error("{path}: {message}")]
    Toml { path: PathBuf, message: String },
    #[error("{path}: {key} = {found}: expected {expected}")]
    Bad {
        path: PathBuf,
        key: String,
        found: f64,
        expected: &'static str,
    },
    #[error("{path}: {key} is missing: {why}")]
    Missing {
        path: PathBuf,
        key: String,
        why: &'static str,
    },
    #[error("{path}: {key}: `{name}` appears twice")]
    Duplicate {
        path: PathBuf,
        key: String,
        name: String,
    },
    #[error(
        "{path}: {key}: unknown template `{name}` (expected one of the mode labels of `deltatwin modal` but \"other\")"
    )]
    UnknownTemplate {
        path: PathBuf,
        key: String,
        name: String,
    },
    #[error("{path}: {key}: unknown base `{name}` (expected `feet` or `anchored`)")]
    UnknownBase {
        path: PathBuf,
        key: String,
        name: String,
    },
    #[error("{path}: {key}: `{name}` is not a numeric parameter of the model file {model}")]
    UnknownParameter {
        path: PathBuf,
        key: String,
        name: String,
        model: PathBuf,
    },
    #[error(transparent)]
    Model(#[from] ModelError),
    #[error(transparent)]
    Sim(#[from] crate::sim::SimError),
    #[error(transparent)]
    Linear(#[from] crate::linear::LinearError),
    #[error(transparent)]
    Report(#[from] crate::report::ReportError),
}

impl CalibrationError {
    /// Bad input (exit 2) rather than a defect.
    pub fn is_input(&self) -> bool {
        !matches!(self, Self::Linear(_) | Self::Report(_) | Self::Sim(_))
    }
}

/// A fitted parameter.
#[derive(Debug, Clone, Serialize)]
pub struct FittedParameter {
    pub key: String,
    /// The model file's value before the fit.
    pub before: f64,
    pub value: f64,
    pub lower: f64,
    pub upper: f64,
    /// Within 1e-6 (relative) of a bound.
    pub at_bound: Option<&'static str>,
    /// Standard deviation of ln(value) from the covariance (relative standard deviation).
    pub rel_sd: f64,
}

/// One target after the fit (and before it, at the model file's values).
#[derive(Debug, Clone, Serialize)]
pub struct TargetRow {
    pub name: String,
    pub template: String,
    pub target_hz: f64,
    pub before_hz: Option<f64>,
    pub before_mac: f64,
    pub twin_hz: Option<f64>,
    /// MAC with the template on the template's subsystem (`objective::template_mac`).
    pub mac: f64,
    /// Share of the paired mode's strain energy in the rubber feet.
    pub feet_share: f64,
    /// The paired mode's own label (by its best template).
    pub label: Option<&'static str>,
    pub damping_ratio: Option<f64>,
    pub before_damping_ratio: Option<f64>,
    /// The thesis's damping ratio, when the target gives one.
    pub target_damping_ratio: Option<f64>,
    /// Weighted log residual of the frequency.
    pub residual: f64,
    /// Weighted log residual of the damping ratio (targets with one).
    pub damping_residual: Option<f64>,
}

/// A validation figure: never in the objective.
#[derive(Debug, Clone, Serialize)]
pub struct ValidationRow {
    pub name: String,
    pub base: String,
    pub thesis_hz: f64,
    pub before_hz: Option<f64>,
    pub twin_hz: Option<f64>,
    pub label: Option<&'static str>,
}

/// One start's outcome.
#[derive(Debug, Clone, Serialize)]
pub struct StartRow {
    pub start: Vec<f64>,
    pub cost: f64,
    pub iterations: usize,
    pub evaluations: usize,
}

/// The calibration's result.
#[derive(Debug, Clone, Serialize)]
pub struct Calibration {
    pub targets_path: PathBuf,
    pub model_path: PathBuf,
    pub source: String,
    /// ½ Σ r² at the best start.
    pub objective: f64,
    pub best_start: usize,
    pub starts: Vec<StartRow>,
    pub parameters: Vec<FittedParameter>,
    pub targets: Vec<TargetRow>,
    /// Singular values of the Jacobian of the residuals w.r.t. the log-parameters, descending.
    pub singular_values: Vec<f64>,
    /// Right singular vectors (columns, same order as `singular_values`) on the parameters.
    pub singular_vectors: Vec<Vec<f64>>,
    /// Covariance of the log-parameters, `σ² (JᵀJ)⁺` with σ the frequencies' relative sd (the
    /// damping residuals are weighted to the same sd).
    pub covariance: Vec<Vec<f64>>,
    pub validations: Vec<ValidationRow>,
}

/// The named values for log-parameters `x`.
fn named(specs: &[ParameterSpec], x: &[f64]) -> Vec<NamedValue> {
    specs
        .iter()
        .zip(x)
        .map(|(p, v)| NamedValue {
            key: p.key.clone(),
            value: v.exp(),
            comment: None,
        })
        .collect()
}

/// Deterministic start `s` in the log box: start 0 is the model file's values (clamped); the
/// others a Weyl sequence (fractional parts of multiples of √prime), spread over the box.
fn start_point(s: usize, x_file: &[f64], lo: &[f64], hi: &[f64]) -> Vec<f64> {
    const PRIMES: [f64; 12] = [2., 3., 5., 7., 11., 13., 17., 19., 23., 29., 31., 37.];
    (0..x_file.len())
        .map(|j| {
            if s == 0 {
                return x_file[j].clamp(lo[j], hi[j]);
            }
            let g = PRIMES[j % PRIMES.len()].sqrt().fract() + (j / PRIMES.len()) as f64 * 0.1;
            let u = 0.1 + 0.8 * (0.5 + s as f64 * g).fract();
            lo[j] + u * (hi[j] - lo[j])
        })
        .collect()
}

/// Paired target rows for the values `x` (log).
fn target_rows(
    source: &ModelSource,
    t: &TargetsFile,
    x: &[f64],
) -> Result<(objective::TwinModes, Vec<objective::Pairing>), CalibrationError> {
    let ms = twin_modes(
        source,
        &named(&t.parameters, x),
        BaseSupport::RubberFeet,
        t.max_freq_hz,
    )?;
    let pairs = pair(&ms, &t.targets);
    Ok((ms, pairs))
}

/// A finite difference's reference point: its log-parameters, modes and pairing.
type Reference = (Vec<f64>, objective::TwinModes, Vec<objective::Pairing>);

/// Run the calibration of `targets`.
pub fn calibrate(targets: &Targets) -> Result<Calibration, CalibrationError> {
    calibrate_observed(targets, &|_, _| {})
}

/// [`calibrate`], calling `start_done(done, starts)` as each start of the multi-start search
/// ends: the CLI's progress bar.
pub fn calibrate_observed(
    targets: &Targets,
    start_done: &dyn Fn(usize, usize),
) -> Result<Calibration, CalibrationError> {
    let t = &targets.file;
    let source = ModelSource::read(&targets.model_path)?;
    let mut x_file = Vec::new();
    for (i, p) in t.parameters.iter().enumerate() {
        let v = source
            .get(&p.key)
            .map_err(|_| CalibrationError::UnknownParameter {
                path: targets.path.clone(),
                key: format!("parameter[{i}].key"),
                name: p.key.clone(),
                model: targets.model_path.clone(),
            })?;
        if !(v.is_finite() && v > 0.0) {
            return Err(CalibrationError::Bad {
                path: targets.model_path.clone(),
                key: p.key.clone(),
                found: v,
                expected: "finite and > 0 (a log-scaled parameter)",
            });
        }
        x_file.push(v.ln());
    }
    let lo: Vec<f64> = t.parameters.iter().map(|p| p.lower.ln()).collect();
    let hi: Vec<f64> = t.parameters.iter().map(|p| p.upper.ln()).collect();
    let f = |x: &[f64]| -> Result<Vec<f64>, CalibrationError> {
        let (ms, pairs) = target_rows(&source, t, x)?;
        Ok(residuals(&ms.modes, &t.targets, &pairs, t.damping_weight()))
    };
    // Finite differences follow the modes paired at the reference point (kept between calls:
    // the Jacobian's columns share one reference).
    let reference: RefCell<Option<Reference>> = RefCell::new(None);
    let fd = |xp: &[f64], x: &[f64]| -> Result<Vec<f64>, CalibrationError> {
        let mut cache = reference.borrow_mut();
        if cache.as_ref().is_none_or(|(xr, _, _)| xr.as_slice() != x) {
            let (ms, pairs) = target_rows(&source, t, x)?;
            *cache = Some((x.to_vec(), ms, pairs));
        }
        let (_, ms_ref, pairs_ref) = cache.as_ref().expect("just set");
        let ms = twin_modes(
            &source,
            &named(&t.parameters, xp),
            BaseSupport::RubberFeet,
            t.max_freq_hz,
        )?;
        let tracked = objective::track(&ms_ref.modes, pairs_ref, &ms);
        Ok(residuals(
            &ms.modes,
            &t.targets,
            &tracked,
            t.damping_weight(),
        ))
    };
    let opts = lsq::LsqOptions::default();
    let mut best: Option<(usize, lsq::LsqResult)> = None;
    let mut starts = Vec::new();
    for s in 0..t.starts {
        let x0 = start_point(s, &x_file, &lo, &hi);
        let r = lsq::solve(&f, &fd, &x0, &lo, &hi, &opts)?;
        starts.push(StartRow {
            start: x0.iter().map(|v| v.exp()).collect(),
            cost: r.cost,
            iterations: r.iterations,
            evaluations: r.evaluations,
        });
        if best.as_ref().is_none_or(|(_, b)| r.cost < b.cost) {
            best = Some((s, r));
        }
        start_done(s + 1, t.starts);
    }
    let (best_start, fit) = best.expect("at least one start");
    let stats = statistics(&fit.jacobian, t.frequency_rel_sd);
    let parameters = t
        .parameters
        .iter()
        .enumerate()
        .map(|(j, p)| {
            let v = fit.x[j].exp();
            let at_bound = if (fit.x[j] - lo[j]).abs() < 1e-6 {
                Some("lower")
            } else if (fit.x[j] - hi[j]).abs() < 1e-6 {
                Some("upper")
            } else {
                None
            };
            FittedParameter {
                key: p.key.clone(),
                before: x_file[j].exp(),
                value: v,
                lower: p.lower,
                upper: p.upper,
                at_bound,
                rel_sd: stats.covariance[(j, j)].max(0.0).sqrt(),
            }
        })
        .collect();
    let (ms0, p0) = target_rows(&source, t, &x_file)?;
    let (ms, p) = target_rows(&source, t, &fit.x)?;
    let res = residuals(&ms.modes, &t.targets, &p, t.damping_weight());
    // The damping residuals follow the frequency ones, in target order.
    let mut damping_res = res[t.targets.len()..].iter();
    let rows = t
        .targets
        .iter()
        .enumerate()
        .map(|(i, tg)| TargetRow {
            name: tg.name.clone(),
            template: tg.template.clone(),
            target_hz: tg.freq_hz,
            before_hz: p0[i].mode.map(|m| ms0.modes[m].freq_hz),
            before_mac: p0[i].mac,
            twin_hz: p[i].mode.map(|m| ms.modes[m].freq_hz),
            mac: p[i].mac,
            feet_share: p[i].mode.map_or(0.0, |m| ms.feet_share[m]),
            label: p[i].mode.map(|m| ms.modes[m].label.label),
            damping_ratio: p[i].mode.map(|m| ms.modes[m].damping_ratio),
            before_damping_ratio: p0[i].mode.map(|m| ms0.modes[m].damping_ratio),
            target_damping_ratio: tg.damping_ratio,
            residual: res[i],
            damping_residual: tg.damping_ratio.and_then(|_| damping_res.next().copied()),
        })
        .collect();
    let validations = validate(&source, t, &x_file, &fit.x)?;
    let cols = |m: &DMatrix<f64>| -> Vec<Vec<f64>> {
        (0..m.ncols())
            .map(|c| m.column(c).iter().copied().collect())
            .collect()
    };
    Ok(Calibration {
        targets_path: targets.path.clone(),
        model_path: targets.model_path.clone(),
        source: t.source.clone(),
        objective: fit.cost,
        best_start,
        starts,
        parameters,
        targets: rows,
        singular_values: stats.singular_values,
        singular_vectors: cols(&stats.vectors),
        covariance: cols(&stats.covariance),
        validations,
    })
}

/// The validation figures before and after: the lowest mode with the base as given.
fn validate(
    source: &ModelSource,
    t: &TargetsFile,
    x_file: &[f64],
    x: &[f64],
) -> Result<Vec<ValidationRow>, CalibrationError> {
    let mut out = Vec::new();
    for v in &t.validations {
        let base = if v.base == "anchored" {
            BaseSupport::Anchored
        } else {
            BaseSupport::RubberFeet
        };
        let first = |x: &[f64]| -> Result<Option<crate::linear::Mode>, CalibrationError> {
            let ms = twin_modes(source, &named(&t.parameters, x), base, t.max_freq_hz)?;
            Ok(ms.modes.into_iter().next())
        };
        let before = first(x_file)?;
        let after = first(x)?;
        out.push(ValidationRow {
            name: v.name.clone(),
            base: v.base.clone(),
            thesis_hz: v.freq_hz,
            before_hz: before.map(|m| m.freq_hz),
            twin_hz: after.as_ref().map(|m| m.freq_hz),
            label: after.map(|m| m.label.label),
        });
    }
    Ok(out)
}

struct Statistics {
    singular_values: Vec<f64>,
    vectors: DMatrix<f64>,
    covariance: DMatrix<f64>,
}

/// SVD of the Jacobian; covariance `σ² V S⁻² Vᵀ` over the singular values above 1e-10 of the
/// largest (the others are directions the data do not identify: left out, and their
/// singular values printed near zero).
fn statistics(j: &DMatrix<f64>, rel_sd: f64) -> Statistics {
    let n = j.ncols();
    let svd = j.clone().svd(false, true);
    let vt = svd.v_t.expect("v_t requested");
    let mut idx: Vec<usize> = (0..svd.singular_values.len()).collect();
    idx.sort_by(|&a, &b| svd.singular_values[b].total_cmp(&svd.singular_values[a]));
    let mut sv: Vec<f64> = idx.iter().map(|&i| svd.singular_values[i]).collect();
    sv.resize(n, 0.0);
    let mut vectors = DMatrix::zeros(n, n);
    for (c, &i) in idx.iter().enumerate() {
        vectors.set_column(c, &vt.row(i).transpose());
    }
    let smax = sv.first().copied().unwrap_or(0.0);
    let mut cov = DMatrix::zeros(n, n);
    for (c, &s) in sv.iter().enumerate() {
        if s > 1e-10 * smax && c < idx.len() {
            let v = vectors.column(c);
            cov += (v * v.transpose()) * (rel_sd * rel_sd / (s * s));
        }
    }
    Statistics {
        singular_values: sv,
        vectors,
        covariance: cov,
    }
}

/// The calibrated model file's text: the model file with the fitted values (each with its
/// calibration comment) and a provenance block on top (targets file, command, objective).
pub fn calibrated_text(
    targets: &Targets,
    cal: &Calibration,
    command: &str,
    urdf: Option<&str>,
) -> Result<String, CalibrationError> {
    let source = ModelSource::read(&targets.model_path)?;
    let values: Vec<NamedValue> = cal
        .parameters
        .iter()
        .zip(&targets.file.parameters)
        .map(|(p, spec)| NamedValue {
            key: p.key.clone(),
            value: p.value,
            comment: Some(format!(
                "calibration: {} (`{}`){}; {}",
                cal.source,
                command,
                p.at_bound
                    .map_or(String::new(), |b| format!(", at its {b} bound")),
                spec.why
            )),
        })
        .collect();
    let body = source.text_with(&values, urdf)?;
    Ok(format!(
        "{}{}",
        provenance(targets, cal, command),
        strip_provenance(&body)
    ))
}

const BEGIN: &str = "# --- calibration provenance ---";
const END: &str = "# --- end of calibration provenance ---";

fn strip_provenance(text: &str) -> String {
    match (text.find(BEGIN), text.find(END)) {
        (Some(a), Some(b)) if b > a => {
            let tail = &text[b + END.len()..];
            format!("{}{}", &text[..a], tail.trim_start_matches('\n'))
        }
        _ => text.to_string(),
    }
}

fn provenance(targets: &Targets, cal: &Calibration, command: &str) -> String {
    let mut s = format!("{BEGIN}\n");
    s += &format!("# command: {command}\n");
    s += &format!("# targets: {} ({})\n", targets.path.display(), cal.source);
    s += &format!(
        "# objective: ½ Σ (w ln(f_twin / f_target))² + ½ Σ (w w_ζ ln(ζ_twin / ζ_target))² = {:.3e} over {} targets, {} residuals (best of {} starts: start {})\n",
        cal.objective,
        cal.targets.len(),
        cal.targets.len()
            + cal
                .targets
                .iter()
                .filter(|r| r.target_damping_ratio.is_some())
                .count(),
        cal.starts.len(),
        cal.best_start
    );
    for r in &cal.targets {
        s += &format!(
            "#   {:<44} target {:7.2} Hz  twin {}  MAC {:.2}\n",
            r.name,
            r.target_hz,
            r.twin_hz.map_or("—".to_string(), |f| format!("{f:7.2} Hz")),
            r.mac
        );
        if let Some(z) = r.target_damping_ratio {
            s += &format!(
                "#   {:<44} target ζ {z:.3}     twin ζ {}\n",
                "",
                r.damping_ratio
                    .map_or("—".to_string(), |d| format!("{d:.3}"))
            );
        }
    }
    s += &format!(
        "# singular values of the Jacobian (log-parameters): {}\n",
        cal.singular_values
            .iter()
            .map(|v| format!("{v:.3e}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    s += &format!("{END}\n");
    s
}
