//! `sim::plant::step_convergence` (issue 13 item 1): the runner's path at several steps against
//! a finer reference. A small study (lines every 4 Hz to 28 Hz, reference 8 steps per lab
//! sample) keeps it in the default suite; the issue's study is `deltatwin bench step`.

use crate::common::repo_path;
use deltatwin::scenario::Scenario;
use deltatwin::sim::plant::step_convergence::{StepStudyOptions, step_convergence};

#[test]
fn step_errors_vanish_at_the_reference_and_shrink_with_the_step() {
    let mut s = Scenario::load(repo_path("scenarios/sine_edges_x.toml")).unwrap();
    s.scenario.machine.overrides.rigid = Some(false);
    let machine = deltatwin::job::scenario_machine(&s).unwrap();
    let options = StepStudyOptions {
        oversamplings: vec![4, 2],
        reference_oversampling: 8,
        period_s: 0.25,
        max_line_hz: 28.0,
        lead_in_periods: 4,
        ..StepStudyOptions::issue()
    };
    let study = step_convergence(&machine, &s, &options).unwrap();
    // Lines 4 … 28 Hz every 4 Hz, interleaved over the three axes.
    assert_eq!(study.reference.drive_frf.lines, 7);
    assert_eq!(study.reference.drive_frf.worst, 0.0);
    assert_eq!(study.reference.actuator_forces.rms, 0.0);
    let (fine, coarse) = (&study.cases[0], &study.cases[1]);
    let floor = study.reference_settling[0];
    println!("{fine:?}\n{coarse:?}\nreference settling {floor:?}");
    // The fade-in's transient left in the reference is below the differences the study reads.
    assert!(
        floor.worst.is_finite() && floor.worst < fine.drive_frf.worst,
        "{floor:?}"
    );
    assert!(fine.drive_frf.rms > 0.0 && fine.drive_frf.rms.is_finite());
    // Halving the step must bring the response closer to the reference.
    assert!(
        fine.drive_frf.rms < coarse.drive_frf.rms,
        "{fine:?} vs {coarse:?}"
    );
    assert!(fine.actuator_forces.rms < coarse.actuator_forces.rms);
    assert_eq!(fine.dt_s, 1.0 / (4.0 * 1024.0));
}
