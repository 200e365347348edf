//! A run's report directory: `comparison.md`, one CSV per table, the PNG figures (with
//! `output.plots`) and `report.json`, each written atomically.
//!
//! May use the runner's result types and the scenario (its description and the settings the
//! figures need); the recording is [`crate::record`]'s and is finished by [`crate::job`].

use super::figures::{FigureSettings, write_figures};
use super::{ReportError, Table, comparisons_markdown, tables, write_atomic, write_json};
use crate::analysis::exposure::StandingExposure;
use crate::scenario::run::RunReport;
use crate::scenario::{Excitation, LoadedScenario};
use std::path::Path;

/// What [`write_run_outputs`] wrote: the comparison as markdown (also logged into the
/// recording) and the file names, in the order written.
#[derive(Debug, Clone)]
pub struct RunFiles {
    pub markdown: String,
    pub outputs: Vec<String>,
}

/// The comparison page of a run: scenario, description, thesis section, completeness and the
/// thesis-vs-twin table.
pub fn comparison_markdown(
    report: &RunReport,
    scenario: &LoadedScenario,
) -> Result<String, ReportError> {
    Ok(format!(
        "# {}\n\n{}\n\nThesis: {}. {}\n\n{}",
        report.scenario,
        scenario.scenario.scenario.description,
        report.thesis,
        if report.complete {
            "Complete run."
        } else {
            "**Incomplete run (interrupted).**"
        },
        comparisons_markdown("Thesis vs twin", &report.comparisons)?
    ) + &exposure_markdown(report)?)
}

/// The exposure of a person standing through each recorded stage (ISO 2631-1 weighted RMS per
/// axis, VDV, the governing A(8) against the directive's values); empty when none was assessed.
/// With a foot-ankle payload a second table gives the same at the ankle.
pub fn exposure_markdown(report: &RunReport) -> Result<String, ReportError> {
    let Some(first) = report.exposure.first() else {
        return Ok(String::new());
    };
    let d = &first.platform.daily;
    let platform = exposure_table(
        "exposure",
        report.exposure.iter().map(|e| (&e.stage, &e.platform)),
    )?;
    let mut md = format!(
        "\n\n## Exposure of a person standing on the platform (ISO 2631-1, Directive 2002/44/EC)\n\n\
         At the platform centre, each stage taken as {} h a day; A(8) = max(1.4 a_wx, 1.4 a_wy, \
         a_wz) · √(T / 8 h) against the action / limit values {} / {} m/s².\n\n{}",
        d.exposure_h,
        d.action_value_a8_mps2,
        d.limit_value_a8_mps2,
        platform.to_markdown()
    );
    let ankle: Vec<_> = report
        .exposure
        .iter()
        .filter_map(|e| e.ankle.as_ref().map(|a| (&e.stage, a)))
        .collect();
    if !ankle.is_empty() {
        let t = exposure_table("exposure_ankle", ankle.into_iter())?;
        md += &format!(
            "\n\nAt the ankle of the foot-ankle model (Ch. IV; the mean of both feet, output y5 \
             of eq 4.16), weighted alike: the sagittal model moves the ankle vertically only, so \
             x and y are the platform's. The weightings are defined for the supporting surface: \
             at the ankle these numbers say what reaches the leg, not a directive-valid \
             exposure.\n\n{}",
            t.to_markdown()
        );
    }
    Ok(md)
}

/// One row per stage of the exposure at one point.
fn exposure_table<'a>(
    name: &str,
    rows: impl Iterator<Item = (&'a String, &'a StandingExposure)>,
) -> Result<Table, ReportError> {
    let mut t = Table::new(
        name,
        &[
            "stage",
            "a_wx (Wd)",
            "a_wy (Wd)",
            "a_wz (Wk)",
            "crest max",
            "VDV max",
            "A(8)",
            "vs action / limit",
        ],
    );
    for (stage, p) in rows {
        let aw = |k: usize| format!("{:.3} m/s²", p.axes[k].weighted_rms_mps2);
        let crest = p.axes.iter().map(|a| a.crest_factor).fold(0.0, f64::max);
        let vdv = p.axes.iter().map(|a| a.vdv_mps1_75).fold(0.0, f64::max);
        let status = if p.daily.a8_above_limit {
            "above the limit"
        } else if p.daily.a8_above_action {
            "above the action value"
        } else {
            "below the action value"
        };
        t.push(vec![
            stage.clone(),
            aw(0),
            aw(1),
            aw(2),
            format!("{crest:.2}"),
            format!("{vdv:.3} m/s^1.75"),
            format!("{:.3} m/s² ({})", p.daily.a8_mps2, p.daily.governing_axis),
            status.into(),
        ])?;
    }
    Ok(t)
}

/// Write `comparison.md`, the CSV tables and (with `output.plots`) the figures of `report`
/// into `out_dir`. `report.json` is written last by [`write_report_json`], once the outputs
/// are complete.
pub fn write_run_outputs(
    report: &RunReport,
    scenario: &LoadedScenario,
    out_dir: &Path,
) -> Result<RunFiles, ReportError> {
    let s = &scenario.scenario;
    let markdown = comparison_markdown(report, scenario)?;
    write_atomic(&out_dir.join("comparison.md"), markdown.as_bytes())?;
    let mut outputs = vec!["comparison.md".to_string()];
    for t in tables(report)? {
        let name = format!("{}.csv", t.name);
        write_atomic(&out_dir.join(&name), t.to_csv().as_bytes())?;
        outputs.push(name);
    }
    if s.output.plots {
        let settings = FigureSettings {
            band_hz: match &s.excitation {
                Excitation::Multisine(m) => Some(s.analysis.band_hz.unwrap_or(m.band_hz)),
                Excitation::WhiteNoise(w) => Some(s.analysis.band_hz.unwrap_or(w.band_hz)),
                _ => s.analysis.band_hz,
            },
            tolerance_db: s.analysis.tolerance_db,
        };
        outputs.extend(write_figures(report, &settings, out_dir)?);
    }
    Ok(RunFiles { markdown, outputs })
}

/// The file of a run's metadata: what differs between two runs of one scenario.
pub const RUN_META_FILE: &str = "run_meta.json";

/// Write [`RUN_META_FILE`]: wall time and the version that made the run (kept out of
/// `report.json`, so two runs of one scenario and seed give byte-identical reports).
pub fn write_run_meta(report: &RunReport, out_dir: &Path) -> Result<(), ReportError> {
    let meta = serde_json::json!({
        "scenario": report.scenario,
        "wall_time_s": report.wall_time_s,
        "deltatwin_version": env!("CARGO_PKG_VERSION"),
    });
    write_json(&out_dir.join(RUN_META_FILE), &meta)
}

/// Write `report.json` (the report with its final list of outputs).
pub fn write_report_json(report: &RunReport, out_dir: &Path) -> Result<(), ReportError> {
    write_json(&out_dir.join("report.json"), report)
}
