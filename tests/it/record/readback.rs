//! The `.rrd` a run writes opens with the Python `rerun-sdk` of the crate's version (0.36.3),
//! with the documented entity paths and the values that were logged.

use crate::common::{machine, python_or_skip, repo_path};
use deltatwin::record::Recorder;
use std::process::Command;

/// Skip locally without the SDK; in CI (`CI` set) its absence is a failure.
fn require_python_rerun() -> bool {
    python_or_skip(
        "import rerun, sys; sys.exit(0 if rerun.__version__ == '0.36.3' else 1)",
        "the .rrd read-back (python3 with rerun-sdk==0.36.3)",
        "python3 -m pip install 'rerun-sdk[datafusion]==0.36.3' (as .ci/run does)",
    )
}

#[test]
fn rrd_opens_in_python_rerun_with_entity_paths_and_values() {
    if !require_python_rerun() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("readback.rrd");
    let machine = machine();
    let rec = Recorder::create(&path, "readback").unwrap();
    rec.log_machine(&machine).unwrap();
    let t: Vec<f64> = (0..1000).map(|k| k as f64 / 1024.0).collect();
    let v: Vec<f64> = t
        .iter()
        .map(|t| (2.0 * std::f64::consts::PI * 5.0 * t).sin())
        .collect();
    rec.log_series("signals/platform/accel_z", "accel_z", &t, &v)
        .unwrap();
    rec.log_spectrum(
        "spectra/platform/accel_z",
        &[1.0, 2.0, 3.0],
        &[0.1, 0.2, 0.3],
    )
    .unwrap();
    rec.log_markdown("report/summary", "# hello").unwrap();
    rec.finish().unwrap();

    let out = Command::new("python3")
        .arg(repo_path("tests/py/rrd_readback.py"))
        .arg(&path)
        .arg("/signals/platform/accel_z")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "python: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let entities: Vec<&str> = j["entities"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e.as_str().unwrap())
        .collect();
    for e in [
        "/machine/platform",
        "/machine/slider_1",
        "/machine/link_2/visual_0",
        "/signals/platform/accel_z",
        "/spectra/platform/accel_z",
        "/report/summary",
    ] {
        if e == "/machine/slider_1" {
            // Joints are not entities; bodies are.
            assert!(!entities.contains(&e));
            continue;
        }
        assert!(entities.contains(&e), "missing {e} in {entities:?}");
    }
    let got: Vec<f64> = j["series"]["/signals/platform/accel_z"]["values"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert_eq!(got.len(), v.len());
    for (a, b) in got.iter().zip(&v) {
        assert_eq!(a, b, "values must round-trip exactly (f64 scalars)");
    }
}
