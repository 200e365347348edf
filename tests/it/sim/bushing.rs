//! Compliance check (issue 3): a bushing's natural frequency equals sqrt(k/m) within 1 % at the
//! chosen step (1/16000 s; the carriage's local tilt mode at 929 Hz needs 1/32000 s). The stiffest springs of the model are checked: the rail bushing on a carriage
//! (lateral and tilt) and a rubber foot under the base's share of mass; the frequency loss of
//! the implicit spring vs step size is printed.
//!
//! Run: `cargo test --release --test it sim::bushing -- --nocapture`.

use crate::common::machine;
use deltatwin::model::Machine;
use deltatwin::sim::SolverSettings;
use deltatwin::sim::bushing::{Bushing, Mount, Oscillator, free_vibration, free_vibration_of};

#[test]
fn bushing_frequencies_match_sqrt_k_over_m() {
    let m = machine();
    let c = m.params.compliance.clone().expect("compliance section");
    let carriage = m.bodies[m.body("carriage_1").unwrap()].clone();
    let j = carriage.inertia_kgm2[(0, 0)];
    let rail = Bushing::rail(&c.rail, carriage.mass_kg, j);
    // The feet's stiffness with a tenth of their loss-factor damping: this checks the
    // integrator's frequency, and at the calibrated 4.4e7 N/m the vertical foot's own damping
    // (ζ 0.38 on this mass) leaves too few clean zero crossings to time.
    let foot = {
        let f = Bushing::foot(&c.feet);
        Bushing {
            stiffness: f.stiffness,
            damping: f.damping.map(|d| 0.1 * d),
        }
    };
    // One foot carries 1/7 of the base + axes (150 + 3 × 20.6 kg, URDF assumptions).
    let base_share = (150.0 + 3.0 * 20.6) / c.feet.count as f64;
    let cases = [
        (
            "rail lateral (x), carriage",
            rail,
            0usize,
            carriage.mass_kg,
            j,
            1e-5,
        ),
        (
            "rail tilt (about x), carriage",
            rail,
            3,
            carriage.mass_kg,
            j,
            1e-3,
        ),
        (
            "foot vertical (z), base share",
            foot,
            2,
            base_share,
            1.0,
            1e-4,
        ),
        ("foot shear (x), base share", foot, 0, base_share, 1.0, 1e-4),
    ];
    for rate in [4000.0, 16000.0, 32000.0] {
        let solver = SolverSettings {
            dt_s: 1.0 / rate,
            ..SolverSettings::default()
        };
        for (name, b, axis, mass, inertia, x0) in cases {
            let r = free_vibration(&b, axis, mass, inertia, x0, &solver, 20).unwrap();
            println!(
                "dt = 1/{rate} s: {name}: measured {:.3} Hz, sqrt(k/m) {:.3} Hz, error {:+.3} %",
                r.measured_hz,
                r.analytic_hz,
                r.relative_error * 100.0
            );
            // The twin's step, 1/16000 s, meets 1 % for the springs whose modes shape the
            // machine's response (rail lateral 364 Hz, feet). The carriage's local tilt on the
            // 250 mm rail blocks (929 Hz, far above the 100 Hz band) loses 3.2 % there and needs
            // 1/32000 s for 1 %: a documented compromise of speed, not hidden.
            let tilt = axis == 3;
            if (rate == 16000.0 && !tilt) || (rate == 32000.0 && tilt) {
                assert!(r.relative_error.abs() < 0.01, "{name}: {r:?}");
            }
        }
    }
}
/// Regression (rapier3d-f64 0.36.1 generic solver path, docs/engine.md "Generic path"): the
/// twin's carriage is a link of the platform's multibody and the rail bushing and screw spring
/// join it to the base and nut by impulse joints, which rapier solves on its generic path, whose
/// angular motor springs act at k/2. Here the carriage is a multibody link on the compliant
/// bushing to the fixed ground, as in the twin; each of the three angular axes must ring at
/// `sqrt(k/J)` and each linear one at `sqrt(k/m)` within 1 %, with the damping of rapier's
/// implicit scheme for the stated `k` and `c` (`c + k h`, so neither the stiffness nor the
/// damping is off). Without the compensation in `Bushing::motor_coefficients` the angular axes
/// ring 29 % low (`1/sqrt 2`).
#[test]
fn angular_springs_on_a_multibody_joint_act_at_full_stiffness() {
    let m = Machine::load(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/models/delta_shaker.toml"
    ))
    .unwrap();
    let c = m.params.compliance.clone().expect("compliance section");
    let carriage = m.bodies[m.body("carriage_1").unwrap()].clone();
    let j = carriage.inertia_kgm2[(0, 0)];
    let rail = Bushing::rail(&c.rail, carriage.mass_kg, j);
    let screw = Bushing::screw(&c.screw, carriage.mass_kg);
    // The compliant twin's solver at half its step (1/64000 s): there the implicit scheme's own
    // frequency loss, ≈ (ωh)²/3, stays under 1 % for the stiffest case (the carriage alone on
    // the screw, 1.1 kHz: −1.9 % at 1/32000), so the test sees only the solver path.
    let solver = SolverSettings {
        dt_s: SolverSettings::COMPLIANT_DT_S / 2.0,
        ..SolverSettings::compliant()
    };
    let cases = [
        ("rail lateral (x)", rail, 0usize, 1e-5),
        ("rail lateral (y)", rail, 1, 1e-5),
        ("screw axial (z)", screw, 2, 1e-5),
        ("rail tilt (about x)", rail, 3, 1e-4),
        ("rail tilt (about y)", rail, 4, 1e-4),
        ("rail rotation about the rail (z)", rail, 5, 1e-4),
    ];
    for (name, bushing, axis, x0) in cases {
        for mount in [Mount::RigidBody, Mount::MultibodyLink] {
            let osc = Oscillator {
                bushing,
                axis,
                mass_kg: carriage.mass_kg,
                inertia_kgm2: j,
                x0,
                mount,
            };
            let r = free_vibration_of(&osc, &solver, 20).unwrap();
            println!(
                "{name}, {mount:?}: measured {:.3} Hz, sqrt(k/m) {:.3} Hz, error {:+.3} %; \
                 damping ratio {:.5} (scheme {:.5})",
                r.measured_hz,
                r.analytic_hz,
                r.relative_error * 100.0,
                r.measured_damping_ratio,
                r.scheme_damping_ratio
            );
            assert!(r.relative_error.abs() < 0.01, "{name}, {mount:?}: {r:?}");
            let zeta_error = r.measured_damping_ratio / r.scheme_damping_ratio - 1.0;
            assert!(zeta_error.abs() < 0.03, "{name}, {mount:?} damping: {r:?}");
        }
    }
}

/// The numerical-damping law (`SolverSettings::numerical_damping`, ENGINE-NOTES "motor springs
/// are a stiffness-proportional damping"): rapier's implicit spring adds `k h` to the stated
/// damping, so a 100 Hz oscillator with 5 % stated damping rings at 5 % + π f h; compensated it
/// must ring at its stated 5 % at every step where `c ≥ k h` (here up to h = 2ζ/ω ≈ 1/6300 s),
/// and where `c < k h` it keeps the scheme's least damping `k h` (never less: no instability).
#[test]
fn compensated_spring_damping_does_not_change_with_the_step() {
    use deltatwin::sim::{NumericalDamping, scheme_damping};
    let (m, f_hz, zeta) = (10.0, 100.0, 0.05);
    let k = m * (std::f64::consts::TAU * f_hz).powi(2);
    let c = 2.0 * zeta * (k * m).sqrt();
    let mut b = Bushing {
        stiffness: [0.0; 6],
        damping: [0.0; 6],
    };
    (b.stiffness[2], b.damping[2]) = (k, c);
    for rate in [8192.0, 16384.0, 65536.0] {
        let at = |law| SolverSettings {
            dt_s: 1.0 / rate,
            numerical_damping: law,
            ..SolverSettings::default()
        };
        let (added, comp) = (
            at(NumericalDamping::Added),
            at(NumericalDamping::Compensated),
        );
        let ra = free_vibration(&b, 2, m, 1.0, 1e-4, &added, 6).unwrap();
        let rc = free_vibration(&b, 2, m, 1.0, 1e-4, &comp, 6).unwrap();
        println!(
            "dt = 1/{rate}: measured ζ added {:.4} (scheme {:.4}), compensated {:.4} (scheme {:.4})",
            ra.measured_damping_ratio,
            ra.scheme_damping_ratio,
            rc.measured_damping_ratio,
            rc.scheme_damping_ratio
        );
        let numerical = std::f64::consts::PI * f_hz / rate;
        assert!(
            (ra.measured_damping_ratio - (zeta + numerical)).abs() < 0.1 * numerical + 2e-4,
            "added: {ra:?}"
        );
        assert!(
            (rc.measured_damping_ratio / zeta - 1.0).abs() < 0.02,
            "compensated at 1/{rate}: {rc:?}"
        );
    }
    // Below `k h` the law keeps backward Euler's own damping: the stated 0.1 % of a stiff
    // spring at 1/8192 s (k h ≫ c) is handed to rapier as 0 extra, i.e. total k h.
    let solver = SolverSettings {
        dt_s: 1.0 / 8192.0,
        numerical_damping: NumericalDamping::Compensated,
        ..SolverSettings::default()
    };
    let c_small = 0.02 * c;
    assert_eq!(scheme_damping(k, c_small, &solver), 0.0);
    assert_eq!(scheme_damping(k, c, &solver), c - k / 8192.0);
}

/// The rubber feet's centred damper (`NumericalDamping::Centred`) is applied by the twin's own
/// step (`Twin::step_with`, the explicit halves `Twin::foot_dampers`): after a smooth vertical
/// pulse on the base (10 ms, sin²) the free response's decay — the RMS over 30–80 ms against
/// 10–30 ms, the heavily damped base modes on the feet — at the runner's 1/8192 s is nearer
/// a 1/65536 s reference (compensated) than the compensated twin's at 1/8192 s: measured
/// −0.86 % against +3.4 % (at 1/16384 s −0.64 % against +1.5 %); −0.16 % against +2.3 % on the
/// viscous variant of the hysteretic calibration (the shipped feet have no dashpot since: this
/// guards the mechanism for a model file with `damping_law = "viscous"`). Without the explicit halves
/// the centred twin would carry half the feet's damping and its tail would be far larger.
/// (The response's own RMS difference is not the measure: it is first order in the step under
/// both laws, 2.3e-2 centred and 1.4e-2 compensated at 1/8192 s, set by how the force's
/// impulse meets rapier's symplectic step, not by the damper.)
#[test]
fn regression_the_twin_applies_the_centred_feet_dampers() {
    use deltatwin::model::params::FeetDampingLaw;
    use deltatwin::sim::{NumericalDamping, PointForce, RigidPayload, Twin};
    use nalgebra::Vector3;
    // Viscous feet (the shipped ones are hysteretic: `sim::hysteretic`, no dashpot to centre).
    let mut m = crate::common::machine();
    m.params.compliance.as_mut().unwrap().feet.damping_law = FeetDampingLaw::Viscous;
    let duration_s = 0.08;
    // Base height with the pulse less without it, sampled every 1/8192 s.
    let response = |h: f64, law: NumericalDamping| -> Vec<f64> {
        let mut cfg = deltatwin::sim::TwinConfig::full(&m, RigidPayload::block(0.0, 0.0)).unwrap();
        cfg.payload = None;
        cfg.solver.dt_s = h;
        cfg.solver.numerical_damping = law;
        let run = |pulse: bool| -> Vec<f64> {
            let mut twin = Twin::new(&m, &cfg).unwrap();
            let steps = (duration_s / h).round() as usize;
            let every = ((1.0 / 8192.0) / h).round() as usize;
            let mut z = Vec::new();
            for n in 0..steps {
                // Sampled at each step's midpoint; its content lies below ≈ 200 Hz.
                let t = (n as f64 + 0.5) * h;
                let shape = if t < 0.01 {
                    (std::f64::consts::PI * t / 0.01).sin().powi(2)
                } else {
                    0.0
                };
                let f = PointForce {
                    point_m: twin.base_position_m(),
                    force_n: Vector3::new(0.0, 0.0, if pulse { -5000.0 * shape } else { 0.0 }),
                };
                twin.apply_base_forces(&[f]);
                twin.step(&m.home_slider_m);
                if (n + 1) % every == 0 {
                    z.push(twin.base_position_m().z);
                }
            }
            z
        };
        let (with, without) = (run(true), run(false));
        with.iter().zip(&without).map(|(a, b)| a - b).collect()
    };
    let decay = |x: &[f64]| {
        let energy = |a: f64, b: f64| -> f64 {
            x.iter()
                .enumerate()
                .filter(|(i, _)| (a..b).contains(&(*i as f64 / 8192.0)))
                .map(|(_, v)| v * v)
                .sum()
        };
        (energy(0.03, 0.08) / energy(0.01, 0.03)).sqrt()
    };
    let reference = decay(&response(1.0 / 65536.0, NumericalDamping::Compensated));
    let centred = decay(&response(1.0 / 8192.0, NumericalDamping::Centred)) / reference - 1.0;
    let compensated =
        decay(&response(1.0 / 8192.0, NumericalDamping::Compensated)) / reference - 1.0;
    println!(
        "base's free decay after a pulse at 1/8192 s against 1/65536 s: centred {:+.2} %, compensated {:+.2} %",
        100.0 * centred,
        100.0 * compensated
    );
    assert!(
        centred.abs() < 0.5 * compensated.abs(),
        "{centred} vs {compensated}"
    );
}

/// The centred law needs one substep (the feet's explicit halves are held over the step, so
/// with substeps they would not be centred): the settings refuse the combination, naming the
/// setting; the compensated law takes substeps.
#[test]
fn centred_damping_with_substeps_is_refused() {
    use deltatwin::sim::{NumericalDamping, SimError};
    let with = |law: NumericalDamping| SolverSettings {
        substeps: 2,
        numerical_damping: law,
        ..SolverSettings::compliant()
    };
    match with(NumericalDamping::Centred).validate() {
        Err(SimError::InvalidSetting { name, value, .. }) => {
            assert_eq!((name, value), ("substeps", 2.0));
        }
        other => panic!("expected the substeps refused, got {other:?}"),
    }
    assert!(with(NumericalDamping::Compensated).validate().is_ok());
}
