//! Tests of `src/body/foot_ankle/params.rs` (`deltatwin::body::foot_ankle::params`).

/// The unit tests of `src/body/foot_ankle/params.rs`, moved here so that the crate's tests are one binary
/// (issue 11); they use its public API.
mod unit {
    use deltatwin::body::foot_ankle::params::*;

    #[test]
    fn builtin_file_holds_tables_24_25_27() {
        let f = FootAnkleFile::builtin();
        assert_eq!(f.segments.s4.inertia_kg_m2, 28e-5);
        assert_eq!(f.segments.s2.length_m, 0.07);
        let t25 = f.set("table25", "x").unwrap();
        assert_eq!(t25.c_c, 3.43e6);
        assert_eq!(t25.k_b, 26.0);
        let t27 = f.set("table27", "x").unwrap();
        assert_eq!(t27.k_h, 1.0e7);
        assert_eq!(t27.c_f, 0.0);
    }

    #[test]
    fn unknown_key_is_rejected_with_file_name() {
        let text = DEFAULT_PARAMS_TOML.replace("k_a = 1.06e6", "k_a = 1.06e6\nk_z = 1.0");
        let e = FootAnkleFile::from_toml_str(&text, "my.toml").unwrap_err();
        let msg = e.to_string();
        assert!(matches!(e, ParamsError::Parse { .. }));
        assert!(msg.contains("my.toml") && msg.contains("k_z"), "{msg}");
    }

    #[test]
    fn negative_value_names_file_key_and_value() {
        let text = DEFAULT_PARAMS_TOML.replace("k_d = 2.63e4", "k_d = -2.63e4");
        let e = FootAnkleFile::from_toml_str(&text, "my.toml").unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains("my.toml"), "{msg}");
        assert!(msg.contains("sets.table25.k_d"), "{msg}");
        assert!(msg.contains("-26300"), "{msg}");
    }

    #[test]
    fn non_finite_value_is_rejected() {
        let text = DEFAULT_PARAMS_TOML.replace("mass_kg = 0.098", "mass_kg = nan");
        let e = FootAnkleFile::from_toml_str(&text, "my.toml").unwrap_err();
        assert!(e.to_string().contains("segments.s1.mass_kg"), "{e}");
        let text = DEFAULT_PARAMS_TOML.replace("c_h = 1.78e3", "c_h = inf");
        let e = FootAnkleFile::from_toml_str(&text, "my.toml").unwrap_err();
        assert!(e.to_string().contains("sets.table25.c_h"), "{e}");
    }

    #[test]
    fn unknown_set_lists_available() {
        let f = FootAnkleFile::builtin();
        let e = f.set("table26", "f.toml").unwrap_err();
        assert!(e.to_string().contains("table25, table27"), "{e}");
    }
}
