//! Tests of `deltatwin::record`.

mod layout;
mod readback;

/// The unit tests of `src/record/mod.rs`, moved here so that the crate's tests are one binary
/// (issue 11); they use its public API.
mod unit {
    use deltatwin::record::*;

    #[test]
    fn recording_is_renamed_into_place_only_when_finished() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("run.rrd");
        let r = Recorder::create(&target, "unit").unwrap();
        r.log_series("signals/test/x", "x", &[0.0, 0.5, 1.0], &[1.0, 2.0, 3.0])
            .unwrap();
        assert!(!target.exists());
        let p = r.finish().unwrap();
        assert_eq!(p, target);
        let bytes = std::fs::read(&target).unwrap();
        assert!(bytes.len() > 100);
        assert!(!dir.path().join("run.rrd.partial").exists());
    }

    #[test]
    fn mismatched_lengths_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        let r = Recorder::create(dir.path().join("x.rrd"), "unit").unwrap();
        let e = r
            .log_series("signals/a", "a", &[0.0], &[1.0, 2.0])
            .unwrap_err();
        assert!(matches!(
            e,
            RecordError::Length {
                times: 1,
                values: 2,
                ..
            }
        ));
    }
}
