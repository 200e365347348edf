//! Model updating of the compliant twin to the thesis's experimental modal analysis (issue 14,
//! the modal part; thesis 3.1 EMA table, digest §3): bounded, log-scaled nonlinear least
//! squares over named model-file parameters, on the linear model, with the targets paired to
//! modes by MAC against template shapes; the identifiability (the Jacobian's singular values,
//! the parameter covariance) and the validation figures that are never fitted; the calibrated
//! model file written with its provenance.
//!
//! The harmonic stage ([`harmonic`], `stage = "harmonic"` in its targets file) fits friction
//! levels to a stepped sine's nX/1X on the rapier twin (issue 14 item 2, the harmonic term).
//!
//! Owns: [`targets`] (the targets file), [`objective`] (model → paired residuals), [`lsq`] (the
//! bounded Levenberg–Marquardt), [`result`] (the result types), [`statistics`] (the Jacobian's
//! SVD and the parameter covariance), [`provenance`] (the calibrated model file and its
//! provenance block), and here the errors, the starts and the search.
//!
//! May use: [`crate::model`] (named parameters), [`crate::sim`] (the linear model's builder),
//! [`crate::linear`], [`crate::report`] (atomic writes); the harmonic stage [`crate::scenario`]
//! (the stepped-sine runs). Deterministic: a fixed order of evaluations and
//! deterministic starts (the modal stage on one thread; the harmonic stage's runs in parallel,
//! each independent and collected in order), so the same command gives the same file.

pub mod harmonic;
pub mod lsq;
pub mod objective;
mod provenance;
mod result;
mod statistics;
pub mod targets;

pub use harmonic::{HarmonicCalibration, HarmonicTargets, calibrate_harmonic};
pub use provenance::{calibrated_text, harmonic_calibrated_text};
pub use result::{Calibration, FittedParameter, StartRow, TargetRow, ValidationRow};
pub use targets::{ModeTarget, ParameterSpec, Targets, TargetsFile, Validation};

use crate::model::ModelError;
use crate::model::named::{ModelSource, NamedValue};
use crate::sim::BaseSupport;
use nalgebra::DMatrix;
use objective::{pair, residuals, twin_modes};
use statistics::statistics;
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
    /// The harmonic stage's scenario file.
    #[error(transparent)]
    Scenario(#[from] crate::scenario::ScenarioError),
    /// A run of the harmonic stage (boxed: the runner's error is large).
    #[error(transparent)]
    Run(#[from] Box<crate::scenario::run::RunError>),
}

impl CalibrationError {
    /// Bad input (exit 2) rather than a defect.
    pub fn is_input(&self) -> bool {
        match self {
            Self::Run(e) => e.is_input(),
            _ => !matches!(self, Self::Linear(_) | Self::Report(_) | Self::Sim(_)),
        }
    }
}

/// Either stage's targets file: `stage = "harmonic"` on top makes it the harmonic stage's
/// ([`harmonic`]), otherwise it is the modal stage's ([`Targets`]).
#[derive(Debug, Clone)]
pub enum AnyTargets {
    Modal(Box<Targets>),
    Harmonic(Box<HarmonicTargets>),
}

impl AnyTargets {
    /// Read `path` once and load it as the stage it names.
    pub fn load(path: impl AsRef<std::path::Path>) -> Result<Self, CalibrationError> {
        let path = path.as_ref();
        let text = crate::limits::read_text(path, crate::limits::Limit::TomlBytes, "targets file")?;
        let stage = toml::from_str::<toml::Table>(&text)
            .ok()
            .and_then(|t| t.get("stage").and_then(|v| v.as_str().map(str::to_owned)));
        match stage.as_deref() {
            Some("harmonic") => {
                return Ok(Self::Harmonic(Box::new(HarmonicTargets::parse(
                    path, &text,
                )?)));
            }
            Some(other) => {
                return Err(CalibrationError::Toml {
                    path: path.to_path_buf(),
                    message: format!(
                        "stage = {other:?}: expected \"harmonic\" (the modal stage's file has no stage key)"
                    ),
                });
            }
            None => {}
        }
        Ok(Self::Modal(Box::new(Targets::parse(path, &text)?)))
    }
}

/// The model file's values of `specs`, as logarithms (each must be finite and > 0).
fn file_values(
    source: &ModelSource,
    specs: &[ParameterSpec],
    targets_path: &std::path::Path,
    model_path: &std::path::Path,
) -> Result<Vec<f64>, CalibrationError> {
    let mut x_file = Vec::new();
    for (i, p) in specs.iter().enumerate() {
        let v = source
            .get(&p.key)
            .map_err(|_| CalibrationError::UnknownParameter {
                path: targets_path.to_path_buf(),
                key: format!("parameter[{i}].key"),
                name: p.key.clone(),
                model: model_path.to_path_buf(),
            })?;
        if !(v.is_finite() && v > 0.0) {
            return Err(CalibrationError::Bad {
                path: model_path.to_path_buf(),
                key: p.key.clone(),
                found: v,
                expected: "finite and > 0 (a log-scaled parameter)",
            });
        }
        x_file.push(v.ln());
    }
    Ok(x_file)
}

/// The fitted parameters' rows: values, bounds hit, relative sd from the covariance.
fn fitted(
    specs: &[ParameterSpec],
    x_file: &[f64],
    x: &[f64],
    lo: &[f64],
    hi: &[f64],
    covariance: &DMatrix<f64>,
) -> Vec<FittedParameter> {
    specs
        .iter()
        .enumerate()
        .map(|(j, p)| {
            let at_bound = if (x[j] - lo[j]).abs() < 1e-6 {
                Some("lower")
            } else if (x[j] - hi[j]).abs() < 1e-6 {
                Some("upper")
            } else {
                None
            };
            FittedParameter {
                key: p.key.clone(),
                before: x_file[j].exp(),
                value: x[j].exp(),
                lower: p.lower,
                upper: p.upper,
                at_bound,
                rel_sd: covariance[(j, j)].max(0.0).sqrt(),
            }
        })
        .collect()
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

/// Solve from each deterministic start (`solve(s, x0)`) and keep the cheapest (the first of
/// equal costs): the best start, its result and every start's row. Both stages search so.
fn multi_start(
    count: usize,
    (x_file, lo, hi): (&[f64], &[f64], &[f64]),
    mut solve: impl FnMut(usize, &[f64]) -> Result<lsq::LsqResult, CalibrationError>,
) -> Result<(usize, lsq::LsqResult, Vec<StartRow>), CalibrationError> {
    let mut best: Option<(usize, lsq::LsqResult)> = None;
    let mut starts = Vec::new();
    for s in 0..count {
        let x0 = start_point(s, x_file, lo, hi);
        let r = solve(s, &x0)?;
        starts.push(StartRow {
            start: x0.iter().map(|v| v.exp()).collect(),
            cost: r.cost,
            iterations: r.iterations,
            evaluations: r.evaluations,
        });
        if best.as_ref().is_none_or(|(_, b)| r.cost < b.cost) {
            best = Some((s, r));
        }
    }
    let (s, r) = best.expect("at least one start (checked on load)");
    Ok((s, r, starts))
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
    let x_file = file_values(&source, &t.parameters, &targets.path, &targets.model_path)?;
    let lo: Vec<f64> = t.parameters.iter().map(|p| p.lower.ln()).collect();
    let hi: Vec<f64> = t.parameters.iter().map(|p| p.upper.ln()).collect();
    let f = |x: &[f64]| -> Result<Vec<f64>, CalibrationError> {
        let (ms, pairs) = target_rows(&source, t, x)?;
        Ok(residuals(
            &ms,
            &t.targets,
            &pairs,
            (t.damping_weight(), t.mac_weight()),
        ))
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
            &ms,
            &t.targets,
            &tracked,
            (t.damping_weight(), t.mac_weight()),
        ))
    };
    let opts = lsq::LsqOptions::default();
    let (best_start, fit, starts) = multi_start(t.starts, (&x_file, &lo, &hi), |s, x0| {
        let r = lsq::solve(&f, &fd, x0, &lo, &hi, &opts);
        start_done(s + 1, t.starts);
        r
    })?;
    let stats = statistics(&fit.jacobian, t.frequency_rel_sd);
    let parameters = fitted(&t.parameters, &x_file, &fit.x, &lo, &hi, &stats.covariance);
    let (ms0, p0) = target_rows(&source, t, &x_file)?;
    let (ms, p) = target_rows(&source, t, &fit.x)?;
    let res = residuals(&ms, &t.targets, &p, (t.damping_weight(), t.mac_weight()));
    // The damping residuals follow the frequency ones, then the MAC floors', in target order.
    let mut damping_res = res[t.targets.len()..].iter();
    let damped = t
        .targets
        .iter()
        .filter(|x| x.damping_ratio.is_some())
        .count();
    let mut mac_res = res[t.targets.len() + damped..].iter();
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
            min_mac: tg.min_mac,
            mac_residual: tg.min_mac.and_then(|_| mac_res.next().copied()),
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
