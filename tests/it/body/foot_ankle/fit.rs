//! Tests of `src/body/foot_ankle/fit/mod.rs` (`deltatwin::body::foot_ankle::fit`).

/// The unit tests of `src/body/foot_ankle/fit/mod.rs`, moved here so that the crate's tests are one binary
/// (issue 11); they use its public API.
mod unit {
    use deltatwin::body::foot_ankle::fit::*;

    use deltatwin::body::foot_ankle::{C64, ElementParams, FootAnkleModel};
    use deltatwin::body::foot_ankle::{FootAnkleFile, ModelOptions};

    fn template() -> FootAnkleModel {
        let f = FootAnkleFile::builtin();
        FootAnkleModel::new(
            &f.config(),
            &f.set("table25", "t").unwrap(),
            ModelOptions::default(),
        )
        .unwrap()
    }

    #[test]
    fn synthetic_grid_gives_thesis_weights_and_zero_error() {
        let m = template();
        let data = MeasuredData::synthetic(&m).unwrap();
        let obj = Objective::new(&data, Weighting::Balanced, "syn").unwrap();
        let n_am = obj.points.iter().filter(|p| p.function == AM).count();
        assert_eq!(n_am, 19);
        assert_eq!(obj.points.len() - n_am, 455);
        assert!(obj.error(&m) < 1e-12);
        let errs = reconstruction_errors(&obj, &m).unwrap();
        assert_eq!(errs.len(), 6);
        assert!(
            errs.iter()
                .all(|e| e.modulus < 1e-12 && e.phase_rad < 1e-12)
        );
    }

    #[test]
    fn objective_is_eq_4_17_by_hand() {
        // One AM point and one T point, each off by a known complex amount.
        let m = template();
        let am = m.frf(5.0).unwrap().apparent_mass;
        let t3 = m.frf(50.0).unwrap().transmissibility[2];
        let data = MeasuredData {
            points: vec![
                MeasuredPoint {
                    function: AM,
                    freq_hz: 5.0,
                    value: am + C64::new(0.3, 0.4),
                    sd_modulus: None,
                    sd_phase_rad: None,
                },
                MeasuredPoint {
                    function: 2,
                    freq_hz: 50.0,
                    value: t3 + C64::new(0.0, 0.2),
                    sd_modulus: None,
                    sd_phase_rad: None,
                },
            ],
        };
        let obj = Objective::new(&data, Weighting::Balanced, "x").unwrap();
        // w_am = 1/1, w_T = 1/1: e = sqrt(0.25 + 0.04).
        assert!((obj.error(&m) - 0.29f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn csv_round_trip_and_errors_name_the_line() {
        let m = template();
        let data = MeasuredData::synthetic(&m).unwrap();
        let back = MeasuredData::parse(&data.to_csv(), "rt.csv").unwrap();
        assert_eq!(back.points.len(), data.points.len());
        for (a, b) in back.points.iter().zip(&data.points) {
            assert!((a.value - b.value).norm() < 1e-12 * (1.0 + b.value.norm()));
        }
        let text = "function,freq_hz,re,im\nAM,2,1.0,0.0\nT9,10,1,0\n";
        let e = MeasuredData::parse(text, "bad.csv").unwrap_err();
        assert_eq!(
            e.to_string(),
            "bad.csv:3: unknown function `T9` (AM, T1..T5)"
        );
        let e = MeasuredData::parse("function,freq_hz,modulus\n", "h.csv").unwrap_err();
        assert!(matches!(e, DataError::Header { .. }), "{e}");
        let e = MeasuredData::parse("function,freq_hz,re,im\nT1,x,1,0\n", "n.csv").unwrap_err();
        assert!(e.to_string().contains("n.csv:2"), "{e}");
        let deg =
            MeasuredData::parse("freq_hz,function,modulus,phase_deg\n10,t1,2,90\n", "d").unwrap();
        assert!((deg.points[0].value - C64::new(0.0, 2.0)).norm() < 1e-12);
    }

    #[test]
    fn local_stage_recovers_exact_parameters_from_a_perturbed_start() {
        let m = template();
        let data = MeasuredData::synthetic(&m).unwrap();
        let obj = Objective::new(&data, Weighting::Balanced, "syn").unwrap();
        let truth = m.elements.to_array();
        let start: [f64; 16] =
            std::array::from_fn(|i| truth[i] * if i % 2 == 0 { 1.2 } else { 0.85 });
        let settings = FitSettings {
            generations: 0,
            ..Default::default()
        };
        let rep = fit(
            &m,
            &obj,
            &settings,
            Some(&ElementParams::from_array(&start)),
        )
        .unwrap();
        assert!(rep.error_final < 0.05 * rep.error_global, "{rep:?}");
    }
}
