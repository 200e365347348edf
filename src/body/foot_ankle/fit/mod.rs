//! Identification of the 16 element parameters (thesis 4.3): a global stage (differential
//! evolution, standing in for MATLAB's `ga`) then a bounded non-linear least-squares stage
//! (Levenberg–Marquardt, standing in for `lsqcurvefit`), both minimising the error `e` of
//! eq 4.17; the mean quadratic errors ε of eq 4.18 are reported per function for modulus and
//! phase.
//!
//! # Measured-data file (CSV)
//! The measured curves are not in the dissertation, so they come from a file:
//! ```text
//! # comment lines start with '#'; blank lines are ignored
//! function,freq_hz,modulus,phase_rad,sd_modulus,sd_phase_rad
//! AM,2,1.02,-0.031,0.05,0.02
//! T1,10,1.01,0.012,,
//! ```
//! - `function`: `AM` (normalised apparent mass) or `T1`..`T5` (toe, forefoot, midfoot, heel,
//!   ankle — the numbering of eqs 4.12–4.16), case-insensitive;
//! - `freq_hz`: frequency in Hz (any grid; the model is evaluated at the file's frequencies);
//! - the value either as `re,im` or as `modulus` with `phase_rad` or `phase_deg` (if both forms
//!   are present, `re,im` wins);
//! - optional `sd_modulus`, `sd_phase_rad` (one standard deviation; empty = unknown). They are
//!   read and reported as the share of fitted points within ±2 SD; like the thesis, the fit
//!   itself does not weight by them.
//!
//! Columns may come in any order. `deltatwin foot frf --csv` writes this format.
//!
//! # Objective (eq 4.17)
//! `e = sqrt(w_am Σ_{AM, 2–20 Hz} |ãm − am|² + w_T Σ_{T1..T5, 10–100 Hz} |T̃ − T|²)` over the
//! file's points in those bands, with `w_am = 1/N_am` and `w_T = 1/N_T` (= 1/19 and 1/455 on
//! the thesis's 1-Hz grid), or `w_am = 0, w_T = 1` for the transmissibility-only fit of
//! Table 27.
//!
//! # Stages and bounds (4.3.1)
//! 1. **Differential evolution** (DE/rand/1/bin, Storn & Price 1997) over the thesis's box
//!    `[0, 1e7]` for every parameter, searched in log10 space (**assumption**: the parameters
//!    span eight decades, from 0.2 to 3.4e6, and a uniform search of `[0, 1e7]` would almost
//!    never try the small ones; the zero bound becomes `1e-3`, whose effect on every function is
//!    nil). Seeded `ChaCha8Rng`; trial vectors are drawn sequentially and evaluated in parallel,
//!    so the result does not depend on the thread count. Written here because no maintained
//!    crate offers a bounded DE over a user objective without pulling in another nalgebra.
//! 2. **Levenberg–Marquardt** with the thesis's second-stage box `[p0/2, 3p0/2]` around the DE
//!    result, imposed by the smooth reparametrisation `p = p0 (1 + ½ sin z)`, forward-difference
//!    Jacobian, Marquardt's diagonal scaling. (The `levenberg-marquardt` crate would need
//!    nalgebra 0.34 next to the crate's 0.35.)

mod data;
mod optimise;

pub use data::{MeasuredData, MeasuredPoint, add_noise};
use optimise::{bounded_lm, differential_evolution};

use serde::Serialize;

use super::{C64, ElementParams, FootAnkleModel, ModelError};

/// Function names in file order: T1..T5 then AM.
pub const FUNCTION_NAMES: [&str; 6] = ["T1", "T2", "T3", "T4", "T5", "AM"];
/// Index of the apparent mass in [`FUNCTION_NAMES`].
pub const AM: usize = 5;
/// Thesis bands (4.3.1), Hz.
pub const AM_BAND_HZ: (f64, f64) = (2.0, 20.0);
pub const T_BAND_HZ: (f64, f64) = (10.0, 100.0);
/// Lower bound used by the log-space global search in place of the thesis's 0.
pub const LOG_FLOOR: f64 = 1e-3;

/// Errors of reading a measured-data file.
#[derive(Debug, thiserror::Error)]
pub enum DataError {
    #[error(transparent)]
    File(#[from] crate::limits::InputFileError),
    #[error("{file}: header: {message}")]
    Header { file: String, message: String },
    #[error("{file}:{line}: {message}")]
    Row {
        file: String,
        line: usize,
        message: String,
    },
    #[error("{file}: no data points in the fit bands (AM 2–20 Hz, T 10–100 Hz)")]
    Empty { file: String },
}

/// Errors of the fit.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum FitError {
    #[error(transparent)]
    Model(#[from] ModelError),
    #[error("bad fit setting `{name}` = {value}: {reason}")]
    Setting {
        name: &'static str,
        value: f64,
        reason: &'static str,
    },
}

/// Weights of eq 4.17.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Weighting {
    /// `w_am = 1/N_am`, `w_T = 1/N_T` (Table 25).
    #[default]
    Balanced,
    /// `w_am = 0`, `w_T = 1` (Table 27).
    TransmissibilityOnly,
}

/// The points the objective uses, with their weights.
#[derive(Debug, Clone)]
pub struct Objective {
    pub points: Vec<MeasuredPoint>,
    /// sqrt of each point's weight.
    sqrt_w: Vec<f64>,
    /// Distinct frequencies, for one model evaluation each.
    freqs_hz: Vec<f64>,
    freq_index: Vec<usize>,
}

impl Objective {
    /// Select the points in the bands of eq 4.17 and set their weights.
    pub fn new(data: &MeasuredData, weighting: Weighting, file: &str) -> Result<Self, DataError> {
        let in_band = |p: &MeasuredPoint| {
            let (lo, hi) = if p.function == AM {
                AM_BAND_HZ
            } else {
                T_BAND_HZ
            };
            p.freq_hz >= lo - 1e-9 && p.freq_hz <= hi + 1e-9
        };
        let mut points: Vec<MeasuredPoint> = data
            .points
            .iter()
            .copied()
            .filter(in_band)
            .filter(|p| !(weighting == Weighting::TransmissibilityOnly && p.function == AM))
            .collect();
        points.sort_by(|a, b| a.freq_hz.total_cmp(&b.freq_hz));
        if points.is_empty() {
            return Err(DataError::Empty {
                file: file.to_string(),
            });
        }
        let n_am = points.iter().filter(|p| p.function == AM).count();
        let n_t = points.len() - n_am;
        let sqrt_w = points
            .iter()
            .map(|p| match (weighting, p.function == AM) {
                (Weighting::Balanced, true) => (1.0 / n_am as f64).sqrt(),
                (Weighting::Balanced, false) => (1.0 / n_t as f64).sqrt(),
                (Weighting::TransmissibilityOnly, _) => 1.0,
            })
            .collect();
        let mut freqs_hz: Vec<f64> = Vec::new();
        let mut freq_index = Vec::new();
        for p in &points {
            if freqs_hz
                .last()
                .is_none_or(|f| (f - p.freq_hz).abs() > 1e-12)
            {
                freqs_hz.push(p.freq_hz);
            }
            freq_index.push(freqs_hz.len() - 1);
        }
        Ok(Objective {
            points,
            sqrt_w,
            freqs_hz,
            freq_index,
        })
    }

    /// Model values at the objective's points.
    pub fn model_values(&self, model: &FootAnkleModel) -> Result<Vec<C64>, ModelError> {
        let frfs = model.frf_sweep(&self.freqs_hz)?;
        Ok(self
            .points
            .iter()
            .zip(&self.freq_index)
            .map(|(p, &i)| {
                if p.function == AM {
                    frfs[i].apparent_mass
                } else {
                    frfs[i].transmissibility[p.function]
                }
            })
            .collect())
    }

    /// Weighted residuals (real and imaginary parts), so that `e = |r|` (eq 4.17).
    pub fn residuals(&self, model: &FootAnkleModel) -> Result<Vec<f64>, ModelError> {
        let v = self.model_values(model)?;
        let mut r = Vec::with_capacity(2 * v.len());
        for ((p, m), w) in self.points.iter().zip(v).zip(&self.sqrt_w) {
            let d = p.value - m;
            r.push(w * d.re);
            r.push(w * d.im);
        }
        Ok(r)
    }

    /// `e` of eq 4.17; +∞ where the model cannot be evaluated (a singular corner of the box).
    pub fn error(&self, model: &FootAnkleModel) -> f64 {
        match self.residuals(model) {
            Ok(r) => {
                let s: f64 = r.iter().map(|x| x * x).sum();
                if s.is_finite() {
                    s.sqrt()
                } else {
                    f64::INFINITY
                }
            }
            Err(_) => f64::INFINITY,
        }
    }
}

/// ε of eq 4.18 for one function.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FunctionError {
    pub function: String,
    pub points: usize,
    /// ε of the modulus (dimensionless).
    pub modulus: f64,
    /// ε of the phase, rad (phase differences wrapped to (−π, π]).
    pub phase_rad: f64,
    /// Share of points with an SD whose model value lies within ±2 SD in modulus (None if the
    /// file gave no SD for this function).
    pub within_2sd_modulus: Option<f64>,
}

/// ε of eq 4.18 per function over the objective's points.
pub fn reconstruction_errors(
    objective: &Objective,
    model: &FootAnkleModel,
) -> Result<Vec<FunctionError>, ModelError> {
    let values = objective.model_values(model)?;
    let mut out = Vec::new();
    for (k, name) in FUNCTION_NAMES.iter().enumerate() {
        let mut n = 0usize;
        let (mut sm, mut sp) = (0.0, 0.0);
        let (mut with_sd, mut inside) = (0usize, 0usize);
        for (p, m) in objective.points.iter().zip(&values) {
            if p.function != k {
                continue;
            }
            n += 1;
            sm += (p.value.norm() - m.norm()).powi(2);
            sp += (p.value / m).arg().powi(2);
            if let Some(sd) = p.sd_modulus {
                with_sd += 1;
                if (p.value.norm() - m.norm()).abs() <= 2.0 * sd {
                    inside += 1;
                }
            }
        }
        if n > 0 {
            out.push(FunctionError {
                function: name.to_string(),
                points: n,
                modulus: (sm / n as f64).sqrt(),
                phase_rad: (sp / n as f64).sqrt(),
                within_2sd_modulus: (with_sd > 0).then(|| inside as f64 / with_sd as f64),
            });
        }
    }
    Ok(out)
}

/// Settings of the two stages.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FitSettings {
    pub weighting: Weighting,
    /// DE population (≥ 4).
    pub population: usize,
    /// DE generations (0 = skip the global stage and start the local one at `start`).
    pub generations: usize,
    /// DE differential weight F.
    pub differential_weight: f64,
    /// DE crossover probability CR.
    pub crossover: f64,
    /// Global box per parameter `[lower, upper]` (thesis: `[0, 1e7]`; the log search uses
    /// `max(lower, LOG_FLOOR)`).
    pub lower: [f64; 16],
    pub upper: [f64; 16],
    /// Maximum Levenberg–Marquardt iterations.
    pub lm_iterations: usize,
    pub seed: u64,
}

impl Default for FitSettings {
    fn default() -> Self {
        FitSettings {
            weighting: Weighting::Balanced,
            // 96 × 2000 recovers Table 25 from its own curves over the thesis's whole box
            // (e = 4e-6, ~40 s); 64 × 400 stops in a local minimum at e ≈ 0.08.
            population: 96,
            generations: 2000,
            differential_weight: 0.7,
            crossover: 0.9,
            lower: [0.0; 16],
            upper: [1e7; 16],
            lm_iterations: 100,
            seed: 1,
        }
    }
}

/// Outcome of a fit.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FitReport {
    pub params: ElementParams,
    /// e of eq 4.17 after the global stage.
    pub error_global: f64,
    /// e of eq 4.17 at the end.
    pub error_final: f64,
    pub errors: Vec<FunctionError>,
    pub evaluations: usize,
    pub lm_iterations: usize,
}

/// Run the two-stage fit; `template` supplies geometry, masses and options, `start` the initial
/// point of the local stage when the global one is skipped.
pub fn fit(
    template: &FootAnkleModel,
    objective: &Objective,
    settings: &FitSettings,
    start: Option<&ElementParams>,
) -> Result<FitReport, FitError> {
    fit_observed(template, objective, settings, start, &|_, _| {})
}

/// [`fit`], calling `generation_done(done, generations)` after each generation of the global
/// stage: the CLI's progress bar.
pub fn fit_observed(
    template: &FootAnkleModel,
    objective: &Objective,
    settings: &FitSettings,
    start: Option<&ElementParams>,
    generation_done: &dyn Fn(usize, usize),
) -> Result<FitReport, FitError> {
    check_settings(settings)?;
    let eval = |p: &[f64; 16]| -> f64 {
        match template.with_elements(&ElementParams::from_array(p)) {
            Ok(m) => objective.error(&m),
            Err(_) => f64::INFINITY,
        }
    };
    let mut evaluations = 0usize;
    let p_global = if settings.generations > 0 {
        let (p, n) = differential_evolution(&eval, settings, generation_done);
        evaluations += n;
        p
    } else {
        start.copied().unwrap_or(template.elements).to_array()
    };
    let error_global = eval(&p_global);
    evaluations += 1;
    let (p_final, iters, n) = bounded_lm(template, objective, &p_global, settings.lm_iterations)?;
    evaluations += n;
    let params = ElementParams::from_array(&p_final);
    let model = template.with_elements(&params)?;
    Ok(FitReport {
        params,
        error_global,
        error_final: objective.error(&model),
        errors: reconstruction_errors(objective, &model)?,
        evaluations,
        lm_iterations: iters,
    })
}

fn check_settings(s: &FitSettings) -> Result<(), FitError> {
    let bad = |name, value: f64, reason| {
        Err(FitError::Setting {
            name,
            value,
            reason,
        })
    };
    if s.population < 4 {
        return bad(
            "population",
            s.population as f64,
            "needs at least 4 members",
        );
    }
    if !(s.differential_weight > 0.0 && s.differential_weight <= 2.0) {
        return bad(
            "differential_weight",
            s.differential_weight,
            "must be in (0, 2]",
        );
    }
    if !(0.0..=1.0).contains(&s.crossover) {
        return bad("crossover", s.crossover, "must be in [0, 1]");
    }
    for i in 0..16 {
        let (lo, hi) = (s.lower[i], s.upper[i]);
        if !(lo.is_finite() && hi.is_finite() && lo >= 0.0 && hi > lo.max(LOG_FLOOR)) {
            return bad(
                "bounds",
                hi,
                "each needs 0 <= lower < upper, upper > 1e-3, finite",
            );
        }
    }
    Ok(())
}
