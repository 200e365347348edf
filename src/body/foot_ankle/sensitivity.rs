//! Monte Carlo sensitivity analysis of thesis 4.4: each of the 16 element parameters drawn
//! independently from N(value, (rel_sd · value)²), the response recomputed for every set, and
//! the coefficient of variation of eq 4.19 `COV_F(f) = 100 σ_F(f) / F(f)` evaluated at the
//! thesis's frequencies (T1..T5: 20, 40, 60, 80, 100 Hz; apparent mass: 4, 8, 12, 16, 20 Hz),
//! separately for modulus and phase.
//!
//! Choices (not in the thesis): σ is the sample standard deviation (n − 1, MATLAB's `std`); the
//! spread of the phase is taken of `arg(F_i / F_nominal)` so that no ±π wrap can inflate it, and
//! divided by `|arg F_nominal|`; a draw below zero (a 5σ event at 20 %) is clamped to zero
//! because a negative stiffness or damping is not physical. The normal deviates come from a
//! Box–Muller transform of [`rand_chacha::ChaCha8Rng`] uniforms, so a seed gives the same sets
//! on every platform.
//!
//! Measured (`deltatwin foot sensitivity --seed 1`, Table 25, default reading), mean ± sd:
//! T modulus 8.6 ± 8.3 (thesis 9.2 ± 8.9), T phase 32.7 ± 33.3 (22.8 ± 14), AM modulus
//! 10.4 ± 4.4 (11.8 ± 4.8), AM phase 9.2 ± 4.2 (10.5 ± 5.5). Seeds 1–10 give T modulus
//! 8.5–9.9, AM modulus 10.2–12.4, AM phase 9.2–11.0: the modulus and AM-phase figures are
//! reproduced within the Monte Carlo's own spread; the T phase COV is not (the toe phase is a
//! few degrees, so eq 4.19's division by it inflates the COV).

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use super::{ElementParams, FootAnkleConfig, FootAnkleModel, ModelError, ModelOptions};

/// Frequencies of the thesis's transmissibility COV (4.4.1), Hz.
pub const T_COV_FREQS_HZ: [f64; 5] = [20.0, 40.0, 60.0, 80.0, 100.0];
/// Frequencies of the thesis's apparent-mass COV (4.4.1), Hz.
pub const AM_COV_FREQS_HZ: [f64; 5] = [4.0, 8.0, 12.0, 16.0, 20.0];

/// Monte Carlo settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MonteCarloSettings {
    /// Number of parameter sets (thesis: 100).
    pub sets: usize,
    /// Standard deviation relative to the value (thesis: 0.2).
    pub relative_sd: f64,
    pub seed: u64,
}

impl Default for MonteCarloSettings {
    fn default() -> Self {
        MonteCarloSettings {
            sets: 100,
            relative_sd: 0.2,
            seed: 1,
        }
    }
}

/// Mean and sample standard deviation of a list.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MeanSd {
    pub mean: f64,
    pub sd: f64,
}

impl MeanSd {
    pub fn of(values: &[f64]) -> MeanSd {
        let n = values.len() as f64;
        let mean = values.iter().sum::<f64>() / n;
        let var = if values.len() > 1 {
            values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0)
        } else {
            0.0
        };
        MeanSd {
            mean,
            sd: var.sqrt(),
        }
    }
}

/// COVs of one function at its frequencies, percent.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FunctionCov {
    pub function: String,
    pub freqs_hz: Vec<f64>,
    pub modulus_cov_pct: Vec<f64>,
    pub phase_cov_pct: Vec<f64>,
}

/// Result of the Monte Carlo.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SensitivityReport {
    pub settings: MonteCarloSettings,
    pub functions: Vec<FunctionCov>,
    /// Over the 25 values of T1..T5 (thesis: 9.2 ± 8.9).
    pub t_modulus: MeanSd,
    /// Thesis: 22.8 ± 14.
    pub t_phase: MeanSd,
    /// Over the 5 apparent-mass values (thesis: 11.8 ± 4.8).
    pub am_modulus: MeanSd,
    /// Thesis: 10.5 ± 5.5.
    pub am_phase: MeanSd,
}

/// Draw the perturbed parameter sets (see the module doc).
pub fn perturbed_sets(base: &ElementParams, settings: &MonteCarloSettings) -> Vec<ElementParams> {
    let mut rng = ChaCha8Rng::seed_from_u64(settings.seed);
    let base = base.to_array();
    (0..settings.sets)
        .map(|_| {
            let mut p = [0.0; 16];
            for (i, v) in p.iter_mut().enumerate() {
                let z = standard_normal(&mut rng);
                *v = (base[i] * (1.0 + settings.relative_sd * z)).max(0.0);
            }
            ElementParams::from_array(&p)
        })
        .collect()
}

/// One N(0, 1) deviate by Box–Muller (the cosine branch; one deviate per two uniforms keeps the
/// stream simple to reproduce).
fn standard_normal(rng: &mut ChaCha8Rng) -> f64 {
    // u1 in (0, 1]: avoid ln(0).
    let u1: f64 = 1.0 - rng.random::<f64>();
    let u2: f64 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

/// Run the Monte Carlo of 4.4.
pub fn monte_carlo(
    config: &FootAnkleConfig,
    base: &ElementParams,
    options: ModelOptions,
    settings: &MonteCarloSettings,
) -> Result<SensitivityReport, ModelError> {
    let nominal = FootAnkleModel::new(config, base, options)?;
    let sets = perturbed_sets(base, settings);
    let models: Vec<FootAnkleModel> = sets
        .iter()
        .map(|p| nominal.with_elements(p))
        .collect::<Result<_, _>>()?;
    // (name, freqs, extractor index: 0..5 = T_k, 5 = am)
    let mut functions = Vec::new();
    for k in 0..6 {
        let (name, freqs) = if k < 5 {
            (super::OUTPUT_NAMES[k].to_string(), T_COV_FREQS_HZ)
        } else {
            ("AM".to_string(), AM_COV_FREQS_HZ)
        };
        let pick = |p: &super::FrfPoint| {
            if k < 5 {
                p.transmissibility[k]
            } else {
                p.apparent_mass
            }
        };
        let mut modulus_cov_pct = Vec::new();
        let mut phase_cov_pct = Vec::new();
        for &f in &freqs {
            let f0 = pick(&nominal.frf(f)?);
            let mut mods = Vec::with_capacity(models.len());
            let mut phases = Vec::with_capacity(models.len());
            for m in &models {
                let v = pick(&m.frf(f)?);
                mods.push(v.norm());
                phases.push((v / f0).arg());
            }
            modulus_cov_pct.push(100.0 * MeanSd::of(&mods).sd / f0.norm());
            phase_cov_pct.push(100.0 * MeanSd::of(&phases).sd / f0.arg().abs());
        }
        functions.push(FunctionCov {
            function: name,
            freqs_hz: freqs.to_vec(),
            modulus_cov_pct,
            phase_cov_pct,
        });
    }
    let collect = |range: std::ops::Range<usize>, phase: bool| -> Vec<f64> {
        functions[range]
            .iter()
            .flat_map(|f| {
                if phase {
                    f.phase_cov_pct.clone()
                } else {
                    f.modulus_cov_pct.clone()
                }
            })
            .collect()
    };
    let t_modulus = MeanSd::of(&collect(0..5, false));
    let t_phase = MeanSd::of(&collect(0..5, true));
    let am_modulus = MeanSd::of(&collect(5..6, false));
    let am_phase = MeanSd::of(&collect(5..6, true));
    Ok(SensitivityReport {
        settings: *settings,
        functions,
        t_modulus,
        t_phase,
        am_modulus,
        am_phase,
    })
}
