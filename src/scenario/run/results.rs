//! What a run returns: per protocol its figures ([`Results`]), the thesis comparisons and the
//! run's metadata ([`RunReport`], written as `report.json` by [`crate::report`]).

use crate::analysis;
use crate::thesis::Comparison;
use serde::Serialize;
use std::path::PathBuf;

/// |H1| a drive FRF must exceed above 20 Hz to count as a resonance (Fig. 46: the horizontal
/// axes peak well above 1 at 47 Hz).
pub const RESONANCE_MIN_GAIN: f64 = 1.1;

/// Opposite vertical edges' phase is reported only where both amplitudes exceed this fraction
/// of the drive amplitude.
pub const ROCKING_MIN_FRACTION: f64 = 1e-3;

/// Per-axis figures of a multisine run.
#[derive(Debug, Clone, Serialize)]
pub struct AxisFigures {
    pub axis: String,
    pub target_rms_mps2: f64,
    pub rms_mps2: f64,
    pub mqe_mmps2: f64,
    pub rms_above_band_mmps2: f64,
    pub bins_out_of_tolerance: usize,
    pub out_of_tolerance_hz: Vec<f64>,
    /// Averaged linear spectrum of the measured platform acceleration (RMS per bin), m/s².
    pub spectrum_freq_hz: Vec<f64>,
    pub spectrum_mps2: Vec<f64>,
    /// Same for the target (reference) signal, m/s².
    pub reference_mps2: Vec<f64>,
}

/// One compensation iteration's error.
#[derive(Debug, Clone, Serialize)]
pub struct IterationError {
    pub iteration: usize,
    /// RMS of (target − measured) over one steady period, per axis, m/s².
    pub rms_error_mps2: [f64; 3],
}

/// The results of a run, by kind.
#[derive(Debug, Clone, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Results {
    Multisine {
        axes: Vec<AxisFigures>,
        crosstalk: Option<analysis::CrosstalkRow>,
        compensation: Vec<IterationError>,
        /// The chain forces over the measured record.
        forces: ChainForces,
    },
    WhiteNoise {
        freq_hz: Vec<f64>,
        h1_modulus: [Vec<f64>; 3],
        h1_phase_deg: [Vec<f64>; 3],
        coherence: [Vec<f64>; 3],
        /// Frequency of the largest |H1| above 20 Hz per axis.
        peak_freq_hz: [f64; 3],
        /// The chain forces over the analysed record.
        forces: ChainForces,
    },
    Sine {
        steps: Vec<SineStepResult>,
    },
    SteppedSine {
        steps: Vec<SteppedStepResult>,
    },
    DesignForces {
        study: serde_json::Value,
    },
}

/// RMS of the chain forces over a protocol's steady record, N; `None` where the plant has no
/// such channel.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct ChainForces {
    /// Actuator (slider) forces, chains 1–3.
    pub actuator_rms_n: Option<[f64; 3]>,
    /// Link axial forces (tension positive), chains 1–3.
    pub link_axial_rms_n: Option<[f64; 3]>,
}

/// One frequency of a sine test.
#[derive(Debug, Clone, Serialize)]
pub struct SineStepResult {
    pub axis: String,
    pub freq_hz: f64,
    /// RMS of the platform-centre acceleration on the driven axis, m/s² (the gain is this over
    /// the target RMS).
    pub platform_rms_mps2: f64,
    pub rms_differences: Vec<analysis::RmsDifference>,
    pub vertical_edge_phase: Vec<(String, analysis::PhaseDifference)>,
    /// The chain forces over the frequency's measured record.
    pub forces: ChainForces,
}

/// One step of a stepped sine.
#[derive(Debug, Clone, Serialize)]
pub struct SteppedStepResult {
    pub axis: String,
    pub freq_hz: f64,
    pub amplitude_mps2: f64,
    /// Centre, driven axis: 1X..nX divided by the centre's 1X.
    pub centre: Vec<f64>,
    /// Actuators 1–3, vertical: 1X..nX divided by the centre's 1X.
    pub actuators: [Vec<f64>; 3],
    /// The chain forces over the step's measured record.
    pub forces: ChainForces,
}

/// The report of one run (written as `report.json`).
#[derive(Debug, Clone, Serialize)]
pub struct RunReport {
    pub scenario: String,
    pub thesis: String,
    pub seed: u64,
    /// False when the run was interrupted: the figures cover what was simulated.
    pub complete: bool,
    pub plant: serde_json::Value,
    pub fs_hz: f64,
    pub simulated_s: f64,
    /// Run metadata, not a result: written to `run_meta.json`, not to `report.json`.
    #[serde(skip)]
    pub wall_time_s: f64,
    pub warnings: Vec<String>,
    /// ISO 2631-1 exposure of a person standing on the platform through each recorded stage.
    pub exposure: Vec<super::StageExposure>,
    pub results: Results,
    pub comparisons: Vec<Comparison>,
    pub outputs: Vec<String>,
}

/// Options of a run from the CLI.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Override the report directory.
    pub out_dir: Option<PathBuf>,
    /// Scale every duration of the scenario (quick looks and tests), 0 < scale ≤ 1.
    pub duration_scale: Option<f64>,
}
