//! The Matsumoto–Griffin 2-DOF standing body (model 2a) on the twin's platform (issue 3 item 5).
//!
//! - Apparent mass measured on the simulated platform (dynamic contact force over the platform's
//!   vertical acceleration, the second difference of the platform-centre top-surface height as
//!   the plant's accelerometer takes it; H1 from a vertical multisine) equals the analytic model
//!   2a apparent mass of the whole body within 2 % (complex relative error), 1–30 Hz, on the
//!   rigid twin and on the compliant twin (servo drive, rail and screw springs, rubber feet):
//!   M1 and M2 are rapier bodies on implicit motor springs, stable at any step (an explicit
//!   co-simulation diverged on the compliant twin). Measured: 0.96 % at 30 Hz on both, a pure
//!   phase lag of ≈ 0.8 step (50 µs): the ankle damper's time constant `m1/c1` = 32 µs is
//!   shorter than the step and its backward-Euler discretisation lags.
//! - `TwinPlant` runs `payload.kind = "standing"`: the body's weight reaches the actuators.
//!
//! Run: `cargo test --release --test it sim::standing -- --nocapture` (prints the errors).

use crate::common::{
    faded_in_trajectory, feed_forward, machine, platform_top_centre_z_m, simulate_to_end,
    vertical_schroeder,
};
use deltatwin::analysis::{Averaging, Window, frf_h1};
use deltatwin::body::standing::TwoDofParams;
use deltatwin::sim::{RigidPayload as Payload, Twin, TwinConfig};
use rustfft::num_complex::Complex64;

const DT_S: f64 = 1.0 / 16384.0;
const BODY_KG: f64 = 70.0;
const TOL: f64 = 0.02;

/// Worst complex relative error of the measured apparent mass 1–30 Hz, and where.
fn apparent_mass_error(config: &TwinConfig) -> (f64, f64) {
    let m = machine();
    // 1–40 Hz.
    let signal = vertical_schroeder(40);
    // 0.5 s fade-in, 0.5 s for the body's transient (slowest mode ~12 Hz, ζ ≈ 0.3), 2 periods.
    let (lead_s, settle_s, periods) = (0.5, 0.5, 2usize);
    let total_s = lead_s + settle_s + periods as f64 + 0.01;
    let traj = faded_in_trajectory(&m, &signal, lead_s, DT_S, total_s);
    let params = TwoDofParams::thesis_whole_body(BODY_KG);
    let mut config = config.clone();
    config.standing_body = Some(params);
    let mut twin = Twin::new(&m, &config).unwrap();
    let servo = !matches!(config.drive, deltatwin::sim::DriveMode::Kinematic);
    let (mut z, mut force) = (Vec::new(), Vec::new());
    let q = &traj.q_m;
    for n in 1..q.len() - 1 {
        if servo {
            let (v, a) = feed_forward(q, n, DT_S);
            twin.step_with(&q[n], &v, &a);
        } else {
            twin.step(&q[n]);
        }
        z.push(platform_top_centre_z_m(&twin, &m));
        // Upward force of the platform on the body (its weight included: H1 ignores the mean).
        force.push(twin.standing_contact_force_n().unwrap());
    }
    let per = (1.0 / DT_S).round() as usize;
    let first = ((lead_s + settle_s) / DT_S).round() as usize;
    let len = periods * per;
    // z[k] is the height after step k + 1, force[k] the contact force over step k + 1, whose
    // platform acceleration is (x_{k+1} − 2 x_k + x_{k−1}) / h² = (v_{k+1} − v_k) / h.
    let accel: Vec<f64> = (first..first + len)
        .map(|n| (z[n] - 2.0 * z[n - 1] + z[n - 2]) / (DT_S * DT_S))
        .collect();
    let avg = Averaging::new(per, Window::Rectangular);
    let am = frf_h1(&accel, &force[first..first + len], 1.0 / DT_S, &avg).unwrap();
    let mut worst = (0.0f64, 0.0f64);
    for f_hz in 1..=30usize {
        assert!((am.freq_hz[f_hz] - f_hz as f64).abs() < 1e-9);
        let (re, im) = params.apparent_mass(std::f64::consts::TAU * f_hz as f64);
        let analytic = Complex64::new(re, im);
        let e = (am.h1[f_hz] - analytic).norm() / analytic.norm();
        // NaN (a blown-up run) must fail: it becomes the worst error.
        if e.is_nan() || e > worst.0 {
            worst = (e, f_hz as f64);
        }
    }
    worst
}

#[test]
fn standing_body_apparent_mass_on_the_rigid_twin_equals_model_2a() {
    let mut c = TwinConfig::rigid();
    c.solver.dt_s = DT_S;
    let (e, f) = apparent_mass_error(&c);
    println!("rigid twin: apparent mass 1–30 Hz, max complex error {e:.3e} at {f} Hz");
    assert!(e < TOL, "{e} at {f} Hz");
}

#[test]
fn standing_body_apparent_mass_on_the_compliant_twin_equals_model_2a() {
    let mut c = crate::common::full_twin(Payload::block(0.0, 0.0));
    c.solver.dt_s = DT_S;
    let (e, f) = apparent_mass_error(&c);
    println!("compliant twin: apparent mass 1–30 Hz, max complex error {e:.3e} at {f} Hz");
    assert!(e < TOL, "{e} at {f} Hz");
}

#[test]
fn twin_plant_runs_the_standing_body_and_its_weight_reaches_the_actuators() {
    use deltatwin::scenario::Scenario;
    use deltatwin::scenario::run::Plant;
    use deltatwin::signal::DriveTrajectory;
    use deltatwin::sim::plant::TwinPlant;
    let m = machine();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("standing.toml");
    std::fs::write(
        &path,
        format!(
            "[scenario]\nname = \"standing\"\nseed = 1\n[payload]\nkind = \"standing\"\nmass_kg = {BODY_KG}\n\
             [machine]\nmodel = \"{}/models/delta_shaker.toml\"\n\
             [excitation]\nkind = \"sine\"\naxes = [\"z\"]\nfreq_hz = [8.0]\nrms_mps2 = 1.0\nduration_s = 1.0\n\
             [sensors]\nrate_hz = 1024.0\n",
            env!("CARGO_MANIFEST_DIR")
        ),
    )
    .unwrap();
    let sc = Scenario::load(&path).unwrap();
    let mut with_body = TwinPlant::new(&m, &sc).unwrap();
    let s = with_body.settings();
    assert_eq!(
        s["standing_body"]["params"]["m1_kg"].as_f64().unwrap()
            + s["standing_body"]["params"]["m2_kg"].as_f64().unwrap(),
        BODY_KG
    );
    let fs = sc.scenario.sensors.rate_hz;
    let n = (0.1 * fs) as usize;
    let zero = vec![0.0; n];
    let drive =
        DriveTrajectory::with_lead_in(&[zero.clone(), zero.clone(), zero], fs, n, 1).unwrap();
    let ch = simulate_to_end(&mut with_body, "test", &drive);
    for name in ["payload/standing/M1", "payload/standing/M2"] {
        assert!(
            ch.body_poses
                .iter()
                .any(|(n, p)| n == name && !p.is_empty()),
            "{name} not recorded"
        );
    }
    let last = ch.samples - 1;
    let total: f64 = (0..3).map(|i| ch.actuator_force_n[i][last]).sum();
    let expected = (m.moving_mass_kg() + BODY_KG) * deltatwin::sim::GRAVITY_MPS2;
    println!("at rest: Σ actuator force {total:.3} N, hand statics {expected:.3} N");
    assert!(
        (total / expected - 1.0).abs() < 1e-3,
        "{total} vs {expected}"
    );
}
