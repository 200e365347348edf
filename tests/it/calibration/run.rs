//! The calibration of the shipped model to the thesis EMA (issue 14 checks: each target within
//! 3 %, reproducible bit for bit across runs and thread counts), and the pairing by MAC.

use crate::common::{deltatwin, repo_path};
use deltatwin::calibration::objective::{pair, residuals, shape_mac, template_mac, twin_modes};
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

/// Issue 14's shape check: every calibrated mode paired with MAC ≥ 0.8, except the structure's
/// rotation (0.40), whose miss `a_rotation_mac_floor_costs_the_translation_split` explains.
#[test]
fn shipped_model_pairs_every_mode_but_the_structure_rotation_with_mac_at_least_0_8() {
    let t = Targets::load(repo_path("calibration/targets.toml")).unwrap();
    let src = ModelSource::read(&t.model_path).unwrap();
    let tm = twin_modes(&src, &[], BaseSupport::RubberFeet, t.file.max_freq_hz).unwrap();
    for (tg, p) in t.file.targets.iter().zip(pair(&tm, &t.file.targets)) {
        println!("{:<44} MAC {:.3}", tg.name, p.mac);
        if tg.template == "structure rotation on supports" {
            assert!(
                p.mac < 0.6,
                "the rotation's miss is gone ({:.3}): update the README",
                p.mac
            );
        } else {
            assert!(p.mac >= 0.8, "{}: MAC {:.3}", tg.name, p.mac);
        }
    }
}

/// The platform's pitch turns about the point where the link lines meet (≈ 0.2 m above the
/// TCP), not about the TCP: with that centre the pitch template matches the twin's pitch modes
/// (MAC ≈ 1); about the TCP they read ≈ 0.70, the rest being the TCP's sideways motion.
#[test]
fn the_pitch_template_turns_about_the_link_lines_meeting_point() {
    let t = Targets::load(repo_path("calibration/targets.toml")).unwrap();
    let src = ModelSource::read(&t.model_path).unwrap();
    let tm = twin_modes(&src, &[], BaseSupport::RubberFeet, t.file.max_freq_hz).unwrap();
    let pivot = tm.pitch_pivot_m.expect("the links are not parallel");
    assert!(pivot.x.abs() < 1e-9 && pivot.y.abs() < 1e-9, "{pivot}");
    assert!(
        (0.15..0.25).contains(&pivot.z),
        "pivot {pivot} m above the TCP"
    );
    let pitch: Vec<usize> = (0..tm.modes.len())
        .filter(|&m| (tm.modes[m].freq_hz - 48.0).abs() < 0.5)
        .collect();
    assert_eq!(pitch.len(), 2, "the pitch pair near 48 Hz");
    for m in pitch {
        let about_pivot = tm.template_mac(m, "platform pitch");
        let about_tcp = template_mac(&tm.modes[m], "platform pitch", None);
        println!(
            "{:.2} Hz: MAC {about_pivot:.4} about the pivot, {about_tcp:.4} about the TCP",
            tm.modes[m].freq_hz
        );
        assert!(about_pivot > 0.99, "{about_pivot}");
        assert!((0.6..0.8).contains(&about_tcp), "{about_tcp}");
    }
}

/// A MAC floor is a hinge: no residual at or above it, `w ln(floor / MAC)` below.
#[test]
fn a_mac_floor_adds_a_hinge_residual() {
    let t = Targets::load(repo_path("calibration/targets.toml")).unwrap();
    let src = ModelSource::read(&t.model_path).unwrap();
    let tm = twin_modes(&src, &[], BaseSupport::RubberFeet, t.file.max_freq_hz).unwrap();
    let mut targets = t.file.targets.clone();
    let pairs = pair(&tm, &targets);
    let plain = residuals(&tm, &targets, &pairs, (0.1, 0.2));
    let rot = targets
        .iter()
        .position(|x| x.template == "structure rotation on supports")
        .unwrap();
    targets[0].min_mac = Some(0.5);
    targets[rot].min_mac = Some(0.9);
    let floored = residuals(&tm, &targets, &pairs, (0.1, 0.2));
    assert_eq!(floored[..plain.len()], plain[..]);
    assert_eq!(floored.len(), plain.len() + 2);
    let mac0 = pairs[0].mac;
    assert!(mac0 > 0.5);
    assert_eq!(floored[plain.len()], 0.0, "MAC {mac0} above its floor");
    let expected = 0.2 * (0.9 / pairs[rot].mac).ln();
    assert!((floored[plain.len() + 1] - expected).abs() < 1e-12);
}

/// Why the structure's rotation keeps MAC 0.40: on a rigid base on isotropic feet the 25 / 30 Hz
/// split can only come from coupling one translation with the rotation (ring foot 1's factor,
/// an offset of the base's CoM; an elliptic ring's rocking anisotropy barely splits them: 23.3 /
/// 24.0 Hz at aspect 1.6, with the rocking down to 53 Hz). With 30 Hz uncoupled, 25 and
/// 37.6 Hz fix that coupling, and so the rotation's mixing with the translation. Forcing its MAC
/// to 0.8 (a floor weighted 5× a frequency) the best fit loses the split: the translations
/// miss by more than the 3 % tolerance (+6.6 % / −7.3 % when measured).
#[test]
fn a_rotation_mac_floor_costs_the_translation_split() {
    let text = std::fs::read_to_string(repo_path("calibration/targets.toml")).unwrap();
    let floored = text
        .replacen(
            "damping_rel_sd = 0.3",
            "mac_rel_sd = 0.002\ndamping_rel_sd = 0.3",
            1,
        )
        .replacen(
            "template = \"structure rotation on supports\"\nfreq_hz = 37.6",
            "template = \"structure rotation on supports\"\nfreq_hz = 37.6\nmin_mac = 0.8",
            1,
        );
    assert_eq!(floored.matches("\nmin_mac = ").count(), 1);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("targets.toml");
    let models = format!("\"{}/", repo_path("models").display());
    std::fs::write(&path, floored.replace("\"../models/", &models)).unwrap();
    let c = calibrate(&Targets::load(&path).unwrap()).unwrap();
    let mut worst_translation: f64 = 0.0;
    for r in &c.targets {
        let err = r.twin_hz.unwrap() / r.target_hz - 1.0;
        println!("{:<44} {:+.2} %  MAC {:.3}", r.name, 100.0 * err, r.mac);
        if r.template == "structure rotation on supports" {
            assert!(r.mac > 0.75, "the floor is not met: {}", r.mac);
        }
        if r.template == "structure translation on supports" {
            worst_translation = worst_translation.max(err.abs());
        }
    }
    assert!(
        worst_translation > 0.03,
        "the split survives the floor: {worst_translation}"
    );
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
    assert!(template_mac(m, "platform rotation about vertical", None) > 0.6);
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

/// `feet.layout_aspect`: an elliptic ring keeps the layout's two mirror planes, so the base's
/// rotation stays uncoupled from its translations (structure MAC ≈ 1 without ring foot 1's
/// asymmetry), and it barely splits the translations (rocking anisotropy couples them weakly).
#[test]
fn an_elliptic_ring_keeps_the_rotation_clean_and_barely_splits_the_translations() {
    use deltatwin::model::named::NamedValue;
    let t = Targets::load(repo_path("calibration/targets.toml")).unwrap();
    let src = ModelSource::read(&t.model_path).unwrap();
    let set = |key: &str, value: f64| NamedValue {
        key: key.into(),
        value,
        comment: None,
    };
    let tm = twin_modes(
        &src,
        &[
            set("compliance.feet.foot_1_stiffness_factor", 1.0),
            set("compliance.feet.layout_aspect", 1.6),
        ],
        BaseSupport::RubberFeet,
        t.file.max_freq_hz,
    )
    .unwrap();
    let p = pair(&tm, &t.file.targets);
    let rot = t
        .file
        .targets
        .iter()
        .position(|x| x.template == "structure rotation on supports")
        .unwrap();
    assert!(p[rot].mac > 0.99, "rotation MAC {}", p[rot].mac);
    let f = |i: usize| tm.modes[p[i].mode.unwrap()].freq_hz;
    let split = f(1) / f(0) - 1.0;
    println!(
        "translations {:.2} / {:.2} Hz, rotation {:.2} Hz",
        f(0),
        f(1),
        f(rot)
    );
    assert!(split > 0.005 && split < 0.06, "split {split}");
}
