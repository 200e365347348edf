//! Two feet on the twin's platform (issue 5 item 6 checks).
//!
//! - The feet's forces reach the machine: at rest the actuators carry the body weight on top of
//!   the machine's own, and under a sine the change of the total actuator force equals the
//!   feet's dynamic force.
//! - Apparent mass measured on the simulated platform (total dynamic foot force over the
//!   platform's vertical acceleration — the second difference of the platform-centre top-surface
//!   height, as the plant's accelerometer — H1 from a multisine run) equals the analytic
//!   `2 · m_static · am(f)` within 2 % (complex relative error) from 1 to 30 Hz.
//! - Transmissibilities y1..y5 over the platform displacement at the contact points (H1 from the
//!   same run) equal the analytic T1..T5 within 2 % from 10 to 100 Hz.
//!
//! - `TwinPlant` runs `payload.kind = "two_feet"` and records the segments as `payload/...`.
//! - The ankles the plant's ankle channel reads follow a held platform translation.
//!
//! Run: `cargo test --release --test it sim::feet -- --nocapture` (prints the errors).

use crate::common::{
    faded_in_trajectory, machine, platform_top_centre_z_m, simulate_to_end, vertical_schroeder,
};
use deltatwin::analysis::{Averaging, Window, frf_h1};
use deltatwin::body::foot_ankle::{FootAnkleFile, ModelOptions};
use deltatwin::model::Machine;
use deltatwin::sim::trajectory::{Multisine, SliderTrajectory};
use deltatwin::sim::{FeetLayout, FeetPayload, GRAVITY_MPS2, Twin, TwinConfig};
use rustfft::num_complex::Complex64;

/// The plant's step: 1024 Hz × 16.
const DT_S: f64 = 1.0 / 16384.0;
const BODY_KG: f64 = 62.0;
const TOL: f64 = 0.02;

fn config() -> TwinConfig {
    let mut c = TwinConfig::rigid();
    c.solver.dt_s = DT_S;
    c
}

fn feet() -> FeetPayload {
    let f = FootAnkleFile::builtin();
    let el = f.set("table25", "t").unwrap();
    let m = FeetPayload::foot_model(&f.config(), &el, ModelOptions::default(), BODY_KG).unwrap();
    FeetPayload::new(m, DT_S, FeetLayout::default_on_platform()).unwrap()
}

/// Set-points for `displacement` from t = 0 (fade-in of `lead_s` by a quintic smoothstep).
fn trajectory(m: &Machine, signal: &Multisine, lead_s: f64, total_s: f64) -> SliderTrajectory {
    faded_in_trajectory(m, signal, lead_s, DT_S, total_s)
}

/// Samples after each step `n` (time `t_n`).
#[derive(Default)]
struct Record {
    /// Platform centre top-surface height, m.
    centre_z_m: Vec<f64>,
    /// Dynamic upward force of the platform on both feet, N.
    feet_force_n: Vec<f64>,
    /// Ground input of the left foot, m.
    y_in_m: Vec<f64>,
    /// y1..y5 of the left foot, m.
    y_m: [Vec<f64>; 5],
    /// Σ actuator forces, N.
    actuator_sum_n: Vec<f64>,
    /// Largest difference between the two feet's ground inputs, m.
    max_left_right_m: f64,
}

/// Run the twin (with or without feet) along `traj`.
fn run(m: &Machine, traj: &SliderTrajectory, with_feet: bool) -> Record {
    let mut twin = Twin::new(m, &config()).unwrap();
    let platform = m.roles.platform;
    let mut feet = with_feet.then(feet);
    if let Some(f) = feet.as_mut() {
        let pose = twin.link_pose(platform);
        twin.apply_platform_forces(&f.forces_on_platform(&pose));
    }
    let mut r = Record::default();
    for q in traj.q_m.iter().skip(1) {
        twin.step(q);
        let pose = twin.link_pose(platform);
        r.centre_z_m.push(platform_top_centre_z_m(&twin, m));
        r.actuator_sum_n.push(twin.actuator_forces_n().iter().sum());
        if let Some(f) = feet.as_mut() {
            f.step(&pose);
            twin.apply_platform_forces(&f.forces_on_platform(&pose));
            let left = f.foot_state(0);
            let right = f.foot_state(1);
            r.feet_force_n.push(f.dynamic_contact_force_n());
            r.y_in_m.push(left.ground.disp_m);
            for k in 0..5 {
                r.y_m[k].push(left.output.outputs_m[k]);
            }
            r.max_left_right_m = r
                .max_left_right_m
                .max((left.ground.disp_m - right.ground.disp_m).abs());
        }
    }
    r
}

#[test]
fn feet_weight_and_dynamic_force_reach_the_actuators() {
    let m = machine();
    // 20 Hz, 2 m/s² vertical sine, faded in over 0.1 s, 0.4 s in all.
    let signal = Multisine::sine(2, 20.0, 2.0);
    let traj = trajectory(&m, &signal, 0.1, 0.4);
    let with = run(&m, &traj, true);
    let without = run(&m, &traj, false);
    let f = feet();
    // Statics: the first 50 steps (the fade-in has not moved the platform yet).
    let n0 = 50;
    let extra: f64 = (10..n0)
        .map(|n| with.actuator_sum_n[n] - without.actuator_sum_n[n])
        .sum::<f64>()
        / (n0 - 10) as f64;
    let weight = BODY_KG * GRAVITY_MPS2;
    let static_err = (extra - weight).abs() / weight;
    println!(
        "static: actuators carry {extra:.4} N extra, body weight {weight:.4} N ({static_err:.2e})"
    );
    assert!(static_err < 1e-3, "{static_err}");
    assert!((f.static_weight_n() - weight).abs() < 1e-9);
    // Dynamics: the feet's force of t_n acts over [t_n, t_n+1] and appears in the actuator
    // forces read after step n+1; compare over the last 0.2 s.
    let start = with.actuator_sum_n.len() - (0.2 / DT_S) as usize;
    let mut num = 0.0;
    let mut den = 0.0;
    for n in start..with.actuator_sum_n.len() {
        let d = with.actuator_sum_n[n] - without.actuator_sum_n[n] - weight;
        let feet_on_platform = with.feet_force_n[n - 1];
        num += (d - feet_on_platform).powi(2);
        den += feet_on_platform.powi(2);
    }
    let dyn_err = (num / den).sqrt();
    println!(
        "dynamic: Σ actuator-force change vs feet force, relative RMS difference {dyn_err:.2e} (feet force RMS {:.2} N)",
        (den / (with.actuator_sum_n.len() - start) as f64).sqrt()
    );
    assert!(dyn_err < 0.01, "{dyn_err}");
}

fn rel(a: Complex64, b: Complex64) -> f64 {
    (a - b).norm() / b.norm()
}

#[test]
fn apparent_mass_and_transmissibilities_on_the_platform_equal_the_analytic_model() {
    let m = machine();
    // 1–100 Hz.
    let signal = vertical_schroeder(100);
    // 1 s fade-in, 1 s for the feet's transient (slowest mode ~5 Hz, well damped), 3 periods.
    let (lead_s, settle_s, periods) = (1.0, 1.0, 3usize);
    let total_s = lead_s + settle_s + periods as f64 + 0.01;
    let traj = trajectory(&m, &signal, lead_s, total_s);
    let r = run(&m, &traj, true);
    println!(
        "platform: left/right ground inputs differ by ≤ {:.2e} m",
        r.max_left_right_m
    );
    let per = (1.0 / DT_S).round() as usize;
    // Sample index n ↔ t_{n+1}; the record starts at t = lead + settle.
    let first = ((lead_s + settle_s) / DT_S).round() as usize - 1;
    let len = periods * per;
    let fs = 1.0 / DT_S;
    // Central second difference at t_n: uses n−1, n, n+1 (all inside the run).
    let accel: Vec<f64> = (first..first + len)
        .map(|n| {
            (r.centre_z_m[n + 1] - 2.0 * r.centre_z_m[n] + r.centre_z_m[n - 1]) / (DT_S * DT_S)
        })
        .collect();
    let force = &r.feet_force_n[first..first + len];
    let avg = Averaging::new(per, Window::Rectangular);
    let am = frf_h1(&accel, force, fs, &avg).unwrap();
    let model = feet().model().clone();
    let m_static = model.static_mass_kg();
    let mut worst_am = (0.0f64, 0.0f64, 0.0f64);
    for f_hz in 1..=30 {
        let k = f_hz; // 1 Hz bins
        assert!((am.freq_hz[k] - f_hz as f64).abs() < 1e-9);
        let analytic = model.frf(f_hz as f64).unwrap().apparent_mass * (2.0 * m_static);
        let e = rel(am.h1[k], analytic);
        let e_mod = (am.h1[k].norm() - analytic.norm()).abs() / analytic.norm();
        if e > worst_am.0 {
            worst_am = (e, e_mod, f_hz as f64);
        }
    }
    println!(
        "apparent mass 1–30 Hz: max complex error {:.3e} (modulus {:.3e}) at {} Hz",
        worst_am.0, worst_am.1, worst_am.2
    );
    let y_in = &r.y_in_m[first..first + len];
    let mut worst_t = [(0.0f64, 0.0f64); 5];
    for (k, y) in r.y_m.iter().enumerate() {
        let t = frf_h1(y_in, &y[first..first + len], fs, &avg).unwrap();
        for f_hz in 10..=100usize {
            let analytic = model.frf(f_hz as f64).unwrap().transmissibility[k];
            let e = rel(t.h1[f_hz], analytic);
            if e > worst_t[k].0 {
                worst_t[k] = (e, f_hz as f64);
            }
        }
        println!(
            "T{} 10–100 Hz: max complex error {:.3e} at {} Hz",
            k + 1,
            worst_t[k].0,
            worst_t[k].1
        );
    }
    assert!(worst_am.0 < TOL, "apparent mass error {worst_am:?}");
    for (k, w) in worst_t.iter().enumerate() {
        assert!(w.0 < TOL, "T{} error {w:?}", k + 1);
    }
    // The platform the feet stand on is the one the drive moves: same displacement as the
    // centre within the drive's own error (rigid platform, tiny rotations).
    let centre0 = r.centre_z_m[0];
    let max_diff = (first..first + len)
        .map(|n| (r.centre_z_m[n] - centre0 - r.y_in_m[n]).abs())
        .fold(0.0, f64::max);
    let peak = y_in.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    println!(
        "contact-point vs centre vertical displacement: max difference {max_diff:.2e} m (peak {peak:.2e} m)"
    );
    assert!(max_diff < 1e-3 * peak, "{max_diff}");
}

#[test]
fn twin_plant_runs_two_feet_and_records_the_moving_segments() {
    use deltatwin::scenario::Scenario;
    use deltatwin::scenario::run::Plant;
    use deltatwin::signal::DriveTrajectory;
    use deltatwin::sim::plant::TwinPlant;
    let m = machine();
    let sc = Scenario::load(crate::common::repo_path(
        "scenarios/pseudo_random_3axis_loaded.toml",
    ))
    .unwrap();
    let mut plant = TwinPlant::new(&m, &sc).unwrap();
    let feet = &plant.settings()["feet"];
    assert_eq!(feet["static_mass_per_foot_kg"], 31.0);
    // 0.25 s periods of a 2 m/s² 8 Hz vertical sine, 0.25 s fade-in, two periods.
    let fs = sc.scenario.sensors.rate_hz;
    let n = (0.25 * fs) as usize;
    let z: Vec<f64> = (0..n)
        .map(|k| 2.0 * (std::f64::consts::TAU * 8.0 * k as f64 / fs).sin())
        .collect();
    let drive = DriveTrajectory::with_lead_in(&[vec![0.0; n], vec![0.0; n], z], fs, n, 2).unwrap();
    let ch = simulate_to_end(&mut plant, "test", &drive);
    let names: Vec<&str> = ch
        .body_poses
        .iter()
        .filter(|(n, _)| n.starts_with("payload/"))
        .map(|(n, _)| n.as_str())
        .collect();
    assert_eq!(names.len(), 12, "{names:?}");
    for foot in ["left_foot", "right_foot"] {
        for seg in ["S1", "S2", "S3", "S4", "M1", "M2"] {
            assert!(names.contains(&format!("payload/{foot}/{seg}").as_str()));
        }
    }
    // The heel segment moves with the platform (a 2 m/s² 8 Hz sine is ±0.8 mm).
    let (_, s4) = ch
        .body_poses
        .iter()
        .find(|(n, _)| n == "payload/left_foot/S4")
        .unwrap();
    let zs: Vec<f64> = s4.iter().map(|p| p.translation.vector.z).collect();
    let range =
        zs.iter().cloned().fold(f64::MIN, f64::max) - zs.iter().cloned().fold(f64::MAX, f64::min);
    assert!(range > 1e-4, "S4 vertical range {range} m");
}

/// The ankle the plant's ankle channel reads (`FeetPayload::ankle_positions_m`): each foot's
/// at its lateral place, following a held platform translation exactly once the feet have
/// settled (the rigid-body mode: the stepper raises every output by the ground's offset).
#[test]
fn ankle_positions_follow_a_held_platform_translation() {
    use nalgebra::{Isometry3, Vector3};
    let mut p = feet();
    let pose0 = Isometry3::translation(0.0, 0.0, 0.5);
    let _ = p.forces_on_platform(&pose0);
    let a0 = p.ankle_positions_m(&pose0);
    assert!(
        (a0[0].y - 0.1).abs() < 1e-12 && (a0[1].y + 0.1).abs() < 1e-12,
        "{a0:?}"
    );
    let shift = Vector3::new(2e-3, -1e-3, 1e-3);
    let pose1 = Isometry3::translation(shift.x, shift.y, 0.5 + shift.z);
    // 4 s: the slowest mode (~5 Hz, well damped) has long decayed.
    for _ in 0..(4.0 / DT_S) as usize {
        p.step(&pose1);
    }
    let a1 = p.ankle_positions_m(&pose1);
    for (before, after) in a0.iter().zip(&a1) {
        let d = after - before;
        assert!(
            (d - shift).norm() < 1e-8,
            "moved by {d}, platform by {shift}"
        );
    }
}
