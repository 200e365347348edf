//! `sim::hysteretic`: the rubber feet's Maxwell branches in the rapier twin.
//!
//! Regression (the branches were stepped but not applied, or applied without relaxing, the
//! feet would hold the base at their instantaneous or storage stiffness): under gravity the
//! base settles to the static deflection of the feet's equilibrium springs `k∞` alone, which the
//! linear model's static state gives (its branch integrators carry no static force), within 1 %
//! of the sag; the storage stiffness at 25 Hz (the viscous law's spring) would sag 0.80 × that
//! and the instantaneous one 0.62 ×, so the check tells them apart.

use deltatwin::linear::{LinearOptions, assemble};
use deltatwin::sim::linear::{LinearBuild, twin_structure};
use deltatwin::sim::{BaseSupport, GRAVITY_MPS2, RigidPayload, Twin};
use nalgebra::{DVector, Vector3};

#[test]
fn hysteretic_feet_creep_to_their_equilibrium_stiffness_under_gravity() {
    let m = crate::common::machine();
    let feet = &m.params.compliance.as_ref().unwrap().feet;
    let series = feet
        .maxwell()
        .unwrap()
        .expect("the shipped feet are hysteretic");
    let mut cfg = crate::common::full_twin(RigidPayload::block(0.0, 0.0));
    cfg.payload = None;
    cfg.base = BaseSupport::RubberFeet;
    // The runner's step (the branches' 300 Hz relaxation is 0.23 steps long there).
    cfg.solver.dt_s = 1.0 / 8192.0;
    let mut twin = Twin::new(&m, &cfg).unwrap();
    assert_eq!(twin.foot_maxwell().len(), feet.count);
    let z0 = twin.base_position_m().z;
    // 2 s: 38 relaxation times of the slowest branch (3 Hz), the base's modes long decayed.
    for _ in 0..(2.0 / cfg.solver.dt_s) as usize {
        twin.step(&m.home_slider_m);
    }
    let sag_rapier = twin.base_position_m().z - z0;
    let s = twin_structure(&m, &cfg, LinearBuild::default()).unwrap();
    let model = assemble(&s, LinearOptions::default()).unwrap();
    let mut f = DVector::zeros(s.dof());
    for (b, body) in s.bodies.iter().enumerate() {
        // The twin builds the nuts without gravity (the servo carries their weight).
        if !body.name.starts_with("nut ") {
            let w = Vector3::new(0.0, 0.0, -body.mass_kg * GRAVITY_MPS2);
            f += s.point_force(Some(b), &body.com_m, &w);
        }
    }
    let (q, _) = model.static_state(&f, &[0.0; 3]).unwrap();
    let sag_linear = (&model.coordinates * &q)[8];
    let ratio = sag_rapier / sag_linear;
    println!(
        "base sag under gravity: rapier {sag_rapier:.4e} m, linear (k∞) {sag_linear:.4e} m, ratio {ratio:.4}; storage / k∞ {:.3}, instantaneous / k∞ {:.3}",
        1.0 / series.equilibrium_ratio,
        series.instantaneous_ratio() / series.equilibrium_ratio
    );
    assert!((ratio - 1.0).abs() < 0.01, "{ratio}");
}
