//! UFF 58 (FRFs) and 55 (modes): the export read back by pyuff (`tests/py/uff_readback.py`)
//! with the values we wrote, our reader against our writer (property), the reader's forms and
//! refusals.

use crate::common::{python_or_skip, run_deltatwin, stdout_json};
use deltatwin::exchange::uff::{Frf, UffError, read_uff58, uff58};
use nalgebra::Complex;
use proptest::prelude::*;
use std::process::Command;

#[test]
fn pyuff_reads_the_exported_uff_with_our_values() {
    if !python_or_skip(
        "import numpy, pyuff",
        "the UFF read-back (python3 with numpy and pyuff)",
        "python3 -m pip install numpy pyuff (as .ci/run does)",
    ) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let (npz, uff, json) = (
        dir.path().join("model.npz"),
        dir.path().join("model.uff"),
        dir.path().join("pyuff.json"),
    );
    let out = run_deltatwin(&[
        "modal",
        "export",
        "--npz",
        npz.to_str().unwrap(),
        "--uff",
        uff.to_str().unwrap(),
        "--df-hz",
        "0.5",
        "--json",
    ]);
    let summary = stdout_json(&out);
    assert!(
        summary["check_max_rel_diff"].as_f64().unwrap() < 1e-9,
        "{summary}"
    );
    let py = Command::new("python3")
        .arg(crate::common::repo_path("tests/py/uff_readback.py"))
        .args([&uff, &json, &npz])
        .output()
        .unwrap();
    assert!(
        py.status.success(),
        "python: {}",
        String::from_utf8_lossy(&py.stderr)
    );
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let sets = j["sets"].as_array().unwrap();
    let ours = read_uff58(&std::fs::read_to_string(&uff).unwrap()).unwrap();
    let py58: Vec<&serde_json::Value> = sets.iter().filter(|s| s["type"] == 58).collect();
    assert_eq!(py58.len(), ours.len());
    assert_eq!(ours.len() as u64, summary["frfs"].as_u64().unwrap());
    for (p, o) in py58.iter().zip(&ours) {
        assert_eq!(p["id1"].as_str().unwrap().trim_end(), o.response);
        assert_eq!(p["id2"].as_str().unwrap().trim_end(), o.reference);
        assert_eq!(p["rsp_node"].as_u64(), Some(o.response_node as u64));
        assert_eq!(p["rsp_dir"].as_i64(), Some(o.response_dir as i64));
        assert_eq!(p["ref_node"].as_u64(), Some(o.reference_node as u64));
        assert_eq!(p["ref_dir"].as_i64(), Some(o.reference_dir as i64));
        let x: Vec<f64> = p["x"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        assert_eq!(x, o.freq_hz, "{}", o.response);
        for (k, v) in o.values.iter().enumerate() {
            // The same decimal text, parsed by Python and by Rust: the same double.
            assert_eq!(p["re"][k].as_f64(), Some(v.re));
            assert_eq!(p["im"][k].as_f64(), Some(v.im));
        }
    }
    // What pyuff read is the model's FRF (the .npz evaluated at pyuff's abscissa) to 1e-9.
    for key in ["frf_drive", "frf_hammer"] {
        let v = j[key].as_f64().unwrap();
        assert!(v < 1e-9, "{key}: {v:e}");
    }
    // The modes: one dataset 55 per mode of `deltatwin modal`, same frequency and damping to
    // the file's E13.5, shapes on the TCP (1) and base (7) nodes scaled to a largest 1.
    let table = stdout_json(&run_deltatwin(&["modal", "--json"]));
    let modes = table["modes"].as_array().unwrap();
    let py55: Vec<&serde_json::Value> = sets.iter().filter(|s| s["type"] == 55).collect();
    assert_eq!(py55.len(), modes.len());
    for (p, m) in py55.iter().zip(modes) {
        let (f, z) = (
            m["freq_hz"].as_f64().unwrap(),
            m["damping_ratio"].as_f64().unwrap(),
        );
        assert!(
            (p["freq"].as_f64().unwrap() - f).abs() <= 5e-6 * f,
            "{p} vs {m}"
        );
        assert!(
            (p["modal_damp_vis"].as_f64().unwrap() - z).abs() <= 5e-6 * z,
            "{p}"
        );
        assert_eq!(p["node_nums"], serde_json::json!([1, 7]));
        let peak = (1..=6)
            .flat_map(|k| p[format!("r{k}")].as_array().unwrap().clone())
            .map(|v| v.as_f64().unwrap().abs())
            .fold(0.0, f64::max);
        assert_eq!(peak, 1.0, "{p}");
    }
}

fn frf_strategy() -> impl Strategy<Value = Frf> {
    let name = "[A-Za-z0-9 ./^+-]{0,79}[A-Za-z0-9]";
    (
        (name, name, "[a-z/^ ]{0,30}[a-z]"),
        (1u32..99_999, -6i32..=6, 1u32..99_999, -6i32..=6),
        prop::collection::vec((1u32..500, -1e6f64..1e6, -1e6f64..1e6, -12i32..12), 1..40),
    )
        .prop_map(|((response, reference, units), (rn, rd, fnode, fd), pts)| {
            // Increasing abscissas with at most 6 significant digits (what E13.5 holds).
            let mut f = 0.0;
            let mut freq_hz = Vec::new();
            let mut values = Vec::new();
            for (step, re, im, e) in pts {
                f += step as f64 * 0.01;
                freq_hz.push(format!("{f:.2}").parse().unwrap());
                let s = 10f64.powi(e);
                values.push(Complex::new(re * s, im * s));
            }
            Frf {
                response,
                reference,
                units,
                response_node: rn,
                response_dir: rd,
                reference_node: fnode,
                reference_dir: fd,
                freq_hz,
                values,
            }
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// What our writer writes, our reader reads: names, DOFs and abscissas exactly, ordinates
    /// to the 12 significant digits of E20.11.
    #[test]
    fn uff58_round_trips_through_our_reader(frfs in prop::collection::vec(frf_strategy(), 1..4)) {
        let back = read_uff58(&uff58(&frfs)).unwrap();
        prop_assert_eq!(back.len(), frfs.len());
        for (a, b) in frfs.iter().zip(&back) {
            prop_assert_eq!(&a.response, &b.response);
            prop_assert_eq!(&a.reference, &b.reference);
            prop_assert_eq!(&a.units, &b.units);
            prop_assert_eq!((a.response_node, a.response_dir), (b.response_node, b.response_dir));
            prop_assert_eq!((a.reference_node, a.reference_dir), (b.reference_node, b.reference_dir));
            prop_assert_eq!(&a.freq_hz, &b.freq_hz);
            for (x, y) in a.values.iter().zip(&b.values) {
                prop_assert!((x.re - y.re).abs() <= 5e-12 * x.re.abs(), "{} vs {}", x.re, y.re);
                prop_assert!((x.im - y.im).abs() <= 5e-12 * x.im.abs(), "{} vs {}", x.im, y.im);
            }
        }
    }
}

/// A dataset 58 with the header records of `kind` (ordinate type, count, spacing, min, inc).
fn dataset(ord: u32, n: usize, even: u32, min: f64, inc: f64, body: &str) -> String {
    let e = |v: f64| {
        let s = format!("{v:.5e}");
        let (m, x) = s.split_once('e').unwrap();
        let x: i32 = x.parse().unwrap();
        format!(
            "{:>13}",
            format!("{m}e{}{:02}", if x < 0 { '-' } else { '+' }, x.abs())
        )
    };
    format!(
        "    -1\n    58\nresp\nref\nunits\nNONE\nNONE\n    4         0    0         0       NONE         2   3       NONE         5  -1\n{ord:10}{n:10}{even:10}{}{}{}\n        18    0    0    0 Frequency            Hz\n         0    0    0    0 NONE                 NONE\n         0    0    0    0 NONE                 NONE\n         0    0    0    0 NONE                 NONE\n{body}    -1\n",
        e(min),
        e(inc),
        e(0.0)
    )
}

#[test]
fn uff58_reader_takes_even_complex_and_uneven_real_datasets() {
    let even = dataset(
        6,
        3,
        1,
        2.0,
        0.5,
        "  1.00000000000e+00  -2.00000000000e+00   3.00000000000e+00   4.00000000000e+00\n  5.00000000000e+00   6.00000000000e+00\n",
    );
    let real = dataset(
        4,
        2,
        0,
        0.0,
        0.0,
        "  1.00000e+00   7.00000000000e+00  2.50000e+00  -8.00000000000e+00\n",
    );
    let single = dataset(
        5,
        2,
        1,
        1.0,
        1.0,
        "  1.00000e+00  2.00000e+00  3.00000e+00  4.00000e+00\n",
    );
    let other = "    -1\n    15\n         1         0         0         0  0.00000e+00  0.00000e+00  0.00000e+00\n    -1\n";
    let f = read_uff58(&format!("{other}{even}{real}{single}")).unwrap();
    assert_eq!(f.len(), 3);
    assert_eq!(
        (f[0].response.as_str(), f[0].reference.as_str()),
        ("resp", "ref")
    );
    assert_eq!((f[0].response_node, f[0].response_dir), (2, 3));
    assert_eq!((f[0].reference_node, f[0].reference_dir), (5, -1));
    assert_eq!(f[0].freq_hz, [2.0, 2.5, 3.0]);
    assert_eq!(
        f[0].values,
        [
            Complex::new(1.0, -2.0),
            Complex::new(3.0, 4.0),
            Complex::new(5.0, 6.0)
        ]
    );
    assert_eq!(f[1].freq_hz, [1.0, 2.5]);
    assert_eq!(
        f[1].values,
        [Complex::new(7.0, 0.0), Complex::new(-8.0, 0.0)]
    );
    assert_eq!(f[2].freq_hz, [1.0, 2.0]);
    assert_eq!(
        f[2].values,
        [Complex::new(1.0, 2.0), Complex::new(3.0, 4.0)]
    );
}

#[test]
fn uff58_reader_refuses_bad_files_naming_the_line() {
    let body = "  1.00000e+00   1.00000000000e+00   0.00000000000e+00\n  2.00000e+00   2.00000000000e+00   0.00000000000e+00\n";
    let good = dataset(6, 2, 0, 0.0, 0.0, body);
    assert!(read_uff58(&good).is_ok());
    let nan = good.replacen("2.00000000000e+00", "NaN", 1);
    assert!(
        matches!(read_uff58(&nan), Err(UffError::Field { line: 15, .. })),
        "{:?}",
        read_uff58(&nan)
    );
    let back = good.replacen("  2.00000e+00", "  1.00000e+00", 1);
    assert!(matches!(
        read_uff58(&back),
        Err(UffError::NotIncreasing { line: 15, .. })
    ));
    let count = dataset(6, 3, 0, 0.0, 0.0, body);
    assert!(matches!(
        read_uff58(&count),
        Err(UffError::Count {
            declared: 3,
            found: 2,
            ..
        })
    ));
    let binary = good.replacen("    58\n", "    58b     1     2\n", 1);
    assert!(matches!(
        read_uff58(&binary),
        Err(UffError::Binary { line: 2 })
    ));
    assert!(matches!(
        read_uff58("    -1\n    15\n    -1\n"),
        Err(UffError::NoFrf { .. })
    ));
    let open = good.trim_end().trim_end_matches("-1").to_string();
    assert!(matches!(
        read_uff58(&open),
        Err(UffError::Unterminated { line: 1 })
    ));
    let bad_type = dataset(3, 2, 0, 0.0, 0.0, body);
    assert!(matches!(
        read_uff58(&bad_type),
        Err(UffError::Field { line: 9, .. })
    ));
}
