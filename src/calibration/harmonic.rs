//! The harmonic stage of `deltatwin calibrate` (issue 14 item 2, the harmonic term; thesis
//! 3.2.2b, Figs. 56–61): bounded, log-scaled least squares of named model-file parameters (the
//! friction levels) to the nX/1X ratios (2X, 3X, …) of a stepped sine at the platform centre,
//! on the rapier twin: the linear model has no harmonics.
//!
//! Owns the harmonic targets file (`stage = "harmonic"`, e.g. `calibration/harmonic.toml`), the
//! twin's harmonic curve at a set of parameter values ([`harmonic_curve`]: one stepped-sine run
//! per frequency, in parallel) and the fit ([`calibrate_harmonic`]). May use [`crate::scenario`]
//! (the stepped-sine runner, the same code as `deltatwin run`), [`crate::sim`] (the plant),
//! [`crate::model`] (one machine per curve, from the model file read once) and the modal
//! stage's solver, statistics and result types ([`super`]).
//!
//! Why one run per frequency: the runner simulates every step of a stepped sine from rest at
//! home (`Plant::simulate`), so a one-step scenario at `f` reads the same bits as the `f` step of
//! the whole one (`calibration::harmonic::the_stage_reads_what_the_stepped_sine_reads`), and the
//! steps can run on every core. Deterministic: each run is independent and collected in
//! frequency order, so any thread count gives the same curve, the same fit and the same file.

use super::result::FittedParameter;
use super::statistics::statistics;
use super::targets::{ParameterSpec, bad, positive};
use super::{CalibrationError, lsq};
use crate::model::named::{ModelSource, NamedValue};
use crate::scenario::run::{Results, RunOptions};
use crate::scenario::{Excitation, LoadedScenario, Scenario};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};

/// The parsed harmonic targets file.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct HarmonicFile {
    /// Always `"harmonic"`: what tells this file from the modal stage's.
    pub stage: String,
    /// The model file calibrated, relative to this file.
    pub model: String,
    /// Where the targets come from (written into the calibrated file's provenance).
    pub source: String,
    /// The stepped-sine scenario measured, relative to this file; its `machine.model` is
    /// replaced by `model`.
    pub scenario: String,
    /// The runner's `--duration-scale` for every run (0 < scale ≤ 1).
    pub duration_scale: f64,
    /// Relative standard deviation of a ratio's reading: scales the covariance.
    pub ratio_rel_sd: f64,
    /// Forward-difference step on the log-parameters (friction makes the curve rough at small
    /// steps: the step must span many of the twin's own step-to-step wiggles).
    pub fd_step: f64,
    /// Most Levenberg–Marquardt iterations (each costs one curve per parameter and one or
    /// more trial curves).
    pub max_iterations: usize,
    /// Deterministic starts, as the modal stage's: the model file's values, then a Weyl
    /// sequence over the log box. Why several: where the nuts' friction stays in its
    /// pre-sliding range the curve does not feel it, and a start there never leaves.
    pub starts: usize,
    #[serde(rename = "parameter")]
    pub parameters: Vec<ParameterSpec>,
    #[serde(rename = "target")]
    pub targets: Vec<HarmonicTarget>,
}

/// A measured harmonic ratio at the platform centre, driven axis.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct HarmonicTarget {
    pub name: String,
    /// The harmonic order (2 for 2X, 3 for 3X, …), at most the scenario's `analysis.harmonics`.
    pub order: usize,
    /// The step the ratio is read at, Hz (one of the scenario's frequencies); without it the
    /// target is the largest ratio over the steps.
    #[serde(default)]
    pub at_hz: Option<f64>,
    /// The thesis's ratio nX / 1X.
    pub ratio: f64,
    pub note: String,
}

/// A loaded, checked harmonic targets file with its scenario.
#[derive(Debug, Clone)]
pub struct HarmonicTargets {
    pub path: PathBuf,
    pub model_path: PathBuf,
    pub file: HarmonicFile,
    /// The scenario, on the targets' model.
    pub scenario: LoadedScenario,
    /// The scenario's step frequencies, Hz.
    pub freqs_hz: Vec<f64>,
}

impl HarmonicTargets {
    /// Parse and check `text` (read from `path`), then load its scenario.
    pub fn parse(path: &Path, text: &str) -> Result<Self, CalibrationError> {
        let file: HarmonicFile = toml::from_str(text).map_err(|e| CalibrationError::Toml {
            path: path.to_path_buf(),
            message: e.to_string().trim_end().to_string(),
        })?;
        let dir = path.parent().unwrap_or(Path::new("."));
        let model_path = dir.join(&file.model);
        let mut scenario = Scenario::load(dir.join(&file.scenario))?;
        scenario.scenario.machine.model =
            std::path::absolute(&model_path).map_err(|e| CalibrationError::Toml {
                path: path.to_path_buf(),
                message: format!("model = {:?}: {e}", file.model),
            })?;
        let freqs_hz = check(path, &file, &scenario)?;
        Ok(Self {
            path: path.to_path_buf(),
            model_path,
            file,
            scenario,
            freqs_hz,
        })
    }
}

/// Check every number of `f` against itself and its scenario; the step frequencies.
fn check(path: &Path, f: &HarmonicFile, sc: &LoadedScenario) -> Result<Vec<f64>, CalibrationError> {
    let positive = |key: String, v: f64| positive(path, key, v);
    if f.stage != "harmonic" {
        return Err(CalibrationError::Toml {
            path: path.to_path_buf(),
            message: format!("stage = {:?}: expected \"harmonic\"", f.stage),
        });
    }
    if !(f.duration_scale > 0.0 && f.duration_scale <= 1.0) {
        return Err(bad(
            path,
            "duration_scale",
            f.duration_scale,
            "above 0 and at most 1",
        ));
    }
    positive("ratio_rel_sd".into(), f.ratio_rel_sd)?;
    if !(f.fd_step > 0.0 && f.fd_step <= 0.5) {
        return Err(bad(
            path,
            "fd_step",
            f.fd_step,
            "above 0 and at most 0.5 (a step on ln p)",
        ));
    }
    if !(1..=50).contains(&f.max_iterations) {
        return Err(bad(
            path,
            "max_iterations",
            f.max_iterations as f64,
            "1 to 50",
        ));
    }
    if !(1..=16).contains(&f.starts) {
        return Err(bad(path, "starts", f.starts as f64, "1 to 16"));
    }
    super::targets::check_parameters(path, &f.parameters, (8, "1 to 8 [[parameter]] entries"))?;
    if f.targets.is_empty() || f.targets.len() > 16 {
        return Err(bad(
            path,
            "target",
            f.targets.len() as f64,
            "1 to 16 [[target]] entries",
        ));
    }
    check_machine(path, f, sc)?;
    let Excitation::SteppedSine(spec) = &sc.scenario.excitation else {
        return Err(CalibrationError::Toml {
            path: path.to_path_buf(),
            message: format!(
                "scenario = {:?}: expected a stepped sine (excitation.kind = \"stepped_sine\")",
                f.scenario
            ),
        });
    };
    if spec.axes.len() != 1 {
        return Err(bad(
            path,
            "scenario (excitation.axes)",
            spec.axes.len() as f64,
            "one axis",
        ));
    }
    let n = ((spec.freq_to_hz - spec.freq_from_hz) / spec.freq_step_hz + 1e-9).floor() as usize + 1;
    let freqs: Vec<f64> = (0..n)
        .map(|k| spec.freq_from_hz + k as f64 * spec.freq_step_hz)
        .collect();
    let orders = sc.scenario.analysis.harmonics;
    for (i, t) in f.targets.iter().enumerate() {
        positive(format!("target[{i}].ratio ({})", t.name), t.ratio)?;
        if !(2..=orders).contains(&t.order) {
            return Err(bad(
                path,
                format!("target[{i}].order ({})", t.name),
                t.order as f64,
                "2 to the scenario's analysis.harmonics",
            ));
        }
        if let Some(at) = t.at_hz
            && !freqs.iter().any(|f| (f - at).abs() < 1e-9)
        {
            return Err(bad(
                path,
                format!("target[{i}].at_hz ({})", t.name),
                at,
                "one of the scenario's step frequencies",
            ));
        }
    }
    Ok(freqs)
}

/// The scenario must run the compliant rapier twin with nothing in its `[machine]` that shadows
/// a fitted parameter; each bound must be a value the model accepts and wider than the
/// finite-difference step. All checked before the first (minutes-long) run.
fn check_machine(
    path: &Path,
    f: &HarmonicFile,
    sc: &LoadedScenario,
) -> Result<(), CalibrationError> {
    let m = &sc.scenario.machine;
    let refuse = |message: String| CalibrationError::Toml {
        path: path.to_path_buf(),
        message: format!("scenario = {:?}: {message}", f.scenario),
    };
    if m.plant != crate::scenario::PlantKind::Rapier {
        return Err(refuse(
            "machine.plant must be the rapier twin (the linear plant has no friction, so no harmonics)".into(),
        ));
    }
    if m.overrides.rigid == Some(true) {
        return Err(refuse(
            "machine.overrides.rigid = true: the rigid design model has no friction to fit".into(),
        ));
    }
    for (i, p) in f.parameters.iter().enumerate() {
        let shadowed = m.parameters.contains_key(&p.key)
            || (p.key == "compliance.servo.coulomb_friction_n"
                && m.overrides.coulomb_friction_n.is_some());
        if shadowed {
            return Err(refuse(format!(
                "its [machine] sets parameter[{i}] ({}), which the stage fits",
                p.key
            )));
        }
        if f.fd_step >= (p.upper / p.lower).ln() {
            return Err(bad(
                path,
                format!("parameter[{i}].upper ({})", p.key),
                p.upper,
                "above lower × e^fd_step (a finite difference must fit inside the bounds)",
            ));
        }
    }
    // The model must accept the box's corners (its plausible ranges, `model::checks`).
    let source = ModelSource::read(sc.resolve(&m.model))?;
    for corner in [false, true] {
        let values: Vec<NamedValue> = f
            .parameters
            .iter()
            .map(|p| NamedValue {
                key: p.key.clone(),
                value: if corner { p.upper } else { p.lower },
                comment: None,
            })
            .collect();
        source.machine_with(&values)?;
    }
    Ok(())
}

/// The twin's centre harmonics, 1X..nX over 1X, at each step frequency.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HarmonicCurve {
    pub freq_hz: Vec<f64>,
    /// Per step: 1X..nX divided by 1X (the runner's `centre`).
    pub ratios: Vec<Vec<f64>>,
    /// The runs' warnings, each once (e.g. a drive over the force budget).
    pub warnings: Vec<String>,
}

impl HarmonicCurve {
    /// The target's reading: (ratio, the step it was read at).
    pub fn read(&self, t: &HarmonicTarget) -> (f64, f64) {
        let at = |k: usize| self.ratios[k].get(t.order - 1).copied().unwrap_or(0.0);
        match t.at_hz {
            Some(f) => {
                let k = self
                    .freq_hz
                    .iter()
                    .position(|x| (x - f).abs() < 1e-9)
                    .expect("checked on load");
                (at(k), f)
            }
            None => (0..self.freq_hz.len())
                .map(|k| (at(k), self.freq_hz[k]))
                .fold(
                    (f64::NEG_INFINITY, f64::NAN),
                    |b, x| if x.0 > b.0 { x } else { b },
                ),
        }
    }
}

/// A run that failed on the twin (not the user's input).
fn failed(why: String) -> CalibrationError {
    CalibrationError::Run(Box::new(crate::scenario::run::RunError::plant_failed(why)))
}

/// One step of the scenario at `freq_hz` on `machine`, run to its report: the centre's ratios
/// and the run's warnings.
fn one_step(
    h: &HarmonicTargets,
    machine: &crate::model::Machine,
    freq_hz: f64,
) -> Result<(Vec<f64>, Vec<String>), CalibrationError> {
    let mut sc = h.scenario.clone();
    if let Excitation::SteppedSine(spec) = &mut sc.scenario.excitation {
        spec.freq_from_hz = freq_hz;
        spec.freq_to_hz = freq_hz;
    }
    let mut plant = crate::sim::scenario_plant(machine, &sc).map_err(Box::new)?;
    let opts = RunOptions {
        out_dir: None,
        duration_scale: Some(h.file.duration_scale),
    };
    let report = crate::scenario::run::run(&sc, plant.as_mut(), None, &opts, &mut |_| {
        ControlFlow::Continue(())
    })
    .map_err(Box::new)?;
    let centre = match report.results {
        Results::SteppedSine { steps } if steps.len() == 1 => steps[0].centre.clone(),
        _ => {
            return Err(failed(format!(
                "the {freq_hz} Hz step reported no result (the run ended early)"
            )));
        }
    };
    if centre.iter().any(|r| !r.is_finite()) {
        return Err(failed(format!(
            "the {freq_hz} Hz step read a non-finite harmonic ratio: {centre:?}"
        )));
    }
    Ok((centre, report.warnings))
}

/// The twin's harmonic curve on the model `source` (the targets' model, read once) with the
/// scenario's `machine.parameters` and then `values` in place of its numbers: one machine for
/// every step, each step from rest, the steps in parallel, collected in frequency order.
pub fn harmonic_curve(
    h: &HarmonicTargets,
    source: &ModelSource,
    values: &[NamedValue],
) -> Result<HarmonicCurve, CalibrationError> {
    let scenario_values = h
        .scenario
        .scenario
        .machine
        .parameters
        .iter()
        .map(|(key, value)| NamedValue {
            key: key.clone(),
            value: *value,
            comment: None,
        });
    let all: Vec<NamedValue> = scenario_values.chain(values.iter().cloned()).collect();
    let machine = source.machine_with(&all)?;
    // Every step's outcome, then the lowest frequency's error: the same on any thread count.
    let steps: Vec<_> = h
        .freqs_hz
        .par_iter()
        .map(|&f| one_step(h, &machine, f))
        .collect();
    let mut ratios = Vec::with_capacity(steps.len());
    let mut warnings = std::collections::BTreeSet::new();
    for step in steps {
        let (r, w) = step?;
        ratios.push(r);
        warnings.extend(w);
    }
    Ok(HarmonicCurve {
        freq_hz: h.freqs_hz.clone(),
        ratios,
        warnings: warnings.into_iter().collect(),
    })
}

/// The residuals `ln(ratio_twin / ratio_target)` (unweighted: every target has the sd
/// `ratio_rel_sd`). A ratio of 0 (no harmonic at all) reads as 1e-12.
fn residuals(curve: &HarmonicCurve, targets: &[HarmonicTarget]) -> Vec<f64> {
    targets
        .iter()
        .map(|t| (curve.read(t).0.max(1e-12) / t.ratio).ln())
        .collect()
}

/// One target after the fit (and before it, at the model file's values).
#[derive(Debug, Clone, Serialize)]
pub struct HarmonicRow {
    pub name: String,
    pub order: usize,
    pub at_hz: Option<f64>,
    pub target: f64,
    pub before: f64,
    pub before_at_hz: f64,
    pub after: f64,
    pub after_at_hz: f64,
    /// ln(after / target).
    pub residual: f64,
}

/// The harmonic stage's result.
#[derive(Debug, Clone, Serialize)]
pub struct HarmonicCalibration {
    pub targets_path: PathBuf,
    pub model_path: PathBuf,
    pub scenario_path: PathBuf,
    pub source: String,
    /// ½ Σ r² at the end of the best start.
    pub objective: f64,
    pub best_start: usize,
    /// Each start's outcome.
    pub starts: Vec<super::StartRow>,
    /// The best start's iterations.
    pub iterations: usize,
    /// Curves computed (each one stepped-sine run per frequency).
    pub evaluations: usize,
    pub parameters: Vec<FittedParameter>,
    pub targets: Vec<HarmonicRow>,
    pub before: HarmonicCurve,
    pub after: HarmonicCurve,
    /// Singular values of the Jacobian d r / d ln p, descending, and their right vectors.
    pub singular_values: Vec<f64>,
    pub singular_vectors: Vec<Vec<f64>>,
}

/// Fit the harmonic targets of `h` on the rapier twin from each start; the best start's
/// result. `evaluated(start, curves)` is called after each curve (the CLI's progress).
pub fn calibrate_harmonic(
    h: &HarmonicTargets,
    evaluated: &dyn Fn(usize, usize),
) -> Result<HarmonicCalibration, CalibrationError> {
    let f = &h.file;
    let source = ModelSource::read(&h.model_path)?;
    let x_file = super::file_values(&source, &f.parameters, &h.path, &h.model_path)?;
    let lo: Vec<f64> = f.parameters.iter().map(|p| p.lower.ln()).collect();
    let hi: Vec<f64> = f.parameters.iter().map(|p| p.upper.ln()).collect();
    let count = std::cell::Cell::new(0usize);
    let start = std::cell::Cell::new(0usize);
    let curve = |x: &[f64]| -> Result<HarmonicCurve, CalibrationError> {
        let c = harmonic_curve(h, &source, &super::named(&f.parameters, x))?;
        count.set(count.get() + 1);
        evaluated(start.get(), count.get());
        Ok(c)
    };
    let r =
        |x: &[f64]| -> Result<Vec<f64>, CalibrationError> { Ok(residuals(&curve(x)?, &f.targets)) };
    let opts = lsq::LsqOptions {
        max_iterations: f.max_iterations,
        fd_step: f.fd_step,
        cost_tolerance: 1e-4,
        step_tolerance: 1e-3,
    };
    let (best_start, fit, starts) = super::multi_start(f.starts, (&x_file, &lo, &hi), |s, x0| {
        start.set(s);
        lsq::solve(&r, |xp: &[f64], _: &[f64]| r(xp), x0, &lo, &hi, &opts)
    })?;
    let before = curve(&x_file)?;
    let after = curve(&fit.x)?;
    let stats = statistics(&fit.jacobian, f.ratio_rel_sd);
    let parameters = super::fitted(&f.parameters, &x_file, &fit.x, &lo, &hi, &stats.covariance);
    let targets = f
        .targets
        .iter()
        .map(|t| {
            let (b, bf) = before.read(t);
            let (a, af) = after.read(t);
            HarmonicRow {
                name: t.name.clone(),
                order: t.order,
                at_hz: t.at_hz,
                target: t.ratio,
                before: b,
                before_at_hz: bf,
                after: a,
                after_at_hz: af,
                residual: (a.max(1e-12) / t.ratio).ln(),
            }
        })
        .collect();
    Ok(HarmonicCalibration {
        targets_path: h.path.clone(),
        model_path: h.model_path.clone(),
        scenario_path: h.scenario.path.clone(),
        source: f.source.clone(),
        objective: fit.cost,
        best_start,
        starts,
        iterations: fit.iterations,
        evaluations: count.get(),
        parameters,
        targets,
        before,
        after,
        singular_values: stats.singular_values,
        singular_vectors: (0..stats.vectors.ncols())
            .map(|c| stats.vectors.column(c).iter().copied().collect())
            .collect(),
    })
}
