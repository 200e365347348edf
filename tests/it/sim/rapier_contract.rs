//! The rapier3d-f64 behaviours the twin relies on, one test per fact of `docs/engine.md` (each
//! test names its section). They test rapier directly, on the smallest world that shows the
//! fact, and assert numbers: an engine upgrade that changes a fact fails here, loudly, before it
//! silently changes the twin. When one fails, read the section, check the new engine's source,
//! and change the twin's code that relies on the fact (the section says where) with the test.
//!
//! Run: `cargo test --release --test it sim::rapier_contract -- --nocapture`.

use deltatwin::sim::SolverSettings;
use deltatwin::sim::bushing::{Bushing, SolverPath, free_vibration};
use rapier3d_f64::math::{Pose, Rotation, Vector};
use rapier3d_f64::prelude::{
    FixedJointBuilder, GenericJoint, JointAxesMask, JointAxis, MassProperties, MotorModel,
    MultibodyJointHandle, PhysicsWorld, RigidBodyBuilder, RigidBodyHandle,
};

/// A world without gravity (unless asked), one substep, stepping `dt_s`.
fn world(dt_s: f64, substeps: usize, gravity_mps2: f64) -> PhysicsWorld {
    let mut w = PhysicsWorld::new();
    w.gravity = Vector::new(0.0, 0.0, -gravity_mps2);
    let ip = &mut w.integration_parameters;
    ip.dt = dt_s;
    ip.num_solver_iterations = substeps;
    ip.num_internal_pgs_iterations = 4;
    w
}

/// A dynamic body at `pose` with mass `m_kg` and isotropic inertia `j_kgm2` at its origin.
fn body(w: &mut PhysicsWorld, pose: Pose, m_kg: f64, j_kgm2: f64) -> RigidBodyHandle {
    w.insert_body(
        RigidBodyBuilder::dynamic()
            .pose(pose)
            .can_sleep(false)
            .additional_mass_properties(MassProperties::new(
                Vector::ZERO,
                m_kg,
                Vector::splat(j_kgm2),
            )),
    )
}

/// Make `b` the free root of a multibody by welding a negligible body to it.
fn make_multibody_root(w: &mut PhysicsWorld, b: RigidBodyHandle) {
    let pose = *w.bodies[b].position();
    let child = body(w, pose, 1e-9, 1e-9);
    w.insert_multibody_joint(b, child, FixedJointBuilder::new().build())
        .expect("weld");
}

/// A joint free on `axis` only (0..6), with a force-based motor spring `(k, c)` towards 0.
fn single_axis_spring(axis: usize, k: f64, c: f64) -> GenericJoint {
    let axes = [
        JointAxis::LinX,
        JointAxis::LinY,
        JointAxis::LinZ,
        JointAxis::AngX,
        JointAxis::AngY,
        JointAxis::AngZ,
    ];
    let mut lock = JointAxesMask::all();
    lock.remove(JointAxesMask::from_bits_truncate(1 << axis));
    let mut j = GenericJoint::new(lock);
    j.set_motor(axes[axis], 0.0, 0.0, k, c);
    j.set_motor_model(axes[axis], MotorModel::ForceBased);
    j
}

/// The pose displaced by `x0` (m or rad) on `axis`.
fn displaced(axis: usize, x0: f64) -> Pose {
    let mut v = Vector::ZERO;
    if axis < 3 {
        v[axis] = x0;
        Pose::from_translation(v)
    } else {
        v[axis - 3] = x0;
        Pose::from_parts(Vector::ZERO, Rotation::from_scaled_axis(v))
    }
}

/// One step of a unit body (1 kg, 1 kg·m²) released at rest from `x0` on `axis`, on a
/// single-axis joint to the ground built by `joint`; `multibody`: the body is a multibody link.
/// Returns (force or torque on the body = −motor impulse / h, the body's velocity on `axis`
/// after the step, `(x⁺ − x0) / h`).
fn one_step(axis: usize, x0: f64, multibody: bool, h: f64, joint: GenericJoint) -> (f64, f64) {
    let mut w = world(h, 1, 0.0);
    let ground = w.insert_body(RigidBodyBuilder::fixed());
    let b = body(&mut w, displaced(axis, x0), 1.0, 1.0);
    if multibody {
        make_multibody_root(&mut w, b);
    }
    let jh = w.insert_impulse_joint(ground, b, joint);
    w.step();
    let j = w.impulse_joints.get(jh).unwrap();
    let f = -j.data.motors[axis].impulse / h;
    // v⁺ from the positions (current for multibody links too; their rigid-body velocities
    // are a substep late, see `multibody_link_velocities_are_one_substep_late`).
    let rb = &w.bodies[b];
    let x1 = if axis < 3 {
        rb.translation()[axis]
    } else {
        let (a, angle) = rb.rotation().to_axis_angle();
        a[axis - 3] * angle
    };
    (f, (x1 - x0) / h)
}

const K: f64 = 1000.0;
const C: f64 = 500.0;
const H: f64 = 1e-3;

/// docs/engine.md "Force-based motor springs": on the rigid–rigid path a force-based motor
/// gives `f = −k x − (c + k h) v⁺` (x at the start of the step, v⁺ the velocity after it), on
/// linear and angular axes alike; the angular error is the angle.
#[test]
fn force_based_motor_spring_law_on_the_rigid_path() {
    for axis in [0, 3] {
        let x0 = 0.01;
        let (f, v) = one_step(axis, x0, false, H, single_axis_spring(axis, K, C));
        let law = -K * x0 - (C + K * H) * v;
        println!("rigid path, axis {axis}: f {f:.9}, law {law:.9}, v⁺ {v:.6}");
        assert!((f / law - 1.0).abs() < 1e-9, "axis {axis}: {f} vs {law}");
    }
}

/// docs/engine.md "Force-based motor springs", a moving target: with a target position `p`
/// and a target velocity `v_t` the motor acts as `k (p + h v_t − x⁺) + c (v_t − v⁺)`
/// (`x⁺ = x + h v⁺`): the spring's target leads by one step of the target velocity. The servo
/// loop sets its target back by `h v_t` for it (`Twin::step_with`).
#[test]
fn a_moving_motor_target_leads_by_one_step_of_its_velocity() {
    let (x0, p, v_t) = (0.01, 0.004, 0.3);
    let mut joint = single_axis_spring(0, K, C);
    joint.set_motor(JointAxis::LinX, p, v_t, K, C);
    let (f, v) = one_step(0, x0, false, H, joint);
    let x1 = x0 + H * v;
    let law = K * (p + H * v_t - x1) + C * (v_t - v);
    let without_lead = K * (p - x1) + C * (v_t - v);
    println!("moving target: f {f:.9}, law {law:.9}, without the lead {without_lead:.9}");
    assert!((f / law - 1.0).abs() < 1e-9, "{f} vs {law}");
}

/// docs/engine.md "Generic path: angular springs at half stiffness": an impulse joint touching
/// a multibody link measures an angular motor's error as `sin(θ/2)`, so `f = −k sin(θ/2) −
/// (c + k h) v⁺` (half the stiffness, the full damping); the linear axes keep the rigid law.
/// If this fails because rapier now uses the angle, drop the compensation in
/// `Bushing::motor_coefficients` (and this test's twin, `sim_bushing.rs`, will tell).
#[test]
fn generic_path_halves_angular_motor_stiffness_only() {
    let x0 = 0.01;
    let (f, v) = one_step(3, x0, true, H, single_axis_spring(3, K, C));
    let half = -K * (0.5 * x0).sin() - (C + K * H) * v;
    let full = -K * x0 - (C + K * H) * v;
    println!("generic path, angular: f {f:.9}, half-stiffness law {half:.9}, rigid law {full:.9}");
    assert!((f / half - 1.0).abs() < 1e-9, "{f} vs {half}");
    let (f, v) = one_step(0, x0, true, H, single_axis_spring(0, K, C));
    let law = -K * x0 - (C + K * H) * v;
    println!("generic path, linear: f {f:.9}, law {law:.9}");
    assert!((f / law - 1.0).abs() < 1e-9, "{f} vs {law}");
}

/// docs/engine.md "Generic path: angular springs at half stiffness", the twin's compensation:
/// a bushing built with `SolverPath::TouchesMultibody` gives, on the generic path, the rigid
/// path's law `−k θ − (c + k h) v⁺` on every axis.
#[test]
fn compensated_bushing_gives_the_rigid_law_on_the_generic_path() {
    let path = SolverPath::TouchesMultibody { substep_s: H };
    for axis in 0..6 {
        let x0 = 1e-4;
        let mut b = Bushing {
            stiffness: [0.0; 6],
            damping: [0.0; 6],
        };
        b.stiffness[axis] = K;
        b.damping[axis] = C;
        let mut joint = b.joint_on(Vector::ZERO, Vector::ZERO, path);
        let mut lock = JointAxesMask::all();
        lock.remove(JointAxesMask::from_bits_truncate(1 << axis));
        joint.lock_axes(lock);
        let (f, v) = one_step(axis, x0, true, H, joint);
        let law = -K * x0 - (C + K * H) * v;
        println!("compensated, generic path, axis {axis}: f {f:.9}, rigid law {law:.9}");
        // 2 sin(θ/2) vs θ: θ²/24 = 4e-10 at 1e-4 rad.
        assert!((f / law - 1.0).abs() < 1e-8, "axis {axis}: {f} vs {law}");
    }
}

/// docs/engine.md "Force-based motor springs": the `k h` part of the damping is numerical
/// damping, `ζ ≈ ω h / 2 = π f h`; measured on an undamped spring (ζ_phys = 0) within 5 %.
#[test]
fn motor_spring_numerical_damping_is_pi_f_h() {
    // 50 Hz on 1 kg at h = 1/4000 s: π f h = 3.9 %.
    let m = 1.0;
    let f_hz = 50.0;
    let k = m * (std::f64::consts::TAU * f_hz).powi(2);
    let b = Bushing {
        stiffness: [k, 0.0, 0.0, 0.0, 0.0, 0.0],
        damping: [0.0; 6],
    };
    let solver = SolverSettings {
        dt_s: 1.0 / 4000.0,
        pgs_iterations: 4,
        ..SolverSettings::default()
    };
    let r = free_vibration(&b, 0, m, 1.0, 1e-3, &solver, 6).unwrap();
    let expected = std::f64::consts::PI * f_hz * solver.dt_s;
    println!(
        "numerical damping: measured ζ {:.5}, π f h {expected:.5}, scheme {:.5}",
        r.measured_damping_ratio, r.scheme_damping_ratio
    );
    assert!(
        (r.measured_damping_ratio / expected - 1.0).abs() < 0.05,
        "{r:?}"
    );
}

/// A 10 kg body hanging from the fixed ground on a vertical force-based spring (`k`, heavily
/// damped), stepped `steps` times at 1/1000 s. Returns the world, the body and the joint.
fn hanging_on_spring(k: f64, steps: usize) -> (PhysicsWorld, RigidBodyHandle, f64) {
    let m = 10.0;
    let mut w = world(1e-3, 1, 9.81);
    let ground = w.insert_body(RigidBodyBuilder::fixed());
    let b = body(&mut w, Pose::IDENTITY, m, 1.0);
    let c = 2.0 * (k * m).sqrt();
    let jh = w.insert_impulse_joint(ground, b, single_axis_spring(2, k, c));
    for _ in 0..steps {
        w.step();
    }
    let j = w.impulse_joints.get(jh).unwrap();
    // Motor impulse on z / h; `impulses` holds the locked axes only.
    assert_eq!(j.impulses[2], 0.0, "a motor axis has no `impulses` entry");
    let motor_force = -j.data.motors[2].impulse / 1e-3;
    (w, b, motor_force)
}

/// docs/engine.md "Force-based motor springs" (static exactness) and "Actuator and spring
/// forces": at rest a force-based spring sits exactly at `x = −m g / k`, and its motor impulse
/// / h is exactly the weight it carries, `m g` up.
#[test]
fn force_based_spring_is_exact_statically() {
    let k = 1.0e6;
    let (w, b, f) = hanging_on_spring(k, 4000);
    let z = w.bodies[b].translation().z;
    let weight = 10.0 * 9.81;
    println!(
        "static spring: z {z:.6e} m (−mg/k {:.6e}), force {f:.9} N",
        -weight / k
    );
    assert!((z / (-weight / k) - 1.0).abs() < 1e-9, "z {z}");
    assert!((f / weight - 1.0).abs() < 1e-9, "force {f}");
}

/// A 10 kg body welded (all axes locked) 0.2 m off the anchor to a rotated fixed body, settled
/// under gravity; `multibody`: the body is a multibody link (generic path). Returns the force
/// and torque read on body 2, `−R₁ · frame1.rotation · impulses / h`, the expected torque about
/// the anchor `m g (r × ẑ)`, and the sum of the motors' impulses.
fn welded_reaction(multibody: bool) -> (Vector, Vector, Vector, f64) {
    let (m, g, h) = (10.0, 9.81, 1e-3);
    let mut w = world(h, 1, g);
    // The ground body turned 30° about x, the joint frame a further 45° about z.
    let r_ground = Rotation::from_scaled_axis(Vector::new(std::f64::consts::FRAC_PI_6, 0.0, 0.0));
    let r_frame = Rotation::from_scaled_axis(Vector::new(0.0, 0.0, std::f64::consts::FRAC_PI_4));
    let ground =
        w.insert_body(RigidBodyBuilder::fixed().pose(Pose::from_parts(Vector::ZERO, r_ground)));
    // Body 2's frame = the joint frame, its CoM 0.2 m from the anchor along its x axis.
    let lever = Vector::new(0.2, 0.0, 0.0);
    let r_body = r_ground * r_frame;
    let b = body(&mut w, Pose::from_parts(r_body * lever, r_body), m, 0.5);
    if multibody {
        make_multibody_root(&mut w, b);
    }
    let joint = FixedJointBuilder::new()
        .local_frame1(Pose::from_parts(Vector::ZERO, r_frame))
        .local_frame2(Pose::from_translation(-lever))
        .build();
    let jh = w.insert_impulse_joint(ground, b, joint);
    for _ in 0..200 {
        w.step();
    }
    let j = w.impulse_joints.get(jh).unwrap();
    let basis = *w.bodies[ground].rotation() * j.data.local_frame1.rotation;
    let imp = j.impulses;
    let force = basis * Vector::new(imp[0], imp[1], imp[2]) * (-1.0 / h);
    let torque = basis * Vector::new(imp[3], imp[4], imp[5]) * (-1.0 / h);
    let r = w.bodies[b].translation();
    let motors: f64 = (0..6).map(|k| j.data.motors[k].impulse.abs()).sum();
    (force, torque, r.cross(Vector::Z) * (m * g), motors)
}

/// docs/engine.md "Joint reactions: signs and frames" and "Locked axes and motors": the force
/// on body 2 is `−R₁ · frame1.rotation · impulses[0..3] / h` on both paths (here its weight,
/// up, to 1e-6). Locked angular rows have the Jacobian `½ axis`, so the torque is
/// `−½ R₁ · frame1.rotation · impulses[3..6] / h`: on the generic path (the twin's nut and rail
/// joints) the torque about the anchor, `m g (r × ẑ)` (the impulses read twice it); on the
/// rigid–rigid path the linear rows are orthogonalised against the angular ones, so on a body
/// welded to the ground the angular impulses hold the torque about body 2's CoM (0 here). A
/// weld's motors carry nothing.
#[test]
fn joint_reaction_is_minus_frame1_rotation_times_impulses_over_h() {
    let weight = Vector::new(0.0, 0.0, 10.0 * 9.81);
    for multibody in [true, false] {
        let (force, torque, about_anchor, motors) = welded_reaction(multibody);
        println!(
            "weld, multibody {multibody}: force {force:?} N, torque {torque:?} N·m \
             (about the anchor {about_anchor:?})"
        );
        assert!((force - weight).length() < 1e-6 * weight.z, "{force:?}");
        // Locked angular rows have the Jacobian ½ · axis (the derivative of the relative
        // quaternion's imaginary part), so their impulse / h is twice the torque.
        let expected = if multibody {
            about_anchor * 2.0
        } else {
            Vector::ZERO
        };
        assert!(
            (torque - expected).length() < 1e-6 * weight.z * 0.2,
            "{torque:?}"
        );
        assert_eq!(motors, 0.0, "no motor on a weld");
    }
}

/// docs/engine.md "Substeps: only the last substep's impulses are written back": with 4
/// substeps, a spring's motor impulse is the last substep's, `h_sub (k x + c v)` at the end
/// state (backward Euler: the last substep's force is the end state's), not the step's sum.
#[test]
fn only_the_last_substep_impulse_is_written_back() {
    let (k, c, dt, n) = (4.0e4, 20.0, 1e-3, 4usize);
    let h_sub = dt / n as f64;
    let mut w = world(dt, n, 0.0);
    let ground = w.insert_body(RigidBodyBuilder::fixed());
    let b = body(&mut w, displaced(0, 0.01), 1.0, 1.0);
    let jh = w.insert_impulse_joint(ground, b, single_axis_spring(0, k, c));
    for _ in 0..3 {
        w.step();
    }
    let j = w.impulse_joints.get(jh).unwrap();
    let (x, v) = (w.bodies[b].translation().x, w.bodies[b].linvel().x);
    let last = h_sub * (k * x + c * v);
    let imp = j.data.motors[0].impulse;
    println!("substeps: impulse {imp:.9e}, last substep's {last:.9e} (x {x:.6e}, v {v:.6e})");
    assert!((imp / last - 1.0).abs() < 1e-9, "{imp} vs {last}");
}

/// A fixed root and a child on a multibody joint free about x with a force-based spring
/// `k` (unit inertia), released from `theta0`; returns the world, the child and the joint.
fn multibody_torsion(
    k: f64,
    h: f64,
    theta0: f64,
) -> (PhysicsWorld, RigidBodyHandle, MultibodyJointHandle) {
    let mut w = world(h, 1, 0.0);
    let root = w.insert_body(RigidBodyBuilder::fixed());
    let child = body(&mut w, Pose::IDENTITY, 1.0, 1.0);
    let mut j = single_axis_spring(3, k, 0.0);
    // Target −θ0 at coordinate 0 = released θ0 from the spring's rest.
    j.set_motor(JointAxis::AngX, -theta0, 0.0, k, 0.0);
    let jh = w.insert_multibody_joint(root, child, j).expect("revolute");
    (w, child, jh)
}

/// docs/engine.md "Multibody joints": a multibody joint's motor spring acts on the joint
/// coordinate (the angle) at full stiffness, `sqrt(k/J)` within 1 % (the twin's link springs),
/// and its motor impulse is not written back (0).
#[test]
fn multibody_joint_spring_acts_at_full_stiffness_and_writes_no_impulse() {
    let (k, h) = (1.0e4, 1.0 / 20000.0);
    let (mut w, child, jh) = multibody_torsion(k, h, 0.01);
    let f_hz = k.sqrt() / std::f64::consts::TAU;
    // The spring's extension from its rest (target −θ0): y = angle + θ0, released at +θ0.
    let theta0 = 0.01;
    let mut prev = theta0;
    let mut crossings = Vec::new();
    for n in 1..=((10.5 / f_hz / h) as usize) {
        w.step();
        let (axis, angle) = w.bodies[child].rotation().to_axis_angle();
        let y = axis.x * angle + theta0;
        if prev < 0.0 && y >= 0.0 {
            crossings.push((n as f64 - 1.0 + prev / (prev - y)) * h);
        }
        prev = y;
    }
    let period = (crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as f64;
    println!(
        "multibody torsion spring: {:.4} Hz, sqrt(k/J) {f_hz:.4} Hz",
        1.0 / period
    );
    assert!(((1.0 / period) / f_hz - 1.0).abs() < 0.01);
    let (mb, link) = w.multibody_joints.get(jh).unwrap();
    let imp = mb.link(link).unwrap().joint.data.motors[3].impulse;
    assert_eq!(
        imp, 0.0,
        "multibody motor impulses are now written back: use them"
    );
}

/// docs/engine.md "Multibody joints": rapier gives the free angular DOF of a multibody joint a
/// default joint damping of 0.1 N·m·s/rad (`multibody_joint.rs` `default_damping`; a free
/// root's angular DOFs too), none on a linear DOF: a damper no model file states, which the
/// twin zeroes (`sim::build::zero_default_multibody_damping`). If this fails, rapier changed its default:
/// the twin's zeroing may be dropped.
#[test]
fn multibody_joints_carry_a_default_angular_damping() {
    let mut w = world(1.0 / 20000.0, 1, 0.0);
    let root = w.insert_body(RigidBodyBuilder::fixed());
    let child = body(&mut w, Pose::IDENTITY, 1.0, 1.0);
    let mut j = single_axis_spring(3, 1.0e3, 0.0);
    j.set_motor(JointAxis::AngX, 0.0, 0.0, 1.0e3, 0.0);
    let jh = w.insert_multibody_joint(root, child, j).expect("revolute");
    // The fixed body is the multibody's root, with a provisional free joint until the first
    // step sets its type: its three angular DOFs get the default too, its linear ones none,
    // then the revolute's one.
    let (mb, _) = w.multibody_joints.get(jh).unwrap();
    assert_eq!(
        mb.damping().as_slice(),
        &[0.0, 0.0, 0.0, 0.1, 0.1, 0.1, 0.1]
    );
    let slider = body(&mut w, Pose::IDENTITY, 1.0, 1.0);
    let jl = w
        .insert_multibody_joint(child, slider, single_axis_spring(0, 1.0e3, 0.0))
        .expect("prismatic");
    let (mb, _) = w.multibody_joints.get(jl).unwrap();
    assert_eq!(
        mb.damping().as_slice().last(),
        Some(&0.0),
        "a linear DOF gets none"
    );
}

/// The twin's world carries no damping rapier adds by default: every multibody DOF's joint
/// damping is zero after `Twin::new` (regression: the cardans' and link springs' 0.1 N·m·s/rad
/// doubled the platform modes' damping against the linear model, issue 12).
#[test]
fn regression_the_twin_has_no_default_multibody_damping() {
    let m = crate::common::machine();
    let twin = deltatwin::sim::Twin::new(
        &m,
        &crate::common::full_twin(deltatwin::sim::RigidPayload::block(200.0, 0.5)),
    )
    .unwrap();
    let mut n = 0;
    for mb in twin.world().multibody_joints.multibodies() {
        assert!(mb.damping().iter().all(|&d| d == 0.0), "{:?}", mb.damping());
        n += mb.damping().len();
    }
    assert!(n >= 18, "the multibody has {n} DOFs");
}

/// docs/engine.md "Multibody joints": a multibody joint with two free angular DOFs panics
/// (`todo!()` in `multibody_joint.rs`), which is why each cardan is two revolutes through a
/// cross body. If this fails, rapier supports it: the crosses could become one joint.
#[test]
fn multibody_joint_with_two_free_angular_dofs_panics() {
    let result = std::panic::catch_unwind(|| {
        let mut w = world(1e-3, 1, 9.81);
        let root = w.insert_body(RigidBodyBuilder::fixed());
        let child = body(
            &mut w,
            Pose::from_translation(Vector::new(0.0, 0.0, -0.1)),
            1.0,
            0.01,
        );
        let mut j = GenericJoint::new(JointAxesMask::LIN_AXES | JointAxesMask::ANG_Z);
        j.set_local_anchor2(Vector::new(0.0, 0.0, 0.1));
        w.insert_multibody_joint(root, child, j).expect("cardan");
        for _ in 0..10 {
            w.step();
        }
    });
    assert!(
        result.is_err(),
        "a two-DOF angular multibody joint now works"
    );
}

/// A multibody double pendulum (revolutes about y, 0.3 m links) released from 0.5 rad, stepped
/// `steps` steps of `dt_s` with `substeps`; returns both links' positions.
fn double_pendulum(dt_s: f64, substeps: usize, steps: usize) -> [Vector; 2] {
    let mut w = world(dt_s, substeps, 9.81);
    let root = w.insert_body(RigidBodyBuilder::fixed());
    let l = 0.3;
    let a = body(
        &mut w,
        Pose::from_translation(Vector::new(l, 0.0, 0.0)),
        1.0,
        0.01,
    );
    let b = body(
        &mut w,
        Pose::from_translation(Vector::new(2.0 * l, 0.0, 0.0)),
        0.5,
        0.01,
    );
    let revolute = |anchor1: Vector, anchor2: Vector| {
        let mut j = GenericJoint::new(JointAxesMask::LOCKED_REVOLUTE_AXES);
        j.set_local_axis1(Vector::Y);
        j.set_local_axis2(Vector::Y);
        j.set_local_anchor1(anchor1);
        j.set_local_anchor2(anchor2);
        j
    };
    w.insert_multibody_joint(root, a, revolute(Vector::ZERO, Vector::new(-l, 0.0, 0.0)))
        .expect("joint");
    w.insert_multibody_joint(a, b, revolute(Vector::ZERO, Vector::new(-l, 0.0, 0.0)))
        .expect("joint");
    for _ in 0..steps {
        w.step();
    }
    [w.bodies[a].translation(), w.bodies[b].translation()]
}

/// docs/engine.md "Multibody mass matrix": the multibody's mass matrix (and its dynamics) is
/// rebuilt in every substep, so 4 substeps of one step are 4 steps of a quarter: a swinging
/// double pendulum agrees to 1e-9 m after 0.2 s (a once-per-step matrix would be off by O(h)).
#[test]
fn multibody_mass_matrix_is_rebuilt_every_substep() {
    let substepped = double_pendulum(1e-3, 4, 200);
    let stepped = double_pendulum(2.5e-4, 1, 800);
    let d = (substepped[1] - stepped[1]).length();
    println!("double pendulum, 4 substeps vs 4 steps: tip differs by {d:.3e} m");
    assert!(d < 1e-9, "{substepped:?} vs {stepped:?}");
}

/// docs/engine.md "Determinism": two identical worlds (a multibody with an impulse-joint spring
/// to the ground) stepped 2000 times give bit-identical poses.
#[test]
fn identical_worlds_step_bit_identically() {
    let run = || {
        let mut w = world(1.0 / 16000.0, 1, 9.81);
        let ground = w.insert_body(RigidBodyBuilder::fixed());
        let b = body(&mut w, displaced(3, 0.02), 2.0, 0.1);
        make_multibody_root(&mut w, b);
        let spring = Bushing {
            stiffness: [1e5, 1e5, 1e5, 1e3, 1e3, 1e3],
            damping: [10.0, 10.0, 10.0, 0.1, 0.1, 0.1],
        };
        w.insert_impulse_joint(ground, b, spring.joint(Vector::ZERO, Vector::ZERO));
        for _ in 0..2000 {
            w.step();
        }
        let p = *w.bodies[b].position();
        [
            p.translation.x,
            p.translation.y,
            p.translation.z,
            p.rotation.x,
            p.rotation.y,
            p.rotation.z,
            p.rotation.w,
        ]
        .map(f64::to_bits)
    };
    assert_eq!(run(), run());
}

/// docs/engine.md "Multibody joints": a multibody joint is inserted at coordinate 0, the child
/// moved to `parent · frame1 · frame2⁻¹` whatever pose it had (the twin chooses the frames so
/// that coordinate 0 is home).
#[test]
fn multibody_joints_are_inserted_at_coordinate_zero() {
    let mut w = world(1e-3, 1, 0.0);
    let root = w.insert_body(RigidBodyBuilder::fixed());
    let wrong = Pose::from_parts(
        Vector::new(0.3, -0.2, 0.1),
        Rotation::from_scaled_axis(Vector::new(0.0, 0.4, 0.0)),
    );
    let child = body(&mut w, wrong, 1.0, 0.01);
    let mut j = GenericJoint::new(JointAxesMask::LOCKED_REVOLUTE_AXES);
    j.set_local_axis1(Vector::Y);
    j.set_local_axis2(Vector::Y);
    j.set_local_anchor1(Vector::new(0.0, 0.0, -0.5));
    w.insert_multibody_joint(root, child, j).expect("joint");
    w.step();
    let p = w.bodies[child].translation();
    println!("child after insertion: {p:?}");
    assert!((p - Vector::new(0.0, 0.0, -0.5)).length() < 1e-12, "{p:?}");
}

/// docs/engine.md "Multibody joints": after a step, a multibody link's rigid-body velocity is
/// the one at the start of the last substep (rapier copies the multibody's velocities into its
/// bodies before each substep's solve, not after the last): one step late. A free-falling
/// multibody root reads `−g (n − 1) h` after `n` steps, a plain body `−g n h`.
#[test]
fn multibody_link_velocities_are_one_substep_late() {
    let (g, h, n) = (9.81, 1e-3, 10);
    let mut w = world(h, 1, g);
    let plain = body(&mut w, Pose::IDENTITY, 1.0, 1.0);
    let link = body(
        &mut w,
        Pose::from_translation(Vector::new(1.0, 0.0, 0.0)),
        1.0,
        1.0,
    );
    make_multibody_root(&mut w, link);
    for _ in 0..n {
        w.step();
    }
    let v_plain = w.bodies[plain].linvel().z;
    let v_link = w.bodies[link].linvel().z;
    let z_link = w.bodies[link].translation().z;
    let z_plain = w.bodies[plain].translation().z;
    println!(
        "after {n} steps: plain v {v_plain:.6} z {z_plain:.9}, link v {v_link:.6} z {z_link:.9}"
    );
    assert!(
        (v_plain + g * n as f64 * h).abs() < 1e-12,
        "plain {v_plain}"
    );
    assert!(
        (v_link + g * (n - 1) as f64 * h).abs() < 1e-12,
        "link {v_link}"
    );
    assert!((z_link - z_plain).abs() < 1e-12, "positions agree");
}

/// docs/engine.md "Locked axes and motors": on the generic path a motor on a locked axis is
/// not dropped (as the rigid path does) but emitted as a second row, which overruns the rows
/// rapier allocated and panics ("Matrix slicing out of bounds"). The twin never sets one.
#[test]
fn generic_path_motor_on_a_locked_axis_panics() {
    let result = std::panic::catch_unwind(|| {
        let mut w = world(H, 1, 0.0);
        let ground = w.insert_body(RigidBodyBuilder::fixed());
        let b = body(&mut w, displaced(0, 0.01), 1.0, 1.0);
        make_multibody_root(&mut w, b);
        let mut j = single_axis_spring(0, K, C);
        j.set_motor(JointAxis::LinY, 0.0, 0.0, K, C);
        j.set_motor_model(JointAxis::LinY, MotorModel::ForceBased);
        w.insert_impulse_joint(ground, b, j);
        w.step();
    });
    assert!(
        result.is_err(),
        "rapier now accepts a motor on a locked generic axis"
    );
}

/// docs/engine.md "User forces and joint axes": a user force's moment stays after
/// `reset_forces` (only `reset_torques` clears it), and a joint's `local_axis1()` is the frame
/// applied to X as a point, anchor included.
#[test]
fn reset_forces_keeps_the_moment_of_an_off_centre_force() {
    let mut w = world(1.0e-3, 1, 0.0);
    let b = body(&mut w, Pose::IDENTITY, 1.0, 1.0);
    let rb = &mut w.bodies[b];
    rb.add_force_at_point(
        Vector::new(0.0, 0.0, -100.0),
        Vector::new(0.1, 0.0, 0.0),
        true,
    );
    rb.reset_forces(false);
    assert_eq!(rb.user_force(), Vector::ZERO);
    // (0.1, 0, 0) × (0, 0, −100) = (0, 10, 0): still there.
    assert!(
        (rb.user_torque().y - 10.0).abs() < 1e-12,
        "{:?}",
        rb.user_torque()
    );
    rb.reset_torques(false);
    assert_eq!(rb.user_torque(), Vector::ZERO);
}

#[test]
fn generic_joint_local_axis1_adds_the_anchor() {
    let mut j = GenericJoint::new(JointAxesMask::LOCKED_REVOLUTE_AXES);
    j.set_local_axis1(Vector::Y);
    j.set_local_anchor1(Vector::new(0.0, 0.0, 0.5));
    // The axis is +y; `local_axis1()` returns y + the anchor.
    assert!((j.local_frame1.rotation * Vector::X - Vector::Y).length() < 1e-15);
    let a = j.local_axis1();
    assert!((a - Vector::new(0.0, 1.0, 0.5)).length() < 1e-15, "{a:?}");
}

/// docs/engine.md "Force-based motor springs", the first-order error left after compensation:
/// the implicit spring's stiffness acts at `x⁺` (backward Euler; its `k h` taken out by the
/// compensated law) but its damping at `v⁺`, the velocity over the step, half a step ahead of
/// the acceleration the step realises. The recurrence is
/// `m (x_n − 2x_{n−1} + x_{n−2})/h² = −k x_{n−1} − c (x_n − x_{n−1})/h`, whose damped frequency
/// is low by ≈ ζ ω h / 2: a heavily damped mode's frequency depends on the step to first order
/// (what is left of `deltatwin bench step`'s error, README "The runner's step"). A 93 Hz, ζ 0.3
/// oscillator under the compensated law: the measured frequency at 1/8192 s against 1/65536 s
/// within 10 % of the recurrence's pole ratio (−0.80 %).
#[test]
fn compensated_damper_leads_by_half_a_step_and_lowers_a_damped_frequency() {
    let (m, f_hz, zeta) = (1.0, 93.0, 0.3);
    let w = std::f64::consts::TAU * f_hz;
    let (k, c) = (m * w * w, 2.0 * zeta * m * w);
    let b = Bushing {
        stiffness: [k, 0.0, 0.0, 0.0, 0.0, 0.0],
        damping: [c, 0.0, 0.0, 0.0, 0.0, 0.0],
    };
    // The damped frequency of the recurrence's pole, Hz.
    let pole_hz = |h: f64| {
        let (a2, a1, a0) = (
            m / (h * h) + c / h,
            k - 2.0 * m / (h * h) - c / h,
            m / (h * h),
        );
        let disc = a1 * a1 - 4.0 * a2 * a0;
        assert!(disc < 0.0);
        let (re, im) = (-a1 / (2.0 * a2), (-disc).sqrt() / (2.0 * a2));
        im.atan2(re) / (std::f64::consts::TAU * h)
    };
    let measured = |h: f64| {
        let solver = SolverSettings {
            dt_s: h,
            pgs_iterations: 4,
            numerical_damping: deltatwin::sim::NumericalDamping::Compensated,
            ..SolverSettings::default()
        };
        free_vibration(&b, 0, m, 1.0, 1e-3, &solver, 4)
            .unwrap()
            .measured_hz
    };
    let (h1, h0) = (1.0 / 8192.0, 1.0 / 65536.0);
    let predicted = pole_hz(h1) / pole_hz(h0) - 1.0;
    let got = measured(h1) / measured(h0) - 1.0;
    println!(
        "93 Hz, ζ 0.3, compensated: frequency at 1/8192 s vs 1/65536 s {:+.3} % (recurrence {:+.3} %, ζωΔh/2 {:+.3} %)",
        100.0 * got,
        100.0 * predicted,
        -100.0 * zeta * w * (h1 - h0) / 2.0
    );
    assert!((got / predicted - 1.0).abs() < 0.1, "{got} vs {predicted}");
}

/// docs/engine.md "The damper leads by half a step", its remedy: half the damping in the
/// implicit row (compensated: rapier gets `c/2 − k h`), half an explicit force `−(c/2) v` from
/// the step's start velocity (`sim::bushing::ExplicitDamper`, the rubber feet under
/// `NumericalDamping::Centred`) make the damper the central difference of the two velocities:
/// the recurrence `m (x_n − 2x_{n−1} + x_{n−2})/h² = −k x_{n−1} − (c/2)(x_n − x_{n−2})/h`,
/// second order. The 93 Hz, ζ 0.3 oscillator of the test above: its discrete pole, fitted from
/// the free response, is the recurrence's to 1e-6, and its damped frequency at 1/8192 s is
/// within 0.1 % of the continuous one (the compensated law: −0.80 %).
#[test]
fn a_centred_damper_is_second_order_in_the_step() {
    use deltatwin::sim::bushing::ExplicitDamper;
    let (m, f_hz, zeta) = (1.0, 93.0, 0.3);
    let w = std::f64::consts::TAU * f_hz;
    let (k, c) = (m * w * w, 2.0 * zeta * m * w);
    let h = 1.0 / 8192.0;
    let mut world = world(h, 1, 0.0);
    let ground = world.insert_body(RigidBodyBuilder::fixed());
    let body_h = body(&mut world, displaced(0, 1e-3), m, 1.0);
    let joint =
        world.insert_impulse_joint(ground, body_h, single_axis_spring(0, k, 0.5 * c - k * h));
    let damper = ExplicitDamper {
        joint,
        point_in_body_m: Vector::ZERO,
        damping_nspm: [0.5 * c, 0.0, 0.0],
    };
    let mut x = Vec::new();
    for _ in 0..60 {
        let b = &mut world.bodies[body_h];
        let (force, point) = damper.force_on(b);
        b.reset_forces(false);
        b.add_force_at_point(force, point, true);
        world.step();
        x.push(world.bodies[body_h].translation().x);
    }
    // The free response's own recurrence x_n = p x_{n−1} + q x_{n−2}, from two of its equations
    // (exact for a linear scheme).
    let det = x[1] * x[1] - x[0] * x[2];
    let p = (x[2] * x[1] - x[0] * x[3]) / det;
    let q = (x[1] * x[3] - x[2] * x[2]) / det;
    let pole_hz = |p: f64, q: f64| {
        let disc = p * p + 4.0 * q;
        assert!(disc < 0.0, "an oscillating pole");
        (-disc).sqrt().atan2(p) / (std::f64::consts::TAU * h)
    };
    let fitted = pole_hz(p, q);
    // The centred recurrence: (m/h² + c/2h) x_n = (2m/h² − k) x_{n−1} − (m/h² − c/2h) x_{n−2}.
    let a2 = m / (h * h) + c / (2.0 * h);
    let predicted = pole_hz(
        (2.0 * m / (h * h) - k) / a2,
        -(m / (h * h) - c / (2.0 * h)) / a2,
    );
    let continuous = f_hz * (1.0 - zeta * zeta).sqrt();
    // A later stretch of the response obeys the same recurrence.
    let residual = (x[40] - p * x[39] - q * x[38]).abs() / x[38].abs().max(x[39].abs());
    println!(
        "93 Hz, ζ 0.3, centred at 1/8192 s: pole {fitted:.4} Hz (recurrence {predicted:.4}, continuous {continuous:.4}: {:+.4} %), residual {residual:.1e}",
        100.0 * (fitted / continuous - 1.0)
    );
    assert!(
        (fitted / predicted - 1.0).abs() < 1e-6,
        "{fitted} vs {predicted}"
    );
    assert!(
        (fitted / continuous - 1.0).abs() < 1e-3,
        "{fitted} vs {continuous}"
    );
    assert!(residual < 1e-6, "{residual}");
}

/// docs/engine.md "An inerter from a velocity motor": a force-based motor with the damping
/// `c + b/h` and the target velocity `(v_t (h k + c) + v₀ b/h) / (h k + c + b/h)` (`v₀` the
/// relative velocity at the step's start) acts as the spring `(k, c)` towards `(p, v_t)` plus an
/// inerter `b`: a 1 kg body on a 1e5 N/m spring with `b` = 9 kg oscillates at
/// `√(k / (m + b))` (15.9 Hz; the scheme's own error (ωh)²/12 and the damping's shift are
/// below 1e-4 at h = 1e-4 s), not at `√(k/m)` (50.3 Hz); and one step of it is the law
/// `f = k (p − x) − (h k + c)(v⁺ − v_t) − b (v⁺ − v₀)/h` to 1e-9. The servo loop's joint carries
/// the rotor's inertia this way (`build::drive::insert_servo_loop`, `Twin::set_servo_motor`).
#[test]
fn a_velocity_motor_towards_the_start_velocity_is_an_inerter() {
    // c = 0 for the oscillation (its frequency is then the inertia's alone); the one-step law
    // is checked with a damping too.
    let (k, b, m, h) = (1.0e5, 9.0, 1.0, 1.0e-4);
    let merged = |joint: &mut GenericJoint, c: f64, p: f64, v_t: f64, v0: f64| {
        let (gain, b_per_h) = (h * k + c, b / h);
        joint.set_motor(
            JointAxis::LinX,
            p,
            (gain * v_t + b_per_h * v0) / (gain + b_per_h),
            k,
            c + b_per_h,
        );
    };
    // One step from x0 at v0 towards (p, v_t): the law.
    let (x0, v0, p, v_t, c) = (0.002, 0.05, 0.001, -0.02, 300.0);
    let mut w = world(h, 1, 0.0);
    let ground = w.insert_body(RigidBodyBuilder::fixed());
    let body_h = body(&mut w, displaced(0, x0), m, 1.0);
    w.bodies[body_h].set_linvel(Vector::new(v0, 0.0, 0.0), true);
    let mut joint = single_axis_spring(0, k, c);
    merged(&mut joint, c, p, v_t, v0);
    let jh = w.insert_impulse_joint(ground, body_h, joint);
    w.step();
    let f = -w.impulse_joints.get(jh).unwrap().data.motors[0].impulse / h;
    let v1 = w.bodies[body_h].linvel().x;
    let law = k * (p + h * v_t - (x0 + h * v1)) + c * (v_t - v1) - b * (v1 - v0) / h;
    println!("inerter step: f {f:.9} N, law {law:.9} N");
    assert!((f / law - 1.0).abs() < 1e-9, "{f} vs {law}");
    // Free oscillation: the period from the upward zero crossings over 10 periods.
    let mut w = world(h, 1, 0.0);
    let ground = w.insert_body(RigidBodyBuilder::fixed());
    let body_h = body(&mut w, displaced(0, 1e-3), m, 1.0);
    let jh = w.insert_impulse_joint(ground, body_h, single_axis_spring(0, k, 0.0));
    let (mut crossings, mut prev) = (Vec::new(), 1e-3);
    for n in 1..=(0.7 / h) as usize {
        let v0 = w.bodies[body_h].linvel().x;
        merged(
            &mut w.impulse_joints.get_mut(jh, false).unwrap().data,
            0.0,
            0.0,
            0.0,
            v0,
        );
        w.step();
        let x = w.bodies[body_h].translation().x;
        if prev < 0.0 && x >= 0.0 {
            crossings.push((n as f64 - x / (x - prev)) * h);
        }
        prev = x;
    }
    let periods = (crossings.len() - 1) as f64;
    let f_hz = periods / (crossings[crossings.len() - 1] - crossings[0]);
    let expected = (k / (m + b)).sqrt() / std::f64::consts::TAU;
    println!(
        "inerter oscillation: {f_hz:.5} Hz against √(k/(m+b)) {expected:.5} Hz (√(k/m) {:.3} Hz)",
        (k / m).sqrt() / std::f64::consts::TAU
    );
    assert!((f_hz / expected - 1.0).abs() < 1e-3, "{f_hz} vs {expected}");
}
