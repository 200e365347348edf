//! Tests of `src/body/foot_ankle/mod.rs` (`deltatwin::body::foot_ankle`).

/// The unit tests of `src/body/foot_ankle/mod.rs`, moved here so that the crate's tests are one binary
/// (issue 11); they use its public API.
mod unit {
    use deltatwin::body::foot_ankle::*;

    use geometry::{Coords, Y_A, Y_IN};
    use geometry::{Y_B, Y_C};

    fn model(set: &str, conv: RelativeAngleConvention) -> FootAnkleModel {
        let file = FootAnkleFile::builtin();
        let opts = ModelOptions {
            convention: conv,
            ..Default::default()
        };
        FootAnkleModel::new(&file.config(), &file.set(set, "t").unwrap(), opts).unwrap()
    }

    #[test]
    fn apparent_mass_tends_to_one_at_low_frequency() {
        for set in ["table25", "table27"] {
            for conv in RelativeAngleConvention::ALL {
                for geo in [GeometricStiffness::Neglected, GeometricStiffness::Included] {
                    let file = FootAnkleFile::builtin();
                    let opts = ModelOptions {
                        convention: conv,
                        geometric_stiffness: geo,
                        insole: None,
                    };
                    let el = file.set(set, "t").unwrap();
                    let m = FootAnkleModel::new(&file.config(), &el, opts).unwrap();
                    let p = m.frf(1e-3).unwrap();
                    assert!(
                        (p.apparent_mass - 1.0).norm() < 1e-4,
                        "{set} {conv:?} {p:?}"
                    );
                    for t in p.transmissibility {
                        assert!((t - 1.0).norm() < 1e-4, "{set} {conv:?} {t}");
                    }
                }
            }
        }
    }

    #[test]
    fn table25_apparent_mass_peak_per_convention() {
        // Regression guard on the figures quoted in the docs and the README (0.01 Hz grid).
        let expected = [
            (RelativeAngleConvention::Geometric, 6.24, 1.424),
            (RelativeAngleConvention::Subtracted, 4.83, 1.297),
            (RelativeAngleConvention::SubtractedAnkle, 4.92, 1.306),
            (RelativeAngleConvention::SubtractedToe, 6.19, 1.399),
        ];
        for (conv, f_hz, modulus) in expected {
            let (f, a) = apparent_mass_peak(&model("table25", conv), 0.5, 30.0).unwrap();
            assert!((f - f_hz).abs() < 0.011, "{conv:?}: {f} Hz");
            assert!((a - modulus).abs() < 2e-3, "{conv:?}: {a}");
        }
        // The default reading reproduces the thesis's "about 5 Hz" (4.3.2).
        let (f, _) = apparent_mass_peak(&model("table25", Default::default()), 0.5, 30.0).unwrap();
        assert!((4.5..5.5).contains(&f), "{f}");
    }

    #[test]
    fn rigid_insole_changes_nothing_and_frequency_errors_are_typed() {
        let file = FootAnkleFile::builtin();
        let el = file.set("table25", "t").unwrap();
        let plain = FootAnkleModel::new(&file.config(), &el, ModelOptions::default()).unwrap();
        let opts = ModelOptions {
            insole: Some(Insole {
                stiffness_n_per_m: 1e13,
                damping_n_s_per_m: 0.0,
            }),
            ..Default::default()
        };
        let rigid = FootAnkleModel::new(&file.config(), &el, opts).unwrap();
        for f in [3.0, 30.0, 100.0] {
            let (a, b) = (plain.frf(f).unwrap(), rigid.frf(f).unwrap());
            for k in 0..5 {
                let d = (a.transmissibility[k] - b.transmissibility[k]).norm();
                assert!(d < 1e-4 * a.transmissibility[k].norm(), "{f} Hz T{k}: {d}");
            }
        }
        assert_eq!(
            plain.frf(0.0).unwrap_err(),
            ModelError::BadFrequency { freq_hz: 0.0 }
        );
        assert!(plain.frf(f64::NAN).is_err());
        let bad = ModelOptions {
            insole: Some(Insole {
                stiffness_n_per_m: -1.0,
                damping_n_s_per_m: 0.0,
            }),
            ..Default::default()
        };
        assert!(FootAnkleModel::new(&file.config(), &el, bad).is_err());
    }

    #[test]
    fn mass_damping_stiffness_are_symmetric_and_semidefinite() {
        for conv in RelativeAngleConvention::ALL {
            let m = model("table25", conv);
            for mat in [m.mass_matrix(), m.damping_matrix(), m.stiffness_matrix()] {
                assert!((mat - mat.transpose()).abs().max() <= 1e-9 * mat.abs().max());
            }
            let p = m.partition();
            // M_FF positive definite (Cholesky exists); the ground carries no mass (M_FC = 0).
            assert!(p.m_ff.cholesky().is_some());
            assert_eq!(p.m_fc, Vec7::zeros());
            // K is singular on the rigid-body translation (all y + δ, angles fixed).
            let mut rigid = Coords::zeros();
            for i in [Y_A, Y_B, Y_C, Y_IN] {
                rigid[i] = 1.0;
            }
            assert!((m.stiffness_matrix() * rigid).norm() < 1e-6);
        }
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(32))]
        /// Any non-negative element set and insole keeps the static limits: the foot follows the
        /// ground and the apparent mass is the static mass.
        #[test]
        fn low_frequency_limits_hold_for_any_parameters(
            scale in proptest::collection::vec(0.2f64..5.0, 16),
            ins_k in 1e3f64..1e7,
            ins_c in 0.0f64..1e3,
        ) {
            let file = FootAnkleFile::builtin();
            let base = file.set("table25", "t").unwrap().to_array();
            let p: [f64; 16] = std::array::from_fn(|i| base[i] * scale[i]);
            let opts = ModelOptions {
                insole: Some(Insole { stiffness_n_per_m: ins_k, damping_n_s_per_m: ins_c }),
                ..Default::default()
            };
            let m = FootAnkleModel::new(&file.config(), &ElementParams::from_array(&p), opts)
                .unwrap();
            let r = m.frf(1e-3).unwrap();
            proptest::prop_assert!((r.apparent_mass - 1.0).norm() < 1e-3, "{:?}", r);
        }
    }
}
mod fit;
mod geometry;
mod nonlinear;
mod params;
mod sensitivity;
mod stepper;
mod whatif;
