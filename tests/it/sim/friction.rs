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
//!
//! The pre-sliding friction of the cardans' outer axes (`sim::friction`, issue 14 item 1): the
//! Dahl element against its closed forms (tangent stiffness, the steady loop's turning force and
//! dissipated energy), its invariants as properties (bounded by its level, rate independent),
//! and its place in the twin (six elements, their tangent springs in the linear model equal to
//! the elastic spring of the same stiffness).

use crate::common::{
    machine, machine_with_free_cardans, simulate_to_end, sine_edges_x_with_overrides,
};
use deltatwin::linear::{LinearOptions, assemble, modes};
use deltatwin::model::Machine;
use deltatwin::signal::DriveTrajectory;
use deltatwin::sim::friction::Dahl;
use deltatwin::sim::linear::{CardanFriction, LinearBuild, twin_structure};
use deltatwin::sim::periodic::amplitude_at;
use deltatwin::sim::plant::TwinPlant;
use deltatwin::sim::{RigidPayload, Twin, TwinConfig};
use nalgebra::Vector3;
use proptest::prelude::*;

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

/// The nuts' Coulomb friction alone: the cardans are ideal pins here (their Dahl friction makes
/// a 3X/1X of 0.27 at this sine by itself, `cardan_dahl_friction_makes_odd_harmonics`).
#[test]
fn coulomb_friction_makes_odd_harmonics_growing_with_it() {
    let m = machine_with_free_cardans();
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

/// The cardans' Dahl friction (the model file's 1 N·m): at an x sine of 10 Hz, 1 m/s² RMS, the
/// links swing by ≈ 1.7 mrad, three pre-sliding ranges, so the elements slide every half cycle and
/// the torque reversals make odd harmonics; with free pins (and no nut friction) there are
/// almost none. Measured: 3X/1X 0.27 with the Dahl elements, 3.7e-5 without.
#[test]
fn cardan_dahl_friction_makes_odd_harmonics() {
    let f = 10.0;
    let [h1, h2, h3] = harmonics(&machine(), 0.0, f);
    let [g1, _, g3] = harmonics(&machine_with_free_cardans(), 0.0, f);
    println!(
        "x sine 10 Hz 1 m/s² RMS, no nut friction: cardan Dahl 1X {h1:.4} m/s², 2X/1X {:.2e}, 3X/1X {:.2e}; free pins 3X/1X {:.2e}",
        h2 / h1,
        h3 / h1,
        g3 / g1
    );
    assert!(h3 / h1 > 100.0 * (g3 / g1), "{} vs {}", h3 / h1, g3 / g1);
    assert!(h3 > h2, "odd over even: 3X {h3} 2X {h2}");
    assert!((h1 / (f64::sqrt(2.0)) - 1.0).abs() < 0.2, "1X {h1}");
}

/// σ0 and Tc of the tests: 1.86e3 N·m/rad and 1 N·m (a 0.54 mrad pre-sliding range).
const SIGMA0: f64 = 1.86e3;
const LEVEL: f64 = 1.0;

#[test]
fn dahl_tangent_stiffness_of_the_unloaded_element_is_sigma0() {
    let mut d = Dahl::new(SIGMA0, LEVEL);
    let dx = 1.0e-6 * d.presliding_range();
    let f = d.advance(dx);
    // F = Tc (1 − e^{−σ0 dx / Tc}) = σ0 dx (1 − σ0 dx / 2 Tc + …): 5e-7 low at this dx.
    assert!((f / dx / SIGMA0 - 1.0).abs() < 1.0e-6, "{}", f / dx);
}

/// Drive the element around the loop ±A in `n` steps a half-cycle, after `settle` cycles;
/// returns (the force at +A, the energy dissipated in the last cycle ∮ F dx).
fn loop_cycle(amplitude: f64, n: usize, settle: usize) -> (f64, f64) {
    let mut d = Dahl::new(SIGMA0, LEVEL);
    let mut x = 0.0;
    let go = |d: &mut Dahl, x: &mut f64, to: f64, work: &mut f64| {
        let dx = (to - *x) / n as f64;
        for _ in 0..n {
            let f0 = d.force();
            let f1 = d.advance(dx);
            // Trapezoid on each sub-increment (the force is smooth inside it).
            *work += 0.5 * (f0 + f1) * dx;
            *x += dx;
        }
    };
    let mut w = 0.0;
    go(&mut d, &mut x, amplitude, &mut w);
    for _ in 0..settle {
        go(&mut d, &mut x, -amplitude, &mut w);
        go(&mut d, &mut x, amplitude, &mut w);
    }
    let f_top = d.force();
    let mut w = 0.0;
    go(&mut d, &mut x, -amplitude, &mut w);
    go(&mut d, &mut x, amplitude, &mut w);
    (f_top, w)
}

#[test]
fn dahl_steady_loop_matches_its_closed_form() {
    // Steady loop between ±A, r = Tc/σ0: the turning force F_A = Tc tanh(A / r) and the energy
    // per cycle W = 2 [2 A Tc − (F_A + Tc) r (1 − e^{−2A/r})] (the upward branch
    // F = Tc − (F_A + Tc) e^{−(x + A)/r} integrated from −A to A, twice).
    let r = LEVEL / SIGMA0;
    for amplitude in [0.1 * r, r, 10.0 * r] {
        let (f_top, w) = loop_cycle(amplitude, 20_000, 100);
        let fa = LEVEL * (amplitude / r).tanh();
        let e = (-2.0 * amplitude / r).exp();
        let w_exact = 2.0 * (2.0 * amplitude * LEVEL - (fa + LEVEL) * r * (1.0 - e));
        assert!(
            (f_top / fa - 1.0).abs() < 1.0e-9,
            "A/r {}: F_A {f_top} vs {fa}",
            amplitude / r
        );
        assert!(
            (w / w_exact - 1.0).abs() < 1.0e-6,
            "A/r {}: W {w} vs {w_exact}",
            amplitude / r
        );
        assert!(w > 0.0);
    }
    // Far beyond the range the loop is Coulomb's rectangle, 4 A Tc.
    let (_, w) = loop_cycle(1000.0 * r, 20_000, 4);
    assert!((w / (4.0 * 1000.0 * r * LEVEL) - 1.0).abs() < 2.0e-3, "{w}");
}

proptest! {
    #[test]
    fn dahl_force_never_exceeds_its_level(steps in prop::collection::vec(-5.0e-3f64..5.0e-3, 1..200)) {
        let mut d = Dahl::new(SIGMA0, LEVEL);
        for dx in steps {
            prop_assert!(d.advance(dx).abs() <= LEVEL);
        }
    }

    #[test]
    fn dahl_is_rate_independent(
        start in prop::collection::vec(-2.0e-3f64..2.0e-3, 0..20),
        dx in -2.0e-3f64..2.0e-3,
        split in 0.0f64..1.0,
    ) {
        // The same monotonic increment in one step or two gives the same force: the element
        // does not depend on the step.
        let mut d = Dahl::new(SIGMA0, LEVEL);
        for s in start {
            d.advance(s);
        }
        let mut two = d;
        let one = d.advance(dx);
        two.advance(split * dx);
        let f2 = two.advance((1.0 - split) * dx);
        prop_assert!((one - f2).abs() <= 1.0e-12 * LEVEL, "{one} vs {f2}");
    }
}

fn machine_with_cardan(stiffness: f64, level: f64) -> Machine {
    let mut m = machine();
    let c = m.params.compliance.as_mut().unwrap();
    c.cardan.outer_axis_stiffness_nm_per_rad = stiffness;
    c.cardan.outer_axis_friction_torque_nm = level;
    c.cardan.outer_axis_damping_nms_per_rad = 0.0;
    m
}

fn no_payload() -> TwinConfig {
    let mut cfg = crate::common::full_twin(RigidPayload::block(0.0, 0.5));
    cfg.payload = None;
    cfg
}

fn frequencies_hz(m: &Machine, cardan_friction: CardanFriction) -> Vec<f64> {
    let build = LinearBuild {
        cardan_friction,
        ..LinearBuild::default()
    };
    // The servo (and its nut friction) of `m`'s own servo section.
    let mut cfg = TwinConfig::full(m, RigidPayload::block(0.0, 0.5)).unwrap();
    cfg.payload = None;
    let s = twin_structure(m, &cfg, build).unwrap();
    let model = assemble(&s, LinearOptions::default()).unwrap();
    let mut f: Vec<f64> = modes(&model, Some(150.0))
        .unwrap()
        .iter()
        .map(|md| md.freq_hz)
        .collect();
    f.sort_by(f64::total_cmp);
    f
}

#[test]
fn presliding_cardans_linearise_to_the_elastic_spring_of_their_stiffness() {
    let elastic = machine_with_cardan(SIGMA0, 0.0);
    let dahl = machine_with_cardan(SIGMA0, LEVEL);
    // Free pins and no nut Dahl elements (which the sliding regime also drops).
    let mut free = machine_with_cardan(0.0, 0.0);
    free.params
        .compliance
        .as_mut()
        .unwrap()
        .servo
        .presliding_range_m = 0.0;
    let twin = Twin::new(&dahl, &no_payload()).unwrap();
    assert_eq!(
        twin.presliding_axes()
            .iter()
            .map(|a| a.dahl.force())
            .collect::<Vec<_>>(),
        vec![0.0; 6],
        "six outer axes, unloaded"
    );
    // Same springs up to the frames' round-off (the eigen-solution of the non-symmetric servo
    // model turns it into ≈ 4e-9; the axis read as a point, with its anchor, made 1e-4).
    let (fe, fd) = (
        frequencies_hz(&elastic, CardanFriction::PreSliding),
        frequencies_hz(&dahl, CardanFriction::PreSliding),
    );
    assert_eq!(fe.len(), fd.len());
    for (a, b) in fe.iter().zip(&fd) {
        assert!((a / b - 1.0).abs() < 1.0e-7, "{a} vs {b}");
    }
    // Sliding: no spring, the free pin's modes.
    let (ff, fs) = (
        frequencies_hz(&free, CardanFriction::PreSliding),
        frequencies_hz(&dahl, CardanFriction::Sliding),
    );
    for (a, b) in ff.iter().zip(&fs) {
        assert!((a / b - 1.0).abs() < 1.0e-7, "{a} vs {b}");
    }
    assert!(fd != fs, "the tangent spring changes the modes");
}

/// A standing body that pushes down with a constant force (its weight).
struct ConstantContact(f64);

impl deltatwin::body::standing::GroundContact for ConstantContact {
    fn step(&mut self, _z: f64, _vz: f64, _dt: f64) -> f64 {
        self.0
    }
    fn static_mass_kg(&self) -> f64 {
        -self.0 / 9.81
    }
}

#[test]
fn regression_platform_torques_do_not_accumulate() {
    // The standing body's contact force (`step_with_contact`) was applied after clearing the
    // platform's force only: the moment of the force about the platform's CoM, non-zero as
    // soon as the platform tilts (here: the base settles on its asymmetric feet), piled up step
    // after step. After each step the platform's user torque must be this step's moment alone
    // (free cardans: their friction would add its own torques to the platform).
    let m = machine_with_free_cardans();
    let mut twin = Twin::new(&m, &no_payload()).unwrap();
    let (platform, _, _) = twin.body_handles();
    let home = twin.platform_position_m();
    let q = m.home_slider_m;
    let mut body = ConstantContact(-600.0);
    let mut largest = 0.0f64;
    for _ in 0..400 {
        // The force goes on at the TCP about the CoM as they stand before the step.
        let tcp = twin.platform_position_m();
        let com = twin.world().bodies[platform].center_of_mass();
        let r = Vector3::new(tcp.x - com.x, tcp.y - com.y, tcp.z - com.z);
        twin.step_with_contact(&q, &[0.0; 3], &[0.0; 3], &mut body, &home);
        let pb = &twin.world().bodies[platform];
        let expected = r.cross(&Vector3::new(0.0, 0.0, -600.0));
        let t = pb.user_torque();
        let got = Vector3::new(t.x, t.y, t.z);
        largest = largest.max(expected.norm());
        assert!((got - expected).norm() < 1e-9, "{got:?} vs {expected:?}");
    }
    println!("largest moment of the contact force over 400 steps: {largest:.2e} N·m");
    assert!(
        largest > 1e-9,
        "the platform must tilt for the test to bite: {largest}"
    );
}

/// The plant records each outer cardan axis's applied torque (six channels, one sample per
/// record line). Under the viscous law it is the Dahl element's, bounded by its level Tc; under
/// the LuGre law it adds the micro-damping `σ1 ż`, which peaks past Tc just after each reversal
/// (`ż` up to 2θ̇ there), so the channel is the torque the bodies feel. The rigid machine
/// records none.
#[test]
fn the_plant_records_the_cardan_friction_torques() {
    use deltatwin::model::params::AxisDampingLaw;
    let peak_of = |law: AxisDampingLaw| {
        let m = with_cardan_damping_law(law);
        let run = |overrides: &str| {
            let sc = sine_edges_x_with_overrides(overrides, "friction_channels.toml");
            let mut plant = TwinPlant::new(&m, &sc).unwrap();
            let fs = sc.scenario.sensors.rate_hz;
            let n = (0.2 * fs) as usize;
            let x: Vec<f64> = (0..n)
                .map(|k| 1.4 * (std::f64::consts::TAU * 10.0 * k as f64 / fs).sin())
                .collect();
            let drive =
                DriveTrajectory::with_lead_in(&[x, vec![0.0; n], vec![0.0; n]], fs, n, 1).unwrap();
            simulate_to_end(&mut plant, "friction", &drive)
        };
        let ch = run("rigid = false\n");
        assert_eq!(ch.cardan_friction_torque_nm.len(), 6);
        for (name, v) in &ch.cardan_friction_torque_nm {
            assert_eq!(v.len(), ch.samples);
            assert!(name.starts_with("cardan_"), "{name}");
        }
        assert!(run("rigid = true\n").cardan_friction_torque_nm.is_empty());
        ch.cardan_friction_torque_nm
            .iter()
            .flat_map(|(_, v)| v)
            .fold(0.0f64, |a, v| a.max(v.abs()))
    };
    let level = machine()
        .params
        .compliance
        .as_ref()
        .unwrap()
        .cardan
        .outer_axis_friction_torque_nm;
    let viscous = peak_of(AxisDampingLaw::Viscous);
    let lugre = peak_of(AxisDampingLaw::Lugre);
    println!(
        "cardan torque peak {viscous:.3} N·m viscous law, {lugre:.3} N·m LuGre (level {level} N·m)"
    );
    // The anti-alias filter may overshoot a sliding plateau's corners a little.
    assert!(
        viscous <= 1.05 * level && viscous > 0.9 * level,
        "{viscous}"
    );
    assert!(
        lugre > 1.05 * level,
        "the micro-damping is not in the channel: {lugre}"
    );
}

/// Regression: the element once read its increment from `angvel()`, which rapier's multibody
/// links report one step late (`docs/engine.md`, "Multibody joints"): a spring fed a late
/// displacement has a negative damping (measured here: ζ −0.027, the oscillation grew).
/// Read from positions, the explicit torque is symplectic Euler's: a free vibration neither
/// grows nor decays (the Dahl loop at A/r = 5e-6 dissipates ζ ≈ 1e-6), at √(σ0/J): measured
/// ζ 2.6e-6, +0.06 %. One substep, as in the twin: with rapier's default four, the torque held
/// over the step while the positions move inside it grows at ζ −0.0185 (ωh = 0.1).
/// A free vibration after a short hammer on one multibody revolute held by a Dahl element (with
/// LuGre's micro-damping `micro_damping_nms`): its frequency, Hz, and damping ratio.
fn free_vibration_on_a_dahl_axis(micro_damping_nms: f64) -> (f64, f64) {
    use deltatwin::sim::friction::PreSlidingAxis;
    use rapier3d_f64::math::{Pose, Vector};
    use rapier3d_f64::prelude::{
        MassProperties, PhysicsWorld, RevoluteJointBuilder, RigidBodyBuilder,
    };
    let (sigma0, level, inertia, h) = (100.0, 1000.0, 0.01, 1.0e-3);
    let mut w = PhysicsWorld::new();
    w.gravity = Vector::ZERO;
    w.integration_parameters.dt = h;
    // One substep, as in the twin (a force held over substeps lags the positions inside the step).
    w.integration_parameters.num_solver_iterations = 1;
    let root = w.insert_body(RigidBodyBuilder::fixed());
    let link = w.insert_body(
        RigidBodyBuilder::dynamic()
            .pose(Pose::IDENTITY)
            .additional_mass_properties(MassProperties::new(
                Vector::ZERO,
                1.0,
                Vector::splat(inertia),
            )),
    );
    w.insert_multibody_joint(root, link, RevoluteJointBuilder::new(Vector::X).build())
        .unwrap();
    // rapier's default multibody joint damping (0.1 N·m·s/rad, ζ 0.05 here) off, as in the twin.
    let mb = w.multibody_joints.rigid_body_link(link).unwrap().multibody;
    w.multibody_joints
        .get_multibody_mut(mb)
        .unwrap()
        .damping_mut()
        .fill(0.0);
    let mut axis = PreSlidingAxis::new(
        &w,
        "test axis".to_string(),
        root,
        link,
        Vector3::x(),
        Vector3::zeros(),
        Dahl::new(sigma0, level),
    )
    .with_micro_damping(micro_damping_nms);
    let angle = |w: &PhysicsWorld| {
        let (ax, a) = w.bodies[link].rotation().to_axis_angle();
        ax.x * a
    };
    let mut theta = Vec::new();
    for step in 0..4000 {
        w.bodies[link].reset_torques(false);
        if step < 5 {
            // A short hammer: 1e-2 N·m for 5 ms.
            w.bodies[link].add_torque(Vector::new(0.01, 0.0, 0.0), true);
        }
        axis.apply(&mut w);
        w.step();
        axis.update(&w, h);
        theta.push(angle(&w));
    }
    // Peaks of the free vibration after the hammer.
    let peaks: Vec<(usize, f64)> = (10..theta.len() - 1)
        .filter(|&k| theta[k] > theta[k - 1] && theta[k] >= theta[k + 1] && theta[k] > 0.0)
        .map(|k| (k, theta[k]))
        .collect();
    let (first, last) = (peaks[0], peaks[peaks.len() - 1]);
    let cycles = (peaks.len() - 1) as f64;
    let period_s = (last.0 - first.0) as f64 * h / cycles;
    let zeta = (first.1 / last.1).ln() / (std::f64::consts::TAU * cycles);
    (1.0 / period_s, zeta)
}

#[test]
fn regression_presliding_axis_reads_positions_not_late_velocities() {
    let (sigma0, inertia): (f64, f64) = (100.0, 0.01);
    let (freq_hz, zeta) = free_vibration_on_a_dahl_axis(0.0);
    let f_expected = (sigma0 / inertia).sqrt() / std::f64::consts::TAU;
    println!(
        "free vibration on a Dahl axis: {freq_hz:.3} Hz (√(σ0/J) {f_expected:.3} Hz), ζ {zeta:.2e}"
    );
    assert!(zeta.abs() < 1.0e-3, "ζ {zeta}");
    assert!((freq_hz / f_expected - 1.0).abs() < 0.01);
}

/// LuGre's micro-damping σ1 (`AxisDampingLaw::Lugre`): within the pre-sliding range (a hammer's
/// 1e-5 of it) the element's deflection rate is the axis's, so a free vibration decays as a
/// viscous `σ1` would make it, `ζ = σ1 / (2 √(σ0 J))`: 0.05 here, within 3 % (the explicit
/// torque's half-step lag, `ωh / 2` = 0.05 rad at this coarse step, moves it a little).
#[test]
fn lugre_micro_damping_damps_a_hammer_like_a_dashpot() {
    let (sigma0, inertia): (f64, f64) = (100.0, 0.01);
    let sigma1 = 0.1 * (sigma0 * inertia).sqrt();
    let (freq_hz, zeta) = free_vibration_on_a_dahl_axis(sigma1);
    let expected = sigma1 / (2.0 * (sigma0 * inertia).sqrt());
    println!("LuGre axis: {freq_hz:.3} Hz, ζ {zeta:.4} (σ1 / 2√(σ0 J) = {expected:.4})");
    assert!((zeta / expected - 1.0).abs() < 0.03, "ζ {zeta}");
}

/// Energy of LuGre's micro-damping per cycle of `θ = A sin ωt` against a dashpot of the same
/// coefficient (`π c ω A²`): ≈ 1 well inside the pre-sliding range (1.0000 at A/r 1e-3), small once the element
/// slides (the law's point: the hammer's damping, not the drive's). `ż θ̇ ≥ 0` at every step.
/// The law on the pure element (`Dahl` and `ż = ΔT / (σ0 h)`, as `PreSlidingAxis::update` takes
/// it); the hammer test above goes through `PreSlidingAxis` itself.
#[test]
fn lugre_micro_damping_fades_once_the_element_slides() {
    let (sigma0, level, sigma1) = (1000.0, 1.0, 5.0);
    let range = level / sigma0;
    let w = std::f64::consts::TAU * 40.0;
    let n = 4000;
    let h = std::f64::consts::TAU / w / n as f64;
    let ratio = |amplitude: f64| {
        let mut dahl = Dahl::new(sigma0, level);
        let mut energy = 0.0;
        let theta = |k: usize| amplitude * (w * h * k as f64).sin();
        // Two cycles; the second measured (the first leaves the virgin curve).
        for k in 0..2 * n {
            let d = theta(k + 1) - theta(k);
            let before = dahl.force();
            dahl.advance(d);
            let z_dot = (dahl.force() - before) / (sigma0 * h);
            assert!(z_dot * d >= 0.0);
            if k >= n {
                energy += sigma1 * z_dot * d;
            }
        }
        energy / (std::f64::consts::PI * sigma1 * w * amplitude * amplitude)
    };
    let small = ratio(1e-3 * range);
    let large = ratio(100.0 * range);
    println!("LuGre micro-damping / dashpot energy: {small:.4} at A/r 1e-3, {large:.4} at A/r 100");
    assert!((small - 1.0).abs() < 0.01, "{small}");
    assert!(large < 0.05, "{large}");
}

/// The machine with the cardans' damping law set to `law`.
fn with_cardan_damping_law(law: deltatwin::model::params::AxisDampingLaw) -> Machine {
    let mut m = crate::common::machine();
    m.params
        .compliance
        .as_mut()
        .unwrap()
        .cardan
        .outer_axis_damping_law = law;
    m
}

/// The linear model's cardan springs that damp their axis, in the friction regime given.
fn damped_cardan_springs(
    m: &Machine,
    cardan_friction: CardanFriction,
) -> Vec<deltatwin::linear::Spring> {
    let build = LinearBuild {
        cardan_friction,
        ..LinearBuild::default()
    };
    twin_structure(m, &no_payload(), build)
        .unwrap()
        .springs
        .into_iter()
        .filter(|sp| sp.name.starts_with("cardan") && sp.damping[3] > 0.0)
        .collect()
}

/// The viscous law: the cardans carry a dashpot beside their Dahl elements (the pitch's
/// calibrated damping): the rapier world has a damping-only motor on each of the six outer axes
/// and, under the twin's centred law, an explicit damper half beside it
/// (`sim::bushing::ExplicitAxisDamper`); the linear model reads both back in both friction
/// regimes (`cardan N` and `cardan damper N`), each axis's two parts summing to the stated
/// damping.
#[test]
fn the_viscous_part_sits_beside_the_dahl_elements_in_both_regimes() {
    let m = with_cardan_damping_law(deltatwin::model::params::AxisDampingLaw::Viscous);
    let c = m.params.compliance.as_ref().unwrap().cardan.clone();
    assert!(c.outer_axis_friction_torque_nm > 0.0 && c.outer_axis_damping_nms_per_rad > 0.0);
    for cardan_friction in [CardanFriction::PreSliding, CardanFriction::Sliding] {
        let viscous = damped_cardan_springs(&m, cardan_friction);
        assert_eq!(viscous.len(), 12, "{cardan_friction:?}");
        let (dampers, motors): (Vec<&deltatwin::linear::Spring>, Vec<_>) = viscous
            .iter()
            .partition(|sp| sp.name.starts_with("cardan damper"));
        assert_eq!((dampers.len(), motors.len()), (6, 6));
        // Every axis has the same stated damping, so any pairing of the two lists sums to it.
        for (d, mo) in dampers.iter().zip(&motors) {
            assert_eq!((d.stiffness[3], mo.stiffness[3]), (0.0, 0.0), "{}", mo.name);
            let total = d.damping[3] + mo.damping[3];
            assert!(
                (total / c.outer_axis_damping_nms_per_rad - 1.0).abs() < 1e-12,
                "{} + {}: {total}",
                mo.name,
                d.name
            );
        }
    }
}

/// LuGre's law: the damping lives in the Dahl elements (`PreSlidingAxis::micro_damping_nms`),
/// no motor or explicit half damps the axes; the linear model carries it in each element's
/// tangent spring (`cardan N`: σ0 and σ1 about the axis) when the elements pre-slide, and not
/// at all when they slide (the drive's regime: `ż → 0`).
#[test]
fn lugre_damping_sits_in_the_dahl_elements_and_leaves_with_the_sliding() {
    let m = with_cardan_damping_law(deltatwin::model::params::AxisDampingLaw::Lugre);
    let c = m.params.compliance.as_ref().unwrap().cardan.clone();
    for (cardan_friction, expected) in [
        (CardanFriction::PreSliding, 6),
        (CardanFriction::Sliding, 0),
    ] {
        let damped = damped_cardan_springs(&m, cardan_friction);
        assert_eq!(damped.len(), expected, "{cardan_friction:?}");
        for sp in &damped {
            assert!(!sp.name.starts_with("cardan damper"), "{}", sp.name);
            assert_eq!(
                sp.stiffness[3], c.outer_axis_stiffness_nm_per_rad,
                "{}",
                sp.name
            );
            assert_eq!(
                sp.damping[3], c.outer_axis_damping_nms_per_rad,
                "{}",
                sp.name
            );
        }
    }
    let twin = Twin::new(&m, &no_payload()).unwrap();
    assert!(twin.axis_dampers().is_empty());
    assert_eq!(twin.presliding_axes().len(), 6);
    for axis in twin.presliding_axes() {
        assert_eq!(
            axis.micro_damping_nms, c.outer_axis_damping_nms_per_rad,
            "{}",
            axis.joint
        );
    }
}

/// The servo section's nut friction (issue 14 item 1): a Dahl element of level
/// `coulomb_friction_n` and pre-sliding stiffness `coulomb_friction_n / presliding_range_m`
/// when both are above 0, else none (a pure Coulomb friction, or no friction).
#[test]
fn the_servo_sections_nut_friction_is_a_dahl_element_when_it_has_a_range() {
    let sp = crate::common::servo();
    let dahl = sp
        .nut_dahl()
        .expect("the shipped model's nuts have a pre-sliding range");
    let sigma0 = sp.coulomb_friction_n / sp.presliding_range_m;
    assert_eq!(dahl.stiffness(), sigma0);
    assert!((dahl.presliding_range() - sp.presliding_range_m).abs() < 1e-18);
    let coulomb = deltatwin::sim::ServoParams {
        presliding_range_m: 0.0,
        ..sp
    };
    assert!(coulomb.nut_dahl().is_none());
    let none = deltatwin::sim::ServoParams {
        coulomb_friction_n: 0.0,
        ..sp
    };
    assert!(none.nut_dahl().is_none());
}

/// The nuts' Dahl elements in the twin: three of them; under a vertical slider sine of 0.2 mm
/// at 5 Hz (40 pre-sliding ranges) each force stays within the level and reaches it (slides),
/// and the motor carries it (the nuts track the set-point). With a pure Coulomb friction the
/// twin has none.
#[test]
fn the_nuts_dahl_friction_slides_within_its_level_under_a_slider_sine() {
    let m = machine();
    let cfg = no_payload();
    let fc = crate::common::servo().coulomb_friction_n;
    let mut twin = Twin::new(&m, &cfg).unwrap();
    assert_eq!(twin.nut_presliding().len(), 3);
    let (amp_m, w) = (2.0e-4, std::f64::consts::TAU * 5.0);
    let dt = cfg.solver.dt_s;
    let mut peak = [0.0f64; 3];
    // The nut's inertia: its rapier body's (read after the first step, which computes it) and
    // the rotor's inerter on the nut's velocity relative to the base.
    let b = twin.rotor_inertance_kg();
    let mut m_body = 0.0;
    let velocities = |twin: &Twin| {
        let (_, base, nuts) = twin.body_handles();
        let base = &twin.world().bodies[base];
        nuts.map(|n| {
            let nut = &twin.world().bodies[n];
            let rel = nut.linvel().z - base.velocity_at_point(nut.translation()).z;
            (nut.linvel().z, rel)
        })
    };
    // Newton on each nut over each step: m Δv / dt + b Δv_rel / dt = motor − friction − screw
    // (the friction applied is the element's force before the step); a missing, doubled or
    // reversed friction force leaves a residual of the friction's size.
    let mut worst_residual = 0.0f64;
    for k in 1..=(0.4 / dt).round() as usize {
        let t = k as f64 * dt;
        let q = m.home_slider_m.map(|h| h + amp_m * (w * t).sin());
        let v = [amp_m * w * (w * t).cos(); 3];
        let a = [-amp_m * w * w * (w * t).sin(); 3];
        let friction: Vec<f64> = twin.nut_presliding().iter().map(|n| n.force_n()).collect();
        let before = velocities(&twin);
        twin.step_with(&q, &v, &a);
        if k == 1 {
            let (_, _, nuts) = twin.body_handles();
            m_body = twin.world().bodies[nuts[0]].mass();
            let expected = m.drive.reflected_mass_kg() - b;
            assert!(
                (m_body / expected - 1.0).abs() < 1e-9,
                "{m_body} vs {expected} kg"
            );
            continue;
        }
        let (motor, _) = twin.motor_forces_n();
        let screw = twin.actuator_forces_n();
        let after = velocities(&twin);
        for i in 0..3 {
            let (dv, dv_rel) = (after[i].0 - before[i].0, after[i].1 - before[i].1);
            let inertia = m_body * dv / dt + b * dv_rel / dt;
            let residual = inertia - (motor[i] - friction[i] - screw[i]);
            worst_residual = worst_residual.max(residual.abs());
        }
        for (p, n) in peak.iter_mut().zip(twin.nut_presliding()) {
            *p = p.max(n.force_n().abs());
        }
    }
    println!(
        "nut Dahl friction, 0.2 mm at 5 Hz: peak forces {peak:?} N (level {fc} N); Newton on the nuts: worst residual {worst_residual:.3e} N"
    );
    assert!(peak.iter().all(|&p| p <= fc && p > 0.95 * fc), "{peak:?}");
    assert!(worst_residual < 0.01 * fc, "{worst_residual} N");
    let mut coulomb = cfg.clone();
    if let deltatwin::sim::DriveMode::Servo(sp) = &mut coulomb.drive {
        sp.presliding_range_m = 0.0;
    }
    assert!(Twin::new(&m, &coulomb).unwrap().nut_presliding().is_empty());
}

/// The linear model takes each nut's Dahl element as its tangent spring σ0 base → nut in the
/// pre-sliding regime (the hammer's) and leaves it out in the sliding one (the drive's).
#[test]
fn the_linear_model_takes_the_nuts_dahl_springs_in_the_presliding_regime_only() {
    let m = machine();
    let sp = crate::common::servo();
    let sigma0 = sp.coulomb_friction_n / sp.presliding_range_m;
    for (regime, expected) in [
        (CardanFriction::PreSliding, 3),
        (CardanFriction::Sliding, 0),
    ] {
        let build = LinearBuild {
            cardan_friction: regime,
            ..LinearBuild::default()
        };
        let s = twin_structure(&m, &no_payload(), build).unwrap();
        let nut_springs: Vec<_> = s
            .springs
            .iter()
            .filter(|sp| sp.name.starts_with("nut friction"))
            .collect();
        assert_eq!(nut_springs.len(), expected, "{regime:?}");
        for (k, spring) in nut_springs.iter().enumerate() {
            assert_eq!(spring.stiffness, [0.0, 0.0, sigma0, 0.0, 0.0, 0.0]);
            // Base → nut k, at the nut (where the twin's force pair acts along z).
            assert_eq!(spring.body1, s.structure.body, "body 1 is the base");
            let nut = spring.body2.expect("the nut is a body of the servo model");
            assert_eq!(s.bodies[nut].name, format!("nut {}", k + 1));
            assert!((spring.frame.anchor_m - s.bodies[nut].com_m).norm() < 1e-12);
        }
    }
}
