//! The calibration of the shipped model to the thesis EMA (issue 14 checks: each target within
//! 3 %, reproducible bit for bit across runs and thread counts), and the pairing by MAC.

use crate::common::{deltatwin, repo_path};
use deltatwin::calibration::objective::{pair, shape_mac, template_mac, twin_modes};
use deltatwin::calibration::{Targets, calibrate};
use deltatwin::model::named::ModelSource;
use deltatwin::sim::BaseSupport;

/// The shipped model is the calibrated one: at its own values every target is met within 3 %
/// (the check of issue 14), paired by MAC on the template's subsystem.
#[test]
fn shipped_model_meets_the_ema_targets() {
    let t = Targets::load(repo_path("calibration/targets.toml")).unwrap();
    let src = ModelSource::read(&t.model_path).unwrap();
    let tm = twin_modes(&src, &[], BaseSupport::RubberFeet, t.file.max_freq_hz).unwrap();
    let pairs = pair(&tm, &t.file.targets);
    for (tg, p) in t.file.targets.iter().zip(&pairs) {
        let m = &tm.modes[p.mode.expect("paired")];
        println!(
            "{:<44} target {:6.2} Hz  twin {:6.2} Hz  MAC {:.2}",
            tg.name, tg.freq_hz, m.freq_hz, p.mac
        );
        assert!(
            (m.freq_hz / tg.freq_hz - 1.0).abs() < 0.03,
            "{}: {} Hz",
            tg.name,
            m.freq_hz
        );
        // Issue 14: damping within 30 % of its target, where the thesis gives one.
        if let Some(z) = tg.damping_ratio {
            println!("{:<44} target ζ {z:.3}  twin ζ {:.3}", "", m.damping_ratio);
            assert!(
                (m.damping_ratio / z - 1.0).abs() < 0.3,
                "{}: ζ {}",
                tg.name,
                m.damping_ratio
            );
        }
    }
    assert!(t.file.targets.iter().any(|t| t.damping_ratio.is_some()));
}

#[test]
fn pairing_follows_the_template_not_the_order() {
    let t = Targets::load(repo_path("calibration/targets.toml")).unwrap();
    let src = ModelSource::read(&t.model_path).unwrap();
    let tm = twin_modes(&src, &[], BaseSupport::RubberFeet, t.file.max_freq_hz).unwrap();
    let mut reversed = t.file.targets.clone();
    reversed.reverse();
    let a = pair(&tm, &t.file.targets);
    let mut b = pair(&tm, &reversed);
    b.reverse();
    assert_eq!(a, b);
    // The yaw target goes to a mode whose platform shape is mostly rotation about vertical
    // (0.70 on the calibrated model, where the yaw mixes with the structure's rotation).
    let yaw = t
        .file
        .targets
        .iter()
        .position(|x| x.template.contains("vertical"))
        .unwrap();
    let m = &tm.modes[a[yaw].mode.unwrap()];
    assert!(template_mac(m, "platform rotation about vertical") > 0.6);
    assert!((shape_mac(&m.shape, &m.shape) - 1.0).abs() < 1e-12);
}

/// Reproducible: the calibrated file is bit-identical across runs and thread counts (the
/// solver is single-threaded; RAYON_NUM_THREADS must not matter).
#[test]
#[ignore = "long check (~60 s on the 2-core machine): cargo test --release --test it -- --ignored"]
fn calibration_is_bit_identical_across_runs_and_threads() {
    // One output path (the command, --out included, is part of the file's provenance).
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("calibrated.toml");
    let mut files = Vec::new();
    for threads in ["1", "2", "1"] {
        let o = deltatwin()
            .env("RAYON_NUM_THREADS", threads)
            .args(["calibrate", "calibration/targets.toml", "--out"])
            .arg(&out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        files.push(std::fs::read(&out).unwrap());
    }
    assert_eq!(files[0], files[1]);
    assert_eq!(files[0], files[2]);
    // The library call gives a fit within 3 % on every target.
    let t = Targets::load(repo_path("calibration/targets.toml")).unwrap();
    let c = calibrate(&t).unwrap();
    for r in &c.targets {
        assert!(r.residual.abs() < 0.03, "{}: {}", r.name, r.residual);
    }
}

/// A digital cascade puts its Padé spring (`4c/τ − k`, ≈ 37 × k at 4 kHz) in the servo axis,
/// which the pairing's strain-energy shares would count: the calibration refuses it, naming the
/// key, instead of pairing by distorted shares.
#[test]
fn calibration_refuses_a_digital_cascade_naming_the_key() {
    use deltatwin::model::named::NamedValue;
    let t = Targets::load(repo_path("calibration/targets.toml")).unwrap();
    let src = ModelSource::read(&t.model_path).unwrap();
    let rate = NamedValue {
        key: "compliance.servo.controller_rate_hz".into(),
        value: 4000.0,
        comment: None,
    };
    let err = twin_modes(&src, &[rate], BaseSupport::RubberFeet, 150.0)
        .map(|_| ())
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("compliance.servo.controller_rate_hz") && err.contains("4000"),
        "{err}"
    );
}
