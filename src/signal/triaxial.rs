//! Three-axis signals on the platform axes X, Y (horizontal) and Z (vertical).

use serde::{Deserialize, Serialize};

use super::error::{SignalError, check_positive};
use super::integrate::{Integrated, integrate_periodic};

/// A platform axis. Written `X`, `Y`, `Z` in results; read `x`, `y`, `z` from scenario files.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all(deserialize = "lowercase"))]
pub enum Axis {
    /// Horizontal X.
    X,
    /// Horizontal Y.
    Y,
    /// Vertical Z.
    Z,
}

impl Axis {
    /// X, Y, Z in order.
    pub const ALL: [Axis; 3] = [Axis::X, Axis::Y, Axis::Z];

    /// 0, 1, 2 for X, Y, Z.
    pub fn index(self) -> usize {
        match self {
            Axis::X => 0,
            Axis::Y => 1,
            Axis::Z => 2,
        }
    }

    /// "x", "y" or "z" (scenario files, entity paths, file names).
    pub fn lower(self) -> &'static str {
        match self {
            Axis::X => "x",
            Axis::Y => "y",
            Axis::Z => "z",
        }
    }

    /// "X", "Y" or "Z".
    pub fn name(self) -> &'static str {
        match self {
            Axis::X => "X",
            Axis::Y => "Y",
            Axis::Z => "Z",
        }
    }
}

/// Three equally long records sampled at one rate, e.g. the platform target acceleration
/// (m/s²) along X, Y, Z.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ThreeAxisSignal {
    /// Sampling rate, Hz.
    pub fs_hz: f64,
    /// Samples per axis, indexed by [`Axis::index`].
    pub axes: [Vec<f64>; 3],
}

impl ThreeAxisSignal {
    /// Errors if the lengths differ or the rate is not positive.
    pub fn new(fs_hz: f64, x: Vec<f64>, y: Vec<f64>, z: Vec<f64>) -> Result<Self, SignalError> {
        check_positive("fs_hz", fs_hz)?;
        if x.len() != y.len() || x.len() != z.len() {
            return Err(SignalError::AxisLengthMismatch {
                x_len: x.len(),
                y_len: y.len(),
                z_len: z.len(),
            });
        }
        Ok(Self {
            fs_hz,
            axes: [x, y, z],
        })
    }

    /// `signal` on `axis`, zeros on the other two (single-axis crosstalk tests).
    pub fn single_axis(fs_hz: f64, axis: Axis, signal: Vec<f64>) -> Result<Self, SignalError> {
        check_positive("fs_hz", fs_hz)?;
        let zeros = vec![0.0; signal.len()];
        let mut axes = [zeros.clone(), zeros.clone(), zeros];
        axes[axis.index()] = signal;
        Ok(Self { fs_hz, axes })
    }

    /// Samples of one axis.
    pub fn axis(&self, axis: Axis) -> &[f64] {
        &self.axes[axis.index()]
    }

    /// Samples per axis.
    pub fn len(&self) -> usize {
        self.axes[0].len()
    }

    /// True when there are no samples.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// `len / fs_hz`, s.
    pub fn duration_s(&self) -> f64 {
        self.len() as f64 / self.fs_hz
    }

    /// Every axis multiplied by `factor` (e.g. the crosstalk tests' 2× and 3×).
    pub fn scaled(&self, factor: f64) -> Self {
        let s = |v: &Vec<f64>| v.iter().map(|x| x * factor).collect::<Vec<f64>>();
        Self {
            fs_hz: self.fs_hz,
            axes: [s(&self.axes[0]), s(&self.axes[1]), s(&self.axes[2])],
        }
    }

    /// RMS per axis.
    pub fn rms(&self) -> [f64; 3] {
        [
            super::rms(&self.axes[0]),
            super::rms(&self.axes[1]),
            super::rms(&self.axes[2]),
        ]
    }

    /// Each axis through [`integrate_periodic`] (the record must be one period).
    pub fn integrate_periodic(&self) -> Result<[Integrated; 3], SignalError> {
        Ok([
            integrate_periodic(&self.axes[0], self.fs_hz)?,
            integrate_periodic(&self.axes[1], self.fs_hz)?,
            integrate_periodic(&self.axes[2], self.fs_hz)?,
        ])
    }
}
