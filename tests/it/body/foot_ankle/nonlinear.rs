//! Tests of `src/body/foot_ankle/nonlinear.rs` (`deltatwin::body::foot_ankle::nonlinear`).

/// The unit tests of `src/body/foot_ankle/nonlinear.rs`, moved here so that the crate's tests are one binary
/// (issue 11); they use its public API.
mod unit {
    use deltatwin::body::foot_ankle::nonlinear::*;

    use deltatwin::body::foot_ankle::RelativeAngleConvention;
    use deltatwin::body::foot_ankle::geometry::Y_IN;
    use deltatwin::body::foot_ankle::{
        FootAnkleFile, FootAnkleModel, GeometricStiffness, Mat8, ModelOptions, static_preloads,
    };

    /// Entry-wise comparison normalised by the diagonal scale, which makes coordinates with
    /// different units (m, rad) comparable.
    fn assert_matrix_close(label: &str, assembled: &Mat8, fd: &Mat8, tol: f64) {
        for a in 0..8 {
            for b in 0..8 {
                let scale = (assembled[(a, a)].abs() * assembled[(b, b)].abs())
                    .sqrt()
                    .max(1e-12);
                let err = (assembled[(a, b)] - fd[(a, b)]).abs() / scale;
                assert!(
                    err < tol,
                    "{label}[{a},{b}]: assembled {} vs finite difference {} (rel {err:e})",
                    assembled[(a, b)],
                    fd[(a, b)]
                );
            }
        }
    }

    fn energies(
        set: &str,
        conv: RelativeAngleConvention,
        preloaded: bool,
    ) -> (ExactEnergies, FootAnkleModel) {
        let file = FootAnkleFile::builtin();
        let cfg = file.config();
        let el = file.set(set, "t").unwrap();
        let opts = ModelOptions {
            convention: conv,
            geometric_stiffness: if preloaded {
                GeometricStiffness::Included
            } else {
                GeometricStiffness::Neglected
            },
            insole: None,
        };
        let model = FootAnkleModel::new(&cfg, &el, opts).unwrap();
        let preloads = if preloaded {
            static_preloads(&cfg, conv).unwrap()
        } else {
            [0.0; 8]
        };
        let e = ExactEnergies {
            geometry: model.geometry().clone(),
            config: cfg,
            elements: el,
            convention: conv,
            preloads,
            gravity: preloaded,
        };
        (e, model)
    }

    #[test]
    fn assembled_mck_equal_linearised_exact_energies_unstressed_reference() {
        for set in ["table25", "table27"] {
            for conv in RelativeAngleConvention::ALL {
                let (e, model) = energies(set, conv, false);
                let q0 = e.geometry.q0;
                let m_fd = quadratic_form_matrix(|v| e.kinetic(&q0, v));
                let c_fd = quadratic_form_matrix(|v| e.dissipation(&q0, v));
                let k_fd = fd_hessian(|q| e.potential(q), &q0, 1e-5);
                // Ground has no mass: its row/column of M is zero.
                assert_eq!(model.mass_matrix()[(Y_IN, Y_IN)], 0.0);
                assert_matrix_close("M", model.mass_matrix(), &m_fd, 1e-7);
                assert_matrix_close("C", model.damping_matrix(), &c_fd, 1e-7);
                assert_matrix_close("K", model.stiffness_matrix(), &k_fd, 1e-5);
            }
        }
    }

    #[test]
    fn preloaded_reference_is_an_equilibrium_and_k_includes_geometric_stiffness() {
        for conv in RelativeAngleConvention::ALL {
            let (e, model) = energies("table25", conv, true);
            let q0 = e.geometry.q0;
            let grad = fd_gradient(|q| e.potential(q), &q0, 1e-6);
            // Free coordinates balanced (forces of order 300 N).
            for i in 0..7 {
                assert!(grad[i].abs() < 1e-5, "{conv:?}: dU/dq[{i}] = {}", grad[i]);
            }
            let k_fd = fd_hessian(|q| e.potential(q), &q0, 1e-5);
            assert_matrix_close("K+Kgeo", model.stiffness_matrix(), &k_fd, 1e-5);
            // And it really differs from the thesis's K (else the test would prove nothing).
            let (_, plain) = energies("table25", conv, false);
            let diff = (model.stiffness_matrix() - plain.stiffness_matrix())
                .abs()
                .max();
            assert!(diff > 1.0, "geometric stiffness vanished: {diff}");
        }
    }

    #[test]
    fn static_forces_carry_the_weight() {
        let file = FootAnkleFile::builtin();
        let cfg = file.config();
        let f = static_preloads(&cfg, RelativeAngleConvention::Geometric).unwrap();
        let w = deltatwin::body::foot_ankle::static_mass_kg(&cfg) * cfg.body.gravity_m_per_s2;
        // e + f + g compressed (negative) by the whole weight.
        assert!((f[4] + f[5] + f[6] + w).abs() < 1e-9 * w);
        // a carries M1 + M2, h carries M2, fascia in tension.
        assert!((f[0] + (cfg.body.m1_kg() + cfg.body.m2_kg()) * 9.81).abs() < 1e-9);
        assert!((f[7] + cfg.body.m2_kg() * 9.81).abs() < 1e-9);
        assert!(f[3] > 0.0, "plantar fascia should be in tension: {}", f[3]);
        for n in [4, 5, 6] {
            assert!(
                f[n] < 0.0,
                "ground element {n} should be compressed: {}",
                f[n]
            );
        }
        assert_eq!(f[2], 0.0);
    }
}
