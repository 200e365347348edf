//! Property tests of the delta kinematics over the thesis workspace (±20 × ±20 × ±30 mm).

use deltatwin::kinematics::Geometry;
use nalgebra::Vector3;
use proptest::prelude::*;

fn home(g: &Geometry) -> Vector3<f64> {
    Vector3::new(0.0, 0.0, g.link_rise_m(&Vector3::zeros(), 0).unwrap())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, .. ProptestConfig::default() })]

    #[test]
    fn fk_of_ik_is_identity_in_the_workspace(x in -0.020..0.020f64, y in -0.020..0.020f64, z in -0.030..0.030f64) {
        let g = Geometry::thesis();
        let p = home(&g) + Vector3::new(x, y, z);
        let q = g.inverse(&p).unwrap();
        let p2 = g.forward(&q).unwrap();
        prop_assert!((p2 - p).norm() < 1e-12, "|FK(IK(p)) - p| = {:e} m", (p2 - p).norm());
    }

    #[test]
    fn ik_of_fk_is_identity_for_reachable_sliders(x in -0.020..0.020f64, y in -0.020..0.020f64, z in -0.030..0.030f64) {
        let g = Geometry::thesis();
        let q = g.inverse(&(home(&g) + Vector3::new(x, y, z))).unwrap();
        let q2 = g.inverse(&g.forward(&q).unwrap()).unwrap();
        prop_assert!((q2 - q).norm() < 1e-12);
    }

    #[test]
    fn jacobian_maps_small_platform_motion_to_slider_motion(x in -0.020..0.020f64, y in -0.020..0.020f64, dir in prop::array::uniform3(-1.0..1.0f64)) {
        let g = Geometry::thesis();
        let p = home(&g) + Vector3::new(x, y, 0.0);
        let dp = Vector3::from(dir) * 1e-7;
        let dq = g.inverse(&(p + dp)).unwrap() - g.inverse(&(p - dp)).unwrap();
        let lin = g.jacobian(&p).unwrap() * (2.0 * dp);
        prop_assert!((dq - lin).norm() < 1e-12, "{:e}", (dq - lin).norm());
    }

    #[test]
    fn icn_is_in_unit_interval_and_mirror_symmetric(x in -0.020..0.020f64, y in -0.020..0.020f64) {
        let g = Geometry::thesis();
        let a = g.icn(&Vector3::new(x, y, 0.0)).unwrap();
        let b = g.icn(&Vector3::new(x, -y, 0.0)).unwrap();
        prop_assert!(a > 0.0 && a <= 1.0 + 1e-15);
        prop_assert!((a - b).abs() < 1e-12);
    }

    #[test]
    fn icn_is_invariant_under_the_threefold_rotation(x in -0.020..0.020f64, y in -0.020..0.020f64) {
        let g = Geometry::thesis();
        let (s, c) = (2.0 * std::f64::consts::PI / 3.0).sin_cos();
        let a = g.icn(&Vector3::new(x, y, 0.0)).unwrap();
        let b = g.icn(&Vector3::new(c * x - s * y, s * x + c * y, 0.0)).unwrap();
        prop_assert!((a - b).abs() < 1e-12);
    }
}
