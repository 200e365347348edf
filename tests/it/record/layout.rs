//! A scenario's recording as a user opens it, read back with the Python Rerun SDK: the blueprint
//! names the views a vibration engineer looks at first, and series that share a time base are
//! stored as one entity (one time column) each, the per-chain channels at a quarter of the lab
//! rate.

use crate::common::{python_or_skip, repo_path, run_deltatwin, shortened_scenario};
use std::process::Command;

fn require_python_rerun() -> bool {
    python_or_skip(
        "import rerun, json",
        "the .rrd layout read-back (python3 with rerun-sdk==0.36.3)",
        "python3 -m pip install 'rerun-sdk[datafusion]==0.36.3' (as .ci/run does)",
    )
}

/// One 5 Hz sine of 1 s on the rigid twin (the edge test's scenario, shortened).
fn short_sine_scenario(dir: &std::path::Path) -> std::path::PathBuf {
    shortened_scenario("scenarios/sine_edges_x.toml", dir, |s| {
        s.replace("freq_hz = [5.0, 10.0, 15.0, 20.0]", "freq_hz = [5.0]")
            .replace("duration_s = 10.0", "duration_s = 1.0")
    })
}

#[test]
fn recording_opens_on_the_blueprint_with_one_time_column_per_group() {
    if !require_python_rerun() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let scenario = short_sine_scenario(dir.path());
    let out = dir.path().join("out");
    let run = run_deltatwin(&[
        "run",
        scenario.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let rrd = out.join("sine_edges_x.rrd");
    let py = Command::new("python3")
        .arg(repo_path("tests/py/rrd_layout.py"))
        .arg(&rrd)
        .output()
        .unwrap();
    assert!(
        py.status.success(),
        "python: {}",
        String::from_utf8_lossy(&py.stderr)
    );
    let j: serde_json::Value = serde_json::from_slice(&py.stdout).unwrap();
    let views: Vec<(String, String)> = j["views"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| (v[0].as_str().unwrap().into(), v[1].as_str().unwrap().into()))
        .collect();
    for (name, class) in [
        ("Machine", "3D"),
        ("Platform x: target vs measured, m/s²", "TimeSeries"),
        ("Platform z: target vs measured, m/s²", "TimeSeries"),
        ("Thesis vs twin", "TextDocument"),
        ("Edge accelerometers, m/s²", "TimeSeries"),
        ("Sliders", "TimeSeries"),
        ("Cardans", "TimeSeries"),
    ] {
        assert!(
            views.contains(&(name.to_string(), class.to_string())),
            "view {name} ({class}) missing from {views:?}"
        );
    }
    let series = &j["series"];
    // The lead-in and the 1 s sine at 1024 Hz: one row per lab sample, target and platform in
    // each row of the per-axis entity.
    let accel = &series["/signals/accel/x_mps2"];
    let rows = accel["rows"].as_u64().unwrap();
    assert!(rows >= 1024, "{accel}");
    assert_eq!(accel["width"], serde_json::json!([2]), "{accel}");
    // Every edge accelerometer in one row (at least the thesis's eight of Tables 21–23).
    let edges = &series["/signals/edge/accel_mps2"]["width"][0];
    assert!(edges.as_u64().unwrap() >= 8, "{edges}");
    for chain_group in ["/signals/slider/force_n", "/signals/link/axial_force_n"] {
        let g = &series[chain_group];
        assert_eq!(g["width"], serde_json::json!([3]), "{chain_group}: {g}");
        assert_eq!(
            g["rows"].as_u64().unwrap(),
            rows.div_ceil(4),
            "{chain_group}: {g}"
        );
    }
    assert_eq!(
        series["/signals/cardan/2/moment_nm"]["width"],
        serde_json::json!([3])
    );
}

/// The static bar charts of a recording (`bars`: entity → values, abscissa; NaN read as `None`)
/// and the blueprint's views (`views`).
fn bars(rrd: &std::path::Path) -> serde_json::Value {
    let py = Command::new("python3")
        .arg(repo_path("tests/py/rrd_bars.py"))
        .arg(rrd)
        .output()
        .unwrap();
    assert!(
        py.status.success(),
        "python: {}",
        String::from_utf8_lossy(&py.stderr)
    );
    serde_json::from_slice(&py.stdout).unwrap()
}

fn floats(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .unwrap_or_else(|| panic!("not an array: {v}"))
        .iter()
        .map(|x| x.as_f64().unwrap_or(f64::NAN))
        .collect()
}

fn view_names(j: &serde_json::Value) -> Vec<String> {
    j["views"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v[0].as_str().unwrap().to_string())
        .collect()
}

fn close(a: &[f64], b: &[f64], what: &str) {
    assert_eq!(a.len(), b.len(), "{what}: {a:?} vs {b:?}");
    for (x, y) in a.iter().zip(b) {
        assert!(
            (x - y).abs() <= 1e-12 * y.abs().max(1.0) || (x.is_nan() && y.is_nan()),
            "{what}: {a:?} vs {b:?}"
        );
    }
}

/// The multisine's result in the recording (on the runner's linear test plant): the target ±
/// tolerance band over the analysis band in the measured spectrum's view, the crosstalk bars
/// equal to the report's ratios.
#[test]
fn multisine_recording_holds_the_tolerance_band_and_the_crosstalk_bars() {
    use crate::scenario::run::{CROSSTALK_X, run_ok, scenario};
    use deltatwin::scenario::run::Results;
    if !require_python_rerun() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let (r, _) = run_ok(&scenario("ct", CROSSTALK_X), dir.path());
    let rrd = dir.path().join("ct.rrd");
    let all = bars(&rrd);
    let j = &all["bars"];
    let Results::Multisine {
        axes,
        crosstalk: Some(c),
        ..
    } = &r.results
    else {
        panic!("no crosstalk")
    };
    // CROSSTALK_X: band 1–50 Hz, default tolerance 3 dB, X driven only.
    let gain = 10f64.powf(3.0 / 20.0);
    let x = &axes[0];
    let (f, target): (Vec<f64>, Vec<f64>) = x
        .spectrum_freq_hz
        .iter()
        .zip(&x.reference_mps2)
        .filter(|(f, _)| (1.0..=50.0).contains(*f))
        .map(|(f, r)| (*f, *r))
        .unzip();
    assert!(f.len() > 10, "{f:?}");
    let up = &j["/spectra/tolerance/accel_x_upper_mps2"];
    let lo = &j["/spectra/tolerance/accel_x_lower_mps2"];
    close(&floats(&up["abscissa"]), &f, "upper abscissa, Hz");
    close(&floats(&lo["abscissa"]), &f, "lower abscissa, Hz");
    let want_up: Vec<f64> = target.iter().map(|t| t * gain).collect();
    let want_lo: Vec<f64> = target.iter().map(|t| t / gain).collect();
    close(&floats(&up["values"]), &want_up, "target + 3 dB");
    close(&floats(&lo["values"]), &want_lo, "target − 3 dB");
    // Undriven axes have no tolerance band; every axis keeps its measured spectrum.
    assert!(j.get("/spectra/tolerance/accel_y_upper_mps2").is_none());
    close(
        &floats(&j["/spectra/platform/accel_x_mps2"]["values"]),
        &x.spectrum_mps2,
        "measured spectrum x",
    );
    for (k, a) in ["x", "y", "z"].iter().enumerate() {
        let e = format!("/results/crosstalk/driven_x/{a}_pct_of_reference");
        close(
            &floats(&j[&e]["values"]),
            &[100.0 * c.ratio_to_reference[k]],
            &e,
        );
    }
    let views = view_names(&all);
    for v in [
        "Spectrum x against target ± tolerance, m/s² per line",
        "Crosstalk, driven x: RMS per axis, % of the target",
    ] {
        assert!(views.iter().any(|n| n == v), "{v} missing from {views:?}");
    }
}

/// The sine test's edge differences and rocking phase, and the stepped sine's 1X–4X, as bars
/// over the test frequencies equal to the report's figures.
#[test]
fn sine_and_stepped_sine_recordings_hold_edge_rocking_and_harmonic_bars() {
    use crate::scenario::run::{run_ok, scenario};
    use deltatwin::scenario::run::Results;
    if !require_python_rerun() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let sine = scenario(
        "sine",
        r#"
[excitation]
kind = "sine"
axes = ["x"]
freq_hz = [5.0, 10.0]
rms_mps2 = 1.0
duration_s = 2.0
[sensors]
edge_accelerometers = true
"#,
    );
    let (r, _) = run_ok(&sine, dir.path());
    let all = bars(&dir.path().join("sine.rrd"));
    let j = &all["bars"];
    let Results::Sine { steps } = &r.results else {
        panic!("not a sine result")
    };
    let want: Vec<f64> = steps
        .iter()
        .map(|s| {
            s.rms_differences
                .iter()
                .find(|d| d.channel == "X_y+")
                .unwrap()
                .difference_pct
        })
        .collect();
    let e = &j["/results/edges/x/x_y_pos_difference_pct"];
    close(&floats(&e["values"]), &want, "X_y+ difference, %");
    // Grouped bars: each channel's bar beside the test frequency, within its width.
    for (x, f) in floats(&e["abscissa"]).iter().zip([5.0, 10.0]) {
        assert!((x - f).abs() < 2.5, "abscissa {x} for {f} Hz");
    }
    let phase: Vec<f64> = steps
        .iter()
        .filter_map(|s| {
            s.vertical_edge_phase
                .iter()
                .find(|(p, _)| p == "Z_x+ vs Z_x-")
                .map(|(_, d)| d.difference_deg)
        })
        .collect();
    assert!(!phase.is_empty(), "the test plant rocks about y");
    close(
        &floats(&j["/results/rocking/x/z_x_pos_vs_opposite_phase_deg"]["values"]),
        &phase,
        "rocking phase, deg",
    );
    assert!(
        view_names(&all)
            .iter()
            .any(|v| v == "Edge RMS − centre RMS, driven x: % vs Hz")
    );

    let stepped = scenario(
        "steps",
        r#"
[excitation]
kind = "stepped_sine"
axes = ["x"]
freq_from_hz = 7.0
freq_to_hz = 9.0
freq_step_hz = 1.0
amplitude_mps2 = 2.0
settle_s = 1.0
measure_s = 1.0
[analysis]
harmonics = 4
"#,
    );
    let (r, _) = run_ok(&stepped, dir.path());
    let all = bars(&dir.path().join("steps.rrd"));
    let j = &all["bars"];
    let Results::SteppedSine { steps } = &r.results else {
        panic!("not a stepped-sine result")
    };
    for h in 0..4 {
        let want: Vec<f64> = steps.iter().map(|s| s.centre[h]).collect();
        let e = format!("/results/harmonics/x/centre/{}x_per_centre_1x", h + 1);
        close(&floats(&j[&e]["values"]), &want, &e);
        let want: Vec<f64> = steps.iter().map(|s| s.actuators[2][h]).collect();
        let e = format!("/results/harmonics/x/actuator_3/{}x_per_centre_1x", h + 1);
        close(&floats(&j[&e]["values"]), &want, &e);
    }
    assert!(
        view_names(&all)
            .iter()
            .any(|v| v == "Harmonics 1X–4X, driven x, centre: per centre 1X vs Hz")
    );
}
