//! Tests of `deltatwin::calibration`: the bounded least-squares solver against problems with
//! a known minimum, the MAC pairing, the targets file's refusals, and the calibration of the
//! shipped model (its targets met, reproducible bit for bit); the harmonic stage on the twin.

mod harmonic;
mod lsq;
mod run;
mod targets;

use crate::common::{repo_path, run_deltatwin};

/// `calibration/<file>` edited by `edit`, its relative paths made absolute, must exit 2 naming
/// `key`, writing nothing.
fn refused_edit(file: &str, edit: impl Fn(&str) -> String, key: &str) {
    let text = std::fs::read_to_string(repo_path("calibration").join(file)).unwrap();
    let edited = edit(&text);
    assert_ne!(edited, text, "the edit changed nothing");
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join(file);
    let abs = |d: &str| format!("\"{}/", repo_path(d).display());
    let edited = edited
        .replace("\"../models/", &abs("models"))
        .replace("\"../scenarios/", &abs("scenarios"))
        .replace(
            "\"harmonic_x_1.toml\"",
            &format!("{}harmonic_x_1.toml\"", abs("calibration")),
        );
    std::fs::write(&path, edited).unwrap();
    let out = run_deltatwin(&[
        "calibrate",
        path.to_str().unwrap(),
        "--out",
        dir.path().join("out.toml").to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains(key), "{key} not named in: {err}");
    assert!(!dir.path().join("out.toml").exists());
}
