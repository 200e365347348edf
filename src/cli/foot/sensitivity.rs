//! `deltatwin foot sensitivity`: the Monte Carlo sensitivity of thesis 4.4 (the model's outputs
//! under random parameter perturbations).

use deltatwin::limits::Limit;
use std::fmt::Write as _;

use anyhow::anyhow;

use deltatwin::body::foot_ankle::ElementParams;
use deltatwin::body::foot_ankle::sensitivity::{self, MonteCarloSettings};

use super::super::{CliError, CliResult, emit};
use super::*;

pub(super) fn sensitivity_cmd(a: SensitivityArgs) -> CliResult {
    if a.sets < 2 {
        return Err(CliError::input(anyhow!("--sets must be at least 2")));
    }
    Limit::Sets
        .check("--sets", a.sets, a.sets as f64, "parameter sets")
        .map_err(CliError::input)?;
    // A spread beyond 100 % makes parameters negative: the model is then not physical (the
    // solver reports a singular stiffness, which reads as a defect).
    if a.relative_sd > 1.0 {
        return Err(CliError::input(anyhow!(
            "--relative-sd {}: expected a relative standard deviation ≤ 1 (100 %)",
            a.relative_sd
        )));
    }
    if !(a.relative_sd.is_finite() && a.relative_sd >= 0.0) {
        return Err(CliError::input(anyhow!(
            "--relative-sd must be finite and >= 0 (got {})",
            a.relative_sd
        )));
    }
    let model = a.model.build(None)?;
    let settings = MonteCarloSettings {
        sets: a.sets,
        relative_sd: a.relative_sd,
        seed: a.seed,
    };
    let base: ElementParams = model.elements;
    let report = sensitivity::monte_carlo(&model.config, &base, model.options, &settings)
        .map_err(CliError::input)?;
    emit(a.model.json, &report, || {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "Monte Carlo (4.4): {} sets, sd {} %, seed {}, set {} ({} reading)",
            a.sets,
            100.0 * a.relative_sd,
            a.seed,
            a.model.set,
            model.options.convention.name()
        );
        let _ = writeln!(s, "COV (eq 4.19) [%], modulus / phase, per frequency:");
        for f in &report.functions {
            let _ = write!(s, "  {:<12}", f.function);
            for i in 0..f.freqs_hz.len() {
                let _ = write!(
                    s,
                    "  {:>3} Hz {:>5.1}/{:<5.1}",
                    f.freqs_hz[i], f.modulus_cov_pct[i], f.phase_cov_pct[i]
                );
            }
            s.push('\n');
        }
        let _ = writeln!(s, "mean ± sd (thesis 4.4.2 in brackets):");
        let _ = writeln!(
            s,
            "  T  modulus {:.1} ± {:.1} (9.2 ± 8.9)   phase {:.1} ± {:.1} (22.8 ± 14)",
            report.t_modulus.mean, report.t_modulus.sd, report.t_phase.mean, report.t_phase.sd
        );
        let _ = writeln!(
            s,
            "  AM modulus {:.1} ± {:.1} (11.8 ± 4.8)  phase {:.1} ± {:.1} (10.5 ± 5.5)",
            report.am_modulus.mean, report.am_modulus.sd, report.am_phase.mean, report.am_phase.sd
        );
        s
    })
}
