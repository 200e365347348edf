//! Tracking (issue 3 check): commanded vs simulated platform acceleration amplitude for sines
//! 5–100 Hz on each axis, rigid machine, within 1 % at the default step (1/16000 s); the error
//! table vs frequency and step size is printed.
//!
//! Also the engine-notes trap: a link's small axial inertia. With the multibody topology the
//! URDF's bare-rod axial inertia (5.6e-5 kg·m²) must give the same x amplitude as the assumed
//! yoke-included one (8e-4 kg·m²); the all-impulse topology is printed for comparison.
//!
//! Run: `cargo test --release --test it sim::tracking -- --nocapture`.

use crate::common::machine;
use deltatwin::model::Machine;
use deltatwin::sim::periodic::amplitude_at;
use deltatwin::sim::{
    Multisine, RigidPayload as Payload, Topology, TwinConfig, record_periodic as run_signal,
};

const AMP_MPS2: f64 = 5.0;

/// Relative amplitude error of the platform acceleration on `axis` for a sine at `f`.
fn amp_error(m: &Machine, cfg: &TwinConfig, axis: usize, f: f64) -> f64 {
    let sig = Multisine::sine(axis, f, AMP_MPS2);
    let periods = (0.1 * f).ceil() as usize;
    let run = run_signal(m, cfg, &sig, 1.0 / f, periods, 0.05).unwrap();
    let a: Vec<f64> = run.platform_accel_mps2.iter().map(|v| v[axis]).collect();
    amplitude_at(&run.time_s, &a, f) / AMP_MPS2 - 1.0
}

#[test]
fn rigid_twin_tracks_sines_5_to_100_hz_within_1_percent_on_every_axis() {
    let m = machine();
    let freqs = [5.0, 10.0, 20.0, 50.0, 100.0];
    for rate in [8000.0, 16000.0] {
        let mut cfg = TwinConfig::design(Payload::block(200.0, 0.5));
        cfg.solver.dt_s = 1.0 / rate;
        for f in freqs {
            let e: Vec<f64> = (0..3).map(|axis| amp_error(&m, &cfg, axis, f)).collect();
            println!(
                "dt = 1/{rate} s, {f:5.1} Hz: amplitude error x {:+.3} %  y {:+.3} %  z {:+.3} %",
                e[0] * 100.0,
                e[1] * 100.0,
                e[2] * 100.0
            );
            if rate == 16000.0 {
                assert!(e.iter().all(|v| v.abs() < 0.01), "{f} Hz: {e:?}");
            }
        }
    }
}

#[test]
fn bare_link_axial_inertia_tracks_like_the_yoke_inertia_on_the_multibody_chain() {
    let m = machine();
    let f = 50.0;
    let mut cfg = TwinConfig::design(Payload::block(200.0, 0.5));
    cfg.link_twist_inertia_kgm2 = None; // the URDF's bare rod, 5.6e-5 kg·m²
    let bare = amp_error(&m, &cfg, 0, f);
    cfg.link_twist_inertia_kgm2 = Some(TwinConfig::LINK_TWIST_INERTIA_KGM2);
    let yoke = amp_error(&m, &cfg, 0, f);
    println!(
        "multibody, x at {f} Hz: bare link {:+.3} %, with yokes {:+.3} %",
        bare * 100.0,
        yoke * 100.0
    );
    assert!(bare.abs() < 0.01 && yoke.abs() < 0.01);
    assert!(
        (bare - yoke).abs() < 1e-3,
        "axial link inertia changes x tracking: {bare} vs {yoke}"
    );
    // For comparison only: the all-impulse chain with the bare link (not asserted beyond running).
    cfg.topology = Topology::ImpulseJoints;
    cfg.link_twist_inertia_kgm2 = None;
    cfg.solver.pgs_iterations = 4;
    let impulse = amp_error(&m, &cfg, 0, f);
    println!(
        "all-impulse, 4 PGS iterations, bare link, x at {f} Hz: {:+.3} %",
        impulse * 100.0
    );
    assert!(impulse.is_finite());
}
