//! `deltatwin calibrate TARGETS.toml [--out FILE]`: model updating of the compliant twin (issue
//! 14 item 2). The modal stage fits the thesis EMA on the linear model; a file with `stage =
//! "harmonic"` fits friction levels to a stepped sine's harmonics on the rapier twin. Either
//! prints each target's residual, the parameters (bounds hit flagged) and the Jacobian's singular
//! values, and writes the calibrated model file atomically with its provenance.

use super::{CliError, CliResult, emit};
use clap::Args;
use deltatwin::calibration::{
    AnyTargets, Calibration, FittedParameter, HarmonicCalibration, HarmonicTargets, Targets,
    calibrate_harmonic, calibrate_observed, calibrated_text, harmonic_calibrated_text,
};
use std::path::{Path, PathBuf};

#[derive(Args, Debug)]
pub struct CalibrateArgs {
    /// The targets file (e.g. calibration/targets.toml).
    pub targets: PathBuf,
    /// The calibrated model file to write (default: `<model>.calibrated.toml` beside the model).
    #[arg(long)]
    pub out: Option<PathBuf>,
    #[arg(long)]
    pub json: bool,
}

/// The `urdf` entry for a file written to `out`: unchanged beside the model, otherwise the
/// model's URDF path as given (relative to the working directory).
fn urdf_for(out: &Path, targets_model: &Path) -> Option<String> {
    let dir = |p: &Path| {
        let d = p
            .parent()
            .filter(|d| !d.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        std::fs::canonicalize(d).ok()
    };
    if let (Some(a), Some(b)) = (dir(targets_model), dir(out))
        && a == b
    {
        return None;
    }
    let urdf = deltatwin::model::named::ModelSource::read(targets_model)
        .ok()?
        .urdf_path;
    std::path::absolute(&urdf)
        .ok()
        .map(|p| p.display().to_string())
}

pub fn run(a: CalibrateArgs) -> CliResult {
    match AnyTargets::load(&a.targets).map_err(CliError::from_fault)? {
        AnyTargets::Modal(t) => run_modal(&a, &t),
        AnyTargets::Harmonic(h) => run_harmonic(&a, &h),
    }
}

/// `--out`, or `<model>.<suffix>.toml` beside the model (`calibrated` for the modal stage,
/// `harmonic` for the harmonic one: a default run of one stage never overwrites the other's).
fn out_path(a: &CalibrateArgs, model_path: &Path, suffix: &str) -> PathBuf {
    a.out.clone().unwrap_or_else(|| {
        let stem = model_path
            .file_stem()
            .map(|s| s.to_string_lossy().to_string())
            .unwrap_or_else(|| "model".into());
        model_path.with_file_name(format!("{stem}.{suffix}.toml"))
    })
}

/// The command line written into the provenance.
fn command(a: &CalibrateArgs) -> String {
    let mut command = format!("deltatwin calibrate {}", a.targets.display());
    if let Some(o) = &a.out {
        command += &format!(" --out {}", o.display());
    }
    command
}

fn run_modal(a: &CalibrateArgs, targets: &Targets) -> CliResult {
    let shown = super::progress::CountProgress::new(a.json, "calibration starts");
    let cal = calibrate_observed(targets, &|d, t| shown.report(d, t));
    shown.finish();
    let cal = cal.map_err(CliError::from_fault)?;
    let out = out_path(a, &targets.model_path, "calibrated");
    let urdf = urdf_for(&out, &targets.model_path);
    let text = calibrated_text(targets, &cal, &command(a), urdf.as_deref())
        .map_err(CliError::from_fault)?;
    deltatwin::report::write_atomic(&out, text.as_bytes()).map_err(CliError::internal)?;
    emit(a.json, &cal, || human(&cal, &out))
}

fn run_harmonic(a: &CalibrateArgs, h: &HarmonicTargets) -> CliResult {
    let started = std::time::Instant::now();
    let quiet = a.json;
    let cal = calibrate_harmonic(h, &|start, k| {
        if !quiet {
            eprintln!(
                "harmonic stage: start {start} (0 to {}), curve {k} ({} stepped-sine runs) after {:.0} s",
                h.file.starts - 1,
                h.freqs_hz.len(),
                started.elapsed().as_secs_f64()
            );
        }
    })
    .map_err(CliError::from_fault)?;
    let out = out_path(a, &h.model_path, "harmonic");
    let urdf = urdf_for(&out, &h.model_path);
    let text = harmonic_calibrated_text(h, &cal, &command(a), urdf.as_deref())
        .map_err(CliError::from_fault)?;
    deltatwin::report::write_atomic(&out, text.as_bytes()).map_err(CliError::internal)?;
    emit(a.json, &cal, || human_harmonic(&cal, &out))
}

fn human_harmonic(c: &HarmonicCalibration, out: &Path) -> String {
    let mut s = format!(
        "harmonic calibration of {} to {} ({}) on the rapier twin, scenario {}: objective ½Σr² = {:.3e}, best of {} starts (start {}, {} iterations; {} curves in all)\n",
        c.model_path.display(),
        c.targets_path.display(),
        c.source,
        c.scenario_path.display(),
        c.objective,
        c.starts.len(),
        c.best_start,
        c.iterations,
        c.evaluations
    );
    for (k, st) in c.starts.iter().enumerate() {
        s += &format!(
            "  start {k}: cost {:.3e} after {} iterations from {}\n",
            st.cost,
            st.iterations,
            st.start
                .iter()
                .map(|v| format!("{v:.3e}"))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    s += "targets (residual ln(ratio_twin / ratio_target)):\n";
    for r in &c.targets {
        s += &format!(
            "  {:<52} {}X/1X target {:.3}  before {:.3} (at {} Hz)  after {:.3} (at {} Hz)  {:+6.1} %\n",
            r.name,
            r.order,
            r.target,
            r.before,
            r.before_at_hz,
            r.after,
            r.after_at_hz,
            100.0 * r.residual.exp_m1()
        );
    }
    s += &parameter_lines(&c.parameters);
    s += "singular values of the Jacobian d r / d ln p, with their right singular vectors:\n";
    s += &singular_lines(&c.singular_values, &c.singular_vectors, &c.parameters);
    for w in &c.after.warnings {
        s += &format!("warning (the runs at the fitted values): {w}\n");
    }
    s += "the curve, nX/1X of the targets' orders (the model file's values → the fitted ones):\n";
    let orders: std::collections::BTreeSet<usize> = c.targets.iter().map(|r| r.order).collect();
    for (k, f) in c.before.freq_hz.iter().enumerate() {
        let cells: Vec<String> = orders
            .iter()
            .map(|&o| {
                let g = |r: &Vec<f64>| r.get(o - 1).copied().unwrap_or(0.0);
                format!(
                    "{o}X {:.3} → {:.3}",
                    g(&c.before.ratios[k]),
                    g(&c.after.ratios[k])
                )
            })
            .collect();
        s += &format!("  {f:6.1} Hz  {}\n", cells.join("  "));
    }
    s += &format!("calibrated model file: {}\n", out.display());
    s
}

fn human(c: &Calibration, out: &Path) -> String {
    let mut s = format!(
        "calibration of {} to {} ({}): objective ½Σr² = {:.3e}, best of {} starts (start {})\n",
        c.model_path.display(),
        c.targets_path.display(),
        c.source,
        c.objective,
        c.starts.len(),
        c.best_start
    );
    s += "targets (paired by MAC with the template on its subsystem × the subsystem's strain-energy share;\n";
    s += "residual = w ln(f_twin/f_target); feet = the paired mode's strain-energy share in the feet):\n";
    s += "  target                                        f_target  before (MAC)      after (MAC)    feet     error    zeta   mode label\n";
    let f = |v: Option<f64>| v.map_or("     —".to_string(), |x| format!("{x:6.2}"));
    for r in &c.targets {
        s += &format!(
            "  {:<44}  {:6.2}  {} ({:.2})  {} ({:.2})  {:.2}  {:+6.2} %  {}  {}\n",
            r.name,
            r.target_hz,
            f(r.before_hz),
            r.before_mac,
            f(r.twin_hz),
            r.mac,
            r.feet_share,
            100.0 * r.residual.exp_m1(),
            r.damping_ratio
                .map_or("  —   ".into(), |z| format!("{z:.4}")),
            r.label.unwrap_or("—")
        );
        if let Some(z) = r.target_damping_ratio {
            s += &format!(
                "  {:<44}  zeta {z:.3} target; before {}, after {}\n",
                "",
                r.before_damping_ratio
                    .map_or("—".into(), |d| format!("{d:.4}")),
                r.damping_ratio.map_or("— (unpaired)".into(), |d| format!(
                    "{d:.4} ({:+.1} %)",
                    100.0 * (d / z - 1.0)
                )),
            );
        }
        if let (Some(floor), Some(res)) = (r.min_mac, r.mac_residual) {
            s += &format!(
                "  {:<44}  MAC floor {floor:.2}: MAC {:.3}, residual {res:.3e}{}\n",
                "",
                r.mac,
                if res > 0.0 { " (below the floor)" } else { "" }
            );
        }
    }
    s += &parameter_lines(&c.parameters);
    s += "singular values of the Jacobian d r / d ln p, with their right singular vectors:\n";
    s += &singular_lines(&c.singular_values, &c.singular_vectors, &c.parameters);
    s += "correlation of the log-parameters:\n";
    let var: Vec<f64> = (0..c.parameters.len())
        .map(|i| c.covariance[i][i])
        .collect();
    for (i, p) in c.parameters.iter().enumerate() {
        s += &format!("  {:<34}", short(&p.key));
        for (j, vj) in var.iter().enumerate() {
            let d = (var[i] * vj).sqrt();
            let r = if d > 0.0 { c.covariance[j][i] / d } else { 0.0 };
            s += &format!(" {r:+.2}");
        }
        s += "\n";
    }
    if !c.validations.is_empty() {
        s += "validation (never in the objective):\n";
        for v in &c.validations {
            s += &format!(
                "  {:<44} base {:<8} thesis {:6.2} Hz  before {}  after {} Hz  ({})\n",
                v.name,
                v.base,
                v.thesis_hz,
                f(v.before_hz),
                f(v.twin_hz),
                v.label.unwrap_or("—")
            );
        }
    }
    s += &format!("calibrated model file: {}\n", out.display());
    s
}

/// The fitted parameters, one line each, bounds hit flagged.
fn parameter_lines(parameters: &[FittedParameter]) -> String {
    let mut s = String::from("parameters (log-scaled; rel. sd from the covariance):\n");
    for p in parameters {
        s += &format!(
            "  {:<48} {:11.4e} (before {:10.3e}; bounds {:.2e} … {:.2e}){}  sd {:.1} %\n",
            p.key,
            p.value,
            p.before,
            p.lower,
            p.upper,
            p.at_bound
                .map_or(String::new(), |b| format!("  AT {b} BOUND")),
            100.0 * p.rel_sd
        );
    }
    s
}

/// Each singular value with the (up to three) parameters its right vector leans on.
fn singular_lines(values: &[f64], vectors: &[Vec<f64>], parameters: &[FittedParameter]) -> String {
    let mut s = String::new();
    for (k, sv) in values.iter().enumerate() {
        let v = &vectors[k];
        let mut idx: Vec<usize> = (0..v.len()).collect();
        idx.sort_by(|&a, &b| v[b].abs().total_cmp(&v[a].abs()));
        let terms: Vec<String> = idx
            .iter()
            .take(3)
            .filter(|&&i| v[i].abs() > 0.2)
            .map(|&i| format!("{:+.2} {}", v[i], short(&parameters[i].key)))
            .collect();
        s += &format!("  s{} = {:10.3e}   {}\n", k + 1, sv, terms.join(", "));
    }
    s
}

fn short(key: &str) -> &str {
    key.strip_prefix("compliance.").unwrap_or(key)
}
