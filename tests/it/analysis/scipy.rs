//! Cross-check of `deltatwin::analysis` against `scipy.signal` (welch, csd, coherence and
//! H1 = Pxy / Pxx) on the same data, within 1e-9 relative.
//!
//! The data are written to a temporary directory from Rust (shortest round-trip decimal, so
//! Python reads the identical doubles), `tests/py/scipy_crosscheck.py` computes the scipy
//! results, and this test compares. Without python3 + numpy + scipy the test is skipped with a
//! notice, unless the environment variable `CI` is set, where it fails with a clear message.

use crate::common::{python_or_skip, repo_path};
use deltatwin::analysis::{Averaging, Detrend, Window, coherence, csd, frf_h1, psd_welch};
use deltatwin::signal::{seeded_rng, standard_normal};
use std::path::Path;
use std::process::Command;

struct Case {
    name: &'static str,
    window: Window,
    nperseg: usize,
    noverlap: usize,
    detrend: Detrend,
}

const CASES: [Case; 4] = [
    Case {
        name: "hann_1024_half_overlap",
        window: Window::Hann,
        nperseg: 1024,
        noverlap: 512,
        detrend: Detrend::None,
    },
    Case {
        name: "boxcar_1000_constant",
        window: Window::Rectangular,
        nperseg: 1000,
        noverlap: 0,
        detrend: Detrend::Mean,
    },
    Case {
        name: "hann_999_odd_constant",
        window: Window::Hann,
        nperseg: 999,
        noverlap: 333,
        detrend: Detrend::Mean,
    },
    Case {
        name: "hann_256_thesis_like",
        window: Window::Hann,
        nperseg: 256,
        noverlap: 0,
        detrend: Detrend::None,
    },
];

const FS_HZ: f64 = 1024.0;

/// Input: Gaussian white noise; output: a recursive filter of it plus independent noise, so
/// every bin has power and the coherence is neither 0 nor 1.
fn data() -> (Vec<f64>, Vec<f64>) {
    let n = 20_011; // not a multiple of any segment: trailing samples are dropped by both
    let mut rx = seeded_rng(77, 0);
    let mut ry = seeded_rng(77, 1);
    let x: Vec<f64> = (0..n).map(|_| standard_normal(&mut rx)).collect();
    let mut y = vec![0.0; n];
    for i in 0..n {
        let prev = if i >= 1 { y[i - 1] } else { 0.0 };
        let x2 = if i >= 2 { x[i - 2] } else { 0.0 };
        y[i] = 0.6 * prev + x[i] - 0.3 * x2;
    }
    for v in y.iter_mut() {
        *v += 0.4 * standard_normal(&mut ry) + 0.25;
    }
    (x, y)
}

fn write_column(path: &Path, v: &[f64]) {
    let s: String = v.iter().map(|x| format!("{x:?}\n")).collect();
    std::fs::write(path, s).expect("write data column");
}

/// Keeps the bins where both auto-spectra hold power: with `detrend='constant'` and a
/// rectangular window the DC bin is exactly zero, so coherence and H1 are 0/0 there (rounding
/// noise in both programs) and not comparable.
fn masked(v: &[f64], keep: &[bool]) -> Vec<f64> {
    v.iter()
        .zip(keep)
        .filter(|(_, k)| **k)
        .map(|(x, _)| *x)
        .collect()
}

fn floats(v: &serde_json::Value, key: &str) -> Vec<f64> {
    v[key]
        .as_array()
        .unwrap_or_else(|| panic!("scipy output lacks {key}"))
        .iter()
        .map(|x| x.as_f64().expect("number"))
        .collect()
}

/// Max over bins of `|a − b| / max(|b|, 1e-12 · max|b|)`: relative, with a floor far below
/// any value these data produce so a bin near zero cannot make the metric meaningless.
fn max_rel(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len(), "bin counts differ");
    let scale = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs() / y.abs().max(1e-12 * scale))
        .fold(0.0, f64::max)
}

#[test]
fn spectra_h1_and_coherence_match_scipy_signal() {
    if !python_or_skip(
        "import numpy, scipy.signal",
        "the scipy cross-check",
        "python3 -m pip install numpy scipy",
    ) {
        return;
    }
    let dir = tempfile::tempdir().expect("temp dir");
    let (x, y) = data();
    write_column(&dir.path().join("x.txt"), &x);
    write_column(&dir.path().join("y.txt"), &y);
    let cases: Vec<serde_json::Value> = CASES
        .iter()
        .map(|c| {
            serde_json::json!({
                "name": c.name,
                "fs": FS_HZ,
                "window": match c.window { Window::Hann => "hann", Window::Rectangular => "boxcar", _ => unreachable!() },
                "nperseg": c.nperseg,
                "noverlap": c.noverlap,
                "detrend": match c.detrend { Detrend::None => "none", Detrend::Mean => "constant" },
            })
        })
        .collect();
    std::fs::write(
        dir.path().join("cases.json"),
        serde_json::to_string(&cases).unwrap(),
    )
    .unwrap();
    let script = repo_path("tests/py/scipy_crosscheck.py");
    let out = Command::new("python3")
        .arg(&script)
        .arg(dir.path())
        .output()
        .expect("run python3");
    assert!(
        out.status.success(),
        "{} failed ({}): {}",
        script.display(),
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(dir.path().join("scipy.json")).expect("scipy.json");
    let sp: serde_json::Value = serde_json::from_str(&text).expect("parse scipy.json");
    eprintln!("scipy {}", sp["scipy_version"]);
    for c in &CASES {
        let r = &sp["cases"][c.name];
        let avg = Averaging::new(c.nperseg, c.window)
            .with_overlap(c.noverlap)
            .with_detrend(c.detrend);
        let pxx = psd_welch(&x, FS_HZ, &avg).unwrap();
        let pyy = psd_welch(&y, FS_HZ, &avg).unwrap();
        let pxy = csd(&x, &y, FS_HZ, &avg).unwrap();
        let coh = coherence(&x, &y, FS_HZ, &avg).unwrap();
        let frf = frf_h1(&x, &y, FS_HZ, &avg).unwrap();
        let freq = floats(r, "freq_hz");
        let (spx, spy) = (floats(r, "pxx"), floats(r, "pyy"));
        let (mx, my) = (
            spx.iter().cloned().fold(0.0, f64::max),
            spy.iter().cloned().fold(0.0, f64::max),
        );
        let keep: Vec<bool> = spx
            .iter()
            .zip(&spy)
            .map(|(a, b)| *a > 1e-20 * mx && *b > 1e-20 * my)
            .collect();
        let dropped = keep.iter().filter(|k| !**k).count();
        assert!(dropped <= 1, "{}: {dropped} bins without power", c.name);
        let m = |v: &[f64]| masked(v, &keep);
        let errs = [
            ("freq", max_rel(&pxx.freq_hz, &freq)),
            ("welch x", max_rel(&pxx.density, &floats(r, "pxx"))),
            ("welch y", max_rel(&pyy.density, &floats(r, "pyy"))),
            (
                "csd re",
                max_rel(
                    &pxy.pxy.iter().map(|c| c.re).collect::<Vec<_>>(),
                    &floats(r, "pxy_re"),
                ),
            ),
            (
                "csd im",
                max_rel(
                    &pxy.pxy.iter().map(|c| c.im).collect::<Vec<_>>(),
                    &floats(r, "pxy_im"),
                ),
            ),
            (
                "coherence",
                max_rel(&m(&coh.coherence), &m(&floats(r, "coherence"))),
            ),
            (
                "H1 re",
                max_rel(
                    &m(&frf.h1.iter().map(|c| c.re).collect::<Vec<_>>()),
                    &m(&floats(r, "h1_re")),
                ),
            ),
            (
                "H1 im",
                max_rel(
                    &m(&frf.h1.iter().map(|c| c.im).collect::<Vec<_>>()),
                    &m(&floats(r, "h1_im")),
                ),
            ),
        ];
        let worst = errs.iter().map(|e| e.1).fold(0.0, f64::max);
        eprintln!(
            "{}: {} segments, max relative difference {worst:.2e} {errs:?}",
            c.name, pxx.segments
        );
        for (what, e) in errs {
            assert!(
                e < 1e-9,
                "{}: {what} differs from scipy by {e:e} (relative)",
                c.name
            );
        }
    }
}
