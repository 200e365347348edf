//! Trajectory pre-check (issue 3): workspace box a warning; stroke, swing and motor torque hard
//! errors naming time, actuator and value.

use crate::common::machine;
use deltatwin::model::Machine;
use deltatwin::sim::trajectory::precheck;
use deltatwin::sim::{Multisine, RigidPayload as Payload, SimError, Twin, TwinConfig};

fn setup() -> (Machine, deltatwin::kinematics::dynamics::RigidDelta) {
    let m = machine();
    let d = Twin::new(&m, &TwinConfig::design(Payload::block(200.0, 0.0)))
        .unwrap()
        .rigid_delta()
        .clone();
    (m, d)
}

#[test]
fn design_signal_passes_with_workspace_warnings() {
    let (m, d) = setup();
    let sig = Multisine::design_2_2(22, 2.0, 0.5, 30.0);
    let p = precheck(
        &sig,
        &d,
        &m.limits,
        m.workspace_half_m,
        &m.drive,
        1.0 / 2000.0,
        2.0,
    )
    .unwrap();
    println!("{p:?}");
    assert!(
        p.peak_torque_nm
            .iter()
            .all(|t| *t > 0.0 && *t < p.torque_limit_nm)
    );
    // The 2.2 design signals exceed the nominal box (digest: ~24/23/38 mm): warnings, not errors.
    assert!(!p.warnings.is_empty());
}

#[test]
fn torque_limit_is_a_hard_error_naming_time_and_actuator() {
    let (m, d) = setup();
    // 60 m/s² vertical at 30 Hz (±1.7 mm): the reflected ~298 kg per actuator plus the load need
    // more than the 71.6 N·m peak torque.
    let sig = Multisine::sine(2, 30.0, 60.0);
    let e = precheck(
        &sig,
        &d,
        &m.limits,
        m.workspace_half_m,
        &m.drive,
        1.0 / 4000.0,
        0.1,
    )
    .unwrap_err();
    println!("{e}");
    match e {
        SimError::TorqueLimit {
            actuator,
            torque_nm,
            limit_nm,
            ..
        } => {
            assert!((1..=3).contains(&actuator) && torque_nm.abs() > limit_nm)
        }
        other => panic!("expected a torque error, got {other}"),
    }
}

#[test]
fn stroke_overrun_is_a_hard_trajectory_error() {
    let (m, d) = setup();
    // 1 m/s² at 0.5 Hz vertical: ±101 mm displacement, beyond the ±100 mm stroke.
    let sig = Multisine::sine(2, 0.5, 1.0);
    let e = precheck(
        &sig,
        &d,
        &m.limits,
        m.workspace_half_m,
        &m.drive,
        1.0 / 1000.0,
        2.0,
    )
    .unwrap_err();
    println!("{e}");
    assert!(matches!(e, SimError::Trajectory { .. }), "{e}");
}
