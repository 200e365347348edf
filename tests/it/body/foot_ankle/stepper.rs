//! Tests of `src/body/foot_ankle/stepper.rs` (`deltatwin::body::foot_ankle::stepper`).

/// The unit tests of `src/body/foot_ankle/stepper.rs`, moved here so that the crate's tests are one binary
/// (issue 11); they use its public API.
mod unit {
    use deltatwin::body::foot_ankle::stepper::*;

    use deltatwin::body::foot_ankle::FootAnkleModel;
    use deltatwin::body::foot_ankle::{FootAnkleFile, Insole, ModelOptions};

    #[test]
    fn rejects_bad_time_step_and_insole() {
        let f = FootAnkleFile::builtin();
        let el = f.set("table25", "t").unwrap();
        let m = FootAnkleModel::new(&f.config(), &el, ModelOptions::default()).unwrap();
        assert_eq!(
            FootAnkleStepper::new(&m, 0.0).unwrap_err(),
            StepperError::BadTimeStep { dt_s: 0.0 }
        );
        assert!(FootAnkleStepper::new(&m, f64::NAN).is_err());
        let opts = ModelOptions {
            insole: Some(Insole {
                stiffness_n_per_m: 1e5,
                damping_n_s_per_m: 100.0,
            }),
            ..Default::default()
        };
        let mi = FootAnkleModel::new(&f.config(), &el, opts).unwrap();
        assert_eq!(
            FootAnkleStepper::new(&mi, 1e-4).unwrap_err(),
            StepperError::InsoleUnsupported
        );
    }

    #[test]
    fn stays_at_rest_without_input_and_follows_static_ground_offset() {
        let f = FootAnkleFile::builtin();
        let el = f.set("table25", "t").unwrap();
        let m = FootAnkleModel::new(&f.config(), &el, ModelOptions::default()).unwrap();
        let mut s = FootAnkleStepper::new(&m, 1e-3).unwrap();
        let out = s.step(GroundMotion::default());
        assert_eq!(out.contact_force_n, 0.0);
        // A ground raised by 1 mm and held: after the transient the whole model is raised by
        // 1 mm (rigid-body mode) and the dynamic contact force returns to zero.
        let g = GroundMotion {
            disp_m: 1e-3,
            ..Default::default()
        };
        let mut last = s.step(g);
        for _ in 0..20_000 {
            last = s.step(g);
        }
        for y in last.outputs_m {
            assert!((y - 1e-3).abs() < 1e-8, "{y}");
        }
        assert!(
            last.contact_force_n.abs() < 1e-4,
            "{}",
            last.contact_force_n
        );
    }
}
