//! Tests of `src/design/drive.rs` (`deltatwin::design::drive`).

/// The unit tests of `src/design/drive.rs`, moved here so that the crate's tests are one binary
/// (issue 11); they use its public API.
mod unit {
    use deltatwin::design::DesignError;
    use deltatwin::design::drive::*;

    fn drive() -> DriveTrain {
        DriveTrain {
            motor_inertia_kgm2: 7.31e-3,
            coupling_inertia_kgm2: 1.04e-4,
            screw_diameter_m: 0.032,
            screw_length_m: 0.4,
            screw_density_kgpm3: 7860.0,
            lead_m: 0.032,
            nominal_torque_nm: 28.7,
            peak_torque_nm: 71.6,
            nominal_speed_rpm: 1000.0,
        }
    }

    #[test]
    fn eq_2_47_balances_gravity_and_inertia() {
        let d = drive();
        let m = 77.0;
        let a = d.vertical_accel_mps2(d.peak_torque_nm, m);
        // Newton at the slider: F = (m_refl + M) A + M g, with F = 2π T / p.
        let f = d.force_from_torque_n(d.peak_torque_nm);
        let lhs = (d.reflected_mass_kg() + m) * a + m * G_MPS2;
        assert!((f - lhs).abs() < 1e-9 * f);
    }

    #[test]
    fn screw_inertia_is_half_m_r_squared() {
        let d = drive();
        let m = std::f64::consts::PI * 0.016f64.powi(2) * 0.4 * 7860.0;
        assert!((d.screw_inertia_kgm2() - 0.5 * m * 0.016f64.powi(2)).abs() < 1e-15);
    }

    #[test]
    fn heavier_payload_lowers_the_acceleration() {
        let d = drive();
        let a1 = d.size(32.0).unwrap().max_vertical_accel_mps2;
        let a2 = d.size(232.0).unwrap().max_vertical_accel_mps2;
        assert!(a2 < a1 && a2 > 0.0);
    }

    #[test]
    fn negative_mass_is_rejected_by_name() {
        assert!(matches!(
            drive().size(-1.0),
            Err(DesignError::InvalidParameter {
                name: "translating_mass_kg",
                ..
            })
        ));
    }
}
