//! The clap arguments of `deltatwin study` and its subcommands, with their value parsers
//! (variations, spreads, shards, Slurm's time formats).
//!
//! Owns the command line's shape only; what the arguments ask for is read in [`super`]. May use
//! the library's parsers ([`deltatwin::study`]) and [`super::super::run::PlantArg`].

use super::super::run::PlantArg;
use clap::{Args, Subcommand};
use deltatwin::study::{Sampling, Shard, SpreadSpec, Variation};
use std::path::PathBuf;

#[derive(Args, Debug)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct StudyArgs {
    #[command(subcommand)]
    pub cmd: Option<StudyCmd>,
    #[command(flatten)]
    pub local: LocalArgs,
}

#[derive(Subcommand, Debug)]
pub enum StudyCmd {
    /// Write the study's manifest (its variants), deterministic from the arguments.
    Plan(PlanArgs),
    /// Run one shard of a planned study (default: the Slurm array task's, else all).
    Run(ShardArgs),
    /// Merge the variants' results into the study's report.
    Merge(MergeArgs),
    /// Write the sbatch scripts of a job array and its merge job (and submit them).
    Slurm(SlurmArgs),
}

/// What the study varies.
#[derive(Args, Debug, Clone)]
pub struct DesignArgs {
    /// Scenario file (TOML).
    #[arg(required = true)]
    pub file: Option<PathBuf>,
    /// A key and its values, e.g. `machine.overrides.platform_mass_kg=16.8,2.4`; several
    /// `--vary` make a full-factorial grid.
    #[arg(long, value_parser = parse_variation)]
    pub vary: Vec<Variation>,
    /// Named what-ifs instead of a grid or a sample: comma-separated items, each a `+`-joined
    /// set of baseline, anchored, light-platform, rails2, screw2, light-links
    /// (e.g. `baseline,rails2,light-platform+rails2`).
    #[arg(long)]
    pub whatif: Option<String>,
    /// Sampled study: this many variants (with `--spread`).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
    pub sample: Option<u64>,
    /// A key spread uniformly within nominal × (1 ± REL), e.g. `machine.overrides.rail_stiffness_factor=0.2`
    /// or `machine.parameters.compliance.link.twist_stiffness_nm_per_rad=0.2`.
    #[arg(long, value_parser = parse_spread)]
    pub spread: Vec<SpreadSpec>,
    /// Sampling of a sampled study.
    #[arg(long, value_enum, default_value = "latin-hypercube")]
    pub method: Sampling,
    /// Seed of the sampling.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Each variant gets its own excitation seed (default: the scenario's, common to all).
    #[arg(long)]
    pub reseed: bool,
    /// Scale every duration, 0 < F ≤ 1.
    #[arg(long)]
    pub duration_scale: Option<f64>,
    /// The simulator of every variant (default: the scenario's `machine.plant`, else rapier).
    #[arg(long, value_enum)]
    pub plant: Option<PlantArg>,
}

#[derive(Args, Debug)]
pub struct LocalArgs {
    #[command(flatten)]
    pub design: DesignArgs,
    /// Study directory (default: `out/<scenario>/study_<keys>_<first 8 digits of the plan's digest>`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Variants run at once (default: one per core). The results do not depend on it.
    #[arg(long, value_parser = clap::value_parser!(u16).range(1..))]
    pub threads: Option<u16>,
    #[arg(long)]
    pub json: bool,
}

#[derive(Args, Debug)]
pub struct PlanArgs {
    #[command(flatten)]
    pub design: DesignArgs,
    /// Study directory.
    #[arg(long)]
    pub out: PathBuf,
    #[arg(long)]
    pub json: bool,
}

#[derive(Args, Debug)]
pub struct ShardArgs {
    /// Study directory (with its `manifest.json`).
    pub dir: PathBuf,
    /// The shard `I/N` (default: `SLURM_ARRAY_TASK_ID`/`SLURM_ARRAY_TASK_COUNT` when set, else
    /// the whole study).
    #[arg(long, value_parser = parse_shard)]
    pub shard: Option<Shard>,
    /// Variants run at once (default: `SLURM_CPUS_PER_TASK` when set, else one per core).
    #[arg(long, value_parser = clap::value_parser!(u16).range(1..))]
    pub threads: Option<u16>,
    #[arg(long)]
    pub json: bool,
}

#[derive(Args, Debug)]
pub struct MergeArgs {
    /// Study directory.
    pub dir: PathBuf,
    /// Merge the results there are, naming the missing variants.
    #[arg(long)]
    pub partial: bool,
    #[arg(long)]
    pub json: bool,
}

#[derive(Args, Debug)]
pub struct SlurmArgs {
    /// Study directory.
    pub dir: PathBuf,
    /// Array tasks (shards), at most the number of variants (default: one per variant, at most 100).
    #[arg(long)]
    pub array_size: Option<usize>,
    /// CPUs per task (variants a task runs at once).
    #[arg(long, default_value_t = 1)]
    pub cpus_per_task: usize,
    /// Time limit per task: minutes, HH:MM:SS or D-HH:MM:SS (default: estimated by a probe run
    /// of the first variant here).
    #[arg(long, value_parser = parse_slurm_time)]
    pub time: Option<f64>,
    #[arg(long)]
    pub partition: Option<String>,
    /// The wall time per simulated second from a `deltatwin bench twin --json` output (run on a
    /// compute node: the compliant twin with servo and friction, the slowest plant, so an upper
    /// bound for a rapier study) instead of the probe run here.
    #[arg(long, conflicts_with = "time")]
    pub bench: Option<PathBuf>,
    /// The deltatwin binary the tasks run (default: this one).
    #[arg(long)]
    pub binary: Option<PathBuf>,
    /// Submit the job array and the merge job with sbatch.
    #[arg(long)]
    pub submit: bool,
    #[arg(long)]
    pub json: bool,
}

fn parse_variation(s: &str) -> Result<Variation, String> {
    Variation::parse(s).map_err(|e| e.to_string())
}
fn parse_spread(s: &str) -> Result<SpreadSpec, String> {
    SpreadSpec::parse(s).map_err(|e| e.to_string())
}
fn parse_shard(s: &str) -> Result<Shard, String> {
    Shard::parse(s).map_err(|e| e.to_string())
}

/// Slurm's time formats: `M`, `HH:MM:SS`, `D-HH:MM:SS`, as seconds.
fn parse_slurm_time(s: &str) -> Result<f64, String> {
    let bad = || format!("expected minutes, HH:MM:SS or D-HH:MM:SS, found `{s}`");
    let (days, rest) = match s.split_once('-') {
        Some((d, r)) => (d.parse::<u64>().map_err(|_| bad())?, r),
        None => (0, s),
    };
    let parts: Vec<u64> = rest
        .split(':')
        .map(|p| p.parse::<u64>().map_err(|_| bad()))
        .collect::<Result<_, _>>()?;
    let secs = match parts.as_slice() {
        [m] if days == 0 => m.checked_mul(60),
        [h, m, sec] if *m < 60 && *sec < 60 => h
            .checked_mul(3600)
            .and_then(|s| s.checked_add(m * 60 + sec)),
        _ => return Err(bad()),
    };
    // At most a year: Slurm's own limits are far below, and no overflow is possible.
    let total = secs.and_then(|s| days.checked_mul(86_400)?.checked_add(s));
    match total {
        Some(t) if t > 0 && t <= 366 * 86_400 => Ok(t as f64),
        _ => Err(format!("{}; at most a year", bad())),
    }
}
