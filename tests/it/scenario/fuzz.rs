//! Fuzzed scenario files (issue 16): random edits of every shipped scenario through the parser
//! and the validation `check` and `run` share. Each case must return a result — accepted or a
//! typed error — and never panic. The number of cases is stated in the README ("Fuzzing");
//! failures found are kept by proptest in `proptest-regressions/` (the corpus) and replayed
//! first.

use crate::common::{fuzzed, repo_path};
use deltatwin::scenario::Scenario;
use proptest::prelude::*;
use std::path::Path;

fn shipped(name: &str) -> String {
    std::fs::read_to_string(repo_path("scenarios").join(name)).unwrap()
}

fn parse_and_validate(text: &str) {
    // `parse` validates too; the budget estimate must also stay finite-or-refused.
    if let Ok(s) = Scenario::parse(text, Path::new("scenarios/fuzz.toml")) {
        let _ = s.validate(Path::new("scenarios/fuzz.toml"));
        let _ = s.simulated_s();
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 1500, ..ProptestConfig::default() })]

    #[test]
    fn fuzzed_multisine_scenarios_never_panic(t in fuzzed(shipped("crosstalk_x_1.toml"), 6)) {
        parse_and_validate(&t);
    }

    #[test]
    fn fuzzed_sine_and_stepped_sine_scenarios_never_panic(
        t in fuzzed(shipped("sine_edges_x.toml") + &shipped("stepped_sine_x_1.toml"), 6)
    ) {
        parse_and_validate(&t);
    }

    #[test]
    fn fuzzed_noise_and_design_scenarios_never_panic(
        t in fuzzed(shipped("drive_frf.toml") + &shipped("design_forces.toml"), 6)
    ) {
        parse_and_validate(&t);
    }
}
