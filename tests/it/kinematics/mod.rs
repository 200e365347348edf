//! Tests of `deltatwin::kinematics`.

mod dynamics;
mod geometry;

/// The unit tests of `src/kinematics/mod.rs`, moved here so that the crate's tests are one binary
/// (issue 11); they use its public API.
mod unit {
    use deltatwin::kinematics::*;
    use nalgebra::Vector3;

    fn home(g: &Geometry) -> Vector3<f64> {
        // Any p_z works; take sliders at 0 for the home pose.
        Vector3::new(0.0, 0.0, g.link_rise_m(&Vector3::zeros(), 0).unwrap())
    }

    #[test]
    fn home_pose_has_equal_sliders_and_rise_from_pythagoras() {
        let g = Geometry::thesis();
        let p = home(&g);
        let q = g.inverse(&p).unwrap();
        for i in 0..3 {
            assert!(q[i].abs() < 1e-15, "q = {q}");
        }
        let rise = (0.215f64.powi(2) - 0.170f64.powi(2)).sqrt();
        assert!((p.z - rise).abs() < 1e-15);
    }

    #[test]
    fn forward_of_inverse_is_identity_over_the_thesis_box() {
        let g = Geometry::thesis();
        let h = home(&g);
        let mut worst: f64 = 0.0;
        for ix in -4..=4 {
            for iy in -4..=4 {
                for iz in -3..=3 {
                    let p =
                        h + Vector3::new(ix as f64 * 0.005, iy as f64 * 0.005, iz as f64 * 0.01);
                    let q = g.inverse(&p).unwrap();
                    let p2 = g.forward(&q).unwrap();
                    worst = worst.max((p2 - p).norm());
                }
            }
        }
        assert!(worst < 1e-12, "worst FK(IK(p)) error {worst:e} m");
    }

    /// Distance of `c` from link `i`'s line at pose `p`, m.
    fn line_distance_m(g: &Geometry, p: &Vector3<f64>, i: usize, c: &Vector3<f64>) -> f64 {
        let a = c - (p + g.platform_joint_offset(i));
        let u = g.link_unit(p, i).unwrap();
        (a - u * a.dot(&u)).norm()
    }

    #[test]
    fn link_lines_meet_on_the_axis_above_the_platform_joints_at_home() {
        let g = Geometry::thesis();
        let p = home(&g);
        let c = g.link_lines_meeting_point(&p).unwrap().unwrap();
        // Similar triangles: a link rises `p_z` (sliders at 0) over the horizontal `s − b`, so
        // its line goes on to the axis `b p_z / (s − b)` above its platform joint.
        let above = g.platform_radius_m * p.z / g.offset_m();
        assert!(
            (c.z - p.z - above).abs() < 1e-12,
            "{} vs {above}",
            c.z - p.z
        );
        assert!(c.x.abs() < 1e-12 && c.y.abs() < 1e-12, "{c}");
        assert!(
            (above - 0.1936).abs() < 1e-4,
            "the digest's ≈ 0.19 m: {above}"
        );
        for i in 0..3 {
            assert!(line_distance_m(&g, &p, i, &c) < 1e-12);
        }
    }

    #[test]
    fn link_lines_meeting_point_is_the_nearest_point_off_home() {
        let g = Geometry::thesis();
        let p = home(&g) + Vector3::new(0.013, -0.017, 0.021);
        let c = g.link_lines_meeting_point(&p).unwrap().unwrap();
        let cost = |x: &Vector3<f64>| -> f64 {
            (0..3).map(|i| line_distance_m(&g, &p, i, x).powi(2)).sum()
        };
        let at = cost(&c);
        for k in 0..3 {
            for sign in [-1.0, 1.0] {
                let mut d = Vector3::zeros();
                d[k] = sign * 1e-4;
                assert!(cost(&(c + d)) > at, "axis {k}: not a minimum");
            }
        }
    }

    #[test]
    fn vertical_links_have_no_meeting_point() {
        // b = s: every link is vertical, the lines are parallel.
        let g = Geometry::new(0.3, 0.3, 0.2).unwrap();
        assert_eq!(
            g.link_lines_meeting_point(&Vector3::new(0.0, 0.0, 0.1)),
            Ok(None)
        );
    }

    #[test]
    fn jacobian_equals_finite_differences_of_inverse() {
        let g = Geometry::thesis();
        let p = home(&g) + Vector3::new(0.013, -0.017, 0.021);
        let j = g.jacobian(&p).unwrap();
        let e = 1e-6;
        for k in 0..3 {
            let mut dp = Vector3::zeros();
            dp[k] = e;
            let col = (g.inverse(&(p + dp)).unwrap() - g.inverse(&(p - dp)).unwrap()) / (2.0 * e);
            for i in 0..3 {
                assert!((col[i] - j[(i, k)]).abs() < 1e-8, "J[{i},{k}]");
            }
        }
    }

    #[test]
    fn jacobian_does_not_depend_on_height() {
        let g = Geometry::thesis();
        let a = g.jacobian(&Vector3::new(0.01, 0.02, 0.0)).unwrap();
        let b = g.jacobian(&Vector3::new(0.01, 0.02, 0.3)).unwrap();
        assert_eq!(a, b);
    }

    #[test]
    fn icn_is_mirror_symmetric_in_y_and_at_most_one() {
        let g = Geometry::thesis();
        for (x, y) in [(0.0, 0.0), (0.02, 0.01), (-0.015, 0.02), (0.005, -0.019)] {
            let a = g.icn(&Vector3::new(x, y, 0.0)).unwrap();
            let b = g.icn(&Vector3::new(x, -y, 0.0)).unwrap();
            assert!((a - b).abs() < 1e-13);
            assert!(a > 0.0 && a <= 1.0);
        }
    }

    #[test]
    fn thesis_design_icn_extremes_match_2_1_1() {
        let g = Geometry::thesis();
        let area = WorkArea {
            half_x_m: 0.020,
            half_y_m: 0.020,
            step_m: 0.001,
        };
        let (lo, hi) = icn_extremes(&g, &area).unwrap();
        // Thesis: 0.55 and 0.91 (two decimals).
        assert!((lo - 0.55).abs() < 0.005, "Cmin {lo}");
        assert!((hi - 0.91).abs() < 0.005, "Cmax {hi}");
    }

    #[test]
    fn unreachable_pose_is_a_typed_error_naming_the_actuator() {
        let g = Geometry::thesis();
        let err = g.inverse(&Vector3::new(-0.1, 0.0, 0.0)).unwrap_err();
        assert!(
            matches!(err, KinematicsError::Unreachable { actuator: 1, .. }),
            "{err}"
        );
    }

    #[test]
    fn limits_refuse_a_swing_beyond_the_cardan() {
        let g = Geometry::thesis();
        let h = home(&g);
        let lim = Limits {
            home_m: h.into(),
            stroke_m: 0.2,
            swing_max_rad: 22.5f64.to_radians(),
        };
        assert!(lim.check(&g, &h).is_ok());
        let err = lim
            .check(&g, &(h + Vector3::new(0.07, 0.0, 0.0)))
            .unwrap_err();
        assert!(
            matches!(err, KinematicsError::SwingLimit { actuator: 1, .. }),
            "{err}"
        );
    }

    #[test]
    fn invalid_geometry_is_rejected_with_its_name() {
        let e = Geometry::new(0.42, 0.25, f64::NAN).unwrap_err();
        assert!(matches!(
            e,
            KinematicsError::InvalidGeometry {
                name: "link_length",
                ..
            }
        ));
        let e = Geometry::new(0.42, 0.25, 0.10).unwrap_err();
        assert!(matches!(
            e,
            KinematicsError::InvalidGeometry {
                name: "link_length",
                ..
            }
        ));
    }
}
