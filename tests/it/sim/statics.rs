//! Statics of the rigid twin (issue 3 check): each actuator force equals hand statics within
//! 0.1 %. At home, by the three-fold symmetry and virtual work with a pure vertical δq, each
//! actuator carries one third of the moving weight. Off home, hand statics is `f = J⁻ᵀ Q_g` with
//! `Q_g` the gravity generalised force (the inverse dynamics at rest).
//!
//! Run: `cargo test --release --test it sim::statics -- --nocapture` (prints every error).

use crate::common::machine;
use deltatwin::kinematics::dynamics::PlatformState;
use deltatwin::sim::trajectory::smoothstep5;
use deltatwin::sim::{GRAVITY_MPS2, RigidPayload as Payload, Twin, TwinConfig};
use nalgebra::Vector3;

const TOL: f64 = 1e-3;

/// Hold the set-points for `steps` and return the mean actuator forces of the last 100 steps.
fn hold(twin: &mut Twin, q: [f64; 3], steps: usize) -> [f64; 3] {
    let mut acc = [0.0; 3];
    for n in 0..steps {
        twin.step(&q);
        if n >= steps - 100 {
            let f = twin.actuator_forces_n();
            for i in 0..3 {
                acc[i] += f[i] / 100.0;
            }
        }
    }
    acc
}

#[test]
fn each_actuator_carries_a_third_of_the_moving_weight_at_home() {
    let m = machine();
    for cfg in [
        TwinConfig::rigid(),
        TwinConfig::design(Payload::block(200.0, 0.8)),
    ] {
        let mut twin = Twin::new(&m, &cfg).unwrap();
        let d = twin.rigid_delta().clone();
        let moving: f64 = d.platform.mass_kg
            + d.chains
                .iter()
                .map(|c| {
                    c.carriage.mass_kg
                        + c.lower_cross.mass_kg
                        + c.link.mass_kg
                        + c.upper_cross.mass_kg
                })
                .sum::<f64>();
        let expected = moving * GRAVITY_MPS2 / 3.0;
        let f = hold(&mut twin, m.home_slider_m, 1000);
        for (i, fi) in f.iter().enumerate() {
            let e = (fi - expected).abs() / expected;
            println!(
                "home, moving mass {moving:.2} kg: actuator {} {fi:.4} N vs hand {expected:.4} N, error {e:.2e}",
                i + 1
            );
            assert!(e < TOL, "actuator {}: {fi} N vs {expected} N", i + 1);
        }
    }
}

#[test]
fn off_home_actuator_forces_equal_the_virtual_work_statics() {
    let m = machine();
    let p = m.home_platform_m + Vector3::new(0.015, -0.012, 0.02);
    let q = m.geometry.inverse(&p).unwrap();
    for h in [0.0, 0.5, 1.0] {
        let cfg = TwinConfig::design(Payload::block(200.0, h));
        let mut twin = Twin::new(&m, &cfg).unwrap();
        // Move there in 0.5 s (quintic smoothstep: starts and ends at rest), then hold.
        let n_move = (0.5 / cfg.solver.dt_s) as usize;
        for n in 1..=n_move {
            let s = smoothstep5(n as f64 / n_move as f64);
            let qq = m
                .geometry
                .inverse(&(m.home_platform_m + (p - m.home_platform_m) * s))
                .unwrap();
            twin.step(&[qq.x, qq.y, qq.z]);
        }
        let f = hold(&mut twin, [q.x, q.y, q.z], 2000);
        let hand = twin
            .rigid_delta()
            .actuator_forces_n(&PlatformState {
                p_m: p,
                v_mps: Vector3::zeros(),
                a_mps2: Vector3::zeros(),
            })
            .unwrap();
        let tilt = twin.platform_rotation_rad().norm();
        for i in 0..3 {
            let e = (f[i] - hand[i]).abs() / hand[i].abs();
            println!(
                "off home, payload CoM {h} m: actuator {} {:.4} N vs J⁻ᵀQ {:.4} N, error {e:.2e}; tilt {tilt:.2e} rad",
                i + 1,
                f[i],
                hand[i]
            );
            assert!(e < TOL, "actuator {} error {e}", i + 1);
        }
        assert!(tilt < 1e-4, "platform tilt {tilt} rad");
    }
}
