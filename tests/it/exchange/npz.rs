//! The state-space `.npz` loaded as Sandia Rattlesnake and scipy.signal load it, its FRF and
//! its discrete simulation reproduced by numpy/scipy (`tests/py/state_space_crosscheck.py`).

use crate::common::{python_or_skip, repo_path};
use crate::linear::{test_spec, twin_model};
use deltatwin::exchange::state_space_npz;
use deltatwin::linear::state_space;
use deltatwin::sim::BaseSupport;
use nalgebra::DVector;
use std::process::Command;

/// A deterministic broadband input: set-point accelerations of ≈ 1 m/s², forces of ≈ 10 N.
fn inputs(steps: usize, n: usize, set_points: usize) -> Vec<DVector<f64>> {
    let mut s: u64 = 0x9e37_79b9_7f4a_7c15;
    (0..steps)
        .map(|_| {
            DVector::from_fn(n, |i, _| {
                s = s
                    .wrapping_mul(6_364_136_223_846_793_005)
                    .wrapping_add(1_442_695_040_888_963_407);
                let r = (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
                r * if i < set_points { 2.0 } else { 20.0 }
            })
        })
        .collect()
}

#[test]
fn npz_loads_in_scipy_and_reproduces_our_frf_and_discrete_simulation() {
    if !python_or_skip(
        "import numpy, scipy.signal",
        "the state-space cross-check (python3 with numpy and scipy)",
        "python3 -m pip install numpy scipy (as .ci/run does)",
    ) {
        return;
    }
    let model = twin_model(BaseSupport::RubberFeet);
    let ss = state_space(&model, &test_spec(&model)).unwrap();
    let dt = 1.0 / 1024.0;
    let sd = ss.discretize_zoh(dt).unwrap();
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("continuous.npz"),
        state_space_npz(&ss).unwrap(),
    )
    .unwrap();
    std::fs::write(
        dir.path().join("discrete.npz"),
        state_space_npz(&sd).unwrap(),
    )
    .unwrap();
    let freq: Vec<f64> = (1..=100).map(|k| k as f64).collect();
    let h = ss.freq_response(&freq).unwrap();
    let part = |f: fn(&nalgebra::Complex<f64>) -> f64| -> Vec<Vec<Vec<f64>>> {
        h.iter()
            .map(|m| {
                (0..m.nrows())
                    .map(|o| (0..m.ncols()).map(|i| f(&m[(o, i)])).collect())
                    .collect()
            })
            .collect()
    };
    let u = inputs(2048, ss.b.ncols(), model.input_stiffness.ncols());
    let y = sd.simulate(&u).unwrap();
    let rows = |v: &[DVector<f64>]| -> Vec<Vec<f64>> {
        v.iter().map(|x| x.iter().copied().collect()).collect()
    };
    let ours = serde_json::json!({
        "freq_hz": freq,
        "frf_re": part(|c| c.re),
        "frf_im": part(|c| c.im),
        "u": rows(&u),
        "y": rows(&y),
    });
    std::fs::write(dir.path().join("ours.json"), ours.to_string()).unwrap();
    let out = Command::new("python3")
        .arg(repo_path("tests/py/state_space_crosscheck.py"))
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "python: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("scipy.json")).unwrap())
            .unwrap();
    eprintln!("scipy cross-check: {j:#}");
    for key in ["frf_drive", "frf_hammer", "zoh", "dlsim"] {
        let v = j[key].as_f64().unwrap();
        assert!(v < 1e-9, "{key}: {v:e}");
    }
    // The rotation and screw-force outputs at 1 Hz are small differences of large terms (a
    // stiff spring's force is k × a deformation of 1e-8 m per m of set-point): both
    // evaluations keep about 8 digits there (measured 4.3e-9 of the band's peak).
    let other = j["frf_other"].as_f64().unwrap();
    assert!(other < 1e-7, "frf_other: {other:e}");
    // scipy.signal.freqresp converts to zeros/poles/gain through a transfer-function
    // polynomial of degree = the state count (72): it loses digits (measured 1.5e-6 on the
    // drive channels); the dense evaluation above is the 1e-9 check.
    let fr = j["frf_freqresp"].as_f64().unwrap();
    assert!(fr < 1e-3, "freqresp: {fr:e}");
    assert_eq!(j["dt"].as_f64(), Some(dt));
    assert_eq!(j["states"].as_u64(), Some(ss.a.nrows() as u64));
    assert!(j["name_kinds"].as_array().unwrap().iter().all(|k| k == "U"));
    let names: Vec<&str> = j["names"]["output_names"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    let expected: Vec<&str> = ss.outputs.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(names, expected);
    let units: Vec<&str> = j["names"]["input_units"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    assert_eq!(units, ["m/s^2", "m/s^2", "m/s^2", "N", "N", "N"]);
}
