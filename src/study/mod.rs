//! What-if studies (thesis 3.1.3 and 4.5 ask them: a lighter platform, stiffer rails, a bolted
//! base, an insole): one scenario run once per value of one key, and the figures side by side.
//!
//! Owns the variation of a scenario (a dotted key of the scenario file set to each value, the
//! result re-validated as a whole scenario) and the comparison table. May use
//! [`crate::scenario`] (parsing, validation), [`crate::job`] (each variant's run) and
//! [`crate::report`] and rayon; the plant is supplied by the caller, so this module does not
//! talk to rapier.
//!
//! The variants run in parallel, as many at once as the caller's rayon pool has threads, one plant
//! per variant built on the worker thread that runs it to the end. Each variant's run depends only on its own scenario, and the reports are
//! gathered in the order of the values, so the study is bit-identical whatever the pool size
//! (tested with one and two threads).

use crate::job::{self, JobError};
use crate::report::{self, ReportError, Table};
use crate::scenario::run::{Plant, Progress, RunError, RunOptions, RunReport};
use crate::scenario::{LoadedScenario, Scenario, ScenarioError};
use serde::Serialize;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use thiserror::Error;

/// Errors of a study.
#[derive(Debug, Error)]
pub enum StudyError {
    /// A `--vary` argument that is not `KEY=V1,V2,...`.
    #[error("--vary: expected KEY=V1,V2,..., found `{spec}`")]
    VariationSpec { spec: String },
    /// A variant's scenario is invalid (names the key and value).
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// A variant's run failed.
    #[error(transparent)]
    Job(#[from] JobError),
    /// Writing the study's own tables failed.
    #[error(transparent)]
    Report(#[from] ReportError),
}

impl StudyError {
    /// True when the user's input is at fault (exit code 2 in the CLI).
    pub fn is_input(&self) -> bool {
        match self {
            StudyError::VariationSpec { .. } | StudyError::Scenario(_) => true,
            StudyError::Job(e) => e.is_input(),
            StudyError::Report(_) => false,
        }
    }
}

impl From<RunError> for StudyError {
    fn from(e: RunError) -> Self {
        StudyError::Job(JobError::Run(e))
    }
}

/// One key of the scenario file and the values it takes.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Variation {
    /// Dotted key, e.g. `machine.overrides.platform_mass_kg`.
    pub key: String,
    /// TOML values, e.g. `16.8`, `2.4`, `true`.
    pub values: Vec<String>,
}

impl Variation {
    /// Parse `KEY=V1,V2,...`.
    pub fn parse(spec: &str) -> Result<Self, StudyError> {
        let bad = || StudyError::VariationSpec {
            spec: spec.to_string(),
        };
        let (key, vals) = spec.split_once('=').ok_or_else(bad)?;
        let values: Vec<String> = vals
            .split(',')
            .map(|v| v.trim().to_string())
            .filter(|v| !v.is_empty())
            .collect();
        if key.trim().is_empty() || values.is_empty() {
            return Err(bad());
        }
        Ok(Self {
            key: key.trim().to_string(),
            values,
        })
    }
}

/// The scenario file's text with `key` set to `value` (a TOML value), re-validated.
pub fn vary(
    base: &LoadedScenario,
    key: &str,
    value: &str,
) -> Result<LoadedScenario, ScenarioError> {
    let invalid = |found: String, expected: &str| ScenarioError::Invalid {
        path: base.path.clone(),
        key: key.to_string(),
        found,
        expected: expected.to_string(),
    };
    let text =
        crate::limits::read_text(&base.path, crate::limits::Limit::TomlBytes, "scenario file")?;
    let mut doc: toml::Table = toml::from_str(&text).map_err(|e| ScenarioError::Parse {
        path: base.path.clone(),
        message: e.to_string(),
    })?;
    let parsed: toml::Value = toml::from_str::<toml::Table>(&format!("v = {value}"))
        .ok()
        .and_then(|mut t| t.remove("v"))
        .ok_or_else(|| {
            invalid(
                value.to_string(),
                "a TOML value (number, true/false, \"string\")",
            )
        })?;
    let parts: Vec<&str> = key.split('.').collect();
    let mut table = &mut doc;
    for p in &parts[..parts.len() - 1] {
        table = table
            .entry(p.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()))
            .as_table_mut()
            .ok_or_else(|| {
                invalid(
                    format!("`{p}` is not a table"),
                    "a dotted key through tables",
                )
            })?;
    }
    table.insert(parts[parts.len() - 1].to_string(), parsed);
    let new_text =
        toml::to_string(&doc).map_err(|e| invalid(e.to_string(), "a serialisable scenario"))?;
    let scenario = Scenario::parse(&new_text, &base.path)?;
    Ok(LoadedScenario {
        path: base.path.clone(),
        scenario,
    })
}

/// Builds the plant for one variant of a study, on the thread that runs the variant.
pub type PlantFactory<'f, 'p> =
    dyn Fn(&LoadedScenario) -> Result<Box<dyn Plant + 'p>, RunError> + Sync + 'f;

/// Progress of the variant with the given index (into the variation's values), called from the
/// thread that runs it. `Break` stops that run; the study then starts no further variant.
pub type StudyProgress<'f> = dyn Fn(usize, Progress) -> ControlFlow<()> + Sync + 'f;

/// The outcome of a study: one report per value, and the figures side by side.
#[derive(Debug, Clone, Serialize)]
pub struct StudyReport {
    pub scenario: String,
    pub variation: Variation,
    pub runs: Vec<RunReport>,
    pub table: Table,
}

fn dir_name(key: &str, value: &str) -> String {
    let v: String = value
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '.' || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect();
    format!("{}={v}", key.rsplit('.').next().unwrap_or(key))
}

/// Run `base` once per value of `variation` (each in its own report directory under `out_dir`)
/// and tabulate every compared figure. The variants run in parallel (as many at once as the
/// current rayon pool has threads);
/// `make_plant` builds the plant for each. After an interruption the report holds the variants
/// before the first one that did not complete (that one included).
pub fn study(
    base: &LoadedScenario,
    variation: &Variation,
    out_dir: &Path,
    duration_scale: Option<f64>,
    make_plant: &PlantFactory<'_, '_>,
    progress: &StudyProgress<'_>,
) -> Result<StudyReport, StudyError> {
    // Validate every variant before running any.
    let variants: Vec<LoadedScenario> = variation
        .values
        .iter()
        .map(|v| vary(base, &variation.key, v))
        .collect::<Result<_, _>>()?;
    let outcomes = run_variants(
        variation,
        &variants,
        out_dir,
        duration_scale,
        make_plant,
        progress,
    );
    // In the order of the values: the first error, else the runs up to the first incomplete.
    let mut runs = Vec::new();
    for outcome in outcomes {
        let Some(r) = outcome else { break };
        let r = r?;
        let stop = !r.complete;
        runs.push(r);
        if stop {
            break;
        }
    }
    let mut header = vec!["quantity".to_string(), "unit".into(), "thesis".into()];
    header.extend(
        variation
            .values
            .iter()
            .take(runs.len())
            .map(|v| format!("{} = {v}", variation.key)),
    );
    let mut table = Table {
        name: "study".into(),
        header,
        rows: Vec::new(),
    };
    if let Some(first) = runs.first() {
        for (k, c) in first.comparisons.iter().enumerate() {
            let mut row = vec![c.quantity.clone(), c.unit.clone(), format!("{}", c.thesis)];
            for r in &runs {
                row.push(
                    r.comparisons
                        .get(k)
                        .filter(|x| x.quantity == c.quantity)
                        .map_or(String::new(), |x| format!("{:.4}", x.twin)),
                );
            }
            table.push(row)?;
        }
        // The physical results beside the thesis rows: a what-if changes them even where the
        // thesis has nothing to compare.
        let figures: Vec<Vec<report::KeyFigure>> = runs.iter().map(report::key_figures).collect();
        for (k, f) in figures[0].iter().enumerate() {
            let mut row = vec![f.quantity.clone(), f.unit.clone(), String::new()];
            for r in &figures {
                row.push(
                    r.get(k)
                        .filter(|x| x.quantity == f.quantity)
                        .map_or(String::new(), |x| format!("{:.4}", x.value)),
                );
            }
            table.push(row)?;
        }
    }
    let md = format!(
        "# Study: {} over {}\n\n{}",
        base.scenario.scenario.name,
        variation.key,
        table.to_markdown()
    );
    report::write_atomic(&out_dir.join("study.md"), md.as_bytes())?;
    report::write_atomic(&out_dir.join("study.csv"), table.to_csv().as_bytes())?;
    let out = StudyReport {
        scenario: base.scenario.scenario.name.clone(),
        variation: variation.clone(),
        runs,
        table,
    };
    report::write_json(&out_dir.join("study.json"), &out)?;
    Ok(out)
}

/// Every variant's run, in the order of the values (`None`: not started after a stop). As many
/// workers as the current rayon pool has threads each take the next variant and run it to the
/// end: with rayon's own tasks a worker waiting inside a run's parallel code would steal the
/// next variant and hold two twins at once.
fn run_variants(
    variation: &Variation,
    variants: &[LoadedScenario],
    out_dir: &Path,
    duration_scale: Option<f64>,
    make_plant: &PlantFactory<'_, '_>,
    progress: &StudyProgress<'_>,
) -> Vec<Option<Result<RunReport, StudyError>>> {
    let stopped = AtomicBool::new(false);
    let next = AtomicUsize::new(0);
    let outcomes: Mutex<Vec<Option<Result<RunReport, StudyError>>>> =
        Mutex::new((0..variants.len()).map(|_| None).collect());
    let run_one = |k: usize| {
        let opts = RunOptions {
            out_dir: Some(out_dir.join(dir_name(&variation.key, &variation.values[k]))),
            duration_scale,
        };
        let mut report = |p: Progress| {
            let flow = progress(k, p);
            if flow.is_break() {
                stopped.store(true, Ordering::SeqCst);
            }
            flow
        };
        let sc = &variants[k];
        let r = make_plant(sc)
            .map_err(StudyError::from)
            .and_then(|mut plant| {
                Ok(job::run_to_dir(
                    sc,
                    plant.as_mut(),
                    None,
                    &opts,
                    &mut report,
                )?)
            });
        if !matches!(&r, Ok(run) if run.complete) {
            stopped.store(true, Ordering::SeqCst);
        }
        r
    };
    let workers = rayon::current_num_threads().clamp(1, variants.len().max(1));
    std::thread::scope(|scope| {
        for _ in 0..workers {
            scope.spawn(|| {
                loop {
                    let k = next.fetch_add(1, Ordering::SeqCst);
                    if k >= variants.len() || stopped.load(Ordering::SeqCst) {
                        break;
                    }
                    let r = run_one(k);
                    // A poisoned lock only means another worker panicked (the scope re-raises it).
                    outcomes.lock().unwrap_or_else(|e| e.into_inner())[k] = Some(r);
                }
            });
        }
    });
    outcomes.into_inner().unwrap_or_else(|e| e.into_inner())
}

/// Default output folder of a study.
pub fn default_dir(base: &LoadedScenario, variation: &Variation) -> PathBuf {
    base.output_dir().join(format!(
        "study_{}",
        variation.key.rsplit('.').next().unwrap_or("key")
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn base() -> LoadedScenario {
        Scenario::load(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/design_forces.toml"))
            .unwrap()
    }

    #[test]
    fn variation_parses_key_and_values() {
        let v = Variation::parse("machine.overrides.platform_mass_kg=16.8, 2.4").unwrap();
        assert_eq!(v.key, "machine.overrides.platform_mass_kg");
        assert_eq!(v.values, vec!["16.8", "2.4"]);
        assert!(Variation::parse("nokey").is_err());
    }

    #[test]
    fn vary_sets_the_key_and_revalidates() {
        let b = base();
        let s = vary(&b, "machine.overrides.platform_mass_kg", "2.4").unwrap();
        assert_eq!(s.scenario.machine.overrides.platform_mass_kg, Some(2.4));
        // An invalid value is refused by the scenario's own validation, naming the key.
        let e = vary(&b, "machine.overrides.platform_mass_kg", "-1.0").unwrap_err();
        assert!(e.to_string().contains("platform_mass_kg"), "{e}");
        // A misspelt key is refused like any unknown key.
        assert!(vary(&b, "machine.overrides.platfrom_mass_kg", "2.4").is_err());
    }
}
