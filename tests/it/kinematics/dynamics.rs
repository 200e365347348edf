//! Tests of `src/kinematics/dynamics.rs` (`deltatwin::kinematics::dynamics`).

/// The unit tests of `src/kinematics/dynamics.rs`, moved here so that the crate's tests are one binary
/// (issue 11); they use its public API.
mod unit {
    use deltatwin::kinematics::Geometry;
    use deltatwin::kinematics::dynamics::*;
    use nalgebra::{Matrix3, Rotation3, Unit, Vector3};

    fn delta(link_mass: f64) -> RigidDelta {
        let g = Geometry::thesis();
        let home = Vector3::new(0.0, 0.0, 0.73);
        let mut chains = [ChainParts {
            carriage: RigidPart::massless(),
            lower_cross: RigidPart::massless(),
            link: RigidPart::massless(),
            upper_cross: RigidPart::massless(),
            axis_a: Vector3::y(),
            axis_b: Vector3::x(),
        }; 3];
        for (i, c) in chains.iter_mut().enumerate() {
            let r = g.radial(i);
            c.axis_a = Vector3::new(-r.y, r.x, 0.0);
            let u0 = g.link_unit(&home, i).unwrap();
            c.axis_b = c.axis_a.cross(&u0).normalize();
            c.carriage.mass_kg = 4.0;
            c.link = RigidPart {
                mass_kg: link_mass,
                com_m: u0 * 0.1075,
                inertia_kgm2: Matrix3::identity() * (4e-3 * link_mass),
            };
        }
        RigidDelta {
            geometry: g,
            home_m: home,
            platform: RigidPart {
                mass_kg: 220.0,
                com_m: Vector3::new(0.0, 0.0, 0.5),
                inertia_kgm2: Matrix3::identity() * 10.0,
            },
            chains,
            gravity_mps2: Vector3::new(0.0, 0.0, -9.81),
        }
    }

    /// With massless links the actuator force is `−N_i u_iz + m_c (q̈_i − g_z)`: two independent
    /// formulas must agree (tolerance 1e-6 relative, finite-difference truncation).
    #[test]
    fn virtual_work_matches_newton_for_massless_links() {
        let d = delta(0.0);
        let s = PlatformState {
            p_m: Vector3::new(0.012, -0.008, 0.74),
            v_mps: Vector3::new(0.1, 0.05, -0.2),
            a_mps2: Vector3::new(3.0, -2.0, 5.0),
        };
        let f = d.actuator_forces_n(&s).unwrap();
        let n = d.massless_link_axial_forces_n(&s).unwrap();
        // q̈ = J p̈ + d/dt(J) ṗ, by central differences of the IK along the path.
        let tau = 1e-4;
        let q = |t: f64| {
            let p = s.p_m + s.v_mps * t + s.a_mps2 * (0.5 * t * t);
            d.geometry.inverse(&p).unwrap()
        };
        let qdd = (q(tau) - q(0.0) * 2.0 + q(-tau)) / (tau * tau);
        for i in 0..3 {
            let u = d.geometry.link_unit(&s.p_m, i).unwrap();
            // A link in tension (N > 0) pulls the carriage up along u.
            let expected = -n[i] * u.z + 4.0 * (qdd[i] + 9.81);
            assert!(
                (f[i] - expected).abs() < 1e-6 * expected.abs().max(1.0),
                "actuator {i}: virtual work {} vs Newton {}",
                f[i],
                expected
            );
        }
    }

    /// The payload's CoM height does not change the actuator forces of the translating delta.
    #[test]
    fn com_height_does_not_change_actuator_forces() {
        let mut d = delta(0.5);
        let s = PlatformState {
            p_m: Vector3::new(0.01, 0.01, 0.72),
            v_mps: Vector3::new(0.2, -0.1, 0.1),
            a_mps2: Vector3::new(-4.0, 6.0, 2.0),
        };
        let f0 = d.actuator_forces_n(&s).unwrap();
        d.platform.com_m.z = 1.2;
        let f1 = d.actuator_forces_n(&s).unwrap();
        assert!((f0 - f1).norm() < 1e-9 * f0.norm());
    }

    #[test]
    fn cardan_angles_reproduce_link_direction() {
        let d = delta(0.5);
        let p = Vector3::new(0.015, -0.02, 0.75);
        for i in 0..3 {
            let (t1, t2) = d.cardan_angles_rad(&p, i).unwrap();
            let ch = &d.chains[i];
            let r = Rotation3::from_axis_angle(&Unit::new_normalize(ch.axis_a), t1)
                * Rotation3::from_axis_angle(&Unit::new_normalize(ch.axis_b), t2);
            let u0 = d.geometry.link_unit(&d.home_m, i).unwrap();
            let u = d.geometry.link_unit(&p, i).unwrap();
            assert!((r * u0 - u).norm() < 1e-12);
        }
    }
}
