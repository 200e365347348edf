//! The study's plan: a manifest of variants (each one's overrides, seed and scenario hash),
//! deterministic from its inputs — a full-factorial grid of `--vary` values, or a Latin
//! hypercube / Monte Carlo sample of relative spreads around the nominal values (the Monte
//! Carlo of thesis 4.4, applied to the machine).
//!
//! The manifest (`manifest.json`) carries the SHA-256 of the scenario file and of the model files
//! it names, and a digest of its own content: a hand-edited manifest, or a scenario or model
//! changed since the plan, is refused before anything runs or merges.

use super::StudyError;
use super::variation::{self, Override, PARAMETER_PREFIX, Variation, toml_float};
use crate::limits::{Limit, read_text};
use crate::model::named::ModelSource;
use crate::scenario::{LoadedScenario, PlantKind, Scenario};
use rand::RngExt;
use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};

/// The manifest's format tag; a manifest of another format is refused.
pub const FORMAT: &str = "deltatwin-study/1";
/// The column a named design's variants are listed by (their what-if names).
pub const WHATIF_KEY: &str = "whatif";

/// The manifest's file name inside the study directory.
pub const MANIFEST_FILE: &str = "manifest.json";

/// How the variants are drawn.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Design {
    /// Every combination of the values (the first key varies slowest).
    Grid { vary: Vec<Variation> },
    /// Named what-ifs ([`super::whatif`]), each its own set of overrides, in the given order.
    Named { whatif: Vec<NamedVariant> },
    /// `samples` variants; each spread key uniform within nominal × (1 ± rel).
    Sampled {
        method: Sampling,
        samples: usize,
        /// Seed of the sampling (and of the variants' scenario seeds with `reseed`).
        seed: u64,
        spread: Vec<Spread>,
        /// Each variant gets its own excitation seed (else all keep the scenario's, so that the
        /// variants differ by their parameters only: common random numbers).
        reseed: bool,
    },
}

/// The sampling of a sampled design.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum Sampling {
    /// Latin hypercube: each key's range cut in `samples` equal strata, one sample per stratum.
    LatinHypercube,
    /// Independent uniform draws.
    MonteCarlo,
}

/// One spread key: uniform within nominal × (1 ± rel).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Spread {
    pub key: String,
    /// The key's value in the scenario, else in the model file, else 1 for a `_factor` key.
    pub nominal: f64,
    /// Relative half-width, 0 < rel < 1.
    pub rel: f64,
}

/// What the user asks to spread: `KEY=REL`.
#[derive(Debug, Clone, PartialEq)]
pub struct SpreadSpec {
    pub key: String,
    pub rel: f64,
}

impl SpreadSpec {
    /// Parse `KEY=REL` (0 < REL < 1, e.g. `0.2` for ±20 %).
    pub fn parse(spec: &str) -> Result<Self, StudyError> {
        let bad = || StudyError::SpreadSpec {
            spec: spec.to_string(),
        };
        let (key, rel) = spec.split_once('=').ok_or_else(bad)?;
        let rel: f64 = rel.trim().parse().map_err(|_| bad())?;
        if key.trim().is_empty() || !(rel > 0.0 && rel < 1.0) {
            return Err(bad());
        }
        Ok(Self {
            key: key.trim().to_string(),
            rel,
        })
    }
}

/// Settings every variant runs with (they change the results, so they are part of the plan).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunSettings {
    /// Every duration scaled, 0 < F ≤ 1.
    pub duration_scale: Option<f64>,
    /// The simulator of every variant (else the scenario's `machine.plant`).
    pub plant: Option<PlantKind>,
}

/// The base scenario and the files its results depend on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioRef {
    /// Absolute path of the scenario file (on a cluster: on the shared file system).
    pub path: PathBuf,
    pub name: String,
    pub sha256: String,
    /// SHA-256 over the model's parameter file and its URDF.
    pub model_sha256: String,
}

/// One variant of the study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Variant {
    /// `v0000`, `v0001`, …: its result directory under `variants/`.
    pub id: String,
    pub overrides: Vec<Override>,
    /// The excitation seed it runs with.
    pub seed: u64,
    /// SHA-256 of the variant's scenario text (the base with the overrides in place).
    pub scenario_sha256: String,
}

/// The manifest of a study (`manifest.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    pub format: String,
    /// The deltatwin version that planned it (results of another version are refused).
    pub deltatwin_version: String,
    pub scenario: ScenarioRef,
    pub design: Design,
    pub settings: RunSettings,
    pub variants: Vec<Variant>,
    /// SHA-256 of the manifest's JSON with this field empty.
    pub digest: String,
}

/// Lower-case hex SHA-256 of `bytes`.
pub fn sha256_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// SHA-256 over every file the scenario's results depend on beyond itself: the model's
/// parameter file and URDF, and a foot-ankle payload's parameter file.
fn model_sha256(base: &LoadedScenario) -> Result<String, StudyError> {
    let source = ModelSource::read(base.resolve(&base.scenario.machine.model))?;
    let mut files = vec![source.params_path.clone(), source.urdf_path.clone()];
    if let crate::scenario::Payload::TwoFeet { params, .. } = &base.scenario.payload {
        files.push(base.resolve(params));
    }
    let mut all = Vec::new();
    for p in &files {
        all.extend(read_text(p, Limit::UrdfBytes, "model file")?.into_bytes());
        all.push(0);
    }
    Ok(sha256_hex(&all))
}

/// The scenario reference of `base` as it is on disk now.
pub fn scenario_ref(base: &LoadedScenario) -> Result<ScenarioRef, StudyError> {
    let path = std::path::absolute(&base.path).map_err(|source| StudyError::Io {
        path: base.path.clone(),
        source,
    })?;
    let text = read_text(&path, Limit::TomlBytes, "scenario file")?;
    Ok(ScenarioRef {
        path,
        name: base.scenario.scenario.name.clone(),
        sha256: sha256_hex(text.as_bytes()),
        model_sha256: model_sha256(base)?,
    })
}

/// Every combination of the grid's values, the first key slowest.
fn grid_overrides(vary: &[Variation]) -> Vec<Vec<Override>> {
    let mut out: Vec<Vec<Override>> = vec![Vec::new()];
    for v in vary {
        out = out
            .into_iter()
            .flat_map(|prefix| {
                v.values.iter().map(move |value| {
                    let mut o = prefix.clone();
                    o.push(Override {
                        key: v.key.clone(),
                        value: value.clone(),
                    });
                    o
                })
            })
            .collect();
    }
    out
}

/// Unit-interval coordinates `u[i][j]` of `n` samples in `dims` dimensions.
fn unit_samples(method: Sampling, n: usize, dims: usize, rng: &mut ChaCha8Rng) -> Vec<Vec<f64>> {
    let mut u = vec![vec![0.0; dims]; n];
    for j in 0..dims {
        match method {
            Sampling::MonteCarlo => u.iter_mut().for_each(|row| row[j] = rng.random::<f64>()),
            Sampling::LatinHypercube => {
                let mut strata: Vec<usize> = (0..n).collect();
                strata.shuffle(rng);
                for (row, s) in u.iter_mut().zip(strata) {
                    row[j] = (s as f64 + rng.random::<f64>()) / n as f64;
                }
            }
        }
    }
    u
}

/// The nominal value of a spread key (see [`Spread::nominal`]).
fn nominal(base: &LoadedScenario, key: &str) -> Result<f64, StudyError> {
    if let Some(v) = variation::scenario_number(base, key) {
        return Ok(v);
    }
    if let Some(param) = key.strip_prefix(PARAMETER_PREFIX) {
        let source = ModelSource::read(base.resolve(&base.scenario.machine.model))?;
        return Ok(source.get(param)?);
    }
    if key.ends_with("_factor") {
        return Ok(1.0);
    }
    Err(StudyError::NoNominal {
        key: key.to_string(),
    })
}

/// A named what-if of a [`Design::Named`]: its name and the overrides it sets.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NamedVariant {
    pub name: String,
    pub overrides: Vec<Override>,
}

/// What the user asks for: a grid, a sample, or named what-ifs.
#[derive(Debug, Clone, PartialEq)]
pub enum DesignRequest {
    Grid(Vec<Variation>),
    Named(Vec<NamedVariant>),
    Sampled {
        method: Sampling,
        samples: usize,
        seed: u64,
        spread: Vec<SpreadSpec>,
        reseed: bool,
    },
}

/// One drawn variant: its overrides and its excitation seed.
type Drawn = (Vec<Override>, u64);

/// Each variant's overrides and seed, from the design.
fn draw(
    base: &LoadedScenario,
    request: &DesignRequest,
) -> Result<(Design, Vec<Drawn>), StudyError> {
    let seed0 = base.scenario.scenario.seed;
    let keys: Vec<&str> = match request {
        DesignRequest::Grid(vary) => vary.iter().map(|v| v.key.as_str()).collect(),
        // A what-if sets several keys, and what-ifs share keys: none is "given twice".
        DesignRequest::Named(_) => Vec::new(),
        DesignRequest::Sampled { spread, .. } => spread.iter().map(|s| s.key.as_str()).collect(),
    };
    // A key given twice would be set twice, the last value winning, and labelled by the first.
    for (i, k) in keys.iter().enumerate() {
        if keys[..i].contains(k) {
            return Err(StudyError::DuplicateKey { key: k.to_string() });
        }
    }
    match request {
        DesignRequest::Grid(vary) => {
            let count: f64 = vary.iter().map(|v| v.values.len() as f64).product();
            Limit::Sets.check("--vary", "the grid", count, "variants")?;
            let rows = grid_overrides(vary);
            let design = Design::Grid { vary: vary.clone() };
            Ok((design, rows.into_iter().map(|o| (o, seed0)).collect()))
        }
        DesignRequest::Named(whatif) => {
            Limit::Sets.check("--whatif", "the list", whatif.len() as f64, "variants")?;
            let rows = whatif
                .iter()
                .map(|w| (w.overrides.clone(), seed0))
                .collect();
            let design = Design::Named {
                whatif: whatif.clone(),
            };
            Ok((design, rows))
        }
        DesignRequest::Sampled {
            method,
            samples,
            seed,
            spread,
            reseed,
        } => {
            Limit::Sets.check("--sample", samples, *samples as f64, "variants")?;
            if *samples == 0 || spread.is_empty() {
                return Err(StudyError::EmptyDesign);
            }
            let spread: Vec<Spread> = spread
                .iter()
                .map(|s| {
                    Ok(Spread {
                        key: s.key.clone(),
                        nominal: nominal(base, &s.key)?,
                        rel: s.rel,
                    })
                })
                .collect::<Result<_, StudyError>>()?;
            let mut rng = ChaCha8Rng::seed_from_u64(*seed);
            let u = unit_samples(*method, *samples, spread.len(), &mut rng);
            let rows = u
                .iter()
                .map(|row| {
                    let o = spread
                        .iter()
                        .zip(row)
                        .map(|(s, &u)| Override {
                            key: s.key.clone(),
                            value: toml_float(s.nominal * (1.0 + s.rel * (2.0 * u - 1.0))),
                        })
                        .collect();
                    // Drawn after the parameters, so that `reseed` leaves them unchanged.
                    (
                        o,
                        if *reseed {
                            rng.random::<u64>() >> 1
                        } else {
                            seed0
                        },
                    )
                })
                .collect();
            let design = Design::Sampled {
                method: *method,
                samples: *samples,
                seed: *seed,
                spread,
                reseed: *reseed,
            };
            Ok((design, rows))
        }
    }
}

/// Plan a study of `base`: every variant drawn, its scenario built and validated (a bad value is
/// refused before anything runs), and the manifest sealed with its digest.
pub fn plan(
    base: &LoadedScenario,
    request: &DesignRequest,
    settings: RunSettings,
) -> Result<Manifest, StudyError> {
    let (design, rows) = draw(base, request)?;
    if rows.is_empty() {
        return Err(StudyError::EmptyDesign);
    }
    let width = (rows.len() - 1).to_string().len().max(4);
    let variants = rows
        .into_iter()
        .enumerate()
        .map(|(k, (mut overrides, seed))| {
            if seed != base.scenario.scenario.seed {
                overrides.push(Override {
                    key: "scenario.seed".into(),
                    value: seed.to_string(),
                });
            }
            let (sc, text) = variation::apply(base, &overrides)?;
            // The seed it runs with, also when a grid varies `scenario.seed` itself.
            let seed = sc.scenario.scenario.seed;
            // Parameter-file values are checked by building the machine (the model's ranges):
            // a value out of range is refused now, not in every task of a job array.
            if !sc.scenario.machine.parameters.is_empty() {
                crate::job::scenario_machine(&sc)?;
            }
            check_settings(sc, settings)?;
            Ok(Variant {
                id: format!("v{k:0width$}"),
                overrides,
                seed,
                scenario_sha256: sha256_hex(text.as_bytes()),
            })
        })
        .collect::<Result<Vec<_>, StudyError>>()?;
    let mut manifest = Manifest {
        format: FORMAT.into(),
        deltatwin_version: env!("CARGO_PKG_VERSION").into(),
        scenario: scenario_ref(base)?,
        design,
        settings,
        variants,
        digest: String::new(),
    };
    manifest.digest = manifest.content_digest();
    Ok(manifest)
}

/// The variant's scenario with the study's settings applied (a plant the variant cannot run
/// on, or a scale out of range, is the scenario's own error).
pub fn check_settings(
    sc: LoadedScenario,
    settings: RunSettings,
) -> Result<LoadedScenario, StudyError> {
    if let Some(f) = settings.duration_scale
        && !(f > 0.0 && f <= 1.0)
    {
        return Err(StudyError::DurationScale { found: f });
    }
    Ok(match settings.plant {
        Some(p) => sc.with_plant(p)?,
        None => sc,
    })
}

mod manifest;
