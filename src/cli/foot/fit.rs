//! `deltatwin foot fit`: the two-stage identification of thesis 4.3 (Table 27) from measured
//! apparent-mass and transmissibility data.

use deltatwin::limits::Limit;
use std::fmt::Write as _;
use std::time::Instant;

use serde::Serialize;

use deltatwin::body::foot_ankle::fit::{self, FitSettings, MeasuredData, Objective, Weighting};
use deltatwin::body::foot_ankle::params::ELEMENT_PARAM_NAMES;

use super::super::{CliError, CliResult, emit};
use super::*;

#[derive(Serialize)]
struct FitJson {
    data: String,
    weighting: Weighting,
    convention: &'static str,
    seed: u64,
    population: usize,
    generations: usize,
    params: std::collections::BTreeMap<&'static str, f64>,
    error_global: f64,
    error_final: f64,
    errors: Vec<fit::FunctionError>,
    evaluations: usize,
    lm_iterations: usize,
    elapsed_s: f64,
}

pub(super) fn fit_cmd(a: FitArgs) -> CliResult {
    let g = a.generations;
    Limit::Iterations
        .check("--generations", g, g as f64, "generations")
        .map_err(CliError::input)?;
    let template = a.model.build(None)?;
    let data = MeasuredData::load(&a.data).map_err(CliError::input)?;
    let weighting = if a.transmissibility_only {
        Weighting::TransmissibilityOnly
    } else {
        Weighting::Balanced
    };
    let objective =
        Objective::new(&data, weighting, &a.data.display().to_string()).map_err(CliError::input)?;
    let settings = FitSettings {
        weighting,
        population: a.population,
        generations: a.generations,
        seed: a.seed,
        ..Default::default()
    };
    let t0 = Instant::now();
    let start = template.elements;
    let shown = super::super::progress::CountProgress::new(a.model.json, "DE generations");
    let report = fit::fit_observed(&template, &objective, &settings, Some(&start), &|d, t| {
        shown.report(d, t)
    });
    shown.finish();
    let report = report.map_err(|e| match e {
        fit::FitError::Setting { .. } => CliError::input(e),
        _ => CliError::internal(e),
    })?;
    let elapsed_s = t0.elapsed().as_secs_f64();
    let doc = FitJson {
        data: a.data.display().to_string(),
        weighting,
        convention: template.options.convention.name(),
        seed: a.seed,
        population: a.population,
        generations: a.generations,
        params: ELEMENT_PARAM_NAMES
            .iter()
            .copied()
            .zip(report.params.to_array())
            .collect(),
        error_global: report.error_global,
        error_final: report.error_final,
        errors: report.errors.clone(),
        evaluations: report.evaluations,
        lm_iterations: report.lm_iterations,
        elapsed_s,
    };
    emit(a.model.json, &doc, || {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "fit of {} ({} reading): e (eq 4.17) = {:.4e} after the global stage, {:.4e} final",
            doc.data, doc.convention, doc.error_global, doc.error_final
        );
        let _ = writeln!(
            s,
            "{} model evaluations, {} LM iterations, {:.1} s",
            doc.evaluations, doc.lm_iterations, doc.elapsed_s
        );
        let _ = writeln!(s, "\nfitted parameters (paste under [sets.<name>]):");
        for (k, v) in &doc.params {
            let _ = writeln!(s, "{k} = {v:.4e}");
        }
        let _ = writeln!(s, "\nmean quadratic error (eq 4.18):");
        let _ = writeln!(
            s,
            "  {:<4} {:>6} {:>10} {:>12}",
            "fn", "points", "modulus", "phase [rad]"
        );
        for e in &doc.errors {
            let _ = writeln!(
                s,
                "  {:<4} {:>6} {:>10.4} {:>12.4}",
                e.function, e.points, e.modulus, e.phase_rad
            );
        }
        s
    })
}
