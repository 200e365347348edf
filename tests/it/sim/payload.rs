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
