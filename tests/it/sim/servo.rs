//! The full twin (servo actuators with reflected inertia and friction, compliant rails and
//! screws): statics through the screw springs, and sine tracking, printed vs frequency.
//!
//! Run: `cargo test --release --test it sim::servo -- --nocapture`.

use crate::common::{faded_in_trajectory, feed_forward, machine};
use deltatwin::kinematics::dynamics::PlatformState;
use deltatwin::sim::periodic::amplitude_at;
use deltatwin::sim::{
    DriveMode, Multisine, RigidPayload as Payload, ServoParams, Twin, TwinConfig,
    record_periodic as run_signal,
};
use nalgebra::Vector3;

/// Without friction the servo's steady screw forces equal hand statics (0.1 %), and the
/// platform sits where the set-points put it (within the springs' static deflection).
#[test]
fn servo_twin_at_rest_equals_hand_statics_and_the_rigid_twin_sensors() {
    let m = machine();
    let mut cfg = crate::common::full_twin(Payload::block(200.0, 0.5));
    cfg.drive = DriveMode::Servo(ServoParams {
        coulomb_friction_n: 0.0,
        viscous_friction_nspm: 0.0,
        ..crate::common::servo()
    });
    let mut twin = Twin::new(&m, &cfg).unwrap();
    // 1 s to settle.
    for _ in 0..(1.0 / cfg.solver.dt_s).round() as usize {
        twin.step(&m.home_slider_m);
    }
    let f = twin.actuator_forces_n();
    let hand = twin
        .rigid_delta()
        .actuator_forces_n(&PlatformState {
            p_m: twin.platform_position_m(),
            v_mps: Vector3::zeros(),
            a_mps2: Vector3::zeros(),
        })
        .unwrap();
    let sag = twin.platform_position_m() - m.home_platform_m;
    // Hand statics at the actual (sagged) pose; the rail springs take a small share of the load
    // through the carriage tilts, hence the 0.2 % tolerance here (a spring on the outer cardan
    // axes would take more: 0.65 % at 1.86e3 N·m/rad).
    for i in 0..3 {
        let e = (f[i] - hand[i]).abs() / hand[i];
        println!(
            "servo statics actuator {}: screw {:.3} N vs hand {:.3} N, error {e:.2e}; platform offset {:.2e} m",
            i + 1,
            f[i],
            hand[i],
            sag.norm()
        );
        assert!(e < 2e-3);
    }
    assert!(sag.norm() < 2e-4, "platform offset {sag:?}");
    // The force sensors at rest equal the rigid twin's (same masses, same pose within the
    // 0.13 mm sag): link axial forces and slider-side cardan reactions within 0.5 %. Regression:
    // on the compliant machine the reactions ignored the rail bushing and read the springs'
    // motor impulses as zero.
    let mut rigid_cfg = TwinConfig::rigid();
    rigid_cfg.payload = cfg.payload;
    let mut rigid = Twin::new(&m, &rigid_cfg).unwrap();
    for _ in 0..200 {
        rigid.step(&m.home_slider_m);
    }
    let (lc, lr) = (twin.link_axial_forces_n(), rigid.link_axial_forces_n());
    let (cc, cr) = (
        twin.lower_cardan_reactions(),
        rigid.lower_cardan_reactions(),
    );
    for i in 0..3 {
        let fc = Vector3::from(cc[i].force_n);
        let fr = Vector3::from(cr[i].force_n);
        println!(
            "chain {}: link axial force {:.2} N (rigid twin {:.2} N); cardan reaction |F| {:.2} N (rigid {:.2} N), difference {:.2e} N",
            i + 1,
            lc[i],
            lr[i],
            fc.norm(),
            fr.norm(),
            (fc - fr).norm()
        );
        assert!(
            (lc[i] / lr[i] - 1.0).abs() < 5e-3,
            "link {i}: {} vs {}",
            lc[i],
            lr[i]
        );
        assert!(
            (fc - fr).norm() < 5e-3 * fr.norm(),
            "cardan {i}: {fc:?} vs {fr:?}"
        );
    }
    // The base sinks on its seven feet as a rigid plate on point springs under the total
    // weight at its centre: (z, tilt x, tilt y) from Σ k_i a_i a_iᵀ, a_i = (1, y_i, −x_i), with
    // ring foot 1 (on +x) `foot_1_stiffness_factor` stiffer (2 %).
    let c = m.params.compliance.clone().unwrap();
    let total_kg = m.bodies.iter().map(|b| b.mass_kg).sum::<f64>() + 200.0;
    let feet = &c.feet;
    // Hysteretic feet: at rest their Maxwell branches have relaxed, the equilibrium springs
    // `k∞` hold the weight.
    let static_ratio = feet.maxwell().unwrap().map_or(1.0, |s| s.equilibrium_ratio);
    let mut k = nalgebra::Matrix3::<f64>::zeros();
    for i in 0..feet.count {
        let (x, y) = if i == 0 {
            (0.0, 0.0)
        } else {
            let a = std::f64::consts::TAU * (i - 1) as f64 / (feet.count - 1) as f64;
            (
                feet.circle_radius_m * a.cos() * feet.layout_aspect,
                feet.circle_radius_m * a.sin() / feet.layout_aspect,
            )
        };
        let ki = feet.vertical_stiffness_n_per_m
            * static_ratio
            * if i == 1 {
                feet.foot_1_stiffness_factor
            } else {
                1.0
            };
        let a = nalgebra::Vector3::new(1.0, y, -x);
        k += a * a.transpose() * ki;
    }
    let w = nalgebra::Vector3::new(total_kg * deltatwin::sim::GRAVITY_MPS2, 0.0, 0.0);
    let expected = (k.try_inverse().unwrap() * w)[0];
    let base0 = Twin::new(&m, &cfg).unwrap().base_position_m();
    let sink = base0.z - twin.base_position_m().z;
    println!("base sink on the feet {sink:.3e} m vs the rigid plate on its feet {expected:.3e} m");
    assert!((sink / expected - 1.0).abs() < 0.02);
}

/// Sine tracking of the full twin (servo with friction, compliant, on its feet, unloaded as in
/// the thesis's tests of 3.2): printed vs frequency. Asserted: every axis within 5 % at 5 Hz
/// (the servo loop and friction are uncalibrated assumptions; above a few hertz the twin's
/// compliance shapes the response, which is the point of the twin: see the printed table).
///
/// With the 200 kg rigid payload of the design case at 0.5 m, the calibrated twist path lets the
/// payload rock (x +46 % at 5 Hz, +79 % at 10 Hz; at 20 Hz the closed chain exceeds the 1 mm
/// assembly limit): that payload is a rigid-machine design case, not a test condition.
#[test]
fn full_twin_tracks_a_5_hz_sine_within_5_percent_on_every_axis() {
    let m = machine();
    let mut cfg = crate::common::full_twin(Payload::block(0.0, 0.0));
    cfg.payload = None;
    for f in [5.0, 10.0, 20.0, 40.0] {
        let mut line = format!("full twin, unloaded, sine {f:4.1} Hz, 2 m/s²:");
        for axis in 0..3 {
            let sig = Multisine::sine(axis, f, 2.0);
            let run = run_signal(&m, &cfg, &sig, 1.0 / f, (0.2 * f).ceil() as usize, 0.2).unwrap();
            let a: Vec<f64> = run.platform_accel_mps2.iter().map(|v| v[axis]).collect();
            let e = amplitude_at(&run.time_s, &a, f) / 2.0 - 1.0;
            line += &format!(" {} {:+.2} %", ["x", "y", "z"][axis], e * 100.0);
            if f == 5.0 {
                assert!(e.abs() < 0.05, "{f} Hz axis {axis}: {e}");
            }
            assert!(e.is_finite());
        }
        println!("{line}");
    }
}

/// Regression guard for the compliant twin's PGS iteration count
/// ([`SolverSettings::compliant`](deltatwin::sim::SolverSettings::compliant)): with the bench's
/// load (200 kg at 0.5 m, three-axis 2.2 multisine) the twin at its default iterations agrees
/// with 8× as many in platform position (relative RMS of the difference ≤ 1e-5) and actuator
/// forces (≤ 1e-4), at the twin's own step (1/32000 s), at the runner's step (1/8192 s,
/// `sim::plant::COMPLIANT_STEP_RATE_HZ`) and at its former 1/16384 and 1/9216 s. Measured with split links and 4
/// iterations (the nuts' whole reflected mass on their bodies): 6.2e-8 and 1.3e-6 at 1/32000 s,
/// 2.0e-5 and 4.1e-4 at 1/9216 s (hence 6); since the rotor inerter (issue 14: light nut
/// bodies, `build::drive::NUT_BODY_FRACTION`), 6 iterations (printed): 3.0e-10 and 1.3e-8,
/// 7.6e-9 and 1.5e-7, 1.2e-7 and 3.8e-6.
#[test]
fn compliant_twin_is_converged_at_its_pgs_iterations() {
    for dt in [
        deltatwin::sim::SolverSettings::COMPLIANT_DT_S,
        1.0 / deltatwin::sim::plant::COMPLIANT_STEP_RATE_HZ,
        1.0 / 16384.0,
        1.0 / 9216.0,
    ] {
        pgs_convergence_at(dt, crate::common::servo(), 1e-4);
    }
    // The pure Coulomb friction (no pre-sliding range): a capped velocity motor on the rails'
    // slides (`build::drive::add_rail_coulomb_friction`; on the light nut body it read 8.2e-6
    // / 1.2e-3). Its stick–slip switching converges worse than the Dahl element: measured
    // 4.5e-7 / 2.3e-4, hence its own force limit.
    let coulomb = ServoParams {
        presliding_range_m: 0.0,
        ..crate::common::servo()
    };
    pgs_convergence_at(
        1.0 / deltatwin::sim::plant::COMPLIANT_STEP_RATE_HZ,
        coulomb,
        5e-4,
    );
}

fn pgs_convergence_at(dt: f64, servo: ServoParams, force_limit: f64) {
    let m = machine();
    let mut base = crate::common::full_twin(Payload::block(200.0, 0.5));
    base.solver.dt_s = dt;
    base.drive = DriveMode::Servo(servo);
    let sig = Multisine::design_2_2(22, 10.0, 0.5, 30.0);
    let traj = faded_in_trajectory(&m, &sig, 0.3, dt, 0.6);
    let run = |iterations: usize| {
        let mut cfg = base.clone();
        cfg.solver.pgs_iterations = iterations;
        let mut twin = Twin::new(&m, &cfg).unwrap();
        let q = &traj.q_m;
        let (mut pos, mut force) = (Vec::new(), Vec::new());
        for n in 1..q.len() - 1 {
            let (v, a) = feed_forward(q, n, dt);
            twin.step_with(&q[n], &v, &a);
            pos.push(twin.platform_position_m() - m.home_platform_m);
            force.push(Vector3::from(twin.actuator_forces_n()));
        }
        (pos, force)
    };
    let default = base.solver.pgs_iterations;
    let (p_a, f_a) = run(default);
    let (p_b, f_b) = run(8 * default);
    let rel = |a: &[Vector3<f64>], b: &[Vector3<f64>], centre: bool| {
        let mean = if centre {
            b.iter().sum::<Vector3<f64>>() / b.len() as f64
        } else {
            Vector3::zeros()
        };
        let e: f64 = a.iter().zip(b).map(|(x, y)| (x - y).norm_squared()).sum();
        let s: f64 = b.iter().map(|y| (y - mean).norm_squared()).sum();
        (e / s).sqrt()
    };
    let (ep, ef) = (rel(&p_a, &p_b, false), rel(&f_a, &f_b, true));
    println!(
        "compliant twin at dt 1/{:.0} s, nut friction {}, {default} vs {} PGS iterations: position {ep:.2e}, force {ef:.2e} (relative RMS)",
        1.0 / dt,
        if servo.nut_dahl().is_some() {
            "Dahl"
        } else {
            "Coulomb"
        },
        8 * default
    );
    assert!(
        ep < 1e-5 && ef < force_limit,
        "dt {dt}: position {ep}, force {ef}"
    );
}

/// The servo without the measured-load feedforward (the shipped model's `load_feedforward =
/// false`: a real drive measures no screw force): at rest, with a P velocity loop, the nut gives
/// way by the static screw force over the loop's stiffness `m Kv Kp` (the P–P cascade), within
/// 2 %; with the load fed forward it holds its set-point (within 1 % of that sag); with the
/// shipped PI velocity loop (`velocity_integral_time_s`) the integral takes the load: after 1 s
/// (30 of its time constants `(Kp + 1/Ti) Ti / Kp`) the nut is within 1 % of that sag of its
/// set-point. Base bolted, no friction, 200 kg payload, so the sag is the loop's alone.
#[test]
fn without_load_feedforward_the_nut_gives_way_by_the_screw_force_over_the_loop_stiffness() {
    let m = machine();
    let sag = |load_feedforward: bool, velocity_integral_time_s: f64| {
        let mut cfg = crate::common::full_twin(Payload::block(200.0, 0.5));
        cfg.base = deltatwin::sim::BaseSupport::Anchored;
        let sp = ServoParams {
            coulomb_friction_n: 0.0,
            viscous_friction_nspm: 0.0,
            load_feedforward,
            velocity_integral_time_s,
            ..crate::common::servo()
        };
        cfg.drive = DriveMode::Servo(sp);
        let mut twin = Twin::new(&m, &cfg).unwrap();
        let (_, _, nuts) = twin.body_handles();
        let z0 = nuts.map(|n| twin.world().bodies[n].translation().z);
        for _ in 0..(1.0 / cfg.solver.dt_s).round() as usize {
            twin.step(&m.home_slider_m);
        }
        let f = twin.actuator_forces_n();
        let k = twin.reflected_mass_kg() * sp.velocity_gain_rad_per_s * sp.position_gain_per_s;
        let moved: Vec<f64> = (0..3)
            .map(|i| twin.world().bodies[nuts[i]].translation().z - z0[i])
            .collect();
        let expected: Vec<f64> = f.iter().map(|fi| fi / k).collect();
        (moved, expected)
    };
    let (moved, expected) = sag(false, 0.0);
    println!("no load feedforward: nut sag {moved:?} m, screw force / (m Kv Kp) {expected:?} m");
    for (d, e) in moved.iter().zip(&expected) {
        assert!((d.abs() / e.abs() - 1.0).abs() < 0.02, "{d} vs {e}");
    }
    let (held, _) = sag(true, 0.0);
    println!("load feedforward: nut sag {held:?} m");
    for (d, e) in held.iter().zip(&expected) {
        assert!(d.abs() < 0.01 * e.abs(), "{d} vs {e}");
    }
    let ti = crate::common::servo().velocity_integral_time_s;
    assert!(ti > 0.0, "the shipped servo has a PI velocity loop");
    let (pi, _) = sag(false, ti);
    println!("PI velocity loop (Ti {ti} s): nut sag {pi:?} m");
    for (d, e) in pi.iter().zip(&expected) {
        assert!(d.abs() < 0.01 * e.abs(), "{d} vs {e}");
    }
}

/// Regression, two bugs of the servo loop that each made the drive's response change with the
/// step (the step study's drive-FRF error against 1/65536 s: 0.91 % at 100 Hz at 1/32768 s,
/// 6.5 % at 1/8192 s): (1) the explicit loop compared the state at a step's start with the
/// set-point of its end, a loop force `m Kv h (a + Kp v)` on perfect tracking that the loop
/// cancelled by lagging one step; (2) as an implicit rapier motor, the loop pulled towards
/// `p_t + h v_t` (rapier's force-based motor leads by one step of its target velocity). The
/// rigid machine, servo without friction, a 40 Hz vertical slider sine of 0.5 mm with the
/// runner's backward-difference feedforward, at 1/4096 and 1/32768 s: the platform's heights
/// agree within 0.1 % of the amplitude. Measured: 0.012 % (explicit loop: 7.3 %; implicit
/// without the lead's correction: 4.3 %, its amplitude 1.041 against 1.0026 at 1/65536 s).
#[test]
fn the_servo_adds_no_step_dependent_delay() {
    let m = machine();
    let (f_hz, amp_m, t_end_s) = (40.0, 5e-4, 0.25);
    let run = |steps_per_s: usize| {
        let mut cfg = TwinConfig::rigid();
        cfg.drive = DriveMode::Servo(ServoParams {
            coulomb_friction_n: 0.0,
            viscous_friction_nspm: 0.0,
            presliding_range_m: 0.0,
            ..crate::common::servo()
        });
        cfg.solver.dt_s = 1.0 / steps_per_s as f64;
        cfg.solver.numerical_damping = deltatwin::sim::NumericalDamping::Compensated;
        let mut twin = Twin::new(&m, &cfg).unwrap();
        let w = std::f64::consts::TAU * f_hz;
        let dt = cfg.solver.dt_s;
        // The slider set-point at step n, its velocity and acceleration by backward
        // differences (the runner's feedforward, `TwinPlant::setpoint`).
        let q = |n: usize| amp_m * (w * n as f64 * dt).sin();
        let sp = |n: usize| {
            let v = |n: usize| (q(n) - q(n - 1)) / dt;
            let a = if n > 1 {
                (v(n) - v(n - 1)) / dt
            } else {
                v(n) / dt
            };
            let qn = m.home_slider_m.map(|h| h + q(n));
            (qn, [v(n); 3], [a; 3])
        };
        // Settle at home under gravity, then track; the heights sampled every 1/4096 s.
        for _ in 0..(0.5 / dt) as usize {
            twin.step(&m.home_slider_m);
        }
        let z0 = twin.platform_position_m().z;
        let every = steps_per_s / 4096;
        let mut z = Vec::new();
        for n in 1..=(t_end_s / dt) as usize {
            let (q, v, a) = sp(n);
            twin.step_with(&q, &v, &a);
            // After the start's velocity step has died out (the loop's 1/Kp = 4 ms, 25 times).
            if n % every == 0 && n as f64 * dt > 0.1 {
                z.push(twin.platform_position_m().z - z0);
            }
        }
        z
    };
    let (coarse, fine) = (run(4096), run(32768));
    let worst = coarse
        .iter()
        .zip(&fine)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    println!(
        "servo, 40 Hz slider sine: platform height at 1/4096 s vs 1/32768 s, worst difference {:.3} % of the amplitude",
        100.0 * worst / amp_m
    );
    assert!(worst < 1e-3 * amp_m, "worst {worst:.3e} m");
}

/// The drive's torque limit caps the servo's whole force (feedforward + loop), and the drive
/// reports it: a 10 mm set-point jump (the loop alone would push ≈ 1e6 N) with a small
/// acceleration feedforward, then a feedforward beyond the peak by itself. Regression: with
/// the loop as a motor capped at the peak on its own, the sum reached twice the peak and the
/// flag missed a clamped feedforward.
#[test]
fn the_torque_limit_caps_feedforward_and_loop_together() {
    let m = machine();
    let peak = m.drive.force_from_torque_n(m.drive.peak_torque_nm);
    for a_ff in [10.0, 1.0e3] {
        let mut cfg = TwinConfig::rigid();
        cfg.drive = DriveMode::Servo(crate::common::servo());
        let mut twin = Twin::new(&m, &cfg).unwrap();
        let q = m.home_slider_m.map(|h| h + 0.01);
        twin.step_with(&q, &[0.0; 3], &[a_ff; 3]);
        let (f, sat) = twin.motor_forces_n();
        println!(
            "set-point jump, feedforward {a_ff} m/s²: motor forces {f:?} N (peak {peak:.0} N), saturated {sat:?}"
        );
        for i in 0..3 {
            assert!(sat[i], "nut {i}");
            assert!(f[i].abs() <= peak * (1.0 + 1e-9), "nut {i}: {} N", f[i]);
            assert!(f[i] > 0.99 * peak, "nut {i}: {} N", f[i]);
        }
    }
    // A jump whose loop force stays within the limit: not saturated, the implicit loop (and
    // the rotor's inerter in its row) reported as the motor's force, below the peak.
    let sp = crate::common::servo();
    let (k, _) = sp.loop_spring(m.drive.reflected_mass_kg());
    let mut cfg = TwinConfig::rigid();
    cfg.drive = DriveMode::Servo(sp);
    let mut twin = Twin::new(&m, &cfg).unwrap();
    let q = m.home_slider_m.map(|h| h + 0.5 * peak / k);
    twin.step_with(&q, &[0.0; 3], &[0.0; 3]);
    let (f, sat) = twin.motor_forces_n();
    println!("set-point jump within the limit: motor forces {f:?} N, saturated {sat:?}");
    for i in 0..3 {
        assert!(!sat[i], "nut {i}");
        assert!(f[i] > 0.2 * peak && f[i] < peak, "nut {i}: {} N", f[i]);
    }
}

/// Regression (issue 14): the servo nuts' reflected mass (the rotor's inertia, 298 kg per
/// nut) does not load the base. The three sliders' vertical sine of 0.1 mm at 20 Hz (below the
/// loop's ≈ 89 Hz and the feet's rocking), base on its feet, no payload, friction off: the
/// base's vertical displacement per the sliders' is (1) what the linear model of the same twin
/// says (within 1 %: the rotor's inerter in rapier, a damping `b/h` towards the step's start,
/// is the linear model's inertance), and (2) within a factor 2 of the linear model's with the
/// nuts as displacement sources, where the base feels the screws' thrust only. Measured: 0.04 %
/// and 1.55× — the rest is the nut bodies' own 2 % of the reflected mass (3 × 6 kg against
/// the unloaded machine's light moving parts; 1 % gives 1.28×, 5 % 2.39×, before recalibration:
/// `build::drive::NUT_BODY_FRACTION`). Before the inerter each nut body carried the whole
/// reflected mass on its ground guide, the loop gave the base `m_r ẍ_nut` too, and the ratio
/// was 32.8×.
#[test]
fn servo_nuts_do_not_load_the_base_with_their_reflected_mass() {
    use deltatwin::linear::{LinearOptions, assemble, frf};
    use deltatwin::sim::linear::{DriveModel, LinearBuild, twin_structure};
    let m = machine();
    let mut cfg = crate::common::full_twin(Payload::block(0.0, 0.0));
    cfg.payload = None;
    cfg.drive = DriveMode::Servo(ServoParams {
        coulomb_friction_n: 0.0,
        presliding_range_m: 0.0,
        ..crate::common::servo()
    });
    let (f_hz, amp_m) = (20.0, 1.0e-4);
    let dt = cfg.solver.dt_s;
    let w = std::f64::consts::TAU * f_hz;
    let rapier = {
        let mut twin = Twin::new(&m, &cfg).unwrap();
        let (settle, record) = ((0.3 / dt).round() as usize, (0.2 / dt).round() as usize);
        let (mut t, mut base_z) = (Vec::new(), Vec::new());
        for n in 1..=settle + record {
            let tn = n as f64 * dt;
            let q = m.home_slider_m.map(|h| h + amp_m * (w * tn).sin());
            let v = [amp_m * w * (w * tn).cos(); 3];
            let a = [-amp_m * w * w * (w * tn).sin(); 3];
            twin.step_with(&q, &v, &a);
            if n > settle {
                t.push(tn);
                base_z.push(twin.base_position_m().z);
            }
        }
        amplitude_at(&t, &base_z, f_hz) / amp_m
    };
    // The structure's z (coordinate 8) per the three set-points driven alike (inputs 0–2),
    // from its accelerance.
    let linear = |drive: DriveModel| {
        let build = LinearBuild {
            drive,
            ..LinearBuild::default()
        };
        let s = twin_structure(&m, &cfg, build).unwrap();
        let opts = LinearOptions {
            numerical_damping_step_s: Some(dt),
        };
        let h = &frf(&assemble(&s, opts).unwrap(), &[f_hz]).unwrap()[0];
        (0..3)
            .map(|i| h[(8, i)])
            .sum::<nalgebra::Complex<f64>>()
            .norm()
            / (w * w)
    };
    let (servo, sources) = (
        linear(DriveModel::Servo),
        linear(DriveModel::DisplacementSource),
    );
    println!(
        "20 Hz vertical slider sine, base z per slider z: rapier {rapier:.4e}, linear {servo:.4e} ({:+.3} %), displacement sources {sources:.4e} (rapier {:.3}×)",
        100.0 * (rapier / servo - 1.0),
        rapier / sources
    );
    assert!((rapier / servo - 1.0).abs() < 0.01, "{rapier} vs {servo}");
    assert!(rapier / sources < 2.0, "{rapier} vs {sources}");
}

/// A digital cascade samples at most every step: a rate above the twin's step rate is refused
/// at build (the linear model's lag would be 1.5 of the rate's periods, the twin's 1.5 steps),
/// and one at the step rate is built.
#[test]
fn a_controller_rate_above_the_step_rate_is_refused() {
    let m = machine();
    let mut cfg = crate::common::full_twin(deltatwin::sim::RigidPayload::block(0.0, 0.5));
    let at = |cfg: &mut deltatwin::sim::TwinConfig, rate: f64| {
        cfg.drive = deltatwin::sim::DriveMode::Servo(ServoParams {
            controller_rate_hz: rate,
            ..crate::common::servo()
        });
    };
    let step_rate_hz = 1.0 / cfg.solver.dt_s;
    at(&mut cfg, 2.0 * step_rate_hz);
    let err = deltatwin::sim::Twin::new(&m, &cfg).err().expect("refused");
    assert!(
        err.to_string().contains("servo.controller_rate_hz"),
        "{err}"
    );
    at(&mut cfg, step_rate_hz);
    assert!(deltatwin::sim::Twin::new(&m, &cfg).is_ok());
}
