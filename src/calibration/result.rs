//! The calibration's result types: the fitted parameters, the targets before and after, the
//! validation figures (never fitted), each start's outcome, and [`Calibration`] with the
//! identifiability (singular values and vectors, covariance of the log-parameters).
//!
//! Owns the serialised shape of a calibration (`deltatwin calibrate --json`, the report). Plain
//! data: uses nothing of the crate.

use serde::Serialize;
use std::path::PathBuf;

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
    /// The target's MAC floor, when it has one.
    pub min_mac: Option<f64>,
    /// Weighted hinge residual of the MAC floor (targets with one; 0 at or above it).
    pub mac_residual: Option<f64>,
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
