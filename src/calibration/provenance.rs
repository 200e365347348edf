//! The calibrated model file: the model file's text with the fitted values (each with its
//! calibration comment) and a provenance block on top (targets file, command, objective, the
//! targets before and after, the Jacobian's singular values); an earlier provenance block is
//! replaced, not stacked.
//!
//! Uses [`crate::model::named`] (the model file's text with named values replaced) and the
//! result types of [`super`].

use super::harmonic::{HarmonicCalibration, HarmonicTargets};
use super::{Calibration, CalibrationError, Targets};
use crate::model::named::{ModelSource, NamedValue};

/// The calibrated model file's text: the model file with the fitted values (each with its
/// calibration comment) and a provenance block on top (targets file, command, objective).
pub fn calibrated_text(
    targets: &Targets,
    cal: &Calibration,
    command: &str,
    urdf: Option<&str>,
) -> Result<String, CalibrationError> {
    let from = format!("{} (`{command}`)", cal.source);
    let body = fitted_text(
        &targets.model_path,
        (&cal.parameters, &targets.file.parameters),
        &from,
        urdf,
    )?;
    Ok(format!(
        "{}{}",
        provenance(targets, cal, command),
        strip_provenance(&body, (BEGIN, END))
    ))
}

/// The model file's text with the fitted values, each commented `calibration: <from>[, at its
/// … bound]; <why>`.
fn fitted_text(
    model_path: &std::path::Path,
    (parameters, specs): (&[super::FittedParameter], &[super::ParameterSpec]),
    from: &str,
    urdf: Option<&str>,
) -> Result<String, CalibrationError> {
    let values: Vec<NamedValue> = parameters
        .iter()
        .zip(specs)
        .map(|(p, spec)| NamedValue {
            key: p.key.clone(),
            value: p.value,
            comment: Some(format!(
                "calibration: {from}{}; {}",
                p.at_bound
                    .map_or(String::new(), |b| format!(", at its {b} bound")),
                spec.why
            )),
        })
        .collect();
    Ok(ModelSource::read(model_path)?.text_with(&values, urdf)?)
}

const BEGIN: &str = "# --- calibration provenance ---";
const END: &str = "# --- end of calibration provenance ---";
/// The harmonic stage's block: its own markers, so that either stage's re-run replaces its own
/// block and keeps the other's.
const HARMONIC_BEGIN: &str = "# --- harmonic calibration provenance ---";
const HARMONIC_END: &str = "# --- end of harmonic calibration provenance ---";

fn strip_provenance(text: &str, (begin, end): (&str, &str)) -> String {
    match (text.find(begin), text.find(end)) {
        (Some(a), Some(b)) if b > a => {
            let tail = &text[b + end.len()..];
            format!("{}{}", &text[..a], tail.trim_start_matches('\n'))
        }
        _ => text.to_string(),
    }
}

/// The harmonic stage's calibrated model file: the model file with the fitted friction values
/// (each with its calibration comment) and the harmonic provenance block on top, after the
/// modal stage's block when the file has one.
pub fn harmonic_calibrated_text(
    targets: &HarmonicTargets,
    cal: &HarmonicCalibration,
    command: &str,
    urdf: Option<&str>,
) -> Result<String, CalibrationError> {
    let from = format!("{} (`{command}`, the rapier twin)", cal.source);
    let body = strip_provenance(
        &fitted_text(
            &targets.model_path,
            (&cal.parameters, &targets.file.parameters),
            &from,
            urdf,
        )?,
        (HARMONIC_BEGIN, HARMONIC_END),
    );
    let mut s = format!("{HARMONIC_BEGIN}\n# command: {command}\n");
    s += &format!(
        "# targets: {} ({}); scenario {}\n",
        targets.path.display(),
        cal.source,
        cal.scenario_path.display()
    );
    s += &format!(
        "# objective: ½ Σ ln(ratio_twin / ratio_target)² = {:.3e} over {} targets (best of {} starts: start {}; {} curves)\n",
        cal.objective,
        cal.targets.len(),
        cal.starts.len(),
        cal.best_start,
        cal.evaluations
    );
    for r in &cal.targets {
        s += &format!(
            "#   {:<52} target {:.3}  twin {:.3} (at {} Hz)\n",
            r.name, r.target, r.after, r.after_at_hz
        );
    }
    s += &format!("{HARMONIC_END}\n");
    // After the modal block, when there is one: that block stays the file's first lines.
    // After the line that ends the modal block (at a char boundary whatever that line holds;
    // a block that ends the file gets its newline first).
    Ok(match body.find(END) {
        Some(b) => {
            let cut = body[b..].find('\n').map_or(body.len(), |i| b + i + 1);
            let sep = if body[..cut].ends_with('\n') {
                ""
            } else {
                "\n"
            };
            format!("{}{sep}{s}{}", &body[..cut], &body[cut..])
        }
        None => format!("{s}{body}"),
    })
}

fn provenance(targets: &Targets, cal: &Calibration, command: &str) -> String {
    let floors = cal.targets.iter().filter(|r| r.min_mac.is_some()).count();
    let mut s = format!("{BEGIN}\n");
    s += &format!("# command: {command}\n");
    s += &format!("# targets: {} ({})\n", targets.path.display(), cal.source);
    s += &format!(
        "# objective: ½ Σ (w ln(f_twin / f_target))² + ½ Σ (w w_ζ ln(ζ_twin / ζ_target))²{} = {:.3e} over {} targets, {} residuals (best of {} starts: start {})\n",
        if floors > 0 {
            " + ½ Σ (w w_MAC max(0, ln(MAC_min / MAC)))²"
        } else {
            ""
        },
        cal.objective,
        cal.targets.len(),
        cal.targets.len()
            + cal
                .targets
                .iter()
                .filter(|r| r.target_damping_ratio.is_some())
                .count()
            + floors,
        cal.starts.len(),
        cal.best_start
    );
    for r in &cal.targets {
        s += &format!(
            "#   {:<44} target {:7.2} Hz  twin {}  MAC {:.2}\n",
            r.name,
            r.target_hz,
            r.twin_hz.map_or("—".to_string(), |f| format!("{f:7.2} Hz")),
            r.mac
        );
        if let Some(z) = r.target_damping_ratio {
            s += &format!(
                "#   {:<44} target ζ {z:.3}     twin ζ {}\n",
                "",
                r.damping_ratio
                    .map_or("—".to_string(), |d| format!("{d:.3}"))
            );
        }
    }
    s += &format!(
        "# singular values of the Jacobian (log-parameters): {}\n",
        cal.singular_values
            .iter()
            .map(|v| format!("{v:.3e}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    s += &format!("{END}\n");
    s
}
