//! Tests of `deltatwin::scenario`: the shipped files and the runner.

mod exposure;
mod files;
mod fuzz;
pub(crate) mod run;

/// The unit tests of `src/scenario/mod.rs`, moved here so that the crate's tests are one binary
/// (issue 11); they use its public API.
mod unit {
    use deltatwin::scenario::*;
    use std::path::Path;

    const GOOD: &str = r#"
[scenario]
name = "pr3"
seed = 7
[machine]
model = "../models/delta_shaker.toml"
[excitation]
kind = "multisine"
axes = ["x", "y", "z"]
band_hz = [1.0, 100.0]
duration_s = 120.0
rms_mps2 = 1.0
period_s = 1.0
"#;

    fn parse(t: &str) -> Result<Scenario, ScenarioError> {
        Scenario::parse(t, Path::new("s.toml"))
    }

    #[test]
    fn a_good_scenario_parses_with_defaults() {
        let s = parse(GOOD).unwrap();
        assert_eq!(s.sensors.rate_hz, 1024.0);
        assert_eq!(s.payload, Payload::None);
        assert_eq!(s.compensation.mode, CompensationMode::None);
    }

    #[test]
    fn regression_unknown_key_is_refused_with_line_and_column() {
        let e = parse(&GOOD.replace("rms_mps2 = 1.0", "rms_mps = 1.0")).unwrap_err();
        let m = e.to_string();
        assert!(m.contains("rms_mps") && m.contains("line"), "{m}");
    }

    #[test]
    fn regression_wrong_type_is_refused() {
        let e = parse(&GOOD.replace("duration_s = 120.0", "duration_s = \"long\"")).unwrap_err();
        assert!(e.to_string().contains("duration_s"), "{e}");
    }

    #[test]
    fn regression_negative_duration_is_refused_with_key_and_value() {
        let e = parse(&GOOD.replace("duration_s = 120.0", "duration_s = -1.0")).unwrap_err();
        let m = e.to_string();
        assert!(
            m.contains("excitation.duration_s") && m.contains("-1"),
            "{m}"
        );
    }

    #[test]
    fn regression_band_above_nyquist_is_refused() {
        let e = parse(&GOOD.replace("[1.0, 100.0]", "[1.0, 600.0]")).unwrap_err();
        let m = e.to_string();
        assert!(m.contains("excitation.band_hz") && m.contains("512"), "{m}");
    }

    #[test]
    fn regression_fractional_segment_is_refused_before_running() {
        let e = parse(&format!("{GOOD}[analysis]\nsegment_s = 0.0001\n")).unwrap_err();
        assert!(e.to_string().contains("analysis.segment_s"), "{e}");
    }

    #[test]
    fn regression_identification_needs_several_periods() {
        let t = GOOD.replace("period_s = 1.0", "period_s = 30.0")
            + "[compensation]\nmode = \"per_axis\"\nidentification_s = 60.0\n";
        let e = parse(&t).unwrap_err();
        assert!(
            e.to_string().contains("compensation.identification_s"),
            "{e}"
        );
    }

    #[test]
    fn regression_non_integer_sine_frequency_is_refused() {
        let t = r#"
[scenario]
name = "s"
seed = 1
[machine]
model = "m.toml"
[excitation]
kind = "sine"
axes = ["x"]
freq_hz = [12.5]
rms_mps2 = 1.0
duration_s = 4.0
"#;
        let e = parse(t).unwrap_err();
        assert!(e.to_string().contains("excitation.freq_hz[0]"), "{e}");
    }

    #[test]
    fn period_must_divide_the_duration() {
        let e = parse(&GOOD.replace("period_s = 1.0", "period_s = 0.7")).unwrap_err();
        assert!(e.to_string().contains("excitation.period_s"), "{e}");
    }
}
