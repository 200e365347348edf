//! What-if studies (`src/study`): the variants run in parallel, one twin per thread, and the
//! study is the same bits with one thread and with two.

use crate::common;
use deltatwin::scenario::run::{Plant, Progress};
use deltatwin::scenario::{LoadedScenario, Scenario};
use deltatwin::sim::plant::TwinPlant;
use deltatwin::study::{self, StudyReport, Variation};
use std::ops::ControlFlow;
use std::path::Path;

/// The study's report as JSON with the wall times (the only figure that may differ) zeroed.
fn without_wall_times(r: &StudyReport) -> String {
    let mut v = serde_json::to_value(r).unwrap();
    for run in v["runs"].as_array_mut().unwrap() {
        run["wall_time_s"] = serde_json::json!(0.0);
    }
    serde_json::to_string_pretty(&v).unwrap()
}

/// About 20 s of CPU (four short runs of the twin, each building its world): ignored by default,
/// run with `cargo test --release --test it study:: -- --ignored`.
#[test]
#[ignore]
fn study_is_bit_identical_with_one_and_two_threads() {
    let dir = tempfile::tempdir().unwrap();
    // One short sine on the rigid shipped machine, no recording: a tiny study of two variants.
    let path = common::shortened_scenario("scenarios/sine_edges_x.toml", dir.path(), |t| {
        t.replace("freq_hz = [5.0, 10.0, 15.0, 20.0]", "freq_hz = [20.0]")
            .replace("duration_s = 10.0", "duration_s = 0.3")
            + "\n[output]\nrrd = false\nplots = false\n"
    });
    let base = Scenario::load(&path).unwrap();
    let machine = common::machine();
    let variation = Variation::parse("machine.overrides.platform_mass_kg=16.8,2.4").unwrap();
    let make = |sc: &LoadedScenario| {
        TwinPlant::new(&machine, sc).map(|p| Box::new(p) as Box<dyn Plant + '_>)
    };
    let quiet = |_: usize, _: Progress| ControlFlow::Continue(());
    let run = |threads: usize, out: &Path| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| study::study(&base, &variation, out, None, &make, &quiet))
            .unwrap()
    };
    let (one_dir, two_dir) = (dir.path().join("one"), dir.path().join("two"));
    let one = run(1, &one_dir);
    let two = run(2, &two_dir);
    assert_eq!(one.runs.len(), 2);
    assert!(one.runs.iter().all(|r| r.complete));
    // The reports come in the order of the values, whatever finished first.
    let masses: Vec<String> = one.table.header[3..].to_vec();
    assert_eq!(
        masses,
        ["16.8", "2.4"].map(|v| format!("machine.overrides.platform_mass_kg = {v}"))
    );
    assert_eq!(without_wall_times(&one), without_wall_times(&two));
    for file in ["study.md", "study.csv"] {
        let a = std::fs::read(one_dir.join(file)).unwrap();
        let b = std::fs::read(two_dir.join(file)).unwrap();
        assert!(a == b, "{file} differs between one and two threads");
    }
    // The variants changed the physics (a study of identical runs would prove nothing).
    let results = |k: usize| serde_json::to_string(&one.runs[k].results).unwrap();
    assert_ne!(results(0), results(1));
}
