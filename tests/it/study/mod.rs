//! Studies (`src/study`): the plan (grids, Latin hypercube and Monte Carlo samples, the sealed
//! manifest), shards (partition, Slurm's array variables, resumption, refusals), the merge (one
//! shard = four shards = the local study, bit for bit; partial merges), the statistics against
//! hand-computed oracles, the sbatch scripts. The CLI and a real Slurm cluster are in
//! `cli::study` and `.ci/slurm/study.sh`.
//!
//! The variants run on the linear plant (≈ 0.1 s each), so these tests run by default; the same
//! study on rapier with one and two threads is `rapier` (ignored: ≈ 20 s).

mod merge;
mod plan;
mod rapier;
mod shard;
mod slurm;
mod stats;
mod whatif;

use crate::common::shortened_scenario;
use deltatwin::model::Machine;
use deltatwin::scenario::run::{Plant, Progress, RunError};
use deltatwin::scenario::{LoadedScenario, PlantKind, Scenario};
use deltatwin::study::{DesignRequest, RunSettings, Variation};
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};

/// One short sine (20 Hz on x, 1 s) without recording or plots: a variant costs ≈ 0.1 s on the
/// linear plant. Written into `dir`.
pub fn quick_scenario(dir: &Path) -> PathBuf {
    shortened_scenario("scenarios/sine_edges_x.toml", dir, |t| {
        t.replace("freq_hz = [5.0, 10.0, 15.0, 20.0]", "freq_hz = [20.0]")
            .replace("duration_s = 10.0", "duration_s = 1.0")
            + "\n[output]\nrrd = false\nplots = false\n"
    })
}

pub fn load(path: &Path) -> LoadedScenario {
    Scenario::load(path).unwrap()
}

/// Every variant on the linear plant.
pub const LINEAR: RunSettings = RunSettings {
    duration_scale: None,
    plant: Some(PlantKind::Linear),
};

/// A grid of `a × b` variants over platform mass and rail stiffness.
pub fn grid(masses: &str, rails: &str) -> DesignRequest {
    DesignRequest::Grid(vec![
        Variation::parse(&format!("machine.overrides.platform_mass_kg={masses}")).unwrap(),
        Variation::parse(&format!("machine.overrides.rail_stiffness_factor={rails}")).unwrap(),
    ])
}

pub fn make_plant<'m>(
    machine: &'m Machine,
    sc: &LoadedScenario,
) -> Result<Box<dyn Plant + 'm>, RunError> {
    deltatwin::sim::scenario_plant(machine, sc)
}

pub fn quiet(_: usize, _: Progress) -> ControlFlow<()> {
    ControlFlow::Continue(())
}

pub fn no_pending(_: &deltatwin::study::Manifest, _: &[usize]) {}

/// The local study of `request` on the linear plant into `dir`, quietly.
pub fn local_linear(
    base: &LoadedScenario,
    request: &DesignRequest,
    dir: &Path,
) -> (
    deltatwin::study::StudyReport,
    deltatwin::study::ShardSummary,
) {
    deltatwin::study::local(
        base,
        request,
        LINEAR,
        dir,
        &make_plant,
        &quiet,
        &mut no_pending,
    )
    .unwrap()
}

/// The bytes of the merged report's files.
pub fn report_bytes(dir: &Path) -> Vec<(String, Vec<u8>)> {
    [
        "study.md",
        "study.csv",
        "variants.csv",
        "study.json",
        "study.png",
    ]
    .iter()
    .map(|f| {
        (
            f.to_string(),
            std::fs::read(dir.join(f)).unwrap_or_default(),
        )
    })
    .collect()
}
