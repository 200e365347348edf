//! The layers of `ARCHITECTURE.md`, checked on the source: which top-level module imports which
//! (every `crate::<module>` path outside comments), no cycle between top-level modules, and the
//! pure modules free of the engine, the recorder, the runner and the report.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

const MODULES: [&str; 19] = [
    "thesis",
    "limits",
    "linear",
    "exchange",
    "exact_arrays",
    "kinematics",
    "signal",
    "analysis",
    "compensate",
    "body",
    "model",
    "design",
    "record",
    "scenario",
    "sim",
    "report",
    "job",
    "study",
    "calibration",
];

/// What each top-level module may import (ARCHITECTURE.md, "Layers").
fn allowed(module: &str) -> &'static [&'static str] {
    match module {
        "thesis" | "limits" | "exact_arrays" | "kinematics" | "signal" | "linear" => &[],
        "exchange" => &["linear"],
        "analysis" => &["signal"],
        "compensate" => &["analysis", "signal"],
        "body" => &["limits", "signal", "analysis"],
        "model" => &["limits", "kinematics", "exact_arrays"],
        "design" => &["limits", "model", "kinematics"],
        "record" => &["model", "kinematics"],
        "scenario" => &[
            "limits",
            "thesis",
            "exact_arrays",
            "kinematics",
            "signal",
            "analysis",
            "compensate",
            "body",
            "model",
            "design",
            "record",
        ],
        "sim" => &[
            "limits",
            "linear",
            "thesis",
            "exact_arrays",
            "kinematics",
            "signal",
            "analysis",
            "compensate",
            "body",
            "model",
            "design",
            "record",
            "scenario",
        ],
        "report" => &["thesis", "scenario", "analysis", "signal"],
        "job" => &["scenario", "record", "report", "model"],
        "study" => &["limits", "job", "scenario", "report", "model"],
        "calibration" => &[
            "limits", "linear", "model", "sim", "report", "thesis", "scenario",
        ],
        other => panic!("unknown module {other}"),
    }
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The top-level modules a file's code (comments and doc comments left out) names as
/// `crate::<module>`.
fn imports_of(text: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    for line in text.lines() {
        let code = line.split("//").next().unwrap_or("");
        for (i, _) in code.match_indices("crate::") {
            let rest = &code[i + "crate::".len()..];
            let name: String = rest
                .chars()
                .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                .collect();
            if MODULES.contains(&name.as_str()) {
                out.insert(name);
            }
        }
    }
    out
}

fn import_graph() -> BTreeMap<String, BTreeSet<String>> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut graph = BTreeMap::new();
    for m in MODULES {
        let mut files = Vec::new();
        let dir = src.join(m);
        if dir.is_dir() {
            rust_files(&dir, &mut files);
        }
        let file = src.join(format!("{m}.rs"));
        if file.is_file() {
            files.push(file);
        }
        assert!(!files.is_empty(), "module {m} has no source under src/");
        let mut deps = BTreeSet::new();
        for f in files {
            deps.extend(imports_of(&std::fs::read_to_string(f).unwrap()));
        }
        deps.remove(m);
        graph.insert(m.to_string(), deps);
    }
    graph
}

#[test]
fn every_module_imports_only_its_allowed_layers() {
    let mut breaches = Vec::new();
    for (m, deps) in import_graph() {
        for d in deps {
            if !allowed(&m).contains(&d.as_str()) {
                breaches.push(format!("{m} → {d}"));
            }
        }
    }
    assert!(
        breaches.is_empty(),
        "imports outside ARCHITECTURE.md's layers: {breaches:?}"
    );
}

#[test]
fn top_level_modules_have_no_import_cycle() {
    let graph = import_graph();
    // Kahn's algorithm: what cannot be ordered is on a cycle.
    let mut indegree: BTreeMap<&str, usize> = graph.keys().map(|k| (k.as_str(), 0)).collect();
    for deps in graph.values() {
        for d in deps {
            *indegree.get_mut(d.as_str()).unwrap() += 1;
        }
    }
    let mut ready: Vec<&str> = indegree
        .iter()
        .filter(|(_, n)| **n == 0)
        .map(|(k, _)| *k)
        .collect();
    let mut ordered = 0;
    while let Some(m) = ready.pop() {
        ordered += 1;
        for d in &graph[m] {
            let n = indegree.get_mut(d.as_str()).unwrap();
            *n -= 1;
            if *n == 0 {
                ready.push(d);
            }
        }
    }
    let cyclic: Vec<_> = indegree
        .iter()
        .filter(|(_, n)| **n > 0)
        .map(|(k, _)| *k)
        .collect();
    assert_eq!(
        ordered,
        graph.len(),
        "modules on an import cycle: {cyclic:?}"
    );
}

#[test]
fn the_import_scanner_sees_paths_in_code_and_not_in_comments() {
    let deps = imports_of(
        "use crate::sim::Twin;\n//! see [`crate::report`]\nlet x = crate::signal::rms(&v); // crate::record",
    );
    assert_eq!(
        deps,
        BTreeSet::from(["sim".to_string(), "signal".to_string()])
    );
}
