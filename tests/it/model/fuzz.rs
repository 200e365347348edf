//! Fuzzed model files (issue 16): random edits of the shipped parameter file and URDF through
//! `Machine::load` (size cap, nesting guard, URDF conversion, checks, ranges, derived
//! geometry). Each case must return a result, never panic. Corpus: `proptest-regressions/`.

use crate::common::{fuzzed, repo_path};
use deltatwin::model::Machine;
use proptest::prelude::*;

fn shipped(name: &str) -> String {
    std::fs::read_to_string(repo_path("models").join(name)).unwrap()
}

fn load(toml: &str, urdf: &str) {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("delta_shaker.toml"), toml).unwrap();
    std::fs::write(dir.path().join("delta_shaker.urdf"), urdf).unwrap();
    let _ = Machine::load(dir.path().join("delta_shaker.toml"));
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    #[test]
    fn fuzzed_parameter_files_never_panic(t in fuzzed(shipped("delta_shaker.toml"), 6)) {
        load(&t, &shipped("delta_shaker.urdf"));
    }

    #[test]
    fn fuzzed_urdf_files_never_panic(u in fuzzed(shipped("delta_shaker.urdf"), 6)) {
        load(&shipped("delta_shaker.toml"), &u);
    }
}
