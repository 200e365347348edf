//! Design tools of thesis 2.1 and 2.2: the dimension synthesis grid search (2.1.1), the
//! drive-train sizing of eq 2.47 and the bearing checks of eq 2.48 (2.2). The normalised atlas of
//! 2.1.2 lives in [`atlas`] when present.
//!
//! May use: [`crate::kinematics`] and rayon. Pure computation: no rapier, no rerun, no files.

pub mod atlas;
pub mod bearing;
pub mod drive;
pub mod synthesis;

pub use bearing::{Bearing, BearingCheck, BearingLoad};
pub use drive::{DriveSizing, DriveTrain};
pub use synthesis::{SynthesisPair, SynthesisResult, SynthesisSpec};

use crate::limits::Limit;
use thiserror::Error;

/// Errors of the design tools: a bad range or parameter, named.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum DesignError {
    #[error("{name} = {value} is invalid: {expected}")]
    InvalidParameter {
        name: &'static str,
        value: f64,
        expected: &'static str,
    },
    #[error("range {name}: from {from} to {to} step {step} is empty or malformed")]
    BadRange {
        name: &'static str,
        from: f64,
        to: f64,
        step: f64,
    },
    /// A grid or search larger than the documented limits (`crate::limits`).
    #[error(transparent)]
    TooLarge(#[from] crate::limits::LimitExceeded),
}

/// An inclusive arithmetic range `from, from + step, …, ≤ to` (with a tolerance of 1e-9 steps),
/// computed as `from + k·step` to avoid accumulating rounding.
pub fn inclusive_range(
    name: &'static str,
    from: f64,
    to: f64,
    step: f64,
) -> Result<Vec<f64>, DesignError> {
    if !(from.is_finite() && to.is_finite() && step.is_finite()) || step <= 0.0 || to < from {
        return Err(DesignError::BadRange {
            name,
            from,
            to,
            step,
        });
    }
    // Count before allocating: a tiny step must be refused, not overflow the allocation.
    let n = ((to - from) / step + 1e-9).floor();
    Limit::GridValues.check(name, format!("{from}:{to}:{step}"), n + 1.0, "grid values")?;
    let n = n as usize;
    Ok((0..=n).map(|k| from + k as f64 * step).collect())
}

/// Refuse a search of more than [`Limit::Evaluations`] point evaluations (`key` names the
/// inputs that set its size).
pub(crate) fn check_evaluations(
    key: &str,
    found: String,
    evaluations: f64,
) -> Result<(), DesignError> {
    Limit::Evaluations.check(key, found, evaluations, "geometry evaluations")?;
    Ok(())
}

pub(crate) fn positive(name: &'static str, value: f64) -> Result<f64, DesignError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(DesignError::InvalidParameter {
            name,
            value,
            expected: "a finite value > 0",
        })
    }
}
