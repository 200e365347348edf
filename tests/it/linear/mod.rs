//! Tests of `deltatwin::linear` on the compliant twin's model (the model against rapier is in
//! `sim::linear`).

mod state_space;

use deltatwin::linear::state_space::{ForceInput, Output, Quantity, Signal, StateSpaceSpec};
use deltatwin::linear::{LinearModel, LinearOptions, assemble};
use deltatwin::sim::linear::{LinearBuild, twin_structure};
use deltatwin::sim::{BaseSupport, RigidPayload, SolverSettings};
use nalgebra::Vector3;

/// The linear model `deltatwin modal` builds by default (servo, no payload, numerical damping
/// at the compliant step), on `base`.
pub fn twin_model(base: BaseSupport) -> LinearModel {
    let mut cfg = crate::common::full_twin(RigidPayload::block(0.0, 0.0));
    cfg.payload = None;
    cfg.base = base;
    let build = LinearBuild::default();
    let s = twin_structure(&crate::common::machine(), &cfg, build).unwrap();
    let opts = LinearOptions {
        numerical_damping_step_s: Some(SolverSettings::COMPLIANT_DT_S),
    };
    assemble(&s, opts).unwrap()
}

/// Outputs: the TCP accelerations (rows 0–2 of the 12 coordinates), the platform rotations,
/// an edge acceleration, every screw's axial force; inputs after the set-points: hammer forces
/// x, y, z at the platform top centre.
pub fn test_spec(model: &LinearModel) -> StateSpaceSpec {
    let s = &model.structure;
    let row = |k: usize| {
        model
            .coordinates
            .row(k)
            .iter()
            .copied()
            .collect::<Vec<f64>>()
    };
    let centre = s.platform.point_m + Vector3::new(0.0, 0.0, 0.07);
    let mut spec = StateSpaceSpec::default();
    for a in 0..3 {
        spec.forces.push(ForceInput {
            signal: Signal::new(format!("hammer {a}"), "N"),
            body: s.platform.body,
            point_m: centre,
            direction: Vector3::ith(a, 1.0),
        });
        spec.outputs.push(Output {
            signal: Signal::new(format!("tcp accel {a}"), "m/s^2"),
            quantity: Quantity::Acceleration(row(a)),
        });
    }
    for a in 0..3 {
        spec.outputs.push(Output {
            signal: Signal::new(format!("rotation {a}"), "rad"),
            quantity: Quantity::Displacement(row(3 + a)),
        });
    }
    let edge = centre + Vector3::new(0.28, 0.0, 0.0);
    spec.outputs.push(Output {
        signal: Signal::new("edge +x accel z", "m/s^2"),
        quantity: Quantity::Acceleration(
            s.point_rows(s.platform.body, &edge)
                .row(2)
                .iter()
                .copied()
                .collect(),
        ),
    });
    for (i, sp) in s.springs.iter().enumerate() {
        if sp.name.starts_with("screw ") {
            let axis = (0..3)
                .max_by(|&p, &q| sp.stiffness[p].total_cmp(&sp.stiffness[q]))
                .unwrap();
            spec.outputs.push(Output {
                signal: Signal::new(format!("{} force", sp.name), "N"),
                quantity: Quantity::SpringForce { spring: i, axis },
            });
        }
    }
    spec
}
