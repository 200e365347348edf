//! The MuJoCo peer (`benches/peers/mujoco_peer.py`, `mjcf.py`; issue 13 item 7): the same
//! mechanism generated as an MJCF from the URDF and the model file and stepped in MuJoCo,
//! against the twin's linear model (`deltatwin modal`, `modal frf`). What it guards: that the
//! peer the README's speed comparison rests on is still this machine — a change of the twin's
//! model (a servo loop, a damping law, a mass split) that the generator does not follow shows
//! here as a moved mode, not as a quietly stale table.
//!
//! Needs `python3 -m pip install numpy mujoco==4.1.0` (skipped with a notice without them,
//! a failure under `CI`). ≈ 7 s: the `--quick` run (modes, the drive FRF at the runner's step).

use crate::common::python_or_skip;
use std::path::Path;
use std::process::Command;

#[test]
fn mujoco_peer_modes_and_drive_frf_match_the_linear_model() {
    if !python_or_skip(
        "import numpy, mujoco; assert mujoco.__version__.startswith('4.1')",
        "the MuJoCo peer",
        "python3 -m pip install numpy mujoco==4.1.0",
    ) {
        return;
    }
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let out = tempfile::tempdir().unwrap();
    let run = Command::new("python3")
        .current_dir(root)
        .arg("benches/peers/mujoco_peer.py")
        .args(["--bin", env!("CARGO_BIN_EXE_deltatwin"), "--quick", "--out"])
        .arg(out.path())
        .output()
        .expect("run python3");
    assert!(
        run.status.success(),
        "mujoco_peer.py failed ({}): {}",
        run.status,
        String::from_utf8_lossy(&run.stderr)
    );
    let doc: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.path().join("mujoco_peer.json")).unwrap())
            .unwrap();
    let f = |v: &serde_json::Value, k: &str| v[k].as_f64().unwrap();
    for base in ["feet", "anchored"] {
        let m = &doc["modes"][base];
        assert_eq!(m["twin_dof"], m["mujoco_dof"], "{base}: degrees of freedom");
        let paired = m["fine_euler"]["paired"].as_array().unwrap();
        let twin_count = if base == "feet" { 9 } else { 3 };
        assert_eq!(
            m["twin_mode_count"], twin_count,
            "{base}: the twin's modes below 150 Hz"
        );
        // One MuJoCo pole per twin mode, none spurious (`pair_modes` would pair the nearest).
        assert_eq!(
            m["mujoco_mode_count"], twin_count,
            "{base}: MuJoCo's poles below 150 Hz"
        );
        assert_eq!(
            paired.len(),
            twin_count,
            "{base}: every mode below 150 Hz paired"
        );
        for p in paired {
            let (ft, fm) = (f(p, "twin_hz"), f(p, "mujoco_hz"));
            let (zt, zm) = (f(p, "twin_zeta"), f(p, "mujoco_zeta"));
            eprintln!("{base}: twin {ft:.3} Hz ζ {zt:.4}, MuJoCo {fm:.3} Hz ζ {zm:.4}");
            // Measured: within 0.09 % (the soft welds and tendon equalities, the base's
            // small-rotation joints) and ζ within 0.1 %.
            assert!(
                (fm / ft - 1.0).abs() < 2e-3,
                "{base}: {ft} Hz against {fm} Hz"
            );
            assert!((zm / zt - 1.0).abs() < 1e-2, "{base}: ζ {zt} against {zm}");
        }
    }
    let frf = &doc["drive_frf"]["runs"][0];
    assert_eq!(frf["integrator"], "Euler");
    let e = &frf["error"];
    eprintln!(
        "drive FRF at 1/8192 s: median {:.4}, worst {:.4} at {} Hz",
        f(e, "median"),
        f(e, "worst"),
        e["worst_at"]["freq_hz"]
    );
    // Measured: median 0.59 %, worst 2.28 % at 100 Hz (MuJoCo's Euler at the runner's step;
    // 0.67 % at 1/32768 s).
    assert!(f(e, "median") < 0.01, "{e}");
    assert!(f(e, "worst") < 0.04, "{e}");
}
