//! The linear plant (`machine.plant = "linear"`): exact against the linear model's own FRF, the
//! scenario refusals, and (ignored, slow) against the rapier twin on the drive-FRF and the main
//! job's scenarios with friction off.
//! Run: `cargo test --release --test it sim::linear_plant -- --nocapture` (add `--ignored` for
//! the rapier comparisons).

use crate::common::{deltatwin, machine, repo_path, shortened_scenario, simulate_to_end};
use deltatwin::linear::frf;
use deltatwin::scenario::run::Plant;
use deltatwin::scenario::{PlantKind, Scenario};
use deltatwin::signal::DriveTrajectory;
use deltatwin::signal::resample::Decimator;
use deltatwin::sim::{LinearPlant, TOP_SURFACE_M};
use nalgebra::{Complex, DVector, Vector3};
use std::f64::consts::TAU;
use std::ops::ControlFlow;

type C = Complex<f64>;
/// Drive amplitude of the FRF check, m/s²: small enough that the inverse kinematics' cubic
/// terms stay below 1e-8 of the response (at 1 m/s² they reach 1e-6 at 13 Hz horizontally).
const AMP: f64 = 0.1;
/// Lab rate of the FRF check, Hz: the commanded motion between lab samples is the quintic
/// Hermite through them (as on the rapier plant), whose acceleration differs from the sine's by
/// ~(ωh)⁴·1e-5 — 3e-6 at 95 Hz and 1024 Hz; at 4096 Hz it is below 1e-7 up to 100 Hz.
const FS_CHECK_HZ: f64 = 4096.0;

/// Phasor of `x` at `f_hz` over its last `n` samples (`Re(X e^{iωt})` convention).
fn phasor(x: &[f64], fs_hz: f64, f_hz: f64, n: usize) -> C {
    let start = x.len() - n;
    let sum: C = x[start..]
        .iter()
        .enumerate()
        .map(|(k, &v)| {
            let t = (start + k) as f64 / fs_hz;
            C::from_polar(v, -TAU * f_hz * t)
        })
        .sum();
    sum * (2.0 / n as f64)
}

/// A sine of `f_hz` ([`AMP`]) on `axis`, 2 s fade-in, 14 s in all, at `fs` (whole Hz): the
/// least damped mode (platform yaw, 43.5 Hz, ζ 0.6 %) has decayed by e⁻²⁰ at the last 3 s.
fn sine_drive(axis: usize, f_hz: f64, fs: f64) -> DriveTrajectory {
    let mut period: [Vec<f64>; 3] = Default::default();
    for (i, p) in period.iter_mut().enumerate() {
        *p = (0..fs as usize)
            .map(|k| {
                if i == axis {
                    AMP * (TAU * f_hz * k as f64 / fs).sin()
                } else {
                    0.0
                }
            })
            .collect();
    }
    DriveTrajectory::from_periodic(&period, fs, 2, 12).unwrap()
}

/// The anti-alias decimator's gain at `f_hz` (real: a symmetric FIR), measured on a long sine.
fn decimator_gain(os: usize, fs_lab: f64, f_hz: f64) -> f64 {
    let d = Decimator::new(os).unwrap();
    let len = 8 * fs_lab as usize;
    let fine: Vec<f64> = (0..os * len)
        .map(|k| (TAU * f_hz * k as f64 / (fs_lab * os as f64)).cos())
        .collect();
    let y = d.apply(&fine);
    // The middle half: clear of both ends' edge extension.
    phasor(&y[..3 * len / 4], fs_lab, f_hz, len / 2).re
}

/// A sine through the linear plant equals the model's exact FRF (set-points → platform-centre
/// acceleration), times the decimator's gain, to 1e-6: the exact discretisation, the quintic
/// hold and the kinematic chain of the set-points add no error of their own.
#[test]
fn linear_plant_sine_matches_the_exact_frf() {
    let m = machine();
    let dir = tempfile::tempdir().unwrap();
    let path = shortened_scenario("scenarios/drive_frf.toml", dir.path(), |t| {
        t.replace("rate_hz = 1024.0", &format!("rate_hz = {FS_CHECK_HZ:.1}"))
    });
    let sc = Scenario::load(&path)
        .unwrap()
        .with_plant(PlantKind::Linear)
        .unwrap();
    let mut plant = LinearPlant::new(&m, &sc).unwrap();
    assert_eq!(plant.settings()["plant"], "linear");
    let jac = m.geometry.jacobian(&m.home_platform_m).unwrap();
    let r = Vector3::new(0.0, 0.0, TOP_SURFACE_M);
    for (axis, f_hz) in [(0usize, 13.0), (1, 95.0), (2, 61.0)] {
        let fs = FS_CHECK_HZ;
        let drive = sine_drive(axis, f_hz, fs);
        let ch = simulate_to_end(&mut plant, "sine", &drive);
        // The last 2 s but one (the decimator extends the record's last value at its end).
        let n = 2 * fs as usize;
        let win = |x: &[f64]| phasor(&x[..x.len() - n / 2], fs, f_hz, n);
        let p: [C; 3] = std::array::from_fn(|i| win(&drive.position_m[i]));
        let u = jac.map(|v| C::new(v, 0.0)) * Vector3::from(p);
        let h = &frf(plant.model(), &[f_hz]).unwrap()[0];
        let y = h * DVector::from_column_slice(u.as_slice());
        // Centre accelerometer: TCP translation plus α × r.
        let a = Vector3::new(y[0], y[1], y[2]);
        let al = Vector3::new(y[3], y[4], y[5]);
        let g = decimator_gain(2, fs, f_hz);
        let expected = (a + al.cross(&r.map(|v| C::new(v, 0.0)))) * C::new(g, 0.0);
        let got: [C; 3] = std::array::from_fn(|i| win(&ch.platform_accel_mps2[i]));
        let err = (Vector3::from(got) - expected).norm() / expected.norm();
        println!(
            "axis {axis} {f_hz} Hz: |a| expected {:.6} got {:.6}, relative error {err:.2e}",
            expected[axis].norm(),
            got[axis].norm()
        );
        assert!(err < 1e-6, "axis {axis}, {f_hz} Hz: {err:e}");
    }
}

/// The linear plant stops on `ControlFlow::Break` with the samples done so far, and its
/// channels have the rapier plant's layout (cardan reactions empty: not modelled).
#[test]
fn linear_plant_stops_on_break_and_fills_the_channels() {
    let m = machine();
    let sc = Scenario::load(repo_path("scenarios/drive_frf.toml")).unwrap();
    let mut plant = LinearPlant::new(&m, &sc).unwrap();
    let drive = sine_drive(0, 10.0, 1024.0);
    let mut calls = 0;
    let ch = plant
        .simulate("s", &drive, &mut |_| {
            calls += 1;
            if calls == 3 {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        })
        .unwrap();
    assert_eq!(calls, 3);
    assert!(
        ch.samples > 512 && ch.samples < drive.len(),
        "{}",
        ch.samples
    );
    assert_eq!(ch.platform_accel_mps2[0].len(), ch.samples);
    assert_eq!(ch.edge_accel_mps2.len(), 12);
    assert_eq!(ch.slider_setpoint_m[0].len(), ch.samples);
    assert!(ch.cardan_reaction[0][0].is_empty());
    // The actuators carry the machine's weight at rest (positive up).
    assert!(
        ch.actuator_force_n.iter().all(|f| f[0] > 100.0),
        "{:?}",
        ch.actuator_force_n.map(|f| f[0])
    );
    assert!(ch.body_poses.iter().all(|(_, p)| !p.is_empty()));
}

/// What the linear plant cannot do is refused naming the key (exit 2), from the file and from
/// `--plant`.
#[test]
fn regression_linear_plant_refuses_what_it_cannot_model() {
    let dir = tempfile::tempdir().unwrap();
    for (edit, key) in [
        (
            "[machine.overrides]\nrigid = true\n",
            "machine.overrides.rigid",
        ),
        (
            "[machine.overrides]\ncoulomb_friction_n = 5.0\n",
            "machine.overrides.coulomb_friction_n",
        ),
        (
            "[payload]\nkind = \"standing\"\nmass_kg = 75.0\n",
            "payload.kind",
        ),
    ] {
        let path = shortened_scenario("scenarios/drive_frf.toml", dir.path(), |t| {
            t.replace(
                "model = \"../models/delta_shaker.toml\"",
                "model = \"../models/delta_shaker.toml\"\nplant = \"linear\"",
            ) + edit
        });
        let e = Scenario::load(&path).unwrap_err().to_string();
        assert!(e.contains(key), "{e}");
    }
    let o = deltatwin()
        .args([
            "run",
            "scenarios/design_forces.toml",
            "--plant",
            "linear",
            "--quiet",
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    // The 2.2 study is set on the rigid design model: the first key the linear plant refuses.
    assert!(err.contains("machine.overrides.rigid"), "{err}");
}

// ---------------------------------------------------------------------------------------------
// Against rapier (slow)
// ---------------------------------------------------------------------------------------------

/// The compliant machine with friction off, shortened, on `plant`: its report.
fn run_on(file: &str, plant: &str, scale: &str) -> serde_json::Value {
    let dir = tempfile::tempdir().unwrap();
    let path = shortened_scenario(file, dir.path(), |t| {
        t + "\n[machine.overrides]\nrigid = false\ncoulomb_friction_n = 0.0\n"
    });
    let out = dir.path().join("out");
    let o = deltatwin()
        .arg("run")
        .arg(&path)
        .args([
            "--plant",
            plant,
            "--duration-scale",
            scale,
            "--quiet",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(out.join("report.json")).unwrap();
    serde_json::from_str(&text).unwrap()
}

fn floats(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// Largest relative difference of two spectra over the bins where the reference exceeds
/// `floor` of its peak.
fn worst_relative(a: &[f64], b: &[f64], floor: f64) -> (f64, usize) {
    let peak = b.iter().cloned().fold(0.0, f64::max);
    a.iter()
        .zip(b)
        .enumerate()
        .filter(|(_, (_, r))| **r > floor * peak)
        .map(|(k, (x, r))| ((x - r).abs() / r, k))
        .fold((0.0, 0), |w, x| if x.0 > w.0 { x } else { w })
}

/// Drive FRF (white noise, 3.1.2): |H1| of the linear plant within 1 % of rapier's, 1–50 Hz,
/// friction off.
#[test]
#[ignore = "long check (rapier compliant twin): cargo test --release --test it -- --ignored"]
fn linear_plant_drive_frf_agrees_with_rapier() {
    let lin = run_on("scenarios/drive_frf.toml", "linear", "0.25");
    let rap = run_on("scenarios/drive_frf.toml", "rapier", "0.25");
    assert_eq!(lin["plant"]["plant"], "linear");
    assert_eq!(rap["plant"]["plant"], "rapier");
    let f = floats(&lin["results"]["freq_hz"]);
    for axis in 0..3 {
        let a = floats(&lin["results"]["h1_modulus"][axis]);
        let b = floats(&rap["results"]["h1_modulus"][axis]);
        let (band_a, band_b): (Vec<f64>, Vec<f64>) = f
            .iter()
            .zip(a.iter().zip(&b))
            .filter(|(f, _)| (1.0..=50.0).contains(*f))
            .map(|(_, (x, y))| (*x, *y))
            .unzip();
        let (w, k) = worst_relative(&band_a, &band_b, 0.0);
        println!(
            "axis {axis}: worst |H1| difference {:.3} % (bin {k})",
            w * 100.0
        );
        assert!(w < 0.01, "axis {axis}: {w}");
    }
}

/// The main job (pseudo-random, 3.2.1), shortened: spectra within 1 % of rapier's where the
/// spectrum is above 1 % of its peak, MQE within 10 %, friction off.
#[test]
#[ignore = "long check (rapier compliant twin): cargo test --release --test it -- --ignored"]
fn linear_plant_main_job_agrees_with_rapier() {
    let file = "scenarios/pseudo_random_3axis_unloaded.toml";
    let lin = run_on(file, "linear", "0.1");
    let rap = run_on(file, "rapier", "0.1");
    for axis in 0..3 {
        let la = &lin["results"]["axes"][axis];
        let ra = &rap["results"]["axes"][axis];
        let (w, k) = worst_relative(
            &floats(&la["spectrum_mps2"]),
            &floats(&ra["spectrum_mps2"]),
            0.01,
        );
        let (mq_l, mq_r) = (
            la["mqe_mmps2"].as_f64().unwrap(),
            ra["mqe_mmps2"].as_f64().unwrap(),
        );
        println!(
            "axis {axis}: worst spectrum difference {:.3} % (bin {k}); MQE linear {mq_l:.2} rapier {mq_r:.2} mm/s²",
            w * 100.0
        );
        assert!(w < 0.01, "axis {axis}: {w}");
        assert!(
            (mq_l - mq_r).abs() < 0.1 * mq_r,
            "axis {axis}: {mq_l} vs {mq_r}"
        );
    }
}
