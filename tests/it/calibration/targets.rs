//! The targets file's refusals: every bad entry exits 2 naming the key.

fn refused(edit: impl Fn(&str) -> String, key: &str) {
    super::refused_edit("targets.toml", edit, key);
}

#[test]
fn unknown_parameter_is_refused_naming_it() {
    refused(
        |t| {
            t.replacen(
                "compliance.feet.circle_radius_m",
                "compliance.feet.circle_radius",
                1,
            )
        },
        "compliance.feet.circle_radius",
    );
}

#[test]
fn inverted_bounds_are_refused() {
    refused(
        |t| {
            t.replacen(
                "lower = 0.30\nupper = 0.85",
                "lower = 0.85\nupper = 0.30",
                1,
            )
        },
        "parameter[2].upper",
    );
}

#[test]
fn non_positive_bounds_are_refused() {
    refused(
        |t| t.replacen("lower = 1.0e4", "lower = -1.0e4", 1),
        "parameter[1].lower",
    );
}

#[test]
fn nan_target_is_refused() {
    refused(
        |t| t.replacen("freq_hz = 43.0", "freq_hz = nan", 1),
        "target[4].freq_hz",
    );
}

#[test]
fn unknown_template_and_unknown_key_are_refused() {
    refused(
        |t| {
            t.replacen(
                "template = \"platform rotation about vertical\"",
                "template = \"platform wobble\"",
                1,
            )
        },
        "target[4].template",
    );
    refused(|t| t.replacen("starts = 4", "startz = 4", 1), "startz");
}

#[test]
fn a_damping_ratio_out_of_range_or_without_its_sd_is_refused() {
    refused(
        |t| t.replacen("damping_ratio = 0.48", "damping_ratio = 1.5", 1),
        "target[5].damping_ratio",
    );
    refused(
        |t| {
            t.lines()
                .filter(|l| !l.starts_with("damping_rel_sd"))
                .collect::<Vec<_>>()
                .join("\n")
        },
        "damping_rel_sd",
    );
}

#[test]
fn a_mac_floor_out_of_range_or_without_its_sd_is_refused() {
    let floor = |v: &'static str| {
        move |t: &str| {
            t.replacen(
                "damping_rel_sd = 0.3",
                "mac_rel_sd = 0.05\ndamping_rel_sd = 0.3",
                1,
            )
            .replacen(
                "freq_hz = 43.0",
                &format!("freq_hz = 43.0\nmin_mac = {v}"),
                1,
            )
        }
    };
    refused(floor("nan"), "target[4].min_mac");
    refused(floor("1.5"), "target[4].min_mac");
    refused(floor("0.0"), "target[4].min_mac");
    refused(
        |t| t.replacen("freq_hz = 43.0", "freq_hz = 43.0\nmin_mac = 0.8", 1),
        "mac_rel_sd",
    );
}
