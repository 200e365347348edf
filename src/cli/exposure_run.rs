//! `deltatwin exposure RUN_DIR [--hours H]`: the exposure a run already assessed (its
//! `report.json`, one entry per recorded stage), with the daily values recomputed for `--hours`
//! from the stored weighted RMS and VDV: A(8) = max(k a_w) √(H / 8 h), daily VDV =
//! max(k VDV) (H · 3600 s / T)^¼ (Directive 2002/44/EC, standing worker: k = 1.4, 1.4, 1).
//! With a foot-ankle payload the ankle's values (`exposure[].ankle`) are recomputed alike.

use super::{CliError, CliResult, emit};
use anyhow::{Context, anyhow};
use deltatwin::analysis::exposure::{
    ACTION_VALUE_A8_MPS2, ACTION_VALUE_VDV_MPS1_75, LIMIT_VALUE_A8_MPS2, LIMIT_VALUE_VDV_MPS1_75,
    a8_mps2,
};
use deltatwin::limits::{self, Limit};
use serde::Serialize;
use std::path::Path;

/// One stage's daily exposure for the asked hours: at the platform, and at the ankle when the
/// run had feet.
#[derive(Debug, Serialize)]
struct StageDaily {
    stage: String,
    #[serde(flatten)]
    platform: PointDaily,
    ankle: Option<PointDaily>,
}

/// The daily exposure at one point (the platform centre or the ankle).
#[derive(Debug, Serialize)]
struct PointDaily {
    measured_s: f64,
    weighted_rms_mps2: Vec<(String, f64)>,
    governing_axis: String,
    a8_mps2: f64,
    vdv_daily_mps1_75: f64,
}

#[derive(Debug, Serialize)]
struct RunExposure {
    run_dir: String,
    hours: f64,
    action_value_a8_mps2: f64,
    limit_value_a8_mps2: f64,
    action_value_vdv_mps1_75: f64,
    limit_value_vdv_mps1_75: f64,
    stages: Vec<StageDaily>,
}

fn num(v: &serde_json::Value, key: &str, report: &Path) -> anyhow::Result<f64> {
    v.get(key)
        .and_then(|x| x.as_f64())
        .ok_or_else(|| anyhow!("{}: `{key}` missing or not a number", report.display()))
}

/// One stage of `report.json`'s `exposure` array, recomputed for `hours`.
fn stage_daily(e: &serde_json::Value, hours: f64, report: &Path) -> anyhow::Result<StageDaily> {
    let stage = e["stage"].as_str().unwrap_or("?").to_string();
    let ankle = match e.get("ankle") {
        Some(a) if !a.is_null() => Some(point_daily(a, &stage, hours, report)?),
        _ => None,
    };
    Ok(StageDaily {
        platform: point_daily(&e["platform"], &stage, hours, report)?,
        stage,
        ankle,
    })
}

/// One point's stored exposure `p` (a `StandingExposure`), recomputed for `hours`.
fn point_daily(
    p: &serde_json::Value,
    stage: &str,
    hours: f64,
    report: &Path,
) -> anyhow::Result<PointDaily> {
    let measured_s = num(p, "duration_s", report)?;
    let axes = p["axes"]
        .as_array()
        .ok_or_else(|| anyhow!("{}: stage `{stage}` has no axes", report.display()))?;
    let (mut best_aw, mut best_vdv, mut governing) = (0.0f64, 0.0f64, String::new());
    let mut weighted = Vec::new();
    for a in axes {
        let name = a["axis"].as_str().unwrap_or("?").to_string();
        let k = num(a, "k_health", report)?;
        let aw = num(a, "weighted_rms_mps2", report)?;
        best_vdv = best_vdv.max(k * num(a, "vdv_mps1_75", report)?);
        if k * aw > best_aw {
            best_aw = k * aw;
            governing = name.clone();
        }
        weighted.push((name, aw));
    }
    Ok(PointDaily {
        measured_s,
        weighted_rms_mps2: weighted,
        governing_axis: governing,
        a8_mps2: a8_mps2(best_aw, hours)?,
        vdv_daily_mps1_75: best_vdv * (hours * 3600.0 / measured_s).powf(0.25),
    })
}

/// The exposure of the run in `dir`.
pub fn run(dir: &Path, hours: f64, json: bool) -> CliResult {
    let report = dir.join("report.json");
    if !report.exists() {
        return Err(CliError::input(anyhow!(
            "{} is not a run directory (no report.json)",
            dir.display()
        )));
    }
    // A report is JSON of a few hundred kB: the TOML cap bounds it too.
    let text =
        limits::read_text(&report, Limit::TomlBytes, "run report").map_err(CliError::input)?;
    let v: serde_json::Value = serde_json::from_str(&text)
        .with_context(|| format!("{} is not JSON", report.display()))
        .map_err(CliError::input)?;
    let entries = v["exposure"].as_array().filter(|a| !a.is_empty()).ok_or_else(|| {
        CliError::input(anyhow!(
            "{}: no exposure assessed (a run made before exposure was reported, or a design-force study)",
            report.display()
        ))
    })?;
    let stages = entries
        .iter()
        .map(|e| stage_daily(e, hours, &report))
        .collect::<anyhow::Result<Vec<_>>>()
        .map_err(CliError::input)?;
    let out = RunExposure {
        run_dir: dir.display().to_string(),
        hours,
        action_value_a8_mps2: ACTION_VALUE_A8_MPS2,
        limit_value_a8_mps2: LIMIT_VALUE_A8_MPS2,
        action_value_vdv_mps1_75: ACTION_VALUE_VDV_MPS1_75,
        limit_value_vdv_mps1_75: LIMIT_VALUE_VDV_MPS1_75,
        stages,
    };
    emit(json, &out, || {
        let mut s = format!(
            "exposure of a person standing through each stage of {}, {} h a day\n\
             (action / limit: A(8) {} / {} m/s², VDV {} / {} m/s^1.75)\n",
            out.run_dir,
            out.hours,
            ACTION_VALUE_A8_MPS2,
            LIMIT_VALUE_A8_MPS2,
            ACTION_VALUE_VDV_MPS1_75,
            LIMIT_VALUE_VDV_MPS1_75
        );
        for st in &out.stages {
            let p = &st.platform;
            s += &format!(
                "  {:<32} A(8) {:.3} m/s² ({})  VDV {:.3} m/s^1.75\n",
                st.stage, p.a8_mps2, p.governing_axis, p.vdv_daily_mps1_75
            );
            if let Some(a) = &st.ankle {
                s += &format!(
                    "  {:<32} A(8) {:.3} m/s² ({})  VDV {:.3} m/s^1.75\n",
                    "  at the ankle", a.a8_mps2, a.governing_axis, a.vdv_daily_mps1_75
                );
            }
        }
        s
    })
}
