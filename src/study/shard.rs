//! Running a study's variants: one shard `I/N` of them (variant k belongs to shard k mod N, so
//! every shard gets an even share of a grid's rows), as many at once as the rayon pool has
//! threads, each variant's result written atomically and variants already complete skipped, so
//! that a pre-empted or killed shard resumes where it stopped.
//!
//! A variant is complete when `variants/<id>.json` (its [`VariantResult`]) exists, names this
//! manifest's digest and its planned scenario hash, and its run's `report.json` still has the
//! hash the result recorded. The result is written after the run's directory is in place (the
//! run is itself atomic, `job`): a shard killed between the two re-runs that one variant.

use super::StudyError;
use super::plan::{Manifest, sha256_hex};
use crate::job;
use crate::limits::{Limit, read_text};
use crate::model::Machine;
use crate::report::{self, KeyFigure};
use crate::scenario::LoadedScenario;
use crate::scenario::run::{Plant, Progress, RunError, RunOptions, RunReport};
use serde::{Deserialize, Serialize};
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// The format tag of a variant's result.
pub const RESULT_FORMAT: &str = "deltatwin-study-result/1";

/// One slice of a study: shard `index` of `count`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl Shard {
    /// The whole study as one shard.
    pub const ALL: Shard = Shard { index: 0, count: 1 };

    /// Parse `I/N` (0 ≤ I < N).
    pub fn parse(spec: &str) -> Result<Self, StudyError> {
        let bad = || StudyError::ShardSpec {
            spec: spec.to_string(),
        };
        let (i, n) = spec.split_once('/').ok_or_else(bad)?;
        let index: usize = i.trim().parse().map_err(|_| bad())?;
        let count: usize = n.trim().parse().map_err(|_| bad())?;
        if count == 0 || index >= count {
            return Err(bad());
        }
        Ok(Self { index, count })
    }

    /// The shard of a Slurm array task: `SLURM_ARRAY_TASK_ID` − `SLURM_ARRAY_TASK_MIN` of
    /// `SLURM_ARRAY_TASK_COUNT`; `None` outside a job array. `var` reads the environment.
    pub fn from_slurm(var: impl Fn(&str) -> Option<String>) -> Result<Option<Self>, StudyError> {
        let Some(id) = var("SLURM_ARRAY_TASK_ID") else {
            return Ok(None);
        };
        let number = |name: &str, v: Option<String>| -> Result<usize, StudyError> {
            let v = v.ok_or_else(|| StudyError::SlurmEnv {
                name: name.to_string(),
                found: "(not set)".into(),
            })?;
            v.trim().parse().map_err(|_| StudyError::SlurmEnv {
                name: name.to_string(),
                found: v,
            })
        };
        let id = number("SLURM_ARRAY_TASK_ID", Some(id))?;
        let count = number("SLURM_ARRAY_TASK_COUNT", var("SLURM_ARRAY_TASK_COUNT"))?;
        let min = match var("SLURM_ARRAY_TASK_MIN") {
            Some(v) => number("SLURM_ARRAY_TASK_MIN", Some(v))?,
            None => 0,
        };
        let index = id.checked_sub(min).filter(|&i| i < count);
        let index = index.ok_or_else(|| StudyError::SlurmEnv {
            name: "SLURM_ARRAY_TASK_ID".into(),
            found: format!("{id} (min {min}, count {count})"),
        })?;
        Ok(Some(Self { index, count }))
    }

    /// The variants of a study of `n` that belong to this shard.
    pub fn variants(&self, n: usize) -> impl Iterator<Item = usize> + '_ {
        (self.index..n).step_by(self.count)
    }
}

/// One row of a variant's result: a thesis comparison or a physical figure of the run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ResultRow {
    pub quantity: String,
    pub unit: String,
    /// The thesis value of a comparison row; `None` for a physical figure.
    pub thesis: Option<f64>,
    /// `None` when the run gave no finite number (JSON has no NaN).
    pub value: Option<f64>,
}

/// What a study keeps of one variant's run (`variants/<id>.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VariantResult {
    pub format: String,
    pub deltatwin_version: String,
    /// The digest of the manifest it was run for.
    pub manifest_digest: String,
    pub id: String,
    pub scenario_sha256: String,
    /// SHA-256 of the run's `report.json`.
    pub report_sha256: String,
    pub rows: Vec<ResultRow>,
}

fn finite(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

/// The rows of a run: its thesis comparisons, then its key figures.
pub fn result_rows(run: &RunReport) -> Vec<ResultRow> {
    let comparisons = run.comparisons.iter().map(|c| ResultRow {
        quantity: c.quantity.clone(),
        unit: c.unit.clone(),
        thesis: finite(c.thesis),
        value: finite(c.twin),
    });
    let figures = report::key_figures(run)
        .into_iter()
        .map(|f: KeyFigure| ResultRow {
            quantity: f.quantity,
            unit: f.unit,
            thesis: None,
            value: finite(f.value),
        });
    comparisons.chain(figures).collect()
}

/// `dir/variants/<id>`: the variant's run outputs.
pub fn run_dir(dir: &Path, id: &str) -> PathBuf {
    dir.join("variants").join(id)
}

/// `dir/variants/<id>.json`: the variant's result.
pub fn result_path(dir: &Path, id: &str) -> PathBuf {
    dir.join("variants").join(format!("{id}.json"))
}

/// Why a variant's result is not (or not validly) there.
#[derive(Debug, Clone, PartialEq)]
pub enum ResultState {
    Complete(VariantResult),
    Missing,
    /// A result that is there but does not belong (names the reason).
    Foreign(String),
}

/// Read and check variant `k`'s result against the manifest.
pub fn read_result(dir: &Path, manifest: &Manifest, k: usize) -> Result<ResultState, StudyError> {
    let v = &manifest.variants[k];
    let path = result_path(dir, &v.id);
    if !path.exists() {
        return Ok(ResultState::Missing);
    }
    let text = read_text(&path, Limit::JsonBytes, "study result")?;
    let r: VariantResult = match serde_json::from_str(&text) {
        Ok(r) => r,
        Err(e) => return Ok(ResultState::Foreign(format!("not a variant result: {e}"))),
    };
    let report = run_dir(dir, &v.id).join("report.json");
    // A run directory removed by hand (to free a recording's space): run the variant again.
    let Ok(report_bytes) = std::fs::read(&report) else {
        return Ok(ResultState::Missing);
    };
    let report_sha = Some(sha256_hex(&report_bytes));
    let problem = if r.format != RESULT_FORMAT {
        Some(format!("format `{}`, expected `{RESULT_FORMAT}`", r.format))
    } else if r.id != v.id {
        Some(format!("it is the result of variant {}", r.id))
    } else if r.deltatwin_version != manifest.deltatwin_version {
        Some(format!(
            "run by deltatwin {}, the plan is of {}",
            r.deltatwin_version, manifest.deltatwin_version
        ))
    } else if r.scenario_sha256 != v.scenario_sha256 {
        Some(format!(
            "run on another scenario version (scenario {}, planned {})",
            r.scenario_sha256, v.scenario_sha256
        ))
    } else if r.manifest_digest != manifest.digest {
        Some(format!(
            "run for another plan (manifest {}, this one {})",
            r.manifest_digest, manifest.digest
        ))
    } else if report_sha.as_deref() != Some(r.report_sha256.as_str()) {
        Some(format!(
            "its run's {} changed since the result was written",
            report.display()
        ))
    } else {
        None
    };
    Ok(match problem {
        Some(p) => ResultState::Foreign(p),
        None => ResultState::Complete(r),
    })
}

/// The shard's variants that have no valid result yet, in order. A result that is there but
/// does not belong to this plan is an error (a mixed-up directory is the user's to sort out).
pub fn pending(dir: &Path, manifest: &Manifest, shard: Shard) -> Result<Vec<usize>, StudyError> {
    let mut out = Vec::new();
    for k in shard.variants(manifest.variants.len()) {
        match read_result(dir, manifest, k)? {
            ResultState::Complete(_) => {}
            ResultState::Missing => out.push(k),
            ResultState::Foreign(problem) => {
                return Err(StudyError::ForeignResult {
                    path: result_path(dir, &manifest.variants[k].id),
                    problem,
                });
            }
        }
    }
    Ok(out)
}

/// Builds the plant for one variant on the thread that runs it, from the variant's machine
/// (the model with its `machine.parameters`), e.g. [`crate::sim::scenario_plant`].
pub type PlantFactory<'f> = dyn for<'m> Fn(&'m Machine, &LoadedScenario) -> Result<Box<dyn Plant + 'm>, RunError>
    + Sync
    + 'f;

/// Progress of the `k`-th pending variant, called from the thread that runs it. `Break` stops
/// that run; no further variant starts.
pub type StudyProgress<'f> = dyn Fn(usize, Progress) -> ControlFlow<()> + Sync + 'f;

/// What a shard did.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct ShardSummary {
    /// The shard's variants in all.
    pub assigned: usize,
    /// Variants run to completion now.
    pub ran: Vec<String>,
    /// Variants already complete before (skipped).
    pub skipped: usize,
    /// Variants another process was running (left to it).
    pub busy: Vec<String>,
    /// False when stopped before every pending variant ran.
    pub complete: bool,
}

/// Run the variants `todo` (indices into the manifest, from [`pending`]) of the study in `dir`:
/// the ids run to completion, and those another process was running. A failed variant does not
/// stop the others; the first failure (in the manifest's order) is returned after they ran.
pub fn run_variants(
    dir: &Path,
    manifest: &Manifest,
    base: &LoadedScenario,
    todo: &[usize],
    make_plant: &PlantFactory<'_>,
    progress: &StudyProgress<'_>,
) -> Result<(Vec<String>, Vec<String>), StudyError> {
    let stopped = AtomicBool::new(false);
    let next = AtomicUsize::new(0);
    let outcomes: Mutex<Vec<Option<Result<Outcome, StudyError>>>> =
        Mutex::new((0..todo.len()).map(|_| None).collect());
    let run_one = |j: usize| -> Result<Outcome, StudyError> {
        let mut report = |p: Progress| {
            let flow = progress(j, p);
            if flow.is_break() {
                stopped.store(true, Ordering::SeqCst);
            }
            flow
        };
        let id = &manifest.variants[todo[j]].id;
        run_variant(dir, manifest, base, todo[j], make_plant, &mut report).map_err(|e| {
            StudyError::Variant {
                id: id.clone(),
                source: Box::new(e),
            }
        })
    };
    // One worker per thread of the pool, each taking the next variant and running it to the
    // end: with rayon's own tasks a worker waiting inside a run's parallel code would steal the
    // next variant and hold two twins at once.
    let workers = rayon::current_num_threads().clamp(1, todo.len().max(1));
    std::thread::scope(|scope| {
        for _ in 0..workers {
            scope.spawn(|| {
                // The run's own parallel code gets a one-thread pool of this worker's, not
                // rayon's global pool (one thread per core of the node): a shard uses the
                // threads it was given (`--threads`, `SLURM_CPUS_PER_TASK`) and no more.
                let own = rayon::ThreadPoolBuilder::new().num_threads(1).build();
                loop {
                    let j = next.fetch_add(1, Ordering::SeqCst);
                    if j >= todo.len() || stopped.load(Ordering::SeqCst) {
                        break;
                    }
                    let r = match &own {
                        Ok(pool) => pool.install(|| run_one(j)),
                        Err(_) => run_one(j),
                    };
                    // An interruption stops the shard; a failed variant does not stop the
                    // others (its error is returned once they have run).
                    if matches!(r, Ok(Outcome::Interrupted)) {
                        stopped.store(true, Ordering::SeqCst);
                    }
                    // A poisoned lock only means another worker panicked (the scope re-raises it).
                    outcomes.lock().unwrap_or_else(|e| e.into_inner())[j] = Some(r);
                }
            });
        }
    });
    let (mut ran, mut busy) = (Vec::new(), Vec::new());
    let mut first_error = None;
    for (j, outcome) in outcomes
        .into_inner()
        .unwrap_or_else(|e| e.into_inner())
        .into_iter()
        .enumerate()
    {
        match outcome {
            Some(Ok(Outcome::Done)) => ran.push(manifest.variants[todo[j]].id.clone()),
            Some(Ok(Outcome::Busy)) => busy.push(manifest.variants[todo[j]].id.clone()),
            Some(Err(e)) => {
                first_error.get_or_insert(e);
            }
            Some(Ok(Outcome::Interrupted)) | None => {}
        }
    }
    match first_error {
        Some(e) => Err(e),
        None => Ok((ran, busy)),
    }
}

/// An exclusive lock on `variants/<id>.lock` (released when dropped, or when the process dies).
struct VariantLock {
    _file: std::fs::File,
}

impl VariantLock {
    /// `None` when another process holds it.
    fn take(dir: &Path, id: &str) -> Result<Option<Self>, StudyError> {
        let path = dir.join("variants").join(format!("{id}.lock"));
        let io = |source| StudyError::Io {
            path: path.clone(),
            source,
        };
        std::fs::create_dir_all(dir.join("variants")).map_err(io)?;
        let file = std::fs::OpenOptions::new()
            .create(true)
            .truncate(false)
            .write(true)
            .open(&path)
            .map_err(io)?;
        match file.try_lock() {
            Ok(()) => Ok(Some(Self { _file: file })),
            Err(std::fs::TryLockError::WouldBlock) => Ok(None),
            Err(std::fs::TryLockError::Error(e)) => Err(io(e)),
        }
    }
}

/// What became of one variant.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Outcome {
    Done,
    /// Interrupted: its directory says so, and no result is written, so that it runs again.
    Interrupted,
    /// Another process runs it (or has just finished it).
    Busy,
}

/// Run variant `k` and write its result.
fn run_variant(
    dir: &Path,
    manifest: &Manifest,
    base: &LoadedScenario,
    k: usize,
    make_plant: &PlantFactory<'_>,
    progress: &mut dyn FnMut(Progress) -> ControlFlow<()>,
) -> Result<Outcome, StudyError> {
    let v = &manifest.variants[k];
    // Two processes on one variant (a task re-submitted while the first still runs) would
    // replace each other's staging directory: the second one leaves it to the first.
    let Some(_lock) = VariantLock::take(dir, &v.id)? else {
        return Ok(Outcome::Busy);
    };
    if !matches!(read_result(dir, manifest, k)?, ResultState::Missing) {
        return Ok(Outcome::Busy);
    }
    let sc = manifest.variant_scenario(base, k)?;
    let machine = job::scenario_machine(&sc)?;
    let mut plant = make_plant(&machine, &sc)?;
    let out = run_dir(dir, &v.id);
    let opts = RunOptions {
        out_dir: Some(out.clone()),
        duration_scale: manifest.settings.duration_scale,
    };
    let run = job::run_to_dir(&sc, plant.as_mut(), Some(&machine), &opts, progress)?;
    if !run.complete {
        return Ok(Outcome::Interrupted);
    }
    let report = out.join("report.json");
    let bytes = std::fs::read(&report).map_err(|source| StudyError::Io {
        path: report.clone(),
        source,
    })?;
    let result = VariantResult {
        format: RESULT_FORMAT.into(),
        deltatwin_version: manifest.deltatwin_version.clone(),
        manifest_digest: manifest.digest.clone(),
        id: v.id.clone(),
        scenario_sha256: v.scenario_sha256.clone(),
        report_sha256: sha256_hex(&bytes),
        rows: result_rows(&run),
    };
    report::write_json(&result_path(dir, &v.id), &result)?;
    Ok(Outcome::Done)
}

/// Run shard `shard` of the study in `dir`: check the manifest's inputs, skip the complete
/// variants, run the rest.
pub fn run_shard(
    dir: &Path,
    shard: Shard,
    make_plant: &PlantFactory<'_>,
    progress: &StudyProgress<'_>,
    on_pending: &mut dyn FnMut(&Manifest, &[usize]),
) -> Result<ShardSummary, StudyError> {
    let manifest = Manifest::load(dir)?;
    let base = manifest.check_inputs()?;
    let assigned = shard.variants(manifest.variants.len()).count();
    let todo = pending(dir, &manifest, shard)?;
    on_pending(&manifest, &todo);
    let (ran, busy) = run_variants(dir, &manifest, &base, &todo, make_plant, progress)?;
    Ok(ShardSummary {
        assigned,
        skipped: assigned - todo.len(),
        complete: ran.len() + busy.len() == todo.len(),
        ran,
        busy,
    })
}
