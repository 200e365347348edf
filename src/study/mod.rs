//! Studies beyond one run (thesis 3.1.3 and 4.5 ask what-ifs: a lighter platform, stiffer rails,
//! a bolted base; thesis 4.4 a Monte Carlo of parameters): a scenario run once per variant, and
//! the figures side by side, with their distributions and sensitivities for sampled studies.
//!
//! A study is a directory: [`plan`] writes its manifest (every variant's overrides, seed and
//! scenario hash, deterministic from its inputs), [`shard`] runs one slice of the variants and
//! writes each one's result atomically (skipping the complete ones: a killed shard resumes),
//! [`merge`] builds the report from the manifest and the results alone, and [`slurm`] writes the
//! job array that runs the shards on a cluster. The local study ([`local`]) is the same path:
//! plan, every variant as one shard on the local cores, merge — so a local study and a sharded
//! one give the same bytes.
//!
//! Owns the variation of a scenario ([`variation`]), the manifest, the results and the merged
//! report. May use [`crate::scenario`], [`crate::model`] (nominal values, model hashes),
//! [`crate::job`] (each variant's run), [`crate::report`] and rayon; the plant is supplied by the
//! caller, so this module does not talk to rapier.

pub mod figures;
pub mod merge;
pub mod plan;
pub mod shard;
pub mod slurm;
pub mod stats;
pub mod variation;
pub mod whatif;

pub use merge::StudyReport;
pub use plan::{DesignRequest, Manifest, RunSettings, Sampling, SpreadSpec};
pub use shard::{PlantFactory, Shard, ShardSummary, StudyProgress};
pub use variation::{Override, Variation, vary};

use crate::job::JobError;
use crate::limits::{InputFileError, LimitExceeded};
use crate::model::ModelError;
use crate::report::ReportError;
use crate::report::plot::PlotError;
use crate::scenario::run::RunError;
use crate::scenario::{LoadedScenario, ScenarioError};
use std::path::{Path, PathBuf};
use thiserror::Error;

/// Errors of a study.
#[derive(Debug, Error)]
pub enum StudyError {
    /// A `--vary` argument that is not `KEY=V1,V2,...`.
    #[error("--vary: expected KEY=V1,V2,..., found `{spec}`")]
    VariationSpec { spec: String },
    #[error("--spread: expected KEY=REL with 0 < REL < 1 (e.g. 0.2 for ±20 %), found `{spec}`")]
    SpreadSpec { spec: String },
    #[error("--shard: expected I/N with 0 ≤ I < N, found `{spec}`")]
    ShardSpec { spec: String },
    #[error("Slurm job array: {name} = {found} is not a task of the array")]
    SlurmEnv { name: String, found: String },
    #[error(
        "--spread {key}: no nominal value (set it in the scenario, name a `machine.parameters.` key of the model file, or a `_factor` key)"
    )]
    NoNominal { key: String },
    #[error("a study needs at least one variant (--vary KEY=V1,… or --sample N with --spread)")]
    EmptyDesign,
    #[error("--duration-scale = {found}: expected 0 < F ≤ 1")]
    DurationScale { found: f64 },
    #[error("{path}: {problem}")]
    Manifest { path: PathBuf, problem: String },
    #[error(
        "{dir} holds another study's plan (manifest digest {found}, this plan {planned}): choose another --out, or remove it"
    )]
    PlanMismatch {
        dir: PathBuf,
        planned: String,
        found: String,
    },
    #[error("{what} was written by deltatwin {found}; this is {}: plan the study again", env!("CARGO_PKG_VERSION"))]
    Version { what: String, found: String },
    #[error(
        "{path}: the {what} changed since the plan (SHA-256 {found}, planned {planned}): plan the study again"
    )]
    InputChanged {
        path: PathBuf,
        what: &'static str,
        planned: String,
        found: String,
    },
    #[error(
        "variant {id}: its scenario is not the planned one (SHA-256 {found}, planned {planned})"
    )]
    VariantChanged {
        id: String,
        planned: String,
        found: String,
    },
    #[error("variant {id}: {source}")]
    Variant { id: String, source: Box<StudyError> },
    #[error(
        "what-if `{item}`: unknown name `{name}`; known: {known} (join with `+`, separate with `,`)"
    )]
    WhatIfName {
        name: String,
        item: String,
        known: String,
    },
    #[error("what-if `{item}`: the same overrides as an earlier item of the list")]
    WhatIfTwice { item: String },
    #[error(
        "what-if list `{list}`: {found} item(s), expected at least {expected} (e.g. baseline,rails2)"
    )]
    WhatIfCount {
        list: String,
        found: usize,
        expected: usize,
    },
    #[error("--vary/--spread: the key `{key}` is given twice")]
    DuplicateKey { key: String },
    #[error("{path}: not a result of this study: {problem}")]
    ForeignResult { path: PathBuf, problem: String },
    #[error(
        "{dir}: {missing} of {of} variants have no result ({ids}); run their shards, or merge with --partial"
    )]
    Incomplete {
        dir: PathBuf,
        missing: usize,
        of: usize,
        ids: String,
    },
    #[error("{option} = `{found}`: expected {expected}")]
    SlurmOption {
        option: &'static str,
        found: String,
        expected: &'static str,
    },
    #[error("no time limit: give --time, or let the probe run measure one")]
    NoEstimate,
    #[error(
        "--array-size {array_size} / --cpus-per-task {cpus_per_task}: expected 1 ≤ array size ≤ {variants} variants and at least one CPU"
    )]
    ArraySize {
        array_size: usize,
        cpus_per_task: usize,
        variants: usize,
    },
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error(transparent)]
    Limit(#[from] LimitExceeded),
    #[error(transparent)]
    File(#[from] InputFileError),
    // Boxed: the run's and the model's errors are large, and a study's error travels through
    // every worker's result.
    #[error(transparent)]
    Scenario(Box<ScenarioError>),
    #[error(transparent)]
    Model(Box<ModelError>),
    #[error(transparent)]
    Job(Box<JobError>),
    #[error(transparent)]
    Report(#[from] ReportError),
    #[error(transparent)]
    Plot(#[from] PlotError),
}

impl StudyError {
    /// True when the user's input is at fault (exit code 2 in the CLI).
    pub fn is_input(&self) -> bool {
        match self {
            StudyError::Job(e) => e.is_input(),
            StudyError::Variant { source, .. } => source.is_input(),
            // A report that cannot be written: the user's environment (a read-only or full
            // disk), as for a run's output directory.
            StudyError::Report(ReportError::Write { .. }) => true,
            StudyError::Model(_) | StudyError::Scenario(_) | StudyError::File(_) => true,
            StudyError::Io { .. } => true,
            StudyError::Report(_) | StudyError::Plot(_) => false,
            _ => true,
        }
    }
}

impl From<RunError> for StudyError {
    fn from(e: RunError) -> Self {
        StudyError::Job(Box::new(JobError::Run(e)))
    }
}

impl From<JobError> for StudyError {
    fn from(e: JobError) -> Self {
        StudyError::Job(Box::new(e))
    }
}

impl From<ModelError> for StudyError {
    fn from(e: ModelError) -> Self {
        StudyError::Model(Box::new(e))
    }
}

impl From<ScenarioError> for StudyError {
    fn from(e: ScenarioError) -> Self {
        StudyError::Scenario(Box::new(e))
    }
}

/// Write `manifest` into `dir`, or keep the one there when it is the same plan; another plan in
/// `dir` is refused (its results would be mixed with this one's).
pub fn save_plan(dir: &Path, manifest: &Manifest) -> Result<(), StudyError> {
    if dir.join(plan::MANIFEST_FILE).exists() {
        let existing = Manifest::load(dir)?;
        if existing.digest != manifest.digest {
            return Err(StudyError::PlanMismatch {
                dir: dir.to_path_buf(),
                planned: manifest.digest.clone(),
                found: existing.digest,
            });
        }
        return Ok(());
    }
    manifest.save(dir)
}

/// A local study: plan into `dir` (resuming a same plan already there), run every variant on
/// the current rayon pool's threads, merge. An interrupted study merges what it has (the report
/// names the missing variants).
pub fn local(
    base: &LoadedScenario,
    request: &DesignRequest,
    settings: RunSettings,
    dir: &Path,
    make_plant: &PlantFactory<'_>,
    progress: &StudyProgress<'_>,
    on_pending: &mut dyn FnMut(&Manifest, &[usize]),
) -> Result<(StudyReport, ShardSummary), StudyError> {
    let manifest = plan::plan(base, request, settings)?;
    save_plan(dir, &manifest)?;
    let summary = shard::run_shard(dir, Shard::ALL, make_plant, progress, on_pending)?;
    let report = merge::merge(dir, !summary.complete)?;
    Ok((report, summary))
}

/// Default output folder of a study: `out/<scenario>/study_<last key segments>`.
pub fn default_dir(base: &LoadedScenario, keys: &[String]) -> PathBuf {
    let names: Vec<&str> = keys
        .iter()
        .map(|k| k.rsplit('.').next().unwrap_or("key"))
        .collect();
    base.output_dir().join(format!("study_{}", names.join("+")))
}
