//! `deltatwin::sim::pose`: the twin moved to a pose of its workspace by its drive (issue 12
//! item 2, the linear model about any pose). The linear model's agreement with rapier there is
//! in `sim::linear` (statics at a corner by default; the EMA and the drive FRF at two corners
//! among the long checks).

use deltatwin::sim::linear::{LinearBuild, twin_structure_at};
use deltatwin::sim::pose::{PoseMove, move_to_pose, pose_setpoints};
use deltatwin::sim::{RigidPayload, SimError, Twin};
use nalgebra::Vector3;

fn config() -> deltatwin::sim::TwinConfig {
    let mut cfg = crate::common::full_twin(RigidPayload::block(0.0, 0.0));
    cfg.payload = None;
    cfg
}

/// Where the drive puts the platform. The rigid machine (kinematic nuts): exactly at home +
/// offset (measured 1.4e-9 m: the move is the IK's). The compliant twin: at the pose's offset
/// from where it rests at home after as long a rest, within 50 µm (measured 26 µm at
/// (+20, +20, +30) mm, the same with the links split: the machine's static deflection under
/// its own weight changes with the pose, which a position loop on the motor side does not see).
#[test]
fn move_to_pose_brings_the_platform_to_the_pose() {
    let m = crate::common::machine();
    let cfg = config();
    let steps = ((PoseMove::RAMP_S + PoseMove::HOLD_S) / cfg.solver.dt_s).round() as usize;
    let mut rest = Twin::new(&m, &cfg).unwrap();
    for _ in 0..steps {
        rest.step_with(&m.home_slider_m, &[0.0; 3], &[0.0; 3]);
    }
    let settled_home = rest.platform_position_m();
    for offset in [[0.020, 0.020, 0.030], [-0.020, 0.010, -0.030]] {
        let mut rigid = Twin::new(&m, &deltatwin::sim::TwinConfig::rigid()).unwrap();
        move_to_pose(&mut rigid, &m, &PoseMove::to(offset)).unwrap();
        let exact = rigid.platform_position_m() - m.home_platform_m - Vector3::from(offset);
        let mut t = Twin::new(&m, &cfg).unwrap();
        let q = move_to_pose(&mut t, &m, &PoseMove::to(offset)).unwrap();
        assert_eq!(q, pose_setpoints(&m, offset).unwrap());
        let moved = t.platform_position_m() - settled_home;
        let err = (moved - Vector3::from(offset)).norm();
        println!(
            "pose {offset:?} m: rigid off by {:.2e} m; compliant moved {moved:?} m, off by {err:.3e} m",
            exact.norm()
        );
        assert!(
            exact.norm() < 1e-8,
            "rigid machine {exact:?} m from the pose"
        );
        assert!(err < 5e-5, "platform {err:.3e} m from the pose");
        let r = t.platform_rotation_rad().norm();
        assert!(r < 1e-3, "platform turned {r:.3e} rad at the pose");
    }
}

/// A home pose takes no step, and the model at home is the one without poses: the mode table
/// `deltatwin modal` printed (on the feet, servo, pre-sliding tangents,
/// k·h at 1/32000 s), to its printed 0.01 Hz. Guards the home model against the joints' force
/// point rule (`sim::linear::read::force_point`: frame 2's origin snapped onto frame 1's locked
/// axes, equal to frame 1's origin at home only to rounding).
#[test]
fn a_home_pose_takes_no_step_and_the_home_model_is_unchanged() {
    use deltatwin::linear::{LinearOptions, assemble, modes};
    use deltatwin::sim::SolverSettings;
    let m = crate::common::machine();
    let cfg = config();
    let mut t = Twin::new(&m, &cfg).unwrap();
    move_to_pose(&mut t, &m, &PoseMove::to([0.0; 3])).unwrap();
    assert_eq!(t.steps(), 0);
    let s = twin_structure_at(&m, &cfg, LinearBuild::default(), &PoseMove::to([0.0; 3])).unwrap();
    let opts = LinearOptions {
        numerical_damping_step_s: Some(SolverSettings::COMPLIANT_DT_S),
    };
    let model = assemble(&s, opts).unwrap();
    let f: Vec<f64> = modes(&model, Some(200.0))
        .unwrap()
        .iter()
        .map(|md| md.freq_hz)
        .collect();
    // Printed at 5d8cb6c; re-read (not recomputed by this code) when the rotor inerter of
    // issue 14 changed the machine and its calibration, and again when the servo's PI velocity
    // loop and the hysteretic feet did (recalibrated: 48.06 → 47.96, 90.98 → 90.64, 148.08 →
    // 143.74, 189.95 → 192.71 Hz; the feet's storage stiffness rises with frequency).
    let golden = [
        25.00, 30.00, 37.60, 43.00, 47.96, 48.00, 85.00, 90.64, 143.74, 192.71,
    ];
    println!("home modes {f:.3?}");
    assert_eq!(f.len(), golden.len(), "{f:?}");
    for (a, b) in f.iter().zip(golden) {
        assert!(
            (a - b).abs() <= 0.005 + 1e-9,
            "{a} Hz against the golden {b} Hz"
        );
    }
}

/// Poses outside the nominal box (±20 / ±20 / ±30 mm) or not finite are refused, naming the
/// axis; the box's own corner is inside.
#[test]
fn poses_outside_the_workspace_are_refused_naming_the_axis() {
    let m = crate::common::machine();
    assert!(pose_setpoints(&m, [0.020, -0.020, 0.030]).is_ok());
    for (offset, axis) in [
        ([0.0201, 0.0, 0.0], "x"),
        ([0.0, -0.0201, 0.0], "y"),
        ([0.0, 0.0, -0.0301], "z"),
        ([0.0, f64::NAN, 0.0], "y"),
    ] {
        match pose_setpoints(&m, offset) {
            Err(SimError::PoseOutsideWorkspace { axis: a, .. }) => assert_eq!(a, axis),
            other => panic!("{offset:?}: expected a refusal on {axis}, got {other:?}"),
        }
    }
    // Moves that would jump: a ramp of 0 s or of one step (peak acceleration beyond
    // `PoseMove::MAX_ACCEL_MPS2`), a rest that is not finite; none takes a step.
    let mut t = Twin::new(&m, &config()).unwrap();
    for (ramp_s, hold_s) in [
        (0.0, 0.25),
        (-0.25, 0.25),
        (1e-4, 0.25),
        (0.25, f64::INFINITY),
        (0.25, -1.0),
    ] {
        let bad = PoseMove {
            ramp_s,
            hold_s,
            ..PoseMove::to([0.01, 0.0, 0.0])
        };
        assert!(
            matches!(
                move_to_pose(&mut t, &m, &bad),
                Err(SimError::InvalidPoseMove { .. })
            ),
            "ramp {ramp_s} s, rest {hold_s} s"
        );
    }
    assert_eq!(t.steps(), 0, "a refused move takes no step");
    // The same bound on the periodic runs' lead-in (the pose's ramp there) and on the EMA's
    // settling time (its first half is the ramp), checked before any step.
    let sig = deltatwin::sim::Multisine::schroeder(2, 1.0, 10, 0.1);
    let cfg = config();
    for lead_in_s in [1e-5, -0.5] {
        let short =
            deltatwin::sim::record_periodic_at(&m, &cfg, &sig, 1.0, 1, lead_in_s, [0.01, 0.0, 0.0]);
        assert!(
            matches!(short, Err(SimError::InvalidPoseMove { .. })),
            "lead-in {lead_in_s} s: {:?}",
            short.err()
        );
    }
    let opts = deltatwin::sim::modal::ModalOptions {
        pose_offset_m: [0.02, 0.0, 0.0],
        settle_s: 0.0,
        ..Default::default()
    };
    let hits = deltatwin::sim::modal::Hit::default_set(&m);
    let ema = deltatwin::sim::modal::virtual_ema(&m, &cfg, &hits, &opts);
    assert!(
        matches!(ema, Err(SimError::InvalidPoseMove { .. })),
        "{:?}",
        ema.err()
    );
}

/// The linear model about a pose is another machine than at home where the link angles change
/// (a lateral offset: the platform's stiffness changes; measured at (+20, +20, 0) mm: see the
/// printout, some mode moves by more than 1 %), and nearly the same one under a pure vertical
/// offset, which moves the three sliders alike and leaves every link angle as it was (only the
/// heights change: the carriages' on their rails, the platform's above the feet): every mode
/// within 1 %, measured 0.84 % at +30 mm on the structure's 85 Hz rocking on its feet, whose
/// inertia grows with the platform's height (before the rotor inerter of issue 14 the nuts'
/// reactionless 3 × 298 kg rode in that mode and the largest move was 0.24 %). Guards against a
/// pose that is not read, or read without its geometry.
#[test]
fn the_linear_model_changes_with_the_pose() {
    use deltatwin::linear::{LinearOptions, assemble, modes};
    let m = crate::common::machine();
    let cfg = config();
    let freqs = |offset: [f64; 3]| -> Vec<f64> {
        let s = twin_structure_at(&m, &cfg, LinearBuild::default(), &PoseMove::to(offset)).unwrap();
        let model = assemble(&s, LinearOptions::default()).unwrap();
        modes(&model, Some(300.0))
            .unwrap()
            .iter()
            .map(|md| md.freq_hz)
            .collect()
    };
    // The modes below 250 Hz at home against as many at the pose (a pose may move one across
    // 250 Hz: the 242 Hz pitch to 258 Hz at (+20, +20, 0) mm).
    let largest_move = |a: &[f64], b: &[f64]| {
        let n = a.iter().filter(|&&f| f < 250.0).count();
        assert!(b.len() >= n, "{a:?} against {b:?}");
        a[..n]
            .iter()
            .zip(b)
            .map(|(x, y)| (y / x - 1.0).abs())
            .fold(0.0, f64::max)
    };
    let home = freqs([0.0; 3]);
    let up = freqs([0.0, 0.0, 0.030]);
    let aside = freqs([0.020, 0.020, 0.0]);
    println!("home  {home:.2?}\nup    {up:.2?}\naside {aside:.2?}");
    let moves: Vec<f64> = home
        .iter()
        .zip(&up)
        .map(|(a, b)| 100.0 * (b / a - 1.0))
        .collect();
    println!("up, per mode (%): {moves:.3?}");
    let (d_up, d_aside) = (largest_move(&home, &up), largest_move(&home, &aside));
    println!(
        "largest move: up {:.3} %, aside {:.3} %",
        100.0 * d_up,
        100.0 * d_aside
    );
    assert!(d_up < 0.01, "a vertical offset moved a mode by {d_up}");
    assert!(
        d_aside > 0.01,
        "no mode moved by 1 % at (+20, +20, 0) mm: {d_aside}"
    );
}
