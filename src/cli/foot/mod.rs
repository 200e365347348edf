//! `deltatwin foot …`: the foot-ankle model of thesis Ch. IV — `frf` (T1–T5 and the apparent
//! mass, with an optional insole), `fit` (the two-stage identification of 4.3) and
//! `sensitivity` (the Monte Carlo of 4.4). Only translates arguments into
//! [`deltatwin::body::foot_ankle`] calls and prints; one file per subcommand (`frf.rs`,
//! `fit.rs`, `sensitivity.rs`), the shared arguments and the model loading here.

use std::path::{Path, PathBuf};

use anyhow::anyhow;
use clap::{Args, Subcommand};

use deltatwin::body::foot_ankle::params::DEFAULT_PARAMS_NAME;
use deltatwin::body::foot_ankle::{
    FootAnkleFile, FootAnkleModel, GeometricStiffness, Insole, ModelOptions,
    RelativeAngleConvention,
};

use super::{CliError, CliResult};

mod fit;
mod frf;
mod sensitivity;

use fit::fit_cmd;
use frf::frf;
use sensitivity::sensitivity_cmd;

#[derive(Args, Debug)]
pub struct FootArgs {
    #[command(subcommand)]
    pub command: FootCommand,
}

#[derive(Subcommand, Debug)]
pub enum FootCommand {
    /// Transmissibilities T1–T5 and normalised apparent mass (modulus, phase) of a parameter set.
    Frf(FrfArgs),
    /// Identify the 16 element parameters from measured curves (eq 4.17; GA-like DE then LM).
    Fit(FitArgs),
    /// Monte Carlo sensitivity of 4.4: COV of eq 4.19 with each parameter ~ N(value, 20 %).
    Sensitivity(SensitivityArgs),
}

/// Options shared by the commands: which model.
#[derive(Args, Debug, Clone)]
pub struct ModelArgs {
    /// Parameter file (default: the built-in models/foot_ankle.toml).
    #[arg(long, value_name = "FILE")]
    pub params: Option<PathBuf>,
    /// Element set in the parameter file.
    #[arg(long, default_value = "table25")]
    pub set: String,
    /// Relative-angle reading: subtracted-ankle (reproduces the thesis), geometric, subtracted,
    /// subtracted-toe.
    #[arg(long, default_value = "subtracted-ankle")]
    pub convention: String,
    /// Include the geometric stiffness of gravity and the static preloads (the thesis does not).
    #[arg(long)]
    pub geometric_stiffness: bool,
    /// Print one JSON document instead of the human text.
    #[arg(long)]
    pub json: bool,
}

#[derive(Args, Debug)]
pub struct FrfArgs {
    #[command(flatten)]
    pub model: ModelArgs,
    /// Lowest frequency, Hz.
    #[arg(long, default_value_t = 1.0)]
    pub fmin: f64,
    /// Highest frequency, Hz.
    #[arg(long, default_value_t = 100.0)]
    pub fmax: f64,
    /// Frequency step, Hz.
    #[arg(long, default_value_t = 1.0)]
    pub step: f64,
    /// Insole in series under e, f, g: `k=<N/m>,c=<N·s/m>`.
    #[arg(long, value_name = "k=..,c=..")]
    pub insole: Option<String>,
    /// Insole what-if scenario file (sets params, set, convention, insole and sweep).
    #[arg(long, value_name = "FILE", conflicts_with = "insole")]
    pub scenario: Option<PathBuf>,
    /// Write the curves as CSV (the `foot fit` data format).
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// Write a PNG plot in the style of Fig. 65.
    #[arg(long, value_name = "FILE")]
    pub png: Option<PathBuf>,
}

#[derive(Args, Debug)]
pub struct FitArgs {
    /// Measured-data CSV (format: `function,freq_hz,` then `re,im` or `modulus,phase_rad`).
    pub data: PathBuf,
    /// The set whose values start the local stage when `--generations 0`; the file's segments
    /// and masses are always used.
    #[command(flatten)]
    pub model: ModelArgs,
    /// Fit only the transmissibilities (w_am = 0, w_T = 1), as for Table 27.
    #[arg(long)]
    pub transmissibility_only: bool,
    /// Differential-evolution population.
    #[arg(long, default_value_t = 96)]
    pub population: usize,
    /// Differential-evolution generations (0: skip the global stage).
    #[arg(long, default_value_t = 2000)]
    pub generations: usize,
    /// Seed of the global stage.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

#[derive(Args, Debug)]
pub struct SensitivityArgs {
    #[command(flatten)]
    pub model: ModelArgs,
    /// Number of parameter sets.
    #[arg(long, default_value_t = 100)]
    pub sets: usize,
    /// Seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Relative standard deviation of each parameter.
    #[arg(long, default_value_t = 0.2)]
    pub relative_sd: f64,
}

pub fn run(args: FootArgs) -> CliResult {
    match args.command {
        FootCommand::Frf(a) => frf(a),
        FootCommand::Fit(a) => fit_cmd(a),
        FootCommand::Sensitivity(a) => sensitivity_cmd(a),
    }
}

impl ModelArgs {
    /// The model these arguments name, with `insole` under the feet if any.
    pub(super) fn build(&self, insole: Option<Insole>) -> Result<FootAnkleModel, CliError> {
        build_model(
            self.params.as_deref(),
            &self.set,
            &self.convention,
            self.geometric_stiffness,
            insole,
        )
    }
}

/// Load the parameter file `params` (default: the built-in one) and build the model.
pub(super) fn build_model(
    params: Option<&Path>,
    set: &str,
    convention: &str,
    geometric: bool,
    insole: Option<Insole>,
) -> Result<FootAnkleModel, CliError> {
    let (file, name) = match params {
        Some(p) => (
            FootAnkleFile::load(p).map_err(CliError::input)?,
            p.display().to_string(),
        ),
        None => (FootAnkleFile::builtin(), DEFAULT_PARAMS_NAME.to_string()),
    };
    let elements = file.set(set, &name).map_err(CliError::input)?;
    let convention = RelativeAngleConvention::from_name(convention).ok_or_else(|| {
        CliError::input(anyhow!(
            "unknown convention `{convention}` (geometric, subtracted, subtracted-ankle, subtracted-toe)"
        ))
    })?;
    let options = ModelOptions {
        convention,
        geometric_stiffness: if geometric {
            GeometricStiffness::Included
        } else {
            GeometricStiffness::Neglected
        },
        insole,
    };
    FootAnkleModel::new(&file.config(), &elements, options).map_err(CliError::input)
}

/// Parse `k=1e5,c=50`.
pub(super) fn parse_insole(text: &str) -> Result<Insole, CliError> {
    let (mut k, mut c) = (None, None);
    for part in text.split(',') {
        let (key, value) = part.split_once('=').ok_or_else(|| {
            CliError::input(anyhow!("--insole `{text}`: expected k=<N/m>,c=<N·s/m>"))
        })?;
        let v: f64 = value.trim().parse().map_err(|_| {
            CliError::input(anyhow!("--insole: `{}` is not a number", value.trim()))
        })?;
        match key.trim() {
            "k" => k = Some(v),
            "c" => c = Some(v),
            other => {
                return Err(CliError::input(anyhow!(
                    "--insole: unknown key `{other}` (k, c)"
                )));
            }
        }
    }
    Ok(Insole {
        stiffness_n_per_m: k.ok_or_else(|| CliError::input(anyhow!("--insole needs k=")))?,
        damping_n_s_per_m: c.unwrap_or(0.0),
    })
}
