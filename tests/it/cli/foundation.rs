//! The foundation's CLI: design figures, model check, and precise refusals of bad model files.

use crate::common::{repo_path, run_deltatwin as run, stdout_json as json};
use std::path::{Path, PathBuf};

/// A copy of the shipped model in a temporary folder, with `edit` applied to the URDF and
/// `edit_toml` to the parameter file.
pub(super) fn broken_model(
    edit: impl Fn(String) -> String,
    edit_toml: impl Fn(String) -> String,
) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let models = repo_path("models");
    let urdf = std::fs::read_to_string(models.join("delta_shaker.urdf")).unwrap();
    let toml = std::fs::read_to_string(models.join("delta_shaker.toml")).unwrap();
    std::fs::write(dir.path().join("delta_shaker.urdf"), edit(urdf)).unwrap();
    let p = dir.path().join("delta_shaker.toml");
    std::fs::write(&p, edit_toml(toml)).unwrap();
    (dir, p)
}

fn refused(path: &Path) -> String {
    let out = run(&["model", "check", path.to_str().unwrap()]);
    assert_eq!(
        out.status.code(),
        Some(2),
        "stdout: {}",
        String::from_utf8_lossy(&out.stdout)
    );
    assert!(
        out.stdout.is_empty(),
        "nothing on stdout for a refused model"
    );
    String::from_utf8(out.stderr).unwrap()
}

#[test]
fn design_json_gives_the_thesis_choice() {
    let v = json(&run(&["design", "--json"]));
    let c = &v["choice"];
    assert!((c["link_length_m"].as_f64().unwrap() - 0.215).abs() < 1e-12);
    assert!((c["base_radius_m"].as_f64().unwrap() - 0.420).abs() < 1e-12);
    assert!((c["cmin"].as_f64().unwrap() - 0.55).abs() < 0.005);
    assert!((c["cmax"].as_f64().unwrap() - 0.91).abs() < 0.005);
}

#[test]
fn design_cmin_flag_moves_the_choice_and_a_bad_link_range_exits_2() {
    let v = json(&run(&["design", "--cmin", "0.59", "--json"]));
    let c = &v["choice"];
    assert!(
        (c["link_length_m"].as_f64().unwrap() - 0.240).abs() < 1e-12,
        "{c}"
    );
    let out = run(&["design", "--link-mm", "150:100:5"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("link"));
}

#[test]
fn model_check_derives_the_thesis_geometry_from_the_urdf() {
    let v = json(&run(&[
        "model",
        "check",
        "models/delta_shaker.urdf",
        "--json",
    ]));
    assert!((v["base_radius_mm"].as_f64().unwrap() - 420.0).abs() < 1e-6);
    assert!((v["platform_radius_mm"].as_f64().unwrap() - 250.0).abs() < 1e-6);
    assert!((v["link_length_mm"].as_f64().unwrap() - 215.0).abs() < 1e-6);
    assert_eq!(v["loop_closures"].as_u64(), Some(2));
}

#[test]
fn drive_sizing_balances_eq_2_47() {
    let v = json(&run(&[
        "design",
        "drive",
        "--translating-kg",
        "232",
        "--json",
    ]));
    let a = v["max_vertical_accel_mps2"].as_f64().unwrap();
    let m = v["mass_per_actuator_kg"].as_f64().unwrap();
    let mr = v["reflected_mass_kg"].as_f64().unwrap();
    let f = v["peak_force_n"].as_f64().unwrap();
    assert!((m - 232.0 / 3.0).abs() < 1e-9);
    assert!(((mr + m) * a + m * 9.80665 - f).abs() < 1e-6 * f);
}

#[test]
fn bearing_check_reproduces_the_ball_bearing_static_load() {
    let v = json(&run(&["design", "bearings", "--json"]));
    assert!((v["ball"]["static_equivalent_n"].as_f64().unwrap() - 925.0).abs() < 1e-9);
}

#[test]
fn regression_joint_naming_a_missing_link_is_refused_with_its_name() {
    let (_d, p) = broken_model(
        |u| u.replacen("<child link=\"link_2\"/>", "<child link=\"link_22\"/>", 1),
        |t| t,
    );
    let e = refused(&p);
    assert!(
        e.contains("link_22") && e.contains("delta_shaker.urdf"),
        "{e}"
    );
}

#[test]
fn regression_negative_mass_is_refused_with_link_and_value() {
    let (_d, p) = broken_model(
        |u| u.replacen("<mass value=\"4.2\"/>", "<mass value=\"-4.2\"/>", 1),
        |t| t,
    );
    let e = refused(&p);
    assert!(
        e.contains("carriage_1") && e.contains("-4.2") && e.contains("mass"),
        "{e}"
    );
}

#[test]
fn regression_nan_is_refused_with_its_field() {
    let (_d, p) = broken_model(
        |u| u.replacen("<mass value=\"0.5\"/>", "<mass value=\"NaN\"/>", 1),
        |t| t,
    );
    let e = refused(&p);
    assert!(e.contains("link_1") && e.contains("NaN"), "{e}");
    let (_d, p) = broken_model(|u| u, |t| t.replacen("lead_m = 0.032", "lead_m = nan", 1));
    let e = refused(&p);
    assert!(e.contains("lead_m") && e.contains("NaN"), "{e}");
}

#[test]
fn regression_unknown_parameter_key_is_refused_with_line() {
    let (_d, p) = broken_model(
        |u| u,
        |t| t.replacen("stroke_m = 0.200", "strok_m = 0.200", 1),
    );
    let e = refused(&p);
    assert!(e.contains("strok_m") && e.contains("line"), "{e}");
}

#[test]
fn regression_unknown_role_name_is_refused() {
    let (_d, p) = broken_model(|u| u, |t| t.replacen("\"slider_3\"]", "\"slider_9\"]", 1));
    let e = refused(&p);
    assert!(
        e.contains("slider_9") && e.contains("roles.sliders[2]"),
        "{e}"
    );
}

#[test]
fn regression_inertia_violating_triangle_inequality_is_refused() {
    let (_d, p) = broken_model(
        |u| {
            let i = u.find("<link name=\"platform\">").unwrap();
            let (a, b) = u.split_at(i);
            let b = b.replacen("izz=\"", "izz=\"1000", 1);
            format!("{a}{b}")
        },
        |t| t,
    );
    let e = refused(&p);
    assert!(e.contains("platform") && e.contains("triangle"), "{e}");
}

#[test]
fn missing_model_file_exits_2_naming_it() {
    let out = run(&["model", "check", "models/nope.toml"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("nope.toml"));
}

#[test]
fn regression_link_compliance_out_of_range_is_refused_with_its_key() {
    let (_d, p) = broken_model(
        |u| u,
        |t| t.replace("poisson_ratio = 0.33 ", "poisson_ratio = 0.7 "),
    );
    let err = refused(&p);
    assert!(err.contains("link.poisson_ratio"), "{err}");
    let (_d, p) = broken_model(
        |u| u,
        |t| t.replace("section_side_m = 0.030 ", "section_side_m = -0.03 "),
    );
    let err = refused(&p);
    assert!(err.contains("link.section_side_m"), "{err}");
}

#[test]
fn regression_missing_link_compliance_section_is_refused() {
    let (_d, p) = broken_model(
        |u| u,
        |t| {
            let start = t.find("[compliance.link]").unwrap();
            let end = start + t[start..].find("\n[").unwrap() + 1;
            format!("{}{}", &t[..start], &t[end..])
        },
    );
    let err = refused(&p);
    assert!(err.contains("link"), "{err}");
}

#[test]
fn ema_with_a_zero_record_length_exits_2_naming_record_s() {
    let out = run(&["simulate", "ema", "--record-s", "0"]);
    assert_eq!(
        out.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("record_s"), "{err}");
}
