//! Tests of `src/design/bearing.rs` (`deltatwin::design::bearing`).

/// The unit tests of `src/design/bearing.rs`, moved here so that the crate's tests are one binary
/// (issue 11); they use its public API.
mod unit {
    use deltatwin::design::bearing::*;

    fn bep7200() -> Bearing {
        Bearing {
            designation: "BEP 7200".into(),
            bore_m: 0.010,
            outer_diameter_m: 0.030,
            width_m: 0.009,
            dynamic_rating_n: 7020.0,
            static_rating_n: 3350.0,
            e: 1.14,
            y0: 0.52,
            y1: 0.55,
            x: 0.35,
        }
    }

    #[test]
    fn thesis_ball_bearing_static_load_is_0_93_kn() {
        let c = bep7200().check(ball_bearing_load(3700.0)).unwrap();
        assert!((c.static_equivalent_n - 925.0).abs() < 1e-9);
        // Thesis: equivalent dynamic load 1.85 kN, 3.8 times below C.
        assert!((c.dynamic_equivalent_n - 1850.0).abs() < 1e-9);
        assert!((c.dynamic_safety - 3.8).abs() < 0.05);
    }

    #[test]
    fn axial_load_above_e_switches_to_the_combined_formula() {
        let c = bep7200()
            .check(BearingLoad {
                radial_n: 100.0,
                axial_n: 200.0,
            })
            .unwrap();
        assert!((c.dynamic_equivalent_n - (0.35 * 100.0 + 0.55 * 200.0)).abs() < 1e-9);
    }

    #[test]
    fn negative_force_is_rejected() {
        assert!(
            bep7200()
                .check(BearingLoad {
                    radial_n: -1.0,
                    axial_n: 0.0
                })
                .is_err()
        );
    }
}
