//! `study.png`: the study's figures side by side. A grid: a quantity measured at several
//! frequencies (a stepped sine's gains, an FRF, the sines' edge differences) is one panel with
//! one curve per variant over frequency; any other quantity one bar per variant, the thesis value
//! beside it. A sampled study: each
//! quantity's histogram over the variants, and Spearman's ρ of the main quantities with each key
//! (the quantities ranked by how much of their variance the keys explain).

use super::merge::StudyReport;
use crate::report::plot::{BarGroup, BarPanel, Cell, Panel, Series, Sheet};

/// Panels on the sheet at most (the thesis comparisons first, then the physical figures).
const MAX_PANELS: usize = 9;
/// Histogram bins of a sampled study.
const BINS: usize = 10;

/// The sheet of figures; `None` when no variant has a result.
pub fn sheet(r: &StudyReport) -> Option<Sheet> {
    let cells = if r.stats.is_empty() {
        grid_cells(r)
    } else {
        sampled_cells(r)
    };
    if cells.is_empty() {
        return None;
    }
    let cols = cells.len().clamp(1, 3);
    let rows = cells.len().div_ceil(cols);
    Some(Sheet {
        title: format!("Study: {}", r.scenario),
        rows,
        cols,
        cells,
        width_px: 520 * cols as u32,
        height_px: 60 + 340 * rows as u32,
    })
}

fn label(quantity: &str, unit: &str) -> String {
    if unit.is_empty() {
        quantity.to_string()
    } else {
        format!("{quantity} [{unit}]")
    }
}

/// `(name without the frequency, frequency)` of a quantity named `… at F Hz …` (the
/// per-frequency figures of sines, stepped sines and FRFs: `platform RMS x at 20 Hz`,
/// `edge X_y+ (x at 20 Hz)`, `|H1| z at 5 Hz`).
pub fn split_frequency(quantity: &str) -> Option<(String, f64)> {
    let i = quantity.find(" at ")?;
    let rest = &quantity[i + 4..];
    let end = rest.find(" Hz")?;
    let f: f64 = rest[..end].parse().ok()?;
    Some((format!("{}{}", &quantity[..i], &rest[end + 3..]), f))
}

/// A legend label per variant: its id and its keys' values (`v0001: platform_mass_kg=2.4`).
fn variant_labels(r: &StudyReport) -> Vec<String> {
    r.variants
        .iter()
        .filter(|v| v.rows.is_some())
        .map(|v| {
            let kv: Vec<String> = r
                .keys
                .iter()
                .zip(&v.values)
                .map(|(k, x)| format!("{}={x}", k.rsplit('.').next().unwrap_or(k)))
                .collect();
            format!("{}: {}", v.id, kv.join(", "))
        })
        .collect()
}

fn grid_cells(r: &StudyReport) -> Vec<Cell> {
    let ids: Vec<String> = r.table.header[3..].to_vec();
    if ids.is_empty() {
        return Vec::new();
    }
    let labels = variant_labels(r);
    let number = |c: &String| c.parse::<f64>().unwrap_or(f64::NAN);
    // Per-frequency quantities become one curve per variant over frequency; the rest bars.
    let mut curves: Vec<(String, String, Vec<&Vec<String>>)> = Vec::new();
    let mut cells = Vec::new();
    for row in &r.table.rows {
        match split_frequency(&row[0]) {
            Some((name, _)) => match curves
                .iter_mut()
                .find(|(n, u, _)| *n == name && *u == row[1])
            {
                Some((_, _, rows)) => rows.push(row),
                None => curves.push((name, row[1].clone(), vec![row])),
            },
            None => cells.push(bar_cell(row, &ids)),
        }
    }
    let mut out: Vec<Cell> = Vec::new();
    curves.retain(|(_, unit, rows)| {
        let values = rows.iter().flat_map(|row| row[3..].iter().map(number));
        informative(unit, values)
    });
    cells.retain(|c| !matches!(c, Cell::Bars(b) if !informative(&b.y_label, b.groups[0].values.iter().copied())));
    for (name, unit, rows) in curves {
        if rows.len() < 2 {
            out.push(bar_cell(rows[0], &ids));
            continue;
        }
        let series = labels
            .iter()
            .enumerate()
            .map(|(v, label)| Series {
                name: label.clone(),
                points: rows
                    .iter()
                    .filter_map(|row| Some((split_frequency(&row[0])?.1, number(&row[3 + v]))))
                    .collect(),
                color: None,
            })
            .collect();
        out.push(Cell::Lines(Panel {
            title: label(&name, &unit),
            x_label: "frequency [Hz]".into(),
            y_label: unit.clone(),
            series,
            ..Panel::default()
        }));
    }
    out.extend(cells);
    out.truncate(MAX_PANELS);
    out
}

/// False for a quantity no variant changes (every value the same), and for a relative difference
/// in % below 1e-6 % everywhere: the edge differences of a rigid platform, zero but for the last
/// bits of the arithmetic, which would otherwise fill the sheet with round-off.
fn informative(unit: &str, values: impl Iterator<Item = f64>) -> bool {
    let v: Vec<f64> = values.filter(|x| x.is_finite()).collect();
    let (lo, hi) = v
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    let tiny = unit == "%" && v.iter().all(|x| x.abs() < 1e-6);
    !v.is_empty() && lo < hi && !tiny
}

/// One bar per variant for a quantity, the thesis value beside it.
fn bar_cell(row: &[String], ids: &[String]) -> Cell {
    let values: Vec<f64> = row[3..]
        .iter()
        .map(|c| c.parse().unwrap_or(f64::NAN))
        .collect();
    let mut groups = vec![BarGroup {
        name: "twin".into(),
        values,
        color: None,
    }];
    if let Ok(thesis) = row[2].parse::<f64>() {
        groups.push(BarGroup {
            name: "thesis".into(),
            values: vec![thesis; ids.len()],
            color: Some((150, 150, 150)),
        });
    }
    Cell::Bars(BarPanel {
        title: label(&row[0], &row[1]),
        x_label: "variant".into(),
        y_label: row[1].clone(),
        categories: ids.to_vec(),
        groups,
        y_range: None,
    })
}

/// The quantities the keys explain best first (R² of the linear fit): a smooth effect of the
/// parameters has R² near 1, round-off noise (an edge difference that is zero but for the last
/// bits) near 0, so the sheet shows the informative quantities.
fn by_explained_variance(r: &StudyReport) -> Vec<&super::merge::QuantityStats> {
    let r2 = |s: &super::merge::QuantityStats| s.src.as_ref().map_or(-1.0, |(_, r2)| *r2);
    let mut stats: Vec<_> = r.stats.iter().collect();
    stats.sort_by(|a, b| r2(b).total_cmp(&r2(a)));
    stats
}

fn sampled_cells(r: &StudyReport) -> Vec<Cell> {
    let ranked = by_explained_variance(r);
    let mut cells: Vec<Cell> = ranked
        .iter()
        .take(MAX_PANELS - 1)
        .map(|s| {
            let d = &s.distribution;
            let values: Vec<f64> = r
                .variants
                .iter()
                .filter_map(|v| {
                    v.rows
                        .as_ref()?
                        .iter()
                        .find(|x| x.quantity == s.quantity && x.unit == s.unit)?
                        .value
                })
                .collect();
            let width = (d.max - d.min) / BINS as f64;
            let mut counts = vec![0.0; BINS];
            for v in values {
                let b = (((v - d.min) / width) as usize).min(BINS - 1);
                counts[b] += 1.0;
            }
            let categories = (0..BINS)
                .map(|b| super::merge::sig4(d.min + (b as f64 + 0.5) * width))
                .collect();
            Cell::Bars(BarPanel {
                title: label(&s.quantity, &s.unit),
                x_label: format!("bin centre [{}]", s.unit),
                y_label: "variants".into(),
                categories,
                groups: vec![BarGroup {
                    name: "count".into(),
                    values: counts,
                    color: None,
                }],
                y_range: None,
            })
        })
        .collect();
    let groups = ranked
        .iter()
        .take(4)
        .map(|s| BarGroup {
            name: s.quantity.clone(),
            values: s.spearman.iter().map(|v| v.unwrap_or(f64::NAN)).collect(),
            color: None,
        })
        .collect();
    cells.push(Cell::Bars(BarPanel {
        title: "Spearman ρ with each key".into(),
        x_label: "key".into(),
        y_label: "ρ".into(),
        categories: r
            .keys
            .iter()
            .map(|k| k.rsplit('.').next().unwrap_or(k).to_string())
            .collect(),
        groups,
        y_range: Some((-1.0, 1.3)),
    }));
    cells
}
