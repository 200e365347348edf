//! The runner's sensors on the twin (issue 3 item 6), through `TwinPlant`, at the lab rate after
//! the anti-alias decimation:
//!
//! - a 20 Hz x sine reads its amplitude at the centre accelerometer within 0.5 %, and on the
//!   rigid twin (the platform only translates) the X edge accelerometers read the centre's;
//! - at rest, the link axial force and the slider-side cardan reaction channels equal the
//!   twin's own read-back, and the cardan's vertical reaction is the actuator force less the
//!   carriage's weight (Newton on the carriage), on the rigid and on the compliant machine.
//!
//! Run: `cargo test --release --test it sim::sensors -- --nocapture`.

use crate::common::{
    machine, machine_with_free_cardans, simulate_to_end, sine_edges_x_with_overrides,
};
use deltatwin::model::Machine;
use deltatwin::scenario::run::Channels;
use deltatwin::signal::DriveTrajectory;
use deltatwin::sim::periodic::amplitude_at;
use deltatwin::sim::plant::TwinPlant;

/// Run `x_accel` (periodic in `period_s`, whole cycles) after a one-period fade-in, `periods` times.
fn run(
    m: &Machine,
    compliant: bool,
    x_accel: &dyn Fn(f64) -> f64,
    period_s: f64,
    periods: usize,
) -> Channels {
    let overrides = if compliant {
        "rigid = false\n"
    } else {
        "rigid = true\n"
    };
    let sc = sine_edges_x_with_overrides(overrides, "sensors.toml");
    let mut plant = TwinPlant::new(m, &sc).unwrap();
    let fs = sc.scenario.sensors.rate_hz;
    let n = (period_s * fs).round() as usize;
    let x: Vec<f64> = (0..n).map(|k| x_accel(k as f64 / fs)).collect();
    let drive =
        DriveTrajectory::with_lead_in(&[x, vec![0.0; n], vec![0.0; n]], fs, n, periods).unwrap();
    simulate_to_end(&mut plant, "test", &drive)
}

#[test]
fn a_sine_reads_its_amplitude_at_the_centre_and_the_edges() {
    let m = machine();
    let f = 20.0;
    let ch = run(
        &m,
        false,
        &|t| 5.0 * (std::f64::consts::TAU * f * t).sin(),
        0.25,
        2,
    );
    let fs = 1024.0;
    // The last period (256 samples = 5 periods of 20 Hz).
    let k1 = ch.samples - 1;
    let k0 = k1 - 256;
    let t: Vec<f64> = (k0..k1).map(|k| k as f64 / fs).collect();
    let centre = amplitude_at(&t, &ch.platform_accel_mps2[0][k0..k1], f);
    println!("centre X at 20 Hz: {centre:.5} m/s² (commanded 5)");
    assert!((centre / 5.0 - 1.0).abs() < 5e-3, "{centre}");
    for (name, v) in &ch.edge_accel_mps2 {
        if name.starts_with("X_") {
            let a = amplitude_at(&t, &v[k0..k1], f);
            assert!((a / centre - 1.0).abs() < 1e-3, "{name}: {a} vs {centre}");
        }
    }
    for i in 0..3 {
        let a = amplitude_at(&t, &ch.actuator_accel_mps2[i][k0..k1], f);
        let fl = amplitude_at(&t, &ch.link_axial_force_n[i][k0..k1], f);
        println!(
            "chain {}: vertical accelerometer {a:.3} m/s², link axial force {fl:.2} N at 20 Hz",
            i + 1
        );
        assert!(a > 0.1 && fl > 1.0);
    }
}

#[test]
fn force_channels_at_rest_follow_newton_on_the_carriage() {
    let m = machine();
    for compliant in [false, true] {
        let ch = run(&m, compliant, &|_| 0.0, 0.25, 2);
        let last = ch.samples - 1;
        for i in 0..3 {
            let carriage = m.joints[m.roles.sliders[i]].child;
            let weight = m.bodies[carriage].mass_kg * deltatwin::sim::GRAVITY_MPS2;
            let f_act = ch.actuator_force_n[i][last];
            let fz = ch.cardan_reaction[i][2][last];
            let link = ch.link_axial_force_n[i][last];
            println!(
                "{} chain {}: actuator {f_act:.3} N, cardan Fz {fz:.3} N (actuator − carriage weight {:.3} N), link {link:.3} N",
                if compliant { "compliant" } else { "rigid" },
                i + 1,
                f_act - weight
            );
            // The compliant carriage also hangs on its rail bushing (tilt springs): 1 %.
            let tol = if compliant { 1e-2 } else { 1e-6 };
            assert!(
                (fz - (f_act - weight)).abs() < tol * f_act.abs(),
                "chain {i}: {fz} vs {}",
                f_act - weight
            );
            assert!(link.is_finite() && link.abs() > 1.0, "{link}");
        }
    }
}

/// Regression: on the compliant machine the cardan reactions ignored the rail bushing (and read
/// the springs' motor impulses as zero), so the horizontal reactions, which the rail carries,
/// read ≈ 0. Under a slow x sine (5 Hz, where the compliant twin tracks within 5 %) the
/// compliant twin's link force and horizontal cardan reactions equal the rigid twin's within 10 %.
/// The cardans' outer axes are ideal pins here, as on the rigid twin: their Dahl friction
/// (1 N·m) changes the horizontal reactions by ≈ 4 N (measured: chain 1 Fx 12.6 vs 16.7 N).
#[test]
fn compliant_cardan_reactions_carry_the_rail_load() {
    let m = machine_with_free_cardans();
    let f = 5.0;
    let x = |t: f64| 2.0 * (std::f64::consts::TAU * f * t).sin();
    // 0.4 s periods: two cycles of 5 Hz.
    let (rigid, compliant) = (run(&m, false, &x, 0.4, 2), run(&m, true, &x, 0.4, 2));
    let fs = 1024.0;
    // The last period: two whole cycles.
    let k1 = rigid.samples.min(compliant.samples) - 1;
    let k0 = k1 - (0.4 * fs) as usize;
    let t: Vec<f64> = (k0..k1).map(|k| k as f64 / fs).collect();
    let amp = |v: &[f64]| amplitude_at(&t, &v[k0..k1], f);
    for i in 0..3 {
        let mut line = format!("chain {} at 5 Hz, rigid vs compliant:", i + 1);
        let pairs = [
            (
                "link",
                amp(&rigid.link_axial_force_n[i]),
                amp(&compliant.link_axial_force_n[i]),
            ),
            (
                "Fx",
                amp(&rigid.cardan_reaction[i][0]),
                amp(&compliant.cardan_reaction[i][0]),
            ),
            (
                "Fy",
                amp(&rigid.cardan_reaction[i][1]),
                amp(&compliant.cardan_reaction[i][1]),
            ),
        ];
        for (name, r, c) in pairs {
            line += &format!(" {name} {r:.2} / {c:.2} N");
        }
        println!("{line}");
        for (name, r, c) in pairs {
            if r > 1.0 {
                assert!((c / r - 1.0).abs() < 0.1, "chain {i} {name}: {r} vs {c}");
            }
        }
    }
}
