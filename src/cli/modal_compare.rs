//! `deltatwin modal --compare A,B,…` (issue 12 item 6): the linear model's mode tables of
//! several what-ifs side by side, each variant's modes paired to the first variant's by MAC on
//! the 12 rigid-body coordinates, with the thesis's stated predictions (digest §3) beside them.
//!
//! A variant is a `+`-joined set of the named what-ifs of [`deltatwin::study::whatif`], read as
//! the scenario's `[machine.overrides]` and applied by the runner's own code path
//! ([`deltatwin::sim::plant::apply_overrides`]) before the linear model is read from the twin.

use super::modal::{CommonArgs, build_variant};
use super::{CliError, CliResult, emit};
use deltatwin::linear::{Mode, modes};
use deltatwin::study::whatif::{self, PRESETS, WhatIf};
use deltatwin::thesis;
use serde::Serialize;

/// Pairs below this MAC are not the same motion (reported unpaired).
const MIN_MAC: f64 = 0.5;
/// Nor are pairs whose frequencies differ by more than this factor: a 12-coordinate shape can
/// match a local mode of a few hundred hertz by its rigid-body projection alone (seen: the
/// heavily damped 38.5 Hz pitch on the feet "paired" at MAC 0.86 with an 897 Hz carriage mode
/// of the anchored twin), and the what-ifs here move a mode by at most about × 2.2.
const MAX_RATIO: f64 = 3.0;

/// What a thesis prediction is compared with.
#[derive(Clone, Copy)]
enum Measure {
    /// The lowest mode.
    First,
    /// The lowest mode whose label starts with this.
    FirstLabelled(&'static str),
    /// The mean frequency shift of the paired modes, %.
    MeanShift,
}

/// The thesis's stated what-if predictions (digest §3, thesis 3.1): the variant (sorted parts),
/// the statement, its figure.
const PREDICTIONS: [(&[&str], &str, Option<f64>, Measure); 5] = [
    (
        &["anchored"],
        "bolting the base to the ground raised the first structure mode 25 -> 34 Hz (EMA)",
        Some(thesis::EMA_BOLTED_FIRST_MODE_HZ),
        Measure::First,
    ),
    (
        &["light-platform"],
        "after the lighter platform the first natural frequency of the moving parts is expected at 40 Hz",
        Some(thesis::WHATIF_LIGHT_PLATFORM_FIRST_MODE_HZ),
        Measure::FirstLabelled("platform"),
    ),
    (
        &["light-platform", "rails2"],
        "lightweight platform + stiffer ball-screw rails -> platform pitch mode 50 Hz (FEM)",
        Some(thesis::WHATIF_LIGHT_PLATFORM_STIFF_RAILS_PITCH_FEM_HZ),
        Measure::FirstLabelled("platform pitch"),
    ),
    (
        &["light-links"],
        "lightening links/cardan parts lowers frequencies (stiffness lost)",
        None,
        Measure::MeanShift,
    ),
    (
        &["screw2"],
        "ball-screw housing compliance is the main source of low stiffness",
        None,
        Measure::MeanShift,
    ),
];

fn mac(a: &[f64; 12], b: &[f64; 12]) -> f64 {
    let ab: f64 = a.iter().zip(b).map(|(x, y)| x * y).sum();
    let aa: f64 = a.iter().map(|x| x * x).sum();
    let bb: f64 = b.iter().map(|x| x * x).sum();
    ab * ab / (aa * bb).max(1e-300)
}

/// Greedy MAC pairing: the best remaining pair first; `pairs[i]` = (variant mode, MAC).
fn pair(reference: &[Mode], variant: &[Mode]) -> Vec<Option<(usize, f64)>> {
    let mut cand: Vec<(f64, usize, usize)> = reference
        .iter()
        .enumerate()
        .flat_map(|(i, r)| {
            variant
                .iter()
                .enumerate()
                .filter(move |(_, v)| {
                    let ratio = v.freq_hz / r.freq_hz;
                    (1.0 / MAX_RATIO..=MAX_RATIO).contains(&ratio)
                })
                .map(move |(j, v)| (mac(&r.shape, &v.shape), i, j))
        })
        .filter(|c| c.0 >= MIN_MAC)
        .collect();
    cand.sort_by(|p, q| q.0.total_cmp(&p.0).then(p.1.cmp(&q.1)).then(p.2.cmp(&q.2)));
    let mut out = vec![None; reference.len()];
    let mut used = vec![false; variant.len()];
    for (m, i, j) in cand {
        if out[i].is_none() && !used[j] {
            out[i] = Some((j, m));
            used[j] = true;
        }
    }
    out
}

#[derive(Serialize)]
pub(super) struct VariantModes {
    pub name: String,
    pub sets: Vec<&'static str>,
    pub modes: Vec<ModeBrief>,
}

#[derive(Serialize)]
pub(super) struct ModeBrief {
    pub freq_hz: f64,
    pub damping_ratio: f64,
    pub label: &'static str,
}

#[derive(Serialize)]
pub(super) struct Paired {
    pub freq_hz: f64,
    pub mac: f64,
    pub shift_pct: f64,
}

#[derive(Serialize)]
pub(super) struct Row {
    pub label: &'static str,
    pub freq_hz: f64,
    pub variants: Vec<Option<Paired>>,
}

#[derive(Serialize)]
pub(super) struct Prediction {
    pub variant: String,
    pub thesis: &'static str,
    pub thesis_hz: Option<f64>,
    pub twin: String,
    pub twin_hz: Option<f64>,
}

#[derive(Serialize)]
pub(super) struct Comparison {
    pub reference: String,
    /// The pose every variant is linearised about: the platform's offset from home, m.
    pub pose_offset_m: [f64; 3],
    pub min_mac: f64,
    pub max_ratio: f64,
    pub variants: Vec<VariantModes>,
    pub rows: Vec<Row>,
    pub predictions: Vec<Prediction>,
}

pub fn compare(c: &CommonArgs, list: &str) -> CliResult {
    let whatifs = whatif::parse_list(list, 2).map_err(CliError::input)?;
    let s = comparison(c, &whatifs)?;
    emit(c.json, &s, || text(&s))
}

/// The what-ifs' mode tables, paired to the first one's.
pub(super) fn comparison(c: &CommonArgs, whatifs: &[WhatIf]) -> Result<Comparison, CliError> {
    let mut all = Vec::new();
    for w in whatifs {
        let model = build_variant(c, &w.machine_overrides())?;
        // The reference's modes up to --max-freq-hz; a variant's up to MAX_RATIO times that,
        // so that a mode a variant moves above the limit is still paired.
        let limit = c.max_freq_hz * if all.is_empty() { 1.0 } else { MAX_RATIO };
        let ms = modes(&model, Some(limit)).map_err(CliError::internal)?;
        all.push((w.name.clone(), w.parts.clone(), ms));
    }
    let reference = &all[0].2;
    let pairs: Vec<Vec<Option<(usize, f64)>>> =
        all.iter().map(|(_, _, ms)| pair(reference, ms)).collect();
    let rows = reference
        .iter()
        .enumerate()
        .map(|(i, r)| Row {
            label: r.label.label,
            freq_hz: r.freq_hz,
            variants: all
                .iter()
                .zip(&pairs)
                .skip(1)
                .map(|((_, _, ms), p)| {
                    p[i].map(|(j, mac)| Paired {
                        freq_hz: ms[j].freq_hz,
                        mac,
                        shift_pct: 100.0 * (ms[j].freq_hz / r.freq_hz - 1.0),
                    })
                })
                .collect(),
        })
        .collect::<Vec<Row>>();
    let predictions = predictions(&all, &rows);
    let s = Comparison {
        reference: all[0].0.clone(),
        pose_offset_m: super::modal::pose_offset_m(c)?,
        min_mac: MIN_MAC,
        max_ratio: MAX_RATIO,
        variants: all
            .iter()
            .map(|(name, parts, ms)| VariantModes {
                name: name.clone(),
                sets: parts.iter().map(|&p| PRESETS[p].sets).collect(),
                modes: ms
                    .iter()
                    .map(|m| ModeBrief {
                        freq_hz: m.freq_hz,
                        damping_ratio: m.damping_ratio,
                        label: m.label.label,
                    })
                    .collect(),
            })
            .collect(),
        rows,
        predictions,
    };
    Ok(s)
}

fn predictions(all: &[(String, Vec<usize>, Vec<Mode>)], rows: &[Row]) -> Vec<Prediction> {
    let mut out = Vec::new();
    for (k, (name, parts, ms)) in all.iter().enumerate() {
        let names: Vec<&str> = parts.iter().map(|&p| PRESETS[p].name).collect();
        for (key, statement, hz, measure) in PREDICTIONS {
            let mut key_sorted: Vec<&str> = key.to_vec();
            key_sorted.sort_by_key(|n| PRESETS.iter().position(|v| v.name == *n));
            if key_sorted != names {
                continue;
            }
            let (twin, twin_hz) = match measure {
                Measure::First => ms.first().map_or(("no mode".into(), None), |m| {
                    let structure = ms.iter().any(|m| m.label.label.starts_with("structure"));
                    let note = if structure {
                        ""
                    } else {
                        "; the anchored twin's base is the ground: no structure mode is left"
                    };
                    let t = format!("first mode {:.2} Hz ({}){note}", m.freq_hz, m.label.label);
                    (t, Some(m.freq_hz))
                }),
                Measure::FirstLabelled(l) => ms
                    .iter()
                    .find(|m| m.label.label.starts_with(l))
                    .map_or((format!("no `{l}` mode"), None), |m| {
                        (
                            format!("{:.2} Hz ({})", m.freq_hz, m.label.label),
                            Some(m.freq_hz),
                        )
                    }),
                Measure::MeanShift if k > 0 => {
                    let shifts: Vec<f64> = rows
                        .iter()
                        .filter_map(|r| r.variants[k - 1].as_ref().map(|p| p.shift_pct))
                        .collect();
                    let mean = shifts.iter().sum::<f64>() / shifts.len().max(1) as f64;
                    let (lo, hi) = shifts
                        .iter()
                        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &s| {
                            (a.min(s), b.max(s))
                        });
                    (
                        format!(
                            "paired modes shift {mean:+.1} % on average ({lo:+.1} to {hi:+.1} %)"
                        ),
                        None,
                    )
                }
                Measure::MeanShift => ("the reference itself".into(), None),
            };
            out.push(Prediction {
                variant: name.clone(),
                thesis: statement,
                thesis_hz: hz,
                twin,
                twin_hz,
            });
        }
    }
    out
}

pub(super) fn text(s: &Comparison) -> String {
    let mut out = format!(
        "linear model about the pose {:?} m from home, modes paired to `{}` by MAC on the 12 rigid-body coordinates (unpaired: MAC below {} or frequency ratio beyond {}):\n",
        s.pose_offset_m, s.reference, s.min_mac, s.max_ratio
    );
    out += &format!("  {:<34} {:>8}", "mode", s.reference);
    for v in s.variants.iter().skip(1) {
        out += &format!(" {:>22}", v.name);
    }
    out += "\n";
    for r in &s.rows {
        out += &format!("  {:<34} {:>8.2}", r.label, r.freq_hz);
        for p in &r.variants {
            out += &match p {
                Some(p) => format!(" {:>8.2} {:>+6.1}% {:.2}", p.freq_hz, p.shift_pct, p.mac),
                None => format!(" {:>22}", "—"),
            };
        }
        out += "\n";
    }
    out += "variants:\n";
    for v in &s.variants {
        out += &format!("  {}: {}\n", v.name, v.sets.join("; "));
    }
    out += "thesis predictions vs the linear twin:\n";
    for p in &s.predictions {
        out += &format!(
            "  {}: thesis: {}{} | twin: {}\n",
            p.variant,
            p.thesis,
            p.thesis_hz.map_or(String::new(), |h| format!(" [{h} Hz]")),
            p.twin
        );
    }
    out
}
