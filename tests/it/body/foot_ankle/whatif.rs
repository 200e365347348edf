//! Tests of `src/body/foot_ankle/whatif.rs` (`deltatwin::body::foot_ankle::whatif`).

/// The unit tests of `src/body/foot_ankle/whatif.rs`, moved here so that the crate's tests are one binary
/// (issue 11); they use its public API.
mod unit {
    use deltatwin::body::foot_ankle::whatif::*;

    use deltatwin::body::foot_ankle::RelativeAngleConvention;
    use std::path::Path;

    #[test]
    fn shipped_example_parses_and_points_at_the_shipped_params() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/whatif/insole_foot.toml");
        let w = InsoleWhatIf::load(&path).unwrap();
        assert_eq!(w.foot.set, "table25");
        assert_eq!(w.foot.convention, RelativeAngleConvention::SubtractedAnkle);
        let p = w.params_path(&path).unwrap();
        assert!(p.exists(), "{}", p.display());
        assert!(w.insole.stiffness_n_per_m > 0.0);
    }

    #[test]
    fn rejects_unknown_keys_and_bad_values() {
        let ok = "[foot]\nset = \"table25\"\n[insole]\nstiffness_n_per_m = 1e5\ndamping_n_s_per_m = 5.0\n";
        assert!(InsoleWhatIf::parse(ok, "a.toml").is_ok());
        let e = InsoleWhatIf::parse(&ok.replace("set =", "colour = 1\nset ="), "a.toml");
        assert!(e.unwrap_err().to_string().contains("colour"));
        let e = InsoleWhatIf::parse(&ok.replace("1e5", "-1e5"), "a.toml").unwrap_err();
        assert!(e.to_string().contains("insole.stiffness_n_per_m"), "{e}");
    }
}
