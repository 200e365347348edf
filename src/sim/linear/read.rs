//! Reading the twin's rapier world into the linear model's parts: every dynamic body but the
//! nuts (its additional mass properties, pose, CoM, as a [`crate::linear::Body`]), and each
//! joint split into its ideal constraint (locked axes) and its spring (force-based motors,
//! through the law rapier applies: on the generic solver path an angular motor acts with k/2
//! and the damping c + k h; see [`super`]).
//!
//! May use rapier (only `sim` does) and [`crate::linear`] (the structure's types).

use super::super::SimError;
use crate::linear::{Body, Constraint, JointFrame, Reroute, Spring, SpringInput, Structure};
use nalgebra::{Matrix3, Vector3};
use rapier3d_f64::dynamics::RigidBodyAdditionalMassProps;
use rapier3d_f64::math::{Pose, Vector};
use rapier3d_f64::prelude::{GenericJoint, MotorModel, PhysicsWorld, RigidBodyHandle};

pub(super) fn v_na(v: Vector) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

/// World rotation matrix of a pose (columns = the pose's axes).
fn axes_of(p: &Pose) -> Matrix3<f64> {
    let c = |v: Vector| Vector3::new(v.x, v.y, v.z);
    let r = p.rotation;
    Matrix3::from_columns(&[c(r * Vector::X), c(r * Vector::Y), c(r * Vector::Z)])
}

/// The bodies of the linear model: every dynamic rapier body but the nuts.
pub(super) struct BodyMap {
    pub(super) handles: Vec<RigidBodyHandle>,
    pub(super) bodies: Vec<Body>,
}

impl BodyMap {
    pub(super) fn index(&self, h: RigidBodyHandle) -> Option<usize> {
        self.handles.iter().position(|&x| x == h)
    }
}

pub(super) fn read_bodies(
    world: &PhysicsWorld,
    skip: &[RigidBodyHandle],
    platform: RigidBodyHandle,
    base: RigidBodyHandle,
) -> Result<BodyMap, SimError> {
    let mut map = BodyMap {
        handles: Vec::new(),
        bodies: Vec::new(),
    };
    for (h, rb) in world.bodies.iter() {
        if !rb.is_dynamic() || skip.contains(&h) {
            continue;
        }
        let mp = match rb.mass_properties().additional_local_mprops.as_deref() {
            Some(RigidBodyAdditionalMassProps::MassProps(mp)) => *mp,
            _ => {
                return Err(SimError::NoMassProperties {
                    body: format!("{:?}", h),
                });
            }
        };
        let pose = rb.position();
        let r = axes_of(pose);
        let i_local = mp.reconstruct_inertia_matrix();
        let i_local = Matrix3::from_columns(&[
            v_na(i_local.x_axis),
            v_na(i_local.y_axis),
            v_na(i_local.z_axis),
        ]);
        let name = if h == platform {
            "platform".to_string()
        } else if h == base {
            "base".to_string()
        } else {
            format!("body {}", map.bodies.len())
        };
        map.handles.push(h);
        map.bodies.push(Body {
            name,
            mass_kg: mp.mass(),
            com_m: v_na(*pose * mp.local_com),
            inertia_kgm2: r * i_local * r.transpose(),
        });
    }
    Ok(map)
}

/// Where rapier applies a joint's force on both bodies (`JointConstraintHelper::new`,
/// `joint_constraint_helper.rs`): frame 2's origin, with its components along frame 1's locked
/// linear axes taken from frame 1 ("snapping free axes to the second frame's center"). At home
/// the two frames coincide; at a pose a carriage that slid up its rail (a free axis) carries
/// the rail's forces at its own height, not at the rail frame's home height (the lever of the
/// rail's lateral springs about the carriage: 1.4 % of the platform's lateral compliance at a
/// workspace corner when the model took frame 1's origin).
fn force_point(f1: &Pose, f2: &Pose, locked: &[bool; 6]) -> Vector3<f64> {
    let (o1, o2) = (v_na(f1.translation), v_na(f2.translation));
    let axes = axes_of(f1);
    let mut p = o2;
    for (i, _) in locked[..3].iter().enumerate().filter(|(_, l)| **l) {
        let a = axes.column(i);
        p -= a * (o2 - o1).dot(&a);
    }
    p
}

/// Split a rapier joint into its constraint (locked axes) and its spring (motors).
#[allow(clippy::too_many_arguments)]
pub(super) fn add_joint(
    out: &mut Structure,
    name: String,
    data: &GenericJoint,
    poses: (&Pose, &Pose),
    b1: Option<usize>,
    b2: Option<usize>,
    generic_path_substep_s: Option<f64>,
    input: Option<SpringInput>,
    reroute_body1: Option<Reroute>,
) {
    let f1 = *poses.0 * data.local_frame1;
    let f2 = *poses.1 * data.local_frame2;
    let bits = data.locked_axes.bits();
    let locked: [bool; 6] = std::array::from_fn(|a| bits & (1 << a) != 0);
    let frame = JointFrame {
        anchor_m: force_point(&f1, &f2, &locked),
        axes: axes_of(&f1),
    };
    if locked.iter().any(|&l| l) {
        out.constraints.push(Constraint {
            name: name.clone(),
            body1: b1,
            body2: b2,
            frame,
            locked,
        });
    }
    let motor_bits = data.motor_axes.bits();
    let mut stiffness = [0.0; 6];
    let mut damping = [0.0; 6];
    let mut numerical = [0.0; 6];
    for a in 0..6 {
        let m = &data.motors[a];
        if locked[a] || motor_bits & (1 << a) == 0 || m.model != MotorModel::ForceBased {
            continue;
        }
        // A pure velocity motor with a force cap is friction, not a spring: skipped.
        if m.stiffness == 0.0 && m.max_force < 1.0e30 {
            continue;
        }
        // The law rapier applies: on the generic path an angular motor acts with k/2 and the
        // damping c + k h; the physical part is what remains after the numerical k_eff h that
        // the model adds back with its switch (as on every other spring).
        let (k, c) = match generic_path_substep_s {
            Some(h) if a >= 3 => (0.5 * m.stiffness, m.damping + 0.5 * m.stiffness * h),
            _ => (m.stiffness, m.damping),
        };
        stiffness[a] = k;
        damping[a] = c;
        numerical[a] = k;
    }
    if stiffness.iter().chain(&damping).any(|&v| v != 0.0) {
        out.springs.push(Spring {
            name,
            body1: b1,
            body2: b2,
            frame,
            stiffness,
            damping,
            numerical_stiffness: numerical,
            input,
            input_inertia_kg: 0.0,
            inertance: [0.0; 6],
            reroute_body1,
        });
    }
}
