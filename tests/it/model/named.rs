//! Named model-file parameters (`model::named`): read, changed for one load, written back with
//! the file's comments kept.

use crate::common::repo_path;
use deltatwin::model::named::{ModelSource, NamedValue};

fn nv(key: &str, value: f64, comment: Option<&str>) -> NamedValue {
    NamedValue {
        key: key.into(),
        value,
        comment: comment.map(str::to_string),
    }
}

#[test]
fn a_named_value_changes_the_loaded_machine_only() {
    let src = ModelSource::read(repo_path("models/delta_shaker.toml")).unwrap();
    let key = "compliance.feet.circle_radius_m";
    let before = src.get(key).unwrap();
    let m = src.machine_with(&[nv(key, 0.61, None)]).unwrap();
    assert_eq!(
        m.params.compliance.as_ref().unwrap().feet.circle_radius_m,
        0.61
    );
    assert_eq!(src.get(key).unwrap(), before);
}

#[test]
fn unknown_or_non_numeric_keys_are_refused_by_name() {
    let src = ModelSource::read(repo_path("models/delta_shaker.toml")).unwrap();
    for key in [
        "compliance.feet.radius_m",
        "compliance.feet",
        "urdf",
        "roles.base",
    ] {
        let e = src.get(key).unwrap_err().to_string();
        assert!(e.contains(key), "{e}");
        assert!(src.machine_with(&[nv(key, 1.0, None)]).is_err());
    }
}

#[test]
fn written_text_keeps_the_comments_and_reloads() {
    let src = ModelSource::read(repo_path("models/delta_shaker.toml")).unwrap();
    let key = "compliance.link.twist_stiffness_nm_per_rad";
    let text = src
        .text_with(&[nv(key, 6.5e4, Some("calibration: a test"))], None)
        .unwrap();
    let original = std::fs::read_to_string(repo_path("models/delta_shaker.toml")).unwrap();
    // Every comment line of the original is still there.
    for line in original.lines().filter(|l| l.trim_start().starts_with('#')) {
        assert!(text.contains(line), "lost: {line}");
    }
    let line = text
        .lines()
        .find(|l| l.starts_with("twist_stiffness_nm_per_rad"))
        .unwrap();
    assert!(
        line.contains("65000") && line.contains("# calibration: a test"),
        "{line}"
    );
    let params: toml::Table = toml::from_str(&text).unwrap();
    assert_eq!(
        params["compliance"]["link"]["twist_stiffness_nm_per_rad"].as_float(),
        Some(6.5e4)
    );
}
