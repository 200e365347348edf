//! The scenario runner: replays a thesis test (Ch. II–III) on a [`Plant`] — the rapier twin in
//! production, a linear model in tests — and hands back the thesis's tables, a report directory
//! and a Rerun recording.
//!
//! May use: [`crate::signal`] (targets, trajectories), [`crate::compensate`] (drive
//! compensation), [`crate::analysis`] (spectra, H1, harmonics, metrics), [`crate::thesis`] (the
//! figures compared against), [`crate::record`] (the stages' channels, streamed), rustfft
//! (band-limiting the compensation error). Never [`crate::report`]: the report depends on these
//! results, not the reverse.
//!
//! Layout: one file per thesis protocol ([`multisine`], [`white_noise`], [`sine`],
//! [`stepped_sine`], [`design_sets`]); [`plant`] (the [`Plant`] trait, [`Channels`], [`RunError`]),
//! [`results`] (what a run returns), [`stage`] (running one stage on the plant), [`compensation`]
//! (the lab controller's iterations), [`record`] (a stage's channels into the recording),
//! [`record_results`] (the protocol's result views into the recording, from its [`Results`]),
//! [`exposure`] (ISO 2631-1 exposure of a person standing through each recorded stage). Adding a
//! protocol = one file and one arm of the dispatch in [`run`].
//! It does not talk to rapier: the twin is reached through the [`Plant`] trait.
//!
//! What each excitation kind runs and reports:
//! - `multisine` (3.2.1): optional drive compensation (white-noise identification, regularised
//!   inverse, iterations on one period; the iterations correct the error inside the band only,
//!   per axis on the driven axes only, MIMO on all three, which cancels the crosstalk), then the
//!   full record; per axis: RMS (Table 11), mean
//!   quadratic error of the spectrum modulus in the band (Table 9), RMS above the band (Table 10),
//!   ±tolerance check (Fig. 47); with one driven axis, the crosstalk row (Tables 12–20).
//! - `white_noise` (3.1.2, Fig. 46): H1 modulus, phase and coherence per axis, the 3×3 FRF.
//! - `sine` (3.2.2a): per frequency, edge-accelerometer RMS differences (Tables 21–23) and the
//!   phase between opposite vertical edges (rocking).
//! - `stepped_sine` (3.2.2b): per step, 1X–4X at the centre (driven axis) and vertical on the
//!   three actuators, complex-averaged over 1 s segments, normalised by the centre's 1X.
//! - `design_sets` (2.2): delegated to [`Plant::design_forces`].
//!
//! A stopped run (progress callback returned `Break`) starts no further stage and still returns
//! its report, marked incomplete, with the figures of what was measured. This module writes no
//! files: [`crate::job`] opens the recording, calls [`run`] and has [`crate::report`] write the
//! report directory.
//!
//! Spectra use segments of `analysis.segment_s` with a Hann window and the RMS ("power") average
//! of the segments' linear spectra; for the twin's periodic responses this equals the modulus of
//! the complex average the thesis names. Thesis comparisons come from [`crate::thesis`].

pub mod compensation;
pub mod design_sets;
pub mod dry;
pub mod exposure;
pub mod multisine;
pub mod plant;
pub mod record;
pub mod record_results;
pub mod results;
pub mod sine;
pub mod stage;
pub mod stepped_sine;
pub mod white_noise;

pub use exposure::StageExposure;
pub use plant::{BoxError, Channels, Plant, Progress, RunError};
pub use results::{
    AxisFigures, ChainForces, IterationError, RESONANCE_MIN_GAIN, ROCKING_MIN_FRACTION, Results,
    RunOptions, RunReport, SineStepResult, SteppedStepResult,
};

use super::{Excitation, LoadedScenario, ScenarioError};
use crate::record::Recorder;
use stage::Ctx;
use std::ops::ControlFlow;

/// Check a run's input before anything is opened or simulated: the duration scale and the
/// scenario as a whole (its fields are public and may have changed since it was loaded).
pub fn validate(scenario: &LoadedScenario, opts: &RunOptions) -> Result<(), RunError> {
    if let Some(sc) = opts.duration_scale
        && !(sc.is_finite() && sc > 0.0 && sc <= 1.0)
    {
        return Err(RunError::Scenario(ScenarioError::Invalid {
            path: scenario.path.clone(),
            key: "--duration-scale".into(),
            found: sc.to_string(),
            expected: "a number in (0, 1]".into(),
        }));
    }
    // A LoadedScenario's fields are public and may have been changed since it was loaded:
    // validate again so that nothing (not even the recording) starts on bad input.
    scenario.scenario.validate(&scenario.path)?;
    Ok(())
}

/// The recording layout of a scenario's protocol.
pub fn blueprint_protocol(excitation: &Excitation) -> crate::record::blueprint::Protocol {
    use crate::record::blueprint::Protocol;
    match excitation {
        Excitation::Multisine(_) => Protocol::Multisine,
        Excitation::WhiteNoise(_) => Protocol::WhiteNoise,
        Excitation::Sine(_) => Protocol::Sine,
        Excitation::SteppedSine(_) => Protocol::SteppedSine,
        Excitation::DesignSets(_) => Protocol::DesignSets,
    }
}

/// Run a loaded scenario on a plant: validate, dispatch on the excitation, return the report
/// (its `outputs` empty: the files are [`crate::report`]'s). The stages' channels go into `rec`
/// when given. Input errors are raised before anything is simulated.
pub fn run(
    scenario: &LoadedScenario,
    plant: &mut dyn Plant,
    rec: Option<&Recorder>,
    opts: &RunOptions,
    progress: &mut dyn FnMut(Progress) -> ControlFlow<()>,
) -> Result<RunReport, RunError> {
    validate(scenario, opts)?;
    let s = &scenario.scenario;
    let started = std::time::Instant::now();
    let mut ctx = Ctx::new(scenario, progress);
    let (results, comparisons) = match &s.excitation {
        Excitation::Multisine(m) => multisine::run(&mut ctx, plant, m, opts, rec)?,
        Excitation::WhiteNoise(w) => white_noise::run(&mut ctx, plant, w, opts, rec)?,
        Excitation::Sine(x) => sine::run(&mut ctx, plant, x, opts, rec)?,
        Excitation::SteppedSine(x) => stepped_sine::run(&mut ctx, plant, x, opts, rec)?,
        Excitation::DesignSets(d) => design_sets::run(plant, d.sets, s.scenario.seed)?,
    };
    if let Some(rec) = rec {
        let band = match &s.excitation {
            Excitation::Multisine(m) => Some(record_results::ToleranceBand {
                driven: &m.axes,
                band_hz: s.analysis.band_hz.unwrap_or(m.band_hz),
                tolerance_db: s.analysis.tolerance_db,
            }),
            _ => None,
        };
        record_results::log_results(rec, &results, band)?;
    }
    Ok(RunReport {
        scenario: s.scenario.name.clone(),
        thesis: s.scenario.thesis.clone(),
        seed: s.scenario.seed,
        complete: !ctx.interrupted,
        plant: plant.settings(),
        fs_hz: ctx.fs,
        simulated_s: ctx.simulated_s,
        wall_time_s: started.elapsed().as_secs_f64(),
        warnings: ctx.warnings,
        exposure: ctx.exposure,
        results,
        comparisons,
        outputs: Vec::new(),
    })
}
