//! The dissertation's reported figures that the twin is compared against, in one place, each
//! with its table or section (the digest's §2 and §4), and the [`Comparison`] row that holds one
//! against the twin. Units as the thesis prints them. Pure data: imports nothing of the crate.
//!
//! These figures are validation unless a model file names one as its calibration target: no
//! objective or tuning loop reads them.

use serde::Serialize;

/// One row of a thesis comparison: what the thesis says, what the twin gives, and whether it
/// is inside the stated tolerance.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Comparison {
    pub quantity: String,
    pub unit: String,
    pub thesis: f64,
    pub twin: f64,
    /// Absolute tolerance in `unit`; `None` means "reported, not claimed".
    pub tolerance: Option<f64>,
}

impl Comparison {
    /// A row that is reported, not claimed: no tolerance.
    pub fn reported(quantity: impl Into<String>, unit: &str, thesis: f64, twin: f64) -> Self {
        Self {
            quantity: quantity.into(),
            unit: unit.into(),
            thesis,
            twin,
            tolerance: None,
        }
    }

    /// Inside the tolerance; `None` where the row is only reported.
    pub fn within(&self) -> Option<bool> {
        self.tolerance.map(|t| (self.twin - self.thesis).abs() <= t)
    }
}

/// 2.2: the largest RMS actuator force over the random design signal sets, N.
pub const DESIGN_MAX_RMS_ACTUATOR_N: f64 = 955.0;
/// 2.2 (multibody model): the largest axial link force, N (3.70 kN).
pub const DESIGN_MAX_LINK_AXIAL_N: f64 = 3700.0;

/// Table 9: mean quadratic error of the spectrum modulus, 1–100 Hz, mm/s², X/Y/Z.
pub const MQE_1_100_UNLOADED_MMPS2: [f64; 3] = [7.0, 11.4, 10.8];
/// Table 9, loaded (62 kg subject).
pub const MQE_1_100_LOADED_MMPS2: [f64; 3] = [5.3, 9.3, 8.1];
/// 3.2.1: mean over the three axes of the MQE in 1–80 Hz, unloaded, mm/s² (± 0.5).
pub const MQE_1_80_UNLOADED_MEAN_MMPS2: f64 = 6.9;
/// 3.2.1: same, loaded.
pub const MQE_1_80_LOADED_MEAN_MMPS2: f64 = 5.5;
/// Table 10: RMS above 100 Hz, mm/s², unloaded.
pub const RMS_ABOVE_100_UNLOADED_MMPS2: [f64; 3] = [9.8, 7.3, 8.3];
/// Table 10, loaded.
pub const RMS_ABOVE_100_LOADED_MMPS2: [f64; 3] = [9.9, 7.5, 8.1];
/// Table 11: RMS, m/s² (reference 1.000), unloaded.
pub const RMS_UNLOADED_MPS2: [f64; 3] = [1.094, 1.010, 1.049];
/// Table 11, loaded.
pub const RMS_LOADED_MPS2: [f64; 3] = [1.063, 1.016, 1.046];

/// Tables 12–20: crosstalk, one axis driven at 1, 2, 3 m/s² RMS (1–50 Hz, no load): measured
/// RMS on X, Y, Z, m/s². Index: `[driven axis][level − 1]`.
pub const CROSSTALK_MPS2: [[[f64; 3]; 3]; 3] = [
    [[0.93, 0.12, 0.37], [1.96, 0.23, 0.70], [3.05, 0.39, 1.05]],
    [[0.19, 0.94, 0.24], [0.37, 1.97, 0.41], [0.54, 3.06, 0.66]],
    [[0.09, 0.08, 0.98], [0.10, 0.18, 1.96], [0.11, 0.23, 2.96]],
];

/// Tables 21–23: RMS difference vs the centre reference, %, at 5, 10, 15, 20 Hz, channels
/// X_y+, X_y−, Y_x+, Y_x−, Z_y+, Z_y−, Z_x+, Z_x−.
pub const EDGE_FREQS_HZ: [f64; 4] = [5.0, 10.0, 15.0, 20.0];
/// Channel names in the order of [`EDGE_DIFF_PCT`]'s columns.
pub const EDGE_CHANNELS: [&str; 8] = [
    "X_y+", "X_y-", "Y_x+", "Y_x-", "Z_y+", "Z_y-", "Z_x+", "Z_x-",
];
/// Rows follow [`EDGE_FREQS_HZ`].
pub const EDGE_DIFF_PCT: [[f64; 8]; 4] = [
    [9.0, 15.0, 5.0, -3.0, 2.0, -3.0, -9.0, 10.0],
    [9.0, 14.0, 6.0, -4.0, -1.0, 3.0, -10.0, 6.0],
    [5.0, -1.0, 4.0, -2.0, 3.0, 15.0, -8.0, 9.0],
    [17.0, -2.0, 3.0, 5.0, 15.0, 23.0, 9.0, 5.0],
];
/// 3.2.2a: phase between opposite vertical edge accelerometers under horizontal drive, degrees
/// (mean, sd); under vertical drive it stays ≤ 15°.
pub const ROCKING_PHASE_HORIZONTAL_DEG: (f64, f64) = (150.0, 46.0);
pub const ROCKING_PHASE_VERTICAL_MAX_DEG: f64 = 15.0;

/// 3.2.2b: the dominant distortion, max 3X/1X at the platform centre and where, per axis
/// `[X, Y, Z]` and level (1, 5 m/s²): `(ratio, freq_hz)`.
pub const STEPPED_SINE_MAX_3X: [[(f64, f64); 2]; 3] = [
    [(0.76, 27.0), (0.46, 24.0)],
    [(0.72, 27.0), (0.36, 27.0)],
    [(0.69, 30.0), (0.20, 32.0)],
];

/// 3.1.2, Fig. 46: the horizontal axes resonate at 47 Hz.
pub const DRIVE_FRF_HORIZONTAL_RESONANCE_HZ: f64 = 47.0;

/// 3.1.2, Fig. 46: "near ideal up to 15 Hz", read as |H1| within 10 % of 1 over 1–15 Hz (our
/// reading, issue 14; the thesis gives no number): the band and the largest deviation.
pub const DRIVE_FRF_NEAR_IDEAL_BAND_HZ: [f64; 2] = [1.0, 15.0];
pub const DRIVE_FRF_NEAR_IDEAL_DEVIATION: f64 = 0.10;

/// 3.1.2, Fig. 46: the horizontal axes dip below 1 in 27–37 Hz; the vertical rises above 37 Hz.
pub const DRIVE_FRF_HORIZONTAL_DIP_BAND_HZ: [f64; 2] = [27.0, 37.0];
pub const DRIVE_FRF_VERTICAL_RISE_FROM_HZ: f64 = 37.0;

/// Thesis 3.1 (digest §3), FEM vs experimental modal analysis: (mode, FEM Hz, EMA Hz). The
/// translation on the supports was measured at 25 and 30 Hz (two directions).
pub const EMA_MODES: [(&str, f64, &[f64]); 7] = [
    ("structure translation on supports", 20.0, &[25.0, 30.0]),
    ("structure rotation on supports", 24.0, &[37.6]),
    ("structure roto-translation", 83.0, &[85.0]),
    ("structure bending", 132.0, &[129.0]),
    ("platform rotation about vertical", 47.0, &[43.0]),
    ("platform pitch", 34.0, &[65.0]),
    ("platform bending", 107.0, &[107.5]),
];

/// Thesis 3.1: bolting the base to the ground raised the first structure mode 25 → 34 Hz.
pub const EMA_BOLTED_FIRST_MODE_HZ: f64 = 34.0;

/// Thesis 3.1 (digest §3): after the lighter platform the first natural frequency of the moving
/// parts is expected at 40 Hz.
pub const WHATIF_LIGHT_PLATFORM_FIRST_MODE_HZ: f64 = 40.0;

/// Thesis 3.1 (digest §3): lightweight platform + stiffer ball-screw rails → platform pitch mode
/// 50 Hz in the FEM.
pub const WHATIF_LIGHT_PLATFORM_STIFF_RAILS_PITCH_FEM_HZ: f64 = 50.0;
