//! Fuzzed foot-ankle inputs (issue 16): random edits of the shipped parameter file and of a
//! measured-data CSV through their parsers. Each case must return a result, never panic.

use crate::common::{fuzzed, repo_path};
use deltatwin::body::foot_ankle::FootAnkleFile;
use deltatwin::body::foot_ankle::fit::MeasuredData;
use proptest::prelude::*;

const CSV: &str =
    "function,freq_hz,re,im\nAM,2,1.0,0.0\nAM,10,0.9,-0.1\nT1,10,1.2,0.3\nT5,40,0.2,-0.5\n";

proptest! {
    #![proptest_config(ProptestConfig { cases: 1000, ..ProptestConfig::default() })]

    #[test]
    fn fuzzed_foot_parameter_files_never_panic(
        t in fuzzed(std::fs::read_to_string(repo_path("models/foot_ankle.toml")).unwrap(), 6)
    ) {
        let _ = FootAnkleFile::from_toml_str(&t, "fuzz.toml");
    }

    #[test]
    fn fuzzed_measured_csv_never_panics(t in fuzzed(CSV.to_string(), 6)) {
        let _ = MeasuredData::parse(&t, "fuzz.csv");
    }
}
