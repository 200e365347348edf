//! The study's report, from the manifest and the variants' results only (never from a run in
//! memory), so that a study run locally and one run as shards on a cluster give the same bytes:
//! `study.md`, `study.csv` (quantities × variants), `variants.csv` (one row per variant: its
//! keys and every quantity), `study.json` and `study.png` (the figures side by side; for a
//! sampled study their distributions and sensitivities).

use super::StudyError;
use super::plan::{Design, Manifest};
use super::shard::{self, ResultRow, ResultState};
use super::stats::{self, Distribution};
use crate::report::{self, Table};
use serde::Serialize;
use std::path::Path;

/// One variant in the report.
#[derive(Debug, Clone, Serialize)]
pub struct VariantRow {
    pub id: String,
    /// The value of each of the study's keys (as planned, TOML text).
    pub values: Vec<String>,
    pub seed: u64,
    /// `None` for a variant missing from a partial merge.
    pub rows: Option<Vec<ResultRow>>,
}

/// A quantity's distribution and sensitivities (sampled studies).
#[derive(Debug, Clone, Serialize)]
pub struct QuantityStats {
    pub quantity: String,
    pub unit: String,
    pub thesis: Option<f64>,
    pub distribution: Distribution,
    /// Spearman's ρ per key (`None`: the quantity or the key did not vary).
    pub spearman: Vec<Option<f64>>,
    /// Standardised regression coefficients per key and the fit's R².
    pub src: Option<(Vec<f64>, f64)>,
}

/// The merged report of a study (`study.json`).
#[derive(Debug, Clone, Serialize)]
pub struct StudyReport {
    pub scenario: String,
    pub manifest_digest: String,
    pub design: Design,
    pub keys: Vec<String>,
    pub variants: Vec<VariantRow>,
    /// Ids of the variants without a result (a `--partial` merge).
    pub missing: Vec<String>,
    /// Quantities × variants.
    pub table: Table,
    /// Sampled studies: each quantity that varied.
    pub stats: Vec<QuantityStats>,
}

impl StudyReport {
    /// True when every planned variant has its result.
    pub fn complete(&self) -> bool {
        self.missing.is_empty()
    }
}

/// Every quantity seen, by (quantity, unit), in first-seen order, with its thesis value.
fn quantities(variants: &[VariantRow]) -> Vec<(String, String, Option<f64>)> {
    let mut out: Vec<(String, String, Option<f64>)> = Vec::new();
    for row in variants.iter().filter_map(|v| v.rows.as_ref()).flatten() {
        if !out
            .iter()
            .any(|(q, u, _)| *q == row.quantity && *u == row.unit)
        {
            out.push((row.quantity.clone(), row.unit.clone(), row.thesis));
        }
    }
    out
}

fn value_of(v: &VariantRow, quantity: &str, unit: &str) -> Option<f64> {
    v.rows
        .as_ref()?
        .iter()
        .find(|r| r.quantity == quantity && r.unit == unit)?
        .value
}

/// Four significant digits, for the Markdown tables (the CSV and JSON keep every digit).
pub fn sig4(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let mag = v.abs().log10().floor();
    if (-3.0..6.0).contains(&mag) {
        format!("{v:.prec$}", prec = (3.0 - mag).max(0.0) as usize)
    } else {
        format!("{v:.3e}")
    }
}

fn opt(v: Option<f64>, f: impl Fn(f64) -> String) -> String {
    v.map(f).unwrap_or_default()
}

/// Read every variant's result and build the report; without `partial`, a missing result is an
/// error naming the variants.
pub fn collect(dir: &Path, manifest: &Manifest, partial: bool) -> Result<StudyReport, StudyError> {
    let keys = manifest.keys();
    let mut variants = Vec::new();
    let mut missing = Vec::new();
    for (k, v) in manifest.variants.iter().enumerate() {
        let rows = match shard::read_result(dir, manifest, k)? {
            ResultState::Complete(r) => Some(r.rows),
            ResultState::Missing => {
                missing.push(v.id.clone());
                None
            }
            ResultState::Foreign(problem) => {
                return Err(StudyError::ForeignResult {
                    path: shard::result_path(dir, &v.id),
                    problem,
                });
            }
        };
        let values = keys.iter().map(|key| manifest.key_value(k, key)).collect();
        variants.push(VariantRow {
            id: v.id.clone(),
            values,
            seed: v.seed,
            rows,
        });
    }
    if !missing.is_empty() && !partial {
        return Err(StudyError::Incomplete {
            dir: dir.to_path_buf(),
            missing: missing.len(),
            of: manifest.variants.len(),
            ids: missing
                .iter()
                .take(20)
                .cloned()
                .collect::<Vec<_>>()
                .join(", "),
        });
    }
    let table = wide_table(&variants)?;
    let stats = match manifest.design {
        Design::Sampled { .. } => sampled_stats(manifest, &variants),
        Design::Grid { .. } | Design::Named { .. } => Vec::new(),
    };
    Ok(StudyReport {
        scenario: manifest.scenario.name.clone(),
        manifest_digest: manifest.digest.clone(),
        design: manifest.design.clone(),
        keys,
        variants,
        missing,
        table,
        stats,
    })
}

/// Quantities × variants (the variants with a result).
fn wide_table(variants: &[VariantRow]) -> Result<Table, StudyError> {
    let present: Vec<&VariantRow> = variants.iter().filter(|v| v.rows.is_some()).collect();
    let mut header = vec!["quantity".to_string(), "unit".into(), "thesis".into()];
    header.extend(present.iter().map(|v| v.id.clone()));
    let mut table = Table {
        name: "study".into(),
        header,
        rows: Vec::new(),
    };
    for (q, u, thesis) in quantities(variants) {
        let mut row = vec![q.clone(), u.clone(), opt(thesis, |t| format!("{t}"))];
        row.extend(
            present
                .iter()
                .map(|v| opt(value_of(v, &q, &u), |x| format!("{x}"))),
        );
        table.push(row)?;
    }
    Ok(table)
}

/// The spread keys' values of each variant, as numbers (rows = variants with a result).
fn key_values(variants: &[VariantRow]) -> Vec<Vec<f64>> {
    variants
        .iter()
        .filter(|v| v.rows.is_some())
        .map(|v| {
            v.values
                .iter()
                .map(|s| s.parse().unwrap_or(f64::NAN))
                .collect()
        })
        .collect()
}

fn sampled_stats(manifest: &Manifest, variants: &[VariantRow]) -> Vec<QuantityStats> {
    let x_all = key_values(variants);
    let present: Vec<&VariantRow> = variants.iter().filter(|v| v.rows.is_some()).collect();
    let mut out = Vec::new();
    for (q, u, thesis) in quantities(variants) {
        // The variants that gave this quantity a finite value.
        let (x, y): (Vec<Vec<f64>>, Vec<f64>) = present
            .iter()
            .zip(&x_all)
            .filter_map(|(v, x)| value_of(v, &q, &u).map(|y| (x.clone(), y)))
            .unzip();
        let Some(distribution) = stats::distribution(&y) else {
            continue;
        };
        // The same value in every variant (its mean may still differ from it by rounding).
        if distribution.min == distribution.max {
            continue;
        }
        let spearman = (0..manifest.keys().len())
            .map(|j| {
                let xj: Vec<f64> = x.iter().map(|row| row[j]).collect();
                stats::spearman(&xj, &y)
            })
            .collect();
        out.push(QuantityStats {
            quantity: q,
            unit: u,
            thesis,
            distribution,
            spearman,
            src: stats::src(&x, &y),
        });
    }
    out
}

/// Write the report's files into `dir`.
pub fn write(dir: &Path, manifest: &Manifest, r: &StudyReport) -> Result<(), StudyError> {
    report::write_atomic(&dir.join("study.md"), markdown(manifest, r).as_bytes())?;
    report::write_atomic(&dir.join("study.csv"), r.table.to_csv().as_bytes())?;
    report::write_atomic(
        &dir.join("variants.csv"),
        variants_table(r)?.to_csv().as_bytes(),
    )?;
    report::write_json(&dir.join("study.json"), r)?;
    let png = super::figures::sheet(r)
        .map(|s| report::plot::render_sheet_png(&s))
        .transpose()?;
    let png_path = dir.join("study.png");
    match png {
        Some(bytes) => report::write_atomic(&png_path, &bytes)?,
        // No result to draw: an older merge's figure must not stand for this one.
        None if png_path.exists() => {
            std::fs::remove_file(&png_path).map_err(|source| StudyError::Io {
                path: png_path.clone(),
                source,
            })?
        }
        None => {}
    }
    Ok(())
}

/// One row per variant: its keys, seed and every quantity.
fn variants_table(r: &StudyReport) -> Result<Table, StudyError> {
    let qs = quantities(&r.variants);
    let mut header = vec!["id".to_string()];
    header.extend(r.keys.iter().cloned());
    header.push("seed".into());
    header.extend(qs.iter().map(|(q, u, _)| {
        if u.is_empty() {
            q.clone()
        } else {
            format!("{q} [{u}]")
        }
    }));
    let mut t = Table {
        name: "variants".into(),
        header,
        rows: Vec::new(),
    };
    for v in &r.variants {
        let mut row = vec![v.id.clone()];
        row.extend(v.values.iter().cloned());
        row.push(v.seed.to_string());
        row.extend(
            qs.iter()
                .map(|(q, u, _)| opt(value_of(v, q, u), |x| format!("{x}"))),
        );
        t.push(row)?;
    }
    Ok(t)
}

fn design_line(manifest: &Manifest) -> String {
    match &manifest.design {
        Design::Grid { vary } => format!(
            "Full-factorial grid of {} variants over {}.",
            manifest.variants.len(),
            vary.iter()
                .map(|v| format!("`{}` ∈ {{{}}}", v.key, v.values.join(", ")))
                .collect::<Vec<_>>()
                .join(" × ")
        ),
        Design::Named { whatif } => format!(
            "{} named what-ifs: {}.",
            whatif.len(),
            whatif
                .iter()
                .map(|w| {
                    let sets: Vec<String> = w
                        .overrides
                        .iter()
                        .map(|o| format!("`{}` = {}", o.key, o.value))
                        .collect();
                    if sets.is_empty() {
                        format!("`{}` (no override)", w.name)
                    } else {
                        format!("`{}` ({})", w.name, sets.join(", "))
                    }
                })
                .collect::<Vec<_>>()
                .join("; ")
        ),
        Design::Sampled {
            method,
            samples,
            seed,
            spread,
            reseed,
        } => format!(
            "{samples} variants, {} sampling (seed {seed}) of {}; excitation seed {}.",
            match method {
                super::plan::Sampling::LatinHypercube => "Latin-hypercube",
                super::plan::Sampling::MonteCarlo => "Monte Carlo",
            },
            spread
                .iter()
                .map(|s| format!("`{}` = {} × (1 ± {})", s.key, sig4(s.nominal), s.rel))
                .collect::<Vec<_>>()
                .join(", "),
            if *reseed {
                "drawn per variant"
            } else {
                "common to all variants"
            }
        ),
    }
}

/// The Markdown report.
fn markdown(manifest: &Manifest, r: &StudyReport) -> String {
    let mut md = format!(
        "# Study: {}\n\n{}\n\nScenario `{}` (SHA-256 {}), manifest digest {}.\n\n",
        r.scenario,
        design_line(manifest),
        manifest.scenario.path.display(),
        manifest.scenario.sha256.get(..16).unwrap_or_default(),
        r.manifest_digest.get(..16).unwrap_or_default(),
    );
    if !r.missing.is_empty() {
        md += &format!(
            "**Partial merge: {} of {} variants have no result** ({}).\n\n",
            r.missing.len(),
            manifest.variants.len(),
            r.missing.join(", ")
        );
    }
    md += &markdown_tables(r);
    md
}

/// The tables wide enough to read: the variants and the quantities side by side up to
/// `MAX_COLUMNS` variants; for a sampled study, the distributions and sensitivities.
fn markdown_tables(r: &StudyReport) -> String {
    const MAX_COLUMNS: usize = 16;
    let mut md = String::new();
    let present = r.table.header.len() - 3;
    if r.stats.is_empty() || present <= MAX_COLUMNS {
        if present <= MAX_COLUMNS {
            let mut ids = Table::new("ids", &["variant"]);
            ids.header.extend(r.keys.iter().cloned());
            ids.header.push("seed".into());
            for v in &r.variants {
                let mut row = vec![v.id.clone()];
                row.extend(v.values.iter().cloned());
                row.push(v.seed.to_string());
                ids.rows.push(row);
            }
            md += &format!("## Variants\n\n{}\n", ids.to_markdown());
            let mut t = r.table.clone();
            for row in &mut t.rows {
                for cell in row.iter_mut().skip(2) {
                    if let Ok(v) = cell.parse::<f64>() {
                        *cell = sig4(v);
                    }
                }
            }
            md += &format!("## Results\n\n{}\n", t.to_markdown());
        } else {
            md += &format!(
                "## Results\n\n{present} variants: too many columns to read here; `study.csv` has \
                 every quantity × variant, `variants.csv` one row per variant.\n\n"
            );
        }
    }
    if !r.stats.is_empty() {
        md += &stats_markdown(r);
    }
    md
}

fn stats_markdown(r: &StudyReport) -> String {
    let mut dist = Table::new(
        "distribution",
        &[
            "quantity", "unit", "thesis", "n", "mean", "std", "min", "p05", "median", "p95", "max",
        ],
    );
    let mut sens_header = vec!["quantity".to_string()];
    sens_header.extend(r.keys.iter().map(|k| format!("ρ {k}")));
    sens_header.extend(r.keys.iter().map(|k| format!("SRC {k}")));
    sens_header.push("R²".into());
    let mut sens = Table {
        name: "sensitivity".into(),
        header: sens_header,
        rows: Vec::new(),
    };
    for s in &r.stats {
        let d = &s.distribution;
        dist.rows.push(vec![
            s.quantity.clone(),
            s.unit.clone(),
            opt(s.thesis, sig4),
            d.n.to_string(),
            sig4(d.mean),
            sig4(d.std),
            sig4(d.min),
            sig4(d.p05),
            sig4(d.median),
            sig4(d.p95),
            sig4(d.max),
        ]);
        let mut row = vec![s.quantity.clone()];
        row.extend(s.spearman.iter().map(|v| opt(*v, |x| format!("{x:.3}"))));
        match &s.src {
            Some((beta, r2)) => {
                row.extend(beta.iter().map(|b| format!("{b:.3}")));
                row.push(format!("{r2:.3}"));
            }
            None => row.extend(std::iter::repeat_n(String::new(), r.keys.len() + 1)),
        }
        sens.rows.push(row);
    }
    format!(
        "## Distributions over the variants\n\n{}\n## Sensitivities\n\nSpearman's rank \
         correlation ρ of each quantity with each key, and the standardised regression \
         coefficients (SRC) of a linear fit with its R² (the SRCs rank the keys when R² is near \
         1).\n\n{}\n",
        dist.to_markdown(),
        sens.to_markdown()
    )
}

/// Merge the study in `dir`: read the manifest and every result, write the report.
pub fn merge(dir: &Path, partial: bool) -> Result<StudyReport, StudyError> {
    let manifest = Manifest::load(dir)?;
    let r = collect(dir, &manifest, partial)?;
    write(dir, &manifest, &r)?;
    Ok(r)
}
