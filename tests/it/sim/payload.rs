//! Standing-body payload on the rigid twin: statics with the 2-DOF body (its weight through the
//! contact force) match hand statics (0.1 %).

use crate::common::machine;
use deltatwin::body::standing::{GroundContact, TwoDofBody, TwoDofParams};
use deltatwin::sim::{GRAVITY_MPS2, Twin, TwinConfig};

#[test]
fn two_dof_body_weight_reaches_the_actuators_through_its_contact() {
    let m = machine();
    let mut twin = Twin::new(&m, &TwinConfig::rigid()).unwrap();
    let mut body = TwoDofBody::new(TwoDofParams::thesis_half_body());
    let q = m.home_slider_m;
    let mut f = [0.0; 3];
    for _ in 0..2000 {
        twin.step_with_contact(&q, &[0.0; 3], &[0.0; 3], &mut body, &m.home_platform_m);
        f = twin.actuator_forces_n();
    }
    let expected = (m.moving_mass_kg() + body.static_mass_kg()) * GRAVITY_MPS2 / 3.0;
    for fi in f {
        println!("actuator {fi:.3} N vs hand {expected:.3} N");
        assert!((fi / expected - 1.0).abs() < 1e-3);
    }
}

/// The unit tests of `src/sim/payload.rs`, moved here so that the crate's tests are one binary
/// (issue 11); they use its public API.
mod unit {
    use deltatwin::body::foot_ankle::FootAnkleFile;
    use deltatwin::body::foot_ankle::ModelOptions;
    use deltatwin::sim::payload::*;
    use nalgebra::Isometry3;

    fn payload(mass: f64) -> FeetPayload {
        let f = FootAnkleFile::builtin();
        let el = f.set("table25", "t").unwrap();
        let m = FeetPayload::foot_model(&f.config(), &el, ModelOptions::default(), mass).unwrap();
        FeetPayload::new(m, 1.0 / 16384.0, FeetLayout::default_on_platform()).unwrap()
    }

    #[test]
    fn static_mass_is_half_the_body_per_foot_and_forces_balance_it() {
        let mut p = payload(62.0);
        assert!((p.model().static_mass_kg() - 31.0).abs() < 1e-12);
        let pose = Isometry3::translation(0.0, 0.0, 0.5);
        let forces = p.forces_on_platform(&pose);
        let total: f64 = forces.iter().map(|f| f.force_n.z).sum();
        assert!((total + p.static_weight_n()).abs() < 1e-9, "{total}");
        assert!((p.static_weight_n() - 62.0 * p.model().config.body.gravity_m_per_s2).abs() < 1e-9);
        // Every contact presses (no ground element in tension at rest).
        assert!(forces.iter().all(|f| f.force_n.z < 0.0), "{forces:?}");
        // The static moments about the ankle balance: the preload split puts the centre of
        // pressure under the ankle line of the model (x of the ankle).
        let cop_x: f64 = forces
            .iter()
            .map(|f| f.point_m.x * f.force_n.z)
            .sum::<f64>()
            / total;
        let l = p.layout();
        assert!((cop_x - l.ankle_x_m.unwrap()).abs() < 0.05, "{cop_x}");
    }

    #[test]
    fn rejects_a_body_lighter_than_the_segments() {
        let f = FootAnkleFile::builtin();
        let el = f.set("table25", "t").unwrap();
        let e =
            FeetPayload::foot_model(&f.config(), &el, ModelOptions::default(), 1.0).unwrap_err();
        assert!(matches!(e, PayloadError::MassTooSmall { .. }));
    }

    #[test]
    fn a_platform_held_still_leaves_the_feet_at_rest() {
        let mut p = payload(70.0);
        let pose = Isometry3::translation(0.01, -0.02, 0.3);
        let _ = p.forces_on_platform(&pose);
        for _ in 0..100 {
            p.step(&pose);
        }
        assert_eq!(p.dynamic_contact_force_n(), 0.0);
        // Contacts within the platform radius and on the surface.
        for i in 0..2 {
            for c in p.contacts_local_m(i) {
                assert!(c.xy().norm() < 0.3, "{c}");
                assert_eq!(c.z, deltatwin::sim::TOP_SURFACE_M);
            }
        }
        let poses = p.segment_poses(&pose);
        assert_eq!(poses.len(), 12);
        assert_eq!(poses[0].0, "payload/left_foot/S1");
    }
}
