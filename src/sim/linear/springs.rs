//! The linear model's springs that are no joint of the rapier world: the pre-sliding friction
//! elements (the outer cardan axes' and the nuts' Dahl elements, explicit forces in the twin) as
//! their tangent springs σ0, with the cardans' LuGre micro-damping σ1 when the law has it
//! ([`super::CardanFriction::PreSliding`]), and each nut's servo loop
//! as a spring-damper base → nut with the set-point as input ([`super::DriveModel::Servo`]).
//!
//! May use rapier (the world the axes are read from), [`crate::linear`] (the spring type) and
//! the twin's friction and servo parameters ([`super::super::friction`],
//! [`super::super::ServoParams`]).

use super::read::BodyMap;
use crate::linear::{Integrator, JointFrame, Spring, SpringInput, Structure};
use nalgebra::{Matrix3, Vector3};
use rapier3d_f64::prelude::PhysicsWorld;

/// A spring of elements the twin applies as explicit forces (no implicit-integration damping
/// to add back, no input, no inertance): per joint axis `stiffness` and `damping` in `frame`.
fn explicit_element(
    name: String,
    (body1, body2): (Option<usize>, Option<usize>),
    frame: JointFrame,
    stiffness: [f64; 6],
    damping: [f64; 6],
) -> Spring {
    Spring {
        name,
        body1,
        body2,
        frame,
        stiffness,
        damping,
        numerical_stiffness: [0.0; 6],
        input: None,
        input_inertia_kg: 0.0,
        inertance: [0.0; 6],
        reroute_body1: None,
    }
}

/// A pre-sliding friction element as its tangent spring about its axis (see
/// [`CardanFriction::PreSliding`]). The twin applies it as an explicit torque: no implicit
/// integration damping.
pub(super) fn presliding_spring(
    n: usize,
    axis: &super::super::friction::PreSlidingAxis,
    world: &PhysicsWorld,
    map: &BodyMap,
) -> Spring {
    let mut stiffness = [0.0; 6];
    stiffness[3] = axis.dahl.stiffness();
    // LuGre's micro-damping: within the pre-sliding range the deflection rate is the axis's.
    let mut damping = [0.0; 6];
    damping[3] = axis.micro_damping_nms;
    explicit_element(
        format!("cardan {n}"),
        (map.index(axis.body1), map.index(axis.body2)),
        axis_frame(axis.axis_world(world), axis.anchor_home_m),
        stiffness,
        damping,
    )
}

/// A centred outer axis's explicit damper half as a damping-only spring about its axis (see
/// `NumericalDamping::Centred`): the twin applies it as an explicit torque pair, so no
/// implicit-integration damping.
pub(super) fn axis_damper_spring(
    n: usize,
    d: &super::super::bushing::ExplicitAxisDamper,
    world: &PhysicsWorld,
    map: &BodyMap,
) -> Spring {
    let r = *world.bodies[d.body1].rotation();
    let axis = super::super::convert::to_na_vec(
        r * super::super::convert::to_rapier_vec(&d.axis_in_body1),
    );
    let mut damping = [0.0; 6];
    damping[3] = d.damping_nms;
    explicit_element(
        format!("cardan damper {n}"),
        (map.index(d.body1), map.index(d.body2)),
        axis_frame(axis, d.anchor_home_m),
        [0.0; 6],
        damping,
    )
}

/// Any orthonormal joint frame at `anchor_m` whose x is `axis` (only its x rotation carries
/// the element).
fn axis_frame(axis: Vector3<f64>, anchor_m: Vector3<f64>) -> JointFrame {
    let a = axis.normalize();
    let helper = if a.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let b = a.cross(&helper).normalize();
    let c = a.cross(&b);
    JointFrame {
        anchor_m,
        axes: Matrix3::from_columns(&[a, b, c]),
    }
}

/// A spring-damper `k`, `c` along world z between `body1` and `body2` at `anchor_m`, an explicit
/// force in the twin (no implicit-integration damping), without input.
fn axial_z_spring(
    name: String,
    anchor_m: Vector3<f64>,
    body1: Option<usize>,
    body2: Option<usize>,
    k_n_per_m: f64,
    c_ns_per_m: f64,
) -> Spring {
    let mut stiffness = [0.0; 6];
    let mut damping = [0.0; 6];
    stiffness[2] = k_n_per_m;
    damping[2] = c_ns_per_m;
    let frame = JointFrame {
        anchor_m,
        axes: Matrix3::identity(),
    };
    explicit_element(name, (body1, body2), frame, stiffness, damping)
}

/// Nut `i`'s pre-sliding friction as its tangent spring `σ0` base → nut along z (see
/// [`CardanFriction::PreSliding`]).
pub(super) fn nut_presliding_spring(
    i: usize,
    anchor_m: Vector3<f64>,
    base: Option<usize>,
    nut: Option<usize>,
    stiffness_n_per_m: f64,
) -> Spring {
    let name = format!("nut friction {}", i + 1);
    axial_z_spring(name, anchor_m, base, nut, stiffness_n_per_m, 0.0)
}

/// The servo of nut `i` (between the model's `base` and `nut` bodies) as a spring-damper
/// base → nut along z with the set-point as input (see [`DriveModel::Servo`]), with the rotor's
/// inerter `rotor_kg` beside it (`build::drive::insert_servo_loop`); the reflected mass
/// `reflected_kg` (the nut body's and the inerter's together) scales the loop's gains and the
/// acceleration feedforward.
/// The twin's loop is a motor spring (`build::drive::insert_servo_loop`): its damping is
/// stored under the solver's numerical-damping law and its numerical part `k h` added by the
/// model's switch, as for every other motor spring. The viscous friction is on the nut's
/// velocity relative to the base like the loop's damping, so it is lumped with it (the twin
/// does not feed it forward: the input's damping is high by `c_visc / (m Kv)` ≈ 5e-4).
pub(super) fn servo_spring(
    i: usize,
    anchor_m: Vector3<f64>,
    (reflected_kg, rotor_kg): (f64, f64),
    (base, nut_index): (Option<usize>, Option<usize>),
    sp: &super::super::ServoParams,
    solver: &super::super::SolverSettings,
) -> Spring {
    let (k, c_loop) = sp.loop_spring(reflected_kg);
    let name = format!("servo {}", i + 1);
    let mut numerical_stiffness = [0.0; 6];
    let (k, c) = match digital_loop_delay_s(sp) {
        // The digital cascade (`sim::twin::DigitalLoop`): an explicit force, no numerical
        // part; its lag as [`digital_loop_integrator`]'s Padé(1,1) delay, whose direct part
        // is this spring: stiffness `4c/τ − k`, damping `−c`.
        Some(tau) => (4.0 * c_loop / tau - k, -c_loop + sp.viscous_friction_nspm),
        None => {
            numerical_stiffness[2] = k;
            let c = super::super::scheme_damping(k, c_loop, solver) + sp.viscous_friction_nspm;
            (k, c)
        }
    };
    Spring {
        numerical_stiffness,
        input: Some(SpringInput {
            index: i,
            direction: Vector3::z(),
        }),
        input_inertia_kg: reflected_kg,
        inertance: [0.0, 0.0, rotor_kg, 0.0, 0.0, 0.0],
        ..axial_z_spring(name, anchor_m, base, nut_index, k, c)
    }
}

/// The digital cascade's lag `τ = 1.5 T` (a zero-order hold and one period of computation,
/// `sim::twin::DigitalLoop`), s; `None` for a continuous cascade.
pub(super) fn digital_loop_delay_s(sp: &super::super::ServoParams) -> Option<f64> {
    (sp.controller_rate_hz > 0.0).then(|| 1.5 / sp.controller_rate_hz)
}

/// The digital cascade's lag on servo spring `spring` as a Padé(1,1) delay `D(s) = (1 −
/// sτ/2)/(1 + sτ/2)` of the whole loop force `k δ + c δ̇ + g y` (`δ` the spring's deformation,
/// `y = ∫δ` the PI loop's integral): `D = −1 + 2/(1 + sτ/2)` splits it into the direct part
/// in the spring (stiffness `4c/τ − k`, damping `−c`: [`servo_spring`]), the PI integral's
/// force `−g y` unchanged, and this leaky integrator `ẏ₂ = δ − (2/τ) y₂` with the force
/// `−2γ y₂`, `γ = (2/τ)(k − 2c/τ − gτ/2)`. Exact for the Padé form, whose phase is within
/// 0.1° of the pure delay's to 100 Hz at 4 kHz. The acceleration feedforward is not delayed
/// (as in the twin).
pub(super) fn digital_loop_integrator(
    s: &Structure,
    spring: usize,
    i: usize,
    (sp, reflected_kg): (&super::super::ServoParams, f64),
) -> Option<Result<crate::linear::Integrator, crate::linear::LinearError>> {
    let tau = digital_loop_delay_s(sp)?;
    let (k, c) = sp.loop_spring(reflected_kg);
    let g = sp.integral_gain(reflected_kg).unwrap_or(0.0);
    let gamma = 2.0 / tau * (k - 2.0 * c / tau - 0.5 * g * tau);
    let name = format!("servo {} controller lag", i + 1);
    Some(
        s.spring_axis_integrator(name, spring, 2, 2.0 * gamma)
            .map(|integ| crate::linear::Integrator {
                leak_per_s: 2.0 / tau,
                ..integ
            }),
    )
}

/// Hysteretic foot `k` (an explicit force in the twin, `sim::hysteretic`) as a spring ground →
/// base at its point, world axes, of its instantaneous stiffness `k∞ + Σ k_b` and no damping (the
/// branches are [`feet_branch_integrators`]; no numerical damping: the twin's force is explicit).
pub(super) fn hysteretic_foot_spring(
    k: usize,
    base: Option<usize>,
    foot: &crate::sim::hysteretic::MaxwellFoot,
) -> Spring {
    let a = foot.anchor_m;
    let frame = JointFrame {
        anchor_m: Vector3::new(a.x, a.y, a.z),
        axes: Matrix3::identity(),
    };
    let [kx, ky, kz] = foot.spring_npm;
    let stiffness = [kx, ky, kz, 0.0, 0.0, 0.0];
    explicit_element(
        format!("foot {}", k + 1),
        (None, base),
        frame,
        stiffness,
        [0.0; 6],
    )
}

/// The hysteretic feet's Maxwell branches as leaky integrators: for branch `b` (relaxation
/// `λ = 1/τ_b`, the same for every foot) six states `ŷ` on the base's six coordinates,
/// `dŷ/dt = q_base − λ ŷ`, and the force `λ K_b ŷ` with `K_b = Σ_feet Tᵀ diag(k_b) T` (the
/// branch's springs through each foot's rows `T`, ground → base). Why six and not one per foot
/// and axis: every foot's deformation is `T q_base` and every branch shares `λ`, so the 21
/// per-foot states are `T ŷ` exactly (same linear equation, same zero start); the twin steps
/// them per foot (`sim::hysteretic`), the linear model keeps 6 per branch (18 for three) instead
/// of 63. A foot's branch as a leaky integrator: `y = x_b / λ` (`x_b` the damper's
/// displacement), force `−k_b (d − λ y)`, its `−k_b d` in the foot's spring (`k∞ + Σ k_b`,
/// [`hysteretic_foot_spring`]).
pub(super) fn feet_branch_integrators(
    s: &Structure,
    base: Option<usize>,
    feet: &[(usize, &crate::sim::hysteretic::MaxwellFoot)],
) -> Vec<Integrator> {
    let (Some(base), Some((_, first))) = (base, feet.first()) else {
        return Vec::new();
    };
    let n = s.dof();
    (0..first.branches.len())
        .flat_map(|b| {
            let lambda = 1.0 / first.branches[b].relaxation_time_s;
            let mut k_b = nalgebra::DMatrix::zeros(n, n);
            for (spring, foot) in feet {
                let sp = &s.springs[*spring];
                let t = s
                    .relative_rows(sp.body1, sp.body2, &sp.frame)
                    .rows(0, 3)
                    .into_owned();
                // Per axis of the foot's spring, whose frame is the world's, as the twin's
                // branches act along.
                let k = nalgebra::DMatrix::from_diagonal(&nalgebra::DVector::from_row_slice(
                    &foot.branches[b].stiffness_npm,
                ));
                k_b += t.transpose() * k * &t;
            }
            (0..6)
                .map(move |j| {
                    let col = 6 * base + j;
                    let mut deformation_row = vec![0.0; n];
                    deformation_row[col] = 1.0;
                    Integrator {
                        name: format!("feet branch {} state {}", b + 1, j + 1),
                        deformation_row,
                        input_row: vec![0.0; s.input_count],
                        force: k_b.column(col).iter().map(|v| lambda * v).collect(),
                        leak_per_s: lambda,
                        output: None,
                    }
                })
                .collect::<Vec<_>>()
        })
        .collect()
}
