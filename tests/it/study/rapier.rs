//! The same study on the rapier twin (one world per variant, built on the thread that runs it)
//! with one thread and with two: the same bytes.

use super::{make_plant, no_pending, quiet, report_bytes};
use crate::common;
use deltatwin::scenario::Scenario;
use deltatwin::study::{self, DesignRequest, RunSettings, Variation};

/// About 20 s of CPU (four short runs of the twin, each building its world): ignored by default,
/// run with `cargo test --release --test it study::rapier -- --ignored`.
#[test]
#[ignore]
fn study_is_bit_identical_with_one_and_two_threads() {
    let dir = tempfile::tempdir().unwrap();
    // One short sine on the rigid shipped machine, no recording: a tiny study of two variants.
    let path = common::shortened_scenario("scenarios/sine_edges_x.toml", dir.path(), |t| {
        t.replace("freq_hz = [5.0, 10.0, 15.0, 20.0]", "freq_hz = [20.0]")
            .replace("duration_s = 10.0", "duration_s = 1.0")
            + "\n[output]\nrrd = false\nplots = false\n"
    });
    let base = Scenario::load(&path).unwrap();
    let request = DesignRequest::Grid(vec![
        Variation::parse("machine.overrides.platform_mass_kg=16.8,2.4").unwrap(),
    ]);
    let run = |threads: usize, out: &std::path::Path| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                study::local(
                    &base,
                    &request,
                    RunSettings::default(),
                    out,
                    &make_plant,
                    &quiet,
                    &mut no_pending,
                )
            })
            .unwrap()
    };
    let (one_dir, two_dir) = (dir.path().join("one"), dir.path().join("two"));
    let (one, _) = run(1, &one_dir);
    run(2, &two_dir);
    assert!(one.complete());
    assert_eq!(one.table.header[3..], ["v0000", "v0001"]);
    assert_eq!(report_bytes(&one_dir), report_bytes(&two_dir));
    // The variants changed the physics (a study of identical runs would prove nothing).
    let column = |k: usize| {
        one.table
            .rows
            .iter()
            .map(|r| r[3 + k].clone())
            .collect::<Vec<_>>()
    };
    assert_ne!(column(0), column(1));
}
