//! Sensors at the lab rate: a 20 Hz sine passes the anti-alias filter unchanged (0.5 %), a
//! 3 kHz component injected at the simulation rate is removed (< 1 % left); on the rigid twin the
//! edge accelerometers read the centre's acceleration (the platform only translates).

use deltatwin::model::Machine;
use deltatwin::sim::run::amplitude_at;
use deltatwin::sim::sensors::lab_channels;
use deltatwin::sim::{Multisine, Payload, TwinConfig, run_signal};

#[test]
fn lab_rate_channels() {
    let m = Machine::load(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/models/delta_shaker.toml"
    ))
    .unwrap();
    let cfg = TwinConfig::design(Payload::block(200.0, 0.5));
    let f = 20.0;
    let mut run = run_signal(&m, &cfg, &Multisine::sine(0, f, 5.0), 1.0 / f, 10, 0.05).unwrap();
    // Inject a 3 kHz tone on the y channel (above the 1024 Hz lab Nyquist): it must be removed.
    for (t, a) in run.time_s.iter().zip(run.platform_accel_mps2.iter_mut()) {
        a[1] += (std::f64::consts::TAU * 3000.0 * t).sin();
    }
    let lab = lab_channels(&run, 2048.0).unwrap();
    // Skip the filter's edge transient (16 lab samples) and keep exactly 5 periods (512 samples
    // at 2048 Hz) so the amplitude fit is unbiased.
    let k0 = 16;
    let k1 = k0 + 512;
    let t = &lab.time_s[k0..k1];
    let x: Vec<f64> = lab.centre_accel_mps2[k0..k1].iter().map(|a| a[0]).collect();
    let y: Vec<f64> = lab.centre_accel_mps2[k0..k1].iter().map(|a| a[1]).collect();
    let ax = amplitude_at(t, &x, f);
    let y_rms = (y.iter().map(|v| v * v).sum::<f64>() / y.len() as f64).sqrt();
    println!(
        "lab 2048 Hz: 20 Hz amplitude {ax:.4} m/s² (5), residual of a 1 m/s² 3 kHz tone {y_rms:.2e} m/s² RMS"
    );
    assert!((ax / 5.0 - 1.0).abs() < 5e-3);
    assert!(y_rms < 0.01);
    for k in 0..2 {
        let e: Vec<f64> = lab.edge_accel_mps2[k0..k1].iter().map(|a| a[k]).collect();
        let ae = amplitude_at(t, &e, f);
        assert!(
            (ae / ax - 1.0).abs() < 1e-3,
            "edge {k}: {ae} vs centre {ax}"
        );
    }
    let act: Vec<f64> = lab.actuator_accel_mps2[k0..k1]
        .iter()
        .map(|a| a[0])
        .collect();
    println!(
        "vertical accelerometer on actuator 1: {:.3} m/s² at 20 Hz",
        amplitude_at(t, &act, f)
    );
}
