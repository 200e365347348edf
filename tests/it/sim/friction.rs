//! Friction in the full twin (issue 3 item 3): the Coulomb friction of screw and rail makes odd
//! harmonics (thesis 3.2.2b, §4 of the digest: 3X dominates), growing with the friction force.
//!
//! An uncompensated 1 m/s² x sine at 10 Hz on the compliant twin through the runner's plant,
//! `machine.overrides.coulomb_friction_n` = 0, 40 (the default assumption) and 160 N: the
//! centre accelerometer's 3X/1X must rise with the friction (monotonic, and by at least 5× from
//! 0 to 160 N) and 3X must exceed 2X at 160 N (odd over even). The values are printed: they are
//! calibration targets for a later issue (thesis: max 3X/1X 0.76 at 27 Hz on X at 1 m/s²).
//!
//! Run: `cargo test --release --test it sim::friction -- --nocapture`.

use crate::common::{machine, simulate_to_end, sine_edges_x_with_overrides};
use deltatwin::model::Machine;
use deltatwin::signal::DriveTrajectory;
use deltatwin::sim::periodic::amplitude_at;
use deltatwin::sim::plant::TwinPlant;

/// (1X, 2X, 3X) of the centre X accelerometer, m/s².
fn harmonics(m: &Machine, coulomb_n: f64, f: f64) -> [f64; 3] {
    let sc = sine_edges_x_with_overrides(
        &format!("rigid = false\ncoulomb_friction_n = {coulomb_n:?}\n"),
        "friction.toml",
    );
    let mut plant = TwinPlant::new(m, &sc).unwrap();
    let fs = sc.scenario.sensors.rate_hz;
    // Periods of 0.5 s (five cycles of 10 Hz); one period of fade-in, two periods.
    let n = (0.5 * fs) as usize;
    let amp = std::f64::consts::SQRT_2;
    let x: Vec<f64> = (0..n)
        .map(|k| amp * (std::f64::consts::TAU * f * k as f64 / fs).sin())
        .collect();
    let drive = DriveTrajectory::with_lead_in(&[x, vec![0.0; n], vec![0.0; n]], fs, n, 2).unwrap();
    let ch = simulate_to_end(&mut plant, "friction", &drive);
    // The last period.
    let k1 = ch.samples - 1;
    let k0 = k1 - n;
    let t: Vec<f64> = (k0..k1).map(|k| k as f64 / fs).collect();
    let a = &ch.platform_accel_mps2[0][k0..k1];
    [1.0, 2.0, 3.0].map(|h| amplitude_at(&t, a, h * f))
}

#[test]
fn coulomb_friction_makes_odd_harmonics_growing_with_it() {
    let m = machine();
    let f = 10.0;
    let mut ratios = Vec::new();
    for fc in [0.0, 40.0, 160.0] {
        let [h1, h2, h3] = harmonics(&m, fc, f);
        println!(
            "compliant twin, x sine 10 Hz 1 m/s² RMS, Coulomb {fc:5.1} N: 1X {h1:.4} m/s², 2X/1X {:.2e}, 3X/1X {:.2e}",
            h2 / h1,
            h3 / h1
        );
        ratios.push((h2 / h1, h3 / h1));
    }
    assert!(
        ratios[0].1 < ratios[1].1 && ratios[1].1 < ratios[2].1,
        "3X/1X must grow with friction: {ratios:?}"
    );
    assert!(ratios[2].1 > 5.0 * ratios[0].1, "{ratios:?}");
    assert!(
        ratios[2].1 > ratios[2].0,
        "odd over even at 160 N: {ratios:?}"
    );
}
