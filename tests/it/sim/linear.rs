//! The compliant twin's linear model (`deltatwin::linear`, `deltatwin::sim::linear`) against
//! the rapier twin it is read from (issue 12 item 2). Run:
//! `cargo test --release --test it sim::linear -- --nocapture` (≈ 2–4 min: two virtual EMAs).
//!
//! What is compared and why the tolerances are what they are:
//! - statics: a platform force ramped in slowly on the rapier twin vs the linear static solve:
//!   vertical within 1e-3 (measured 2.1e-4), lateral within 3e-3 (measured 2.2e-3): rapier
//!   keeps the gravity preload's geometric stiffness (the links in compression under the
//!   platform's weight soften the lateral stiffness by ≈ P/L), which the linear model neglects.
//! - modes: the rapier virtual EMA (`sim::modal`, 2 s records, poles fitted by the
//!   poly-reference LSCF over the four hits with stabilisation, `analysis::modal_fit`) vs the
//!   linear model built as rapier 0.36.1 runs (angular springs of the rail bushings at k/2,
//!   numerical damping k·h at the twin's step, the servo): every linear mode below 120 Hz,
//!   however damped, has its own EMA pole (one pole per mode: a merged pair fails) within 0.5 %
//!   in natural frequency and 10 % in damping (issue 12 items 2 and 4). Each EMA mode is printed
//!   beside its linear partner (the best MAC within 2 % in frequency) with the MAC of the EMA's
//!   complex shape (the residues of the hit that excites the mode most) with the linear shape on
//!   the 12 coordinates. Until rapier's default multibody joint damping was zeroed in the twin
//!   (0.1 N·m·s/rad on every free angular DOF) rapier damped the 40 Hz modes 1.5–2× more.
//! - drive FRF: a 0.1 m/s² multisine on the rapier twin (anchored) vs the linear FRF applied to
//!   the run's set-points, after removing a 1.5-step time-stamp offset of the run: z within
//!   1 % on every line 1–100 Hz (measured 0.28 %, RMS 0.19 %); x within 3 % away from the
//!   40 Hz platform modes and the 60–65 Hz antiresonance (measured 2.0 %). At those
//!   modes the lines sit on lightly damped peaks (ζ ≈ 0.4 %, most of it the step's numerical
//!   part), where the 1.5-step offset and the servo's transfer (left out of the model) weigh
//!   most. Rapier's extra damping there, once ≈ 2× the model's, was its default multibody joint
//!   damping, now zeroed in the twin.

use deltatwin::linear::{LinearModel, LinearOptions, assemble, modes};
use deltatwin::model::Machine;
use deltatwin::sim::linear::{LinearBuild, twin_structure, twin_structure_at};
use deltatwin::sim::modal::{Hit, ModalOptions, virtual_ema};
use deltatwin::sim::pose::PoseMove;
use deltatwin::sim::{
    BaseSupport, DriveMode, PointForce, ServoParams, SolverSettings, Twin, TwinConfig,
};
use nalgebra::{DVector, Vector3};

/// The model file's machine with the cardans' Dahl friction replaced by the elastic spring of
/// its pre-sliding stiffness: these checks hold the linear model against rapier as an oracle
/// of a linear system (the Dahl element's own linearisation is checked in `sim::friction`, its
/// rapier EMA in `sim::modal`).
fn machine() -> Machine {
    let mut m = Machine::load(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/models/delta_shaker.toml"
    ))
    .unwrap();
    let c = m.params.compliance.as_mut().unwrap();
    c.cardan.outer_axis_friction_torque_nm = 0.0;
    m
}

/// The machine of the checks at workspace corners: [`machine`] without the spring on the
/// cardans' outer axes (their viscous part kept). Away from home an elastic spring σ0 on those
/// axes carries the cardans' swing (σ0 × a few degrees: tens of N·m), a preload whose
/// geometric stiffness the linear model leaves out (rapier keeps it): with it the corner's
/// lateral static compliance differed by 1 %, a check of the oracle's artefact, not of the
/// model. On the shipped machine those axes are Dahl elements, which slide through such a
/// swing and hold at most their friction torque (1 N·m).
fn corner_machine() -> Machine {
    let mut m = machine();
    let c = m.params.compliance.as_mut().unwrap();
    c.cardan.outer_axis_stiffness_nm_per_rad = 0.0;
    m
}

/// The checks' machine at `offset_m`: [`machine`] at home, [`corner_machine`] elsewhere.
fn machine_at(offset_m: [f64; 3]) -> Machine {
    if offset_m == [0.0; 3] {
        machine()
    } else {
        corner_machine()
    }
}

/// The EMA's twin: compliant, servo without Coulomb friction, no payload.
fn config(base: BaseSupport) -> TwinConfig {
    let mut cfg = crate::common::full_twin(deltatwin::sim::RigidPayload::block(0.0, 0.0));
    cfg.payload = None;
    cfg.base = base;
    cfg.drive = DriveMode::Servo(ServoParams {
        coulomb_friction_n: 0.0,
        ..crate::common::servo()
    });
    cfg
}

fn linear(m: &Machine, base: BaseSupport) -> LinearModel {
    linear_at(m, base, [0.0; 3])
}

/// The linear model about the pose `offset_m` (from home, m; `sim::pose`).
fn linear_at(m: &Machine, base: BaseSupport, offset_m: [f64; 3]) -> LinearModel {
    let build = LinearBuild::default();
    let pose = PoseMove::to(offset_m);
    let s = twin_structure_at(m, &config(base), build, &pose).unwrap();
    let opts = LinearOptions {
        numerical_damping_step_s: Some(SolverSettings::COMPLIANT_DT_S),
    };
    assemble(&s, opts).unwrap()
}

/// TCP translation and platform rotation of the twin now.
fn platform_pose(t: &Twin) -> [f64; 6] {
    let p = t.platform_position_m();
    let r = t.platform_rotation_rad();
    [p.x, p.y, p.z, r.x, r.y, r.z]
}

/// Rapier's static response to `force_n` at the TCP: ramped in over 0.3 s (half cosine),
/// held 0.2 s and averaged over the hold (the ramp leaves a residual vibration of the 40 Hz
/// modes of ≈ 2e-3 of the static deflection: 1/(2 f T)²), minus the same run without the
/// force (the gravity sag).
///
/// About the pose `offset_m`: the twin moved there first (`sim::pose`; home takes no step).
fn rapier_static_at(
    m: &Machine,
    cfg: &TwinConfig,
    force_n: Vector3<f64>,
    offset_m: [f64; 3],
) -> [f64; 6] {
    let run = |f: Vector3<f64>| {
        let mut t = Twin::new(m, cfg).unwrap();
        let q = deltatwin::sim::pose::move_to_pose(&mut t, m, &PoseMove::to(offset_m)).unwrap();
        let dt = cfg.solver.dt_s;
        let (ramp, hold) = ((0.3 / dt) as usize, (0.2 / dt) as usize);
        let mut mean = [0.0; 6];
        for n in 0..ramp + hold {
            let s = (n as f64 / ramp as f64).min(1.0);
            let w = 0.5 - 0.5 * (std::f64::consts::PI * s).cos();
            let pf = [PointForce {
                point_m: t.platform_position_m(),
                force_n: f * w,
            }];
            t.apply_platform_forces(&pf);
            t.step_with(&q, &[0.0; 3], &[0.0; 3]);
            if n >= ramp {
                let p = platform_pose(&t);
                for i in 0..6 {
                    mean[i] += p[i] / hold as f64;
                }
            }
        }
        mean
    };
    let (a, b) = (run(force_n), run(Vector3::zeros()));
    std::array::from_fn(|i| a[i] - b[i])
}

#[test]
fn static_platform_compliance_matches_rapier() {
    static_compliance_check([0.0; 3]);
}

/// The same statics about a workspace corner (issue 12 item 2: the linear model about any
/// pose), same tolerances: the model read at the corner is rapier's machine there.
#[test]
fn static_platform_compliance_matches_rapier_at_a_workspace_corner() {
    static_compliance_check([0.020, -0.020, 0.030]);
}

fn static_compliance_check(offset_m: [f64; 3]) {
    let m = machine_at(offset_m);
    let cfg = config(BaseSupport::Anchored);
    let model = linear_at(&m, BaseSupport::Anchored, offset_m);
    let s = &model.structure;
    // 100 N: small enough that the second-order kinematic coupling (a lateral translation
    // lowers the platform by ∝ δx², 1.1 % of δx at 2000 N, measured) stays below 1e-3.
    let mut worst = 0.0f64;
    for force in [
        Vector3::new(100.0, 0.0, 0.0),
        Vector3::new(0.0, 100.0, 0.0),
        Vector3::new(0.0, 0.0, -100.0),
    ] {
        let f = s.point_force(s.platform.body, &s.platform.point_m, &force);
        let q = model.static_response(&f, &[0.0; 3]).unwrap();
        let c: DVector<f64> = &model.coordinates * &q;
        let lin: [f64; 6] = std::array::from_fn(|i| c[i]);
        let rap = rapier_static_at(&m, &cfg, force, offset_m);
        let norm = lin[..3].iter().map(|v| v * v).sum::<f64>().sqrt();
        let err = (0..3)
            .map(|i| (lin[i] - rap[i]).powi(2))
            .sum::<f64>()
            .sqrt();
        println!(
            "{offset_m:?} m, F {force:?} N: linear {:?} m, rapier {:?} m, relative error {:.2e}",
            &lin[..3],
            &rap[..3],
            err / norm
        );
        // Vertical: no preload coupling, 1e-3. Lateral: the links carry the platform's weight
        // in compression, whose geometric stiffness (≈ −Σ P/L per link, neglected by the linear
        // model) softens rapier by ≈ 2e-3 (measured 1.7e-3), so 3e-3. At the corner (+20, −20,
        // +30) mm, where the links lean and share the weight unequally and a vertical force
        // moves the platform sideways as much as down, 5e-3 on every axis (measured x 1.4e-3,
        // y 3.2e-3, z 3.2e-3; x 1.4e-2 before the model applied the rail's forces where rapier
        // does, `sim::linear::read::force_point`).
        let tol = match (offset_m == [0.0; 3], force.z != 0.0) {
            (true, true) => 1e-3,
            (true, false) => 3e-3,
            (false, _) => 5e-3,
        };
        assert!(
            err / norm < tol,
            "static compliance off by {:.2e} (tolerance {tol:.0e})",
            err / norm
        );
        worst = worst.max(err / norm);
    }
    println!("worst relative error {worst:.2e}");
}

fn compare_with_ema(base: BaseSupport) {
    compare_with_ema_at(base, [0.0; 3]);
}

/// [`compare_with_ema`] about the pose `offset_m`: the linear model read there
/// (`twin_structure_at`) against the rapier EMA run there (`ModalOptions::pose_offset_m`).
fn compare_with_ema_at(base: BaseSupport, offset_m: [f64; 3]) {
    let m = machine_at(offset_m);
    let model = linear_at(&m, base, offset_m);
    let lin = modes(&model, Some(250.0)).unwrap();
    let cfg = config(base);
    let opts = ModalOptions {
        pose_offset_m: offset_m,
        ..ModalOptions::default()
    };
    let ema = virtual_ema(&m, &cfg, &Hit::default_set(&m), &opts).unwrap();
    println!(
        "{base:?} at {offset_m:?} m: rapier EMA (poly-reference LSCF poles) vs linear (as rapier integrates it, servo, k·h at 1/32000 s)"
    );
    let mut failures: Vec<String> = Vec::new();
    for e in &ema.modes {
        // The linear partner: among the modes within 2 % in frequency, the best MAC (a
        // repeated pair has two, orthogonal); else the nearest in frequency.
        let macs: Vec<f64> = lin
            .iter()
            .map(|l| deltatwin::analysis::modal_fit::mac(&e.shape, &l.complex_shape).unwrap())
            .collect();
        let near = |i: &usize| (lin[*i].freq_hz / e.freq_hz - 1.0).abs() < 0.02;
        let best = (0..lin.len())
            .filter(near)
            .max_by(|&a, &b| macs[a].total_cmp(&macs[b]))
            .or_else(|| {
                (0..lin.len()).min_by(|&a, &b| {
                    (lin[a].freq_hz - e.freq_hz)
                        .abs()
                        .total_cmp(&(lin[b].freq_hz - e.freq_hz).abs())
                })
            })
            .unwrap();
        let l = &lin[best];
        let rel = l.freq_hz / e.freq_hz - 1.0;
        let rel_z = e.damping_ratio / l.damping_ratio - 1.0;
        println!(
            "  EMA {:7.2} Hz ζ {:.4} {:<36} ({:2} orders) | linear {:7.2} Hz ζ {:.4} {:<34} {:+.3} % / ζ {:+.1} %, MAC {:.3}",
            e.freq_hz,
            e.damping_ratio,
            e.label,
            e.stable_orders,
            l.freq_hz,
            l.damping_ratio,
            l.label.label,
            100.0 * rel,
            100.0 * rel_z,
            macs[best]
        );
    }
    // Every linear mode below 150 Hz, however damped (the structure's translations and
    // rotation on the feet, ζ 0.06–0.08; the yaw; the ζ 0.48 pitch pair; the feet's 85 / 91 Hz
    // rocking, ζ 0.21; the feet's 148 Hz mode, ζ 0.31), has an EMA pole within 0.5 % and ζ
    // within 10 %, and its shape MAC ≥ 0.98 with the linear modes within 1 % of it (a repeated
    // pair as its span: the bolted base's pitch pair is 0.01 % apart, and inside it any
    // combination is a shape). Measured: every single MAC ≥ 0.998 but the bolted pair's
    // members (0.87 / 0.67), whose span reads 0.9999 / 0.9988. What made them pass: the fit's
    // residues with the poles' participations (`lsfd_with_participation`) and a fit band to
    // 500 Hz (`ModalOptions::fit_top_hz`); the feet's 148 Hz mode was +0.51 % until the feet's
    // damper was centred. (The scalar LSCF merged the heavily damped ones or missed them.)
    // Paired by the distance of the poles in the complex plane (at a workspace corner the
    // ζ 0.55 pitch is 0.05 % from the ζ 0.03 yaw in natural frequency: by frequency alone the
    // pitch took the yaw's pole).
    let pole = |f_hz: f64, zeta: f64| {
        let w = std::f64::consts::TAU * f_hz;
        nalgebra::Complex::new(-zeta * w, w * (1.0 - zeta * zeta).sqrt())
    };
    let mut taken: Vec<f64> = Vec::new();
    for l in lin.iter().filter(|l| l.freq_hz < 150.0) {
        let pl = pole(l.freq_hz, l.damping_ratio);
        let e = ema
            .modes
            .iter()
            .filter(|e| !taken.contains(&e.freq_hz))
            .min_by(|a, b| {
                (pole(a.freq_hz, a.damping_ratio) - pl)
                    .norm()
                    .total_cmp(&(pole(b.freq_hz, b.damping_ratio) - pl).norm())
            })
            .expect("the EMA found fewer modes than the linear model has below 150 Hz");
        taken.push(e.freq_hz);
        // The shape against the span of the linear modes within 1 % of this one (the pitch
        // pair is 0.1 % apart: inside a repeated pair any combination is a shape).
        let group: Vec<Vec<nalgebra::Complex<f64>>> = lin
            .iter()
            .filter(|o| (o.freq_hz / l.freq_hz - 1.0).abs() < 0.01)
            .map(|o| o.complex_shape.to_vec())
            .collect();
        let mac_sub = deltatwin::analysis::modal_fit::subspace_mac(&e.shape, &group).unwrap();
        println!(
            "  linear {:7.2} Hz ζ {:.4} {:<34}: EMA {:7.2} Hz, MAC with the span of the {} linear mode(s) within 1 %: {:.4}",
            l.freq_hz,
            l.damping_ratio,
            l.label.label,
            e.freq_hz,
            group.len(),
            mac_sub
        );
        // The MAC ≥ 0.98 on the 12 rigid-body coordinates.
        if mac_sub < 0.98 {
            failures.push(format!(
                "linear {:.2} Hz ({}) vs EMA {:.2} Hz: MAC {:.4} with the span of {} mode(s)",
                l.freq_hz,
                l.label.label,
                e.freq_hz,
                mac_sub,
                group.len()
            ));
        }
        let rel = l.freq_hz / e.freq_hz - 1.0;
        if rel.abs() >= 0.005 {
            failures.push(format!(
                "linear {:.2} Hz ({}) vs EMA {:.2} Hz: {:+.3} %",
                l.freq_hz,
                l.label.label,
                e.freq_hz,
                100.0 * rel
            ));
        }
        // The damping within 10 % (the tolerance) for every paired pole
        // (the pitch pairs included). Until the twin zeroed rapier's default multibody joint damping (0.1 N·m·s/rad
        // on every free angular DOF, `sim::build::zero_default_multibody_damping`) rapier damped
        // these modes 1.5–2× more than the model.
        let rel_z = e.damping_ratio / l.damping_ratio - 1.0;
        if rel_z.abs() >= 0.10 {
            failures.push(format!(
                "linear {:.2} Hz ({}) ζ {:.4} vs EMA ζ {:.4}: {:+.1} %",
                l.freq_hz,
                l.label.label,
                l.damping_ratio,
                e.damping_ratio,
                100.0 * rel_z
            ));
        }
    }
    assert!(
        failures.is_empty(),
        "{base:?} at {offset_m:?} m (tolerance 0.5 %, ζ 10 %, MAC 0.98): {failures:#?}"
    );
}

/// Two opposite corners of the nominal workspace box (thesis Ch. II: ±20 / ±20 / ±30 mm).
const CORNERS_M: [[f64; 3]; 2] = [[0.020, 0.020, 0.030], [-0.020, -0.020, -0.030]];

/// Issue 12 item 2 at two workspace corners: the same tolerances as at home.
#[test]
#[ignore = "long check (≈ 2 min CPU: two virtual EMAs on the feet): cargo test --release --test it -- --ignored"]
fn modes_match_rapier_ema_at_two_workspace_corners() {
    for c in CORNERS_M {
        compare_with_ema_at(BaseSupport::RubberFeet, c);
    }
}

#[test]
#[ignore = "long check (≈ 55 s CPU; 5 min 44 s wall with the feet case beside it on the loaded 2-core machine): cargo test --release --test it -- --ignored"]
fn modes_match_rapier_ema_anchored() {
    compare_with_ema(BaseSupport::Anchored);
}

#[test]
#[ignore = "long check (≈ 58 s CPU; 5 min 44 s wall with the anchored case beside it on the loaded 2-core machine): cargo test --release --test it -- --ignored"]
fn modes_match_rapier_ema_on_feet() {
    compare_with_ema(BaseSupport::RubberFeet);
}

/// The pure assembly on a case with a closed form: one body on a spring to the ground, the
/// other five axes locked by an ideal joint.
#[test]
fn single_spring_closed_form() {
    let s = crate::linear::guided_mass(4.0e4, 8.0, 4.0e4, false);
    let h = 1.0e-4;
    let model = assemble(
        &s,
        LinearOptions {
            numerical_damping_step_s: Some(h),
        },
    )
    .unwrap();
    assert_eq!(model.dof_r(), 1);
    let md = &modes(&model, None).unwrap()[0];
    let wn = (4.0e4f64 / 4.0).sqrt();
    let zeta = (8.0 + 4.0e4 * h) / (2.0 * (4.0e4f64 * 4.0).sqrt());
    assert!((md.freq_hz / (wn / std::f64::consts::TAU) - 1.0).abs() < 1e-9);
    assert!((md.damping_ratio / zeta - 1.0).abs() < 1e-9);
    assert_eq!(md.label.label, "platform translation z");
}

/// The centred dampers (`NumericalDamping::Centred`: half of each foot's damping an explicit
/// force on the base, half of each outer cardan axis's an explicit torque pair) change how
/// rapier integrates them, not the model: the
/// linear model read from the centred twin has every foot's damping of the compensated twin's
/// (the explicit halves added back, `sim::linear`), so every mode's frequency and damping agree
/// to 1e-9; the centred twin holds seven explicit dampers, each half its foot's stated damping.
#[test]
fn regression_the_centred_feet_keep_their_damping_in_the_linear_model() {
    use deltatwin::model::params::FeetDampingLaw;
    use deltatwin::sim::NumericalDamping;
    // Viscous feet (the shipped ones are hysteretic: no dashpot to centre).
    let mut m = machine();
    m.params.compliance.as_mut().unwrap().feet.damping_law = FeetDampingLaw::Viscous;
    let h = 1.0 / 9216.0;
    let at = |law: NumericalDamping| {
        let mut cfg = config(BaseSupport::RubberFeet);
        cfg.solver.dt_s = h;
        cfg.solver.numerical_damping = law;
        let tl = deltatwin::sim::linear::twin_linear(&m, &cfg, LinearBuild::default()).unwrap();
        let opts = LinearOptions {
            numerical_damping_step_s: Some(h),
        };
        let md = modes(&assemble(&tl.structure, opts).unwrap(), None).unwrap();
        // The outer cardan axes' explicit halves too (six axes).
        let axes = tl.twin.axis_dampers().len();
        assert_eq!(
            axes,
            if law == NumericalDamping::Centred {
                6
            } else {
                0
            }
        );
        (md, tl.twin.foot_dampers().to_vec())
    };
    let (centred, dampers) = at(NumericalDamping::Centred);
    let (compensated, none) = at(NumericalDamping::Compensated);
    assert!(none.is_empty());
    assert_eq!(dampers.len(), 7);
    let feet = &m.params.compliance.as_ref().unwrap().feet;
    let c_stated = feet.loss_factor * feet.vertical_stiffness_n_per_m
        / (std::f64::consts::TAU * feet.reference_frequency_hz)
        + m.params
            .compliance
            .as_ref()
            .unwrap()
            .structure
            .stiffness_proportional_damping_s
            * feet.vertical_stiffness_n_per_m;
    // Foot 0 is the centre foot (no levelling factor).
    let c_e = dampers[0].damping_nspm[2];
    assert!(
        (c_e / (0.5 * c_stated) - 1.0).abs() < 1e-12,
        "{c_e} vs {c_stated}/2"
    );
    assert_eq!(centred.len(), compensated.len());
    for (a, b) in centred.iter().zip(&compensated) {
        assert!(
            (a.freq_hz / b.freq_hz - 1.0).abs() < 1e-9,
            "{} vs {}",
            a.freq_hz,
            b.freq_hz
        );
        assert!(
            (a.damping_ratio - b.damping_ratio).abs() < 1e-9,
            "{} Hz: ζ {} vs {}",
            a.freq_hz,
            a.damping_ratio,
            b.damping_ratio
        );
    }
}

/// The model's damping does not change with the step (issue 14 item 1): with the structure's
/// stiffness-proportional damping β (`[compliance.structure]`) at least the step, the
/// compensated scheme takes rapier's numerical part `k h` out of every spring, so the linear
/// model of what rapier integrates (numerical part added at the build step) is the same at
/// 1/8192 and 1/32768 s: every mode below 150 Hz within 1e-6 in frequency and damping
/// (measured ≤ 3e-7: the two twins' built states). Without β (printed) the lightly damped
/// springs keep `k h` and the yaw's ζ follows the step (0.0285 against 0.0175).
#[test]
fn the_models_damping_does_not_change_with_the_step() {
    let modes_at = |m: &Machine, h: f64| {
        let mut cfg = config(BaseSupport::RubberFeet);
        cfg.solver.dt_s = h;
        let s = twin_structure(m, &cfg, LinearBuild::default()).unwrap();
        let opts = LinearOptions {
            numerical_damping_step_s: Some(h),
        };
        let model = assemble(&s, opts).unwrap();
        let md = modes(&model, None).unwrap();
        md.into_iter()
            .filter(|x| x.freq_hz < 150.0)
            .map(|x| (x.freq_hz, x.damping_ratio))
            .collect::<Vec<_>>()
    };
    let m = machine();
    let beta = m
        .params
        .compliance
        .as_ref()
        .unwrap()
        .structure
        .stiffness_proportional_damping_s;
    assert!(beta >= 1.0 / 8192.0, "β {beta} s below the step checked");
    let (a, b) = (modes_at(&m, 1.0 / 8192.0), modes_at(&m, 1.0 / 32768.0));
    assert_eq!(a.len(), b.len());
    for ((fa, za), (fb, zb)) in a.iter().zip(&b) {
        println!(
            "β {beta:.3e} s: {fa:.4} Hz ζ {za:.5} at 1/8192 s, {fb:.4} Hz ζ {zb:.5} at 1/32768 s ({:.1e}, {:.1e})",
            fa / fb - 1.0,
            za / zb - 1.0
        );
        assert!((fa / fb - 1.0).abs() < 1e-6 && (za / zb - 1.0).abs() < 1e-6);
    }
    let mut m0 = machine();
    m0.params
        .compliance
        .as_mut()
        .unwrap()
        .structure
        .stiffness_proportional_damping_s = 0.0;
    let (a0, b0) = (modes_at(&m0, 1.0 / 8192.0), modes_at(&m0, 1.0 / 32768.0));
    for ((fa, za), (fb, zb)) in a0.iter().zip(&b0) {
        println!("β 0: {fa:.4} Hz ζ {za:.5} at 1/8192 s, {fb:.4} Hz ζ {zb:.5} at 1/32768 s");
    }
}

/// The drive FRF at low frequency is the delta's kinematics: at home each slider lifts the
/// platform by 1/3 of its own travel, and equal travel of the three translates it vertically
/// only (accelerance / ω² → displacement gain; the servo's feedforward makes the nut follow).
#[test]
fn drive_frf_low_frequency_is_the_kinematics() {
    let m = machine();
    for base in [BaseSupport::Anchored, BaseSupport::RubberFeet] {
        let model = linear(&m, base);
        let f_hz = [0.5, 1.0];
        let h = deltatwin::linear::frf(&model, &f_hz).unwrap();
        let w2 = (std::f64::consts::TAU * f_hz[0]).powi(2);
        let hz = &h[0];
        for i in 0..3 {
            let gain = -hz[(2, i)].re / w2;
            println!("{base:?}: z per slider {} = {gain:.6}", i + 1);
            assert!((gain - 1.0 / 3.0).abs() < 1e-3, "z gain {gain}");
        }
        // Equal travel moves the platform laterally only through an asymmetry: none when
        // anchored; on the feet the levelling asymmetry (ring foot 1 stiffer) tilts the base
        // under the vertical inertia forces (measured 1e-4 of the vertical gain).
        let lateral_tol = match base {
            BaseSupport::Anchored => 1e-6,
            BaseSupport::RubberFeet => 1e-3,
        };
        for o in 0..2 {
            let sum: nalgebra::Complex<f64> = (0..3).map(|i| hz[(o, i)]).sum();
            assert!(
                sum.norm() / w2 < lateral_tol,
                "lateral response to equal travel {sum}"
            );
        }
    }
}

/// DFT of `x` sampled at `t_s` at `freq_hz` (one whole period recorded: exact at the lines).
fn dft(t_s: &[f64], x: &[f64], freq_hz: f64) -> nalgebra::Complex<f64> {
    let w = std::f64::consts::TAU * freq_hz;
    let n = x.len() as f64;
    t_s.iter()
        .zip(x)
        .map(|(t, v)| nalgebra::Complex::from_polar(*v, -w * t))
        .sum::<nalgebra::Complex<f64>>()
        * (2.0 / n)
}

/// Drive FRF vs a rapier run (anchored, friction off): a 0.1 m/s² RMS Schroeder multisine,
/// 1–100 Hz on 1 Hz lines, one axis at a time; at each line the linear prediction
/// `Σᵢ H_i(f) Q_i(f)` (H from [`deltatwin::linear::frf`], Q the DFT of the set-points the run
/// used) against the DFT of rapier's TCP acceleration on the driven axis, and the time
/// history: rapier's recorded period against the sum of the predicted lines, RMS difference
/// ≤ 1 % of the linear RMS (issue 12). The model is built as rapier integrates the twin (k·h at
/// the twin's step).
#[test]
#[ignore = "long check (~46 s on the 2-core machine): cargo test --release --test it -- --ignored"]
fn drive_frf_matches_a_rapier_multisine() {
    drive_frf_check([0.0; 3], 0.0);
}

/// Issue 14 item 1, the cascade at a controller rate (`servo.controller_rate_hz`, here 4 kHz:
/// 8 twin steps a sample at 1/32000 s; then 4096 Hz at the runner's 1/8192 s): rapier's
/// digital loop (samples, one period of computation, a zero-order hold:
/// `sim::twin::DigitalLoop`) against the linear model with the
/// loop's 1.5-period lag as a Padé(1,1) delay, the same tolerances as the continuous check. It
/// can fail: the continuous cascade's model misses the digital twin's z lines by 0.67 % at
/// 100 Hz, the lagged model by 0.05 %, and this asserts a fourfold difference. Found by it: the
/// digital loop first paired the nut's velocity at `t − h/2` with the set-point's at `t + h/2`
/// (+0.020 rad at 100 Hz, whatever the rate).
#[test]
#[ignore = "long check (~46 s on the 2-core machine): cargo test --release --test it -- --ignored"]
fn drive_frf_with_a_digital_controller_matches_a_rapier_multisine() {
    drive_frf_check([0.0; 3], 4000.0);
    // At the runner's step, 2 steps a sample: the damper path's extra h/2 (61 µs) is not in
    // the model's lag; measured z 0.07 %, x 0.30 % (the continuous cascade there 0.10 / 0.26 %).
    drive_frf_check_at([0.0; 3], 4096.0, 1.0 / 8192.0);
}

/// Issue 12 item 2 at two workspace corners: [`drive_frf_matches_a_rapier_multisine`]'s
/// multisine played about each corner, the linear model read there; same tolerances.
#[test]
#[ignore = "long check (~1.5 min on the 2-core machine): cargo test --release --test it -- --ignored"]
fn drive_frf_matches_a_rapier_multisine_at_two_workspace_corners() {
    for c in CORNERS_M {
        drive_frf_check(c, 0.0);
    }
}

/// The linear model of `m` with the twin `cfg` about the pose `offset_m`.
fn linear_of(m: &Machine, cfg: &TwinConfig, offset_m: [f64; 3]) -> LinearModel {
    let s = twin_structure_at(m, cfg, LinearBuild::default(), &PoseMove::to(offset_m)).unwrap();
    let opts = LinearOptions {
        numerical_damping_step_s: Some(cfg.solver.dt_s),
    };
    assemble(&s, opts).unwrap()
}

/// [`config`] anchored at step `dt_s`, its cascade at `controller_rate_hz` (0: continuous).
fn config_at_rate(controller_rate_hz: f64, dt_s: f64) -> TwinConfig {
    let mut cfg = config(BaseSupport::Anchored);
    cfg.solver.dt_s = dt_s;
    if let DriveMode::Servo(sp) = &mut cfg.drive {
        sp.controller_rate_hz = controller_rate_hz;
    }
    cfg
}

fn drive_frf_check(offset_m: [f64; 3], controller_rate_hz: f64) {
    drive_frf_check_at(offset_m, controller_rate_hz, SolverSettings::COMPLIANT_DT_S);
}

fn drive_frf_check_at(offset_m: [f64; 3], controller_rate_hz: f64, dt_s: f64) {
    use deltatwin::sim::{Multisine, record_periodic_at, trajectory::SliderTrajectory};
    let m = machine_at(offset_m);
    let cfg = config_at_rate(controller_rate_hz, dt_s);
    let model = linear_of(&m, &cfg, offset_m);
    // The continuous cascade's model: what a digital twin must differ from.
    let continuous = linear_of(&m, &config_at_rate(0.0, dt_s), offset_m);
    let q_pose = deltatwin::sim::pose::pose_setpoints(&m, offset_m).unwrap();
    let offset = Vector3::from(offset_m);
    let lines: Vec<f64> = (1..=100).map(|k| k as f64).collect();
    let h = deltatwin::linear::frf(&model, &lines).unwrap();
    let h_continuous = deltatwin::linear::frf(&continuous, &lines).unwrap();
    for axis in [2usize, 0] {
        let sig = Multisine::schroeder(axis, 1.0, 100, 0.1);
        // Lead-in 8 s: the 40 Hz platform modes (ζ ≈ 0.0043 since rapier's default multibody
        // damping is zeroed) excited by the fade-in decay to 2.5e-4 (with 4 s, 1.6e-2: x lines
        // on the modes' flanks off by 4.6 %; with 0.5 s, 10 % at 5 Hz).
        let run = record_periodic_at(&m, &cfg, &sig, 1.0, 1, 8.0, offset_m).unwrap();
        let t = &run.time_s;
        let dt = cfg.solver.dt_s;
        let traj = SliderTrajectory::from_fn(
            |tt| offset + sig.displacement_m(tt),
            &m.geometry,
            &m.limits,
            dt,
            t[0],
            t.len() - 1,
        )
        .unwrap();
        let a: Vec<f64> = run.platform_accel_mps2.iter().map(|v| v[axis]).collect();
        let q: Vec<Vec<f64>> = (0..3)
            .map(|i| {
                traj.q_m[..t.len()]
                    .iter()
                    .map(|qq| qq[i] - q_pose[i])
                    .collect()
            })
            .collect();
        let (mut worst, mut worst_f, mut sum2, mut ref2) = (0.0f64, 0.0, 0.0, 0.0);
        // Lines away from the 40 Hz platform modes and the 60–65 Hz antiresonance of x.
        let mut worst_away = 0.0f64;
        let mut worst_vs_continuous = 0.0f64;
        let mut predicted_lines = Vec::with_capacity(lines.len());
        for (k, f) in lines.iter().enumerate() {
            let ar = dft(t, &a, *f);
            let pred: nalgebra::Complex<f64> =
                (0..3).map(|i| h[k][(axis, i)] * dft(t, &q[i], *f)).sum();
            // No time-stamp correction: the second difference's stamp leads the set-points by
            // half a step and the runner's backward-difference feedforward (`sim::periodic`)
            // lags them by half a step; the two cancel (measured: z's phase at 100 Hz −0.0003
            // rad at 1/32000 s). With central differences the lead was corrected here (half a
            // step) and the magnitude was low by an O(h) 1.0 % at 100 Hz (3.9 % at 1/8192 s).
            predicted_lines.push(pred);
            let e = (ar - pred).norm() / pred.norm();
            let pred_c: nalgebra::Complex<f64> = (0..3)
                .map(|i| h_continuous[k][(axis, i)] * dft(t, &q[i], *f))
                .sum();
            worst_vs_continuous = worst_vs_continuous.max((ar - pred_c).norm() / pred_c.norm());
            if k % 10 == 9 || (37..44).contains(&k) {
                println!(
                    "  axis {axis} {f:5.1} Hz |rapier| {:.4e} |linear| {:.4e} phase diff {:+.3} rad err {:.3}",
                    ar.norm(),
                    pred.norm(),
                    (ar / pred).arg(),
                    e
                );
            }
            if axis == 2 || !(33.0..=72.0).contains(f) {
                worst_away = worst_away.max(e);
            }
            sum2 += (ar - pred).norm_sqr();
            ref2 += pred.norm_sqr();
            if e > worst {
                (worst, worst_f) = (e, *f);
            }
        }
        let rms = (sum2 / ref2).sqrt();
        // The time history (issue 12: RMS difference ≤ 1 %): rapier's recorded acceleration
        // against the linear model's, the sum of its predicted lines, over the recorded
        // period; whatever rapier puts between the lines (its nonlinearity) counts too.
        let (mut d2, mut p2) = (0.0, 0.0);
        for (ti, ai) in t.iter().zip(&a) {
            let p: f64 = lines
                .iter()
                .zip(&predicted_lines)
                .map(|(f, c)| {
                    (c * nalgebra::Complex::from_polar(1.0, std::f64::consts::TAU * f * ti)).re
                })
                .sum();
            d2 += (ai - p).powi(2);
            p2 += p * p;
        }
        let history = (d2 / p2).sqrt();
        println!(
            "{offset_m:?} m, axis {axis}: time history, rapier vs linear: RMS difference {:.3} % of the linear RMS",
            100.0 * history
        );
        assert!(
            history < 0.01,
            "{offset_m:?} m, axis {axis}: time-history RMS difference {history}"
        );
        println!(
            "{offset_m:?} m, axis {axis}: drive FRF linear vs rapier, 1–100 Hz: worst line {:.2} % at {worst_f} Hz, RMS over lines {:.3} %",
            100.0 * worst,
            100.0 * rms
        );
        println!(
            "{offset_m:?} m, axis {axis}: worst line away from 33–72 Hz (x) {:.2} %",
            100.0 * worst_away
        );
        // z: every line within 1 % (measured 0.91 % at 100 Hz; 0.28 % with the last round's
        // delay-compensated servo). x: 2 % away from the platform modes (measured 0.86 %; every
        // line 1–100 Hz within 0.99 %, the worst at 58 Hz, since the servo's timing fix and
        // the structural damping; before them 1.28 % away from the modes and 7.6–12 % on the
        // 38–39 Hz lines beside the lightly damped pitch pair), printed.
        let tol = if axis == 2 { 0.01 } else { 0.02 };
        assert!(
            worst_away < tol,
            "{offset_m:?} m, axis {axis}: complex error {worst_away} > {tol}"
        );
        println!(
            "{offset_m:?} m, axis {axis}, controller {controller_rate_hz} Hz: worst line against the continuous cascade's model {:.2} %",
            100.0 * worst_vs_continuous
        );
        if controller_rate_hz > 0.0 && axis == 2 {
            // The lag is seen: at 4 kHz the continuous cascade's model misses the digital twin
            // by 0.67 % (z, 100 Hz) where the lagged model is within 0.05 %.
            assert!(
                worst_vs_continuous > 0.005 && worst < 0.25 * worst_vs_continuous,
                "{worst} against the lagged model, {worst_vs_continuous} against the continuous one"
            );
        }
    }
}

/// Issue 13 item 2: the links' spring folded into the drive (`LinkCompliance::Folded`: each
/// link one body, its twist in series with the rail's rotation about the link axis, its axial
/// compliance in series with the screw; 24 → 18 multibody DOFs) keeps every mode of the split
/// model below 100 Hz within 1 % in frequency, paired one to one by MAC on the 12 rigid-body
/// coordinates (≥ 0.98; measured ≥ 0.993), as many modes below 100 Hz in each, anchored and on
/// the feet (measured: ≤ 0.9 %). Printed: each pair to 250 Hz, its damping ratios and MAC.
#[test]
fn folded_links_keep_the_modes_below_100_hz() {
    use deltatwin::sim::LinkCompliance;
    let m = machine();
    for base in [BaseSupport::Anchored, BaseSupport::RubberFeet] {
        let modes_of = |links: LinkCompliance| {
            let mut cfg = config(base);
            cfg.links = links;
            let s = twin_structure(&m, &cfg, LinearBuild::default()).unwrap();
            let opts = LinearOptions {
                numerical_damping_step_s: Some(SolverSettings::COMPLIANT_DT_S),
            };
            (
                modes(&assemble(&s, opts).unwrap(), Some(250.0)).unwrap(),
                s.dof(),
            )
        };
        let (split, n_split) = modes_of(LinkCompliance::Split);
        let (folded, n_folded) = modes_of(LinkCompliance::Folded);
        println!("{base:?}: {n_split} coordinates split, {n_folded} folded");
        let mac = |a: &[f64; 12], b: &[f64; 12]| {
            let ab: f64 = a.iter().zip(b).map(|(x, y)| x * y).sum();
            let aa: f64 = a.iter().map(|x| x * x).sum();
            let bb: f64 = b.iter().map(|x| x * x).sum();
            ab * ab / (aa * bb)
        };
        // As many modes in the band, no folded mode paired twice.
        let in_band =
            |v: &[deltatwin::linear::Mode]| v.iter().filter(|x| x.freq_hz < 100.0).count();
        assert_eq!(
            in_band(&split),
            in_band(&folded),
            "{base:?}: modes below 100 Hz"
        );
        let mut paired = vec![false; folded.len()];
        for s in split.iter().filter(|s| s.freq_hz < 250.0) {
            let (k, best) = folded
                .iter()
                .enumerate()
                .filter(|(k, f)| !paired[*k] && (f.freq_hz / s.freq_hz - 1.0).abs() < 0.05)
                .max_by(|(_, a), (_, b)| {
                    mac(&s.shape, &a.shape).total_cmp(&mac(&s.shape, &b.shape))
                })
                .unwrap_or_else(|| panic!("{base:?}: no folded mode near {:.2} Hz", s.freq_hz));
            paired[k] = true;
            let (e, q) = (best.freq_hz / s.freq_hz - 1.0, mac(&s.shape, &best.shape));
            println!(
                "  {:7.3} Hz ζ {:.4} → {:7.3} Hz ζ {:.4}: {:+.3} %, MAC {q:.3}",
                s.freq_hz,
                s.damping_ratio,
                best.freq_hz,
                best.damping_ratio,
                100.0 * e
            );
            // Above the band (the vertical mode near 180 Hz, the pitch pair near 220 Hz):
            // printed, not asserted.
            if s.freq_hz < 100.0 {
                assert!(
                    e.abs() < 0.01 && q >= 0.98,
                    "{base:?} {:.2} Hz: {e:+.4}, MAC {q:.3}",
                    s.freq_hz
                );
            }
        }
    }
}

/// Issue 14 item 1: a digital cascade (`servo.controller_rate_hz` > 0) adds one lag state per
/// nut (`sim::linear` springs' `digital_loop_integrator`) and nothing else; at 0 the model is
/// the continuous cascade's, state for state.
#[test]
fn a_digital_controller_adds_one_lag_state_per_nut() {
    let m = machine();
    let structure = |rate: f64| {
        twin_structure_at(
            &m,
            &config_at_rate(rate, SolverSettings::COMPLIANT_DT_S),
            LinearBuild::default(),
            &PoseMove::to([0.0; 3]),
        )
        .unwrap()
    };
    let (continuous, digital) = (structure(0.0), structure(4000.0));
    let lags = |s: &deltatwin::linear::Structure| {
        s.integrators
            .iter()
            .filter(|i| i.name.ends_with("controller lag"))
            .count()
    };
    assert_eq!(lags(&continuous), 0);
    assert_eq!(lags(&digital), 3);
    assert_eq!(digital.integrators.len(), continuous.integrators.len() + 3);
    for lag in digital
        .integrators
        .iter()
        .filter(|i| i.name.ends_with("lag"))
    {
        // λ = 2/τ with τ = 1.5 periods of 1/4000 s.
        assert!(
            (lag.leak_per_s - 2.0 / 1.5 * 4000.0).abs() < 1e-9,
            "{}",
            lag.leak_per_s
        );
    }
    assert_eq!(digital.springs.len(), continuous.springs.len());
    // The Padé form's direct part in the servo spring: stiffness 4c/τ − k, damping −c + c_visc.
    let sp = crate::common::servo();
    let mr = m.drive.reflected_mass_kg();
    let (k, c) = sp.loop_spring(mr);
    let tau = 1.5 / 4000.0;
    for s in digital
        .springs
        .iter()
        .filter(|s| s.name.starts_with("servo"))
    {
        assert!(
            (s.stiffness[2] / (4.0 * c / tau - k) - 1.0).abs() < 1e-12,
            "{}",
            s.stiffness[2]
        );
        assert!((s.damping[2] - (sp.viscous_friction_nspm - c)).abs() < 1e-6 * c);
        assert_eq!(s.numerical_stiffness[2], 0.0, "an explicit force: no k h");
    }
    // The lag state's force gain 2γ, γ = (2/τ)(k − 2c/τ − gτ/2): negative with these gains.
    let g = sp.integral_gain(mr).unwrap_or(0.0);
    let gamma = 2.0 / tau * (k - 2.0 * c / tau - 0.5 * g * tau);
    for lag in digital
        .integrators
        .iter()
        .filter(|i| i.name.ends_with("lag"))
    {
        let o = lag.output.expect("on the servo axis");
        assert!(
            (o.gain / (2.0 * gamma) - 1.0).abs() < 1e-12 && o.gain < 0.0,
            "{}",
            o.gain
        );
    }
}
