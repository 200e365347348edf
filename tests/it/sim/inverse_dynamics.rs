//! Rigid inverse dynamics (issue 3 check): the independent virtual-work computation of
//! `kinematics::dynamics` (no rapier) agrees with the rigid twin's actuator forces within 1 % RMS
//! for a three-axis sine and for a 2.2 design multisine (200 kg payload, CoM 0.5 m).
//!
//! Run: `cargo test --release --test it sim::inverse_dynamics -- --nocapture`.

use crate::common::machine;
use deltatwin::kinematics::dynamics::PlatformState;
use deltatwin::model::Machine;
use deltatwin::sim::trajectory::Harmonic;
use deltatwin::sim::{
    Multisine, RigidPayload as Payload, TwinConfig, record_periodic as run_signal,
};

const TOL: f64 = 0.01;

/// Relative RMS error per actuator between twin and inverse dynamics on every `stride`-th sample.
fn compare(m: &Machine, cfg: &TwinConfig, sig: &Multisine, period: f64, label: &str) -> [f64; 3] {
    let run = run_signal(m, cfg, sig, period, 1, 0.2).unwrap();
    let twin = deltatwin::sim::Twin::new(m, cfg).unwrap();
    let delta = twin.rigid_delta();
    let (mut err, mut refsq, mut dynsq) = ([0.0; 3], [0.0; 3], [0.0; 3]);
    // The static share (weight at home) is most of the RMS: also measure the error against the
    // dynamic part alone, which is the harder test.
    let f_static = delta
        .actuator_forces_n(&PlatformState {
            p_m: m.home_platform_m,
            v_mps: nalgebra::Vector3::zeros(),
            a_mps2: nalgebra::Vector3::zeros(),
        })
        .unwrap();
    for k in (0..run.time_s.len()).step_by(8) {
        let t = run.time_s[k];
        let s = PlatformState {
            p_m: m.home_platform_m + sig.displacement_m(t),
            v_mps: sig.velocity_mps(t),
            a_mps2: sig.accel_mps2(t),
        };
        let f = delta.actuator_forces_n(&s).unwrap();
        for i in 0..3 {
            err[i] += (run.actuator_force_n[k][i] - f[i]).powi(2);
            refsq[i] += f[i] * f[i];
            dynsq[i] += (f[i] - f_static[i]).powi(2);
        }
    }
    let rel: [f64; 3] = std::array::from_fn(|i| (err[i] / refsq[i]).sqrt());
    let rel_dyn: [f64; 3] = std::array::from_fn(|i| (err[i] / dynsq[i]).sqrt());
    println!(
        "{label}: error relative to the dynamic part (force − home statics): {:.3e} / {:.3e} / {:.3e}",
        rel_dyn[0], rel_dyn[1], rel_dyn[2]
    );
    assert!(
        rel_dyn.iter().all(|e| *e < TOL),
        "dynamic-part error {rel_dyn:?}"
    );
    let n = (run.time_s.len() / 8) as f64;
    println!(
        "{label}: RMS force (ID) {:.1} / {:.1} / {:.1} N, relative RMS error {:.3e} / {:.3e} / {:.3e}",
        (refsq[0] / n).sqrt(),
        (refsq[1] / n).sqrt(),
        (refsq[2] / n).sqrt(),
        rel[0],
        rel[1],
        rel[2]
    );
    rel
}

#[test]
fn rigid_twin_forces_equal_inverse_dynamics_for_a_three_axis_sine() {
    let m = machine();
    let cfg = TwinConfig::design(Payload::block(200.0, 0.5));
    // 10 Hz on x, 20 Hz on y, 15 Hz on z (5 m/s² each; common period 0.2 s).
    let mut sig = Multisine {
        axes: Default::default(),
    };
    for (axis, f) in [(0, 10.0), (1, 20.0), (2, 15.0)] {
        sig.axes[axis].push(Harmonic {
            freq_hz: f,
            amp_mps2: 5.0,
            phase_rad: 0.3 * axis as f64,
        });
    }
    let rel = compare(&m, &cfg, &sig, 0.2, "sine 10/20/15 Hz, 5 m/s²");
    assert!(rel.iter().all(|e| *e < TOL), "{rel:?}");
}

#[test]
fn rigid_twin_forces_equal_inverse_dynamics_for_a_2_2_design_multisine() {
    let m = machine();
    let cfg = TwinConfig::design(Payload::block(200.0, 0.5));
    let sig = Multisine::design_2_2(22, 2.0, 0.5, 30.0);
    let rel = compare(&m, &cfg, &sig, 2.0, "2.2 multisine set seed 22");
    assert!(rel.iter().all(|e| *e < TOL), "{rel:?}");
}
