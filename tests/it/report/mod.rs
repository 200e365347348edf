//! Tests of `src/report/mod.rs` (`deltatwin::report`).

/// The unit tests of `src/report/mod.rs`, moved here so that the crate's tests are one binary
/// (issue 11); they use its public API.
mod unit {
    use deltatwin::report::*;

    #[test]
    fn atomic_write_replaces_the_file_whole() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("sub/r.json");
        write_json(&p, &serde_json::json!({"a": 1})).unwrap();
        write_json(&p, &serde_json::json!({"a": 2})).unwrap();
        let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&p).unwrap()).unwrap();
        assert_eq!(v["a"], 2);
        // No temporary files left behind.
        assert_eq!(std::fs::read_dir(p.parent().unwrap()).unwrap().count(), 1);
    }

    #[test]
    fn csv_quotes_what_needs_quoting() {
        let mut t = Table::new("t", &["a", "b"]);
        t.push(vec!["1,5".into(), "say \"hi\"".into()]).unwrap();
        assert_eq!(t.to_csv(), "a,b\n\"1,5\",\"say \"\"hi\"\"\"\n");
        assert!(t.push(vec!["x".into()]).is_err());
    }

    #[test]
    fn comparison_status() {
        let c = Comparison {
            quantity: "x".into(),
            unit: "N".into(),
            thesis: 955.0,
            twin: 950.0,
            tolerance: Some(10.0),
        };
        assert_eq!(c.within(), Some(true));
        assert!(comparisons_markdown("T", &[c]).unwrap().contains("within"));
    }
}
mod plot;
