//! The named what-ifs (`src/study/whatif.rs`) and the named design of a study
//! (`study::plan::Design::Named`): one table of presets read the same way by the mode table and
//! the scenario path; the list's refusals; a named study planned, run and merged.

use super::{LINEAR, load, local_linear, quick_scenario};
use deltatwin::study::plan::{self, Design, NamedVariant, WHATIF_KEY};
use deltatwin::study::whatif::{PRESETS, parse_list};
use deltatwin::study::{self, DesignRequest, StudyError};

/// The named design of these what-ifs.
fn named(ws: &[deltatwin::study::whatif::WhatIf]) -> DesignRequest {
    DesignRequest::Named(
        ws.iter()
            .map(|w| NamedVariant {
                name: w.name.clone(),
                overrides: w.overrides(),
            })
            .collect(),
    )
}

/// Each preset's keys, applied to a scenario file as a study applies them, give the same
/// `[machine.overrides]` as the preset read directly (the mode table's path).
#[test]
fn every_preset_reads_the_same_through_the_scenario_and_directly() {
    let dir = tempfile::tempdir().unwrap();
    let base = load(&quick_scenario(dir.path()));
    for (i, p) in PRESETS.iter().enumerate() {
        let w = &parse_list(p.name, 1).unwrap()[0];
        assert_eq!(w.parts, [i]);
        let (sc, _) = study::variation::apply(&base, &w.overrides()).unwrap();
        assert_eq!(
            sc.scenario.machine.overrides,
            w.machine_overrides(),
            "{}",
            p.name
        );
        // Every preset but the baseline changes something.
        assert_eq!(p.overrides.is_empty(), i == 0, "{}", p.name);
    }
}

#[test]
fn a_joined_what_if_sets_every_part_and_baseline_adds_nothing() {
    let ws = parse_list("light-platform+rails2, rails2+baseline", 2).unwrap();
    let o = ws[0].machine_overrides();
    assert_eq!(o.platform_mass_kg, Some(2.4));
    assert_eq!(o.rail_stiffness_factor, Some(2.0));
    assert_eq!(ws[1].part_names(), ["rails2"]);
    assert_eq!(ws[1].name, "rails2+baseline");
}

#[test]
fn a_bad_what_if_list_is_refused_naming_the_item() {
    match parse_list("baseline,rails3", 1) {
        Err(StudyError::WhatIfName { name, item, known }) => {
            assert_eq!((name.as_str(), item.as_str()), ("rails3", "rails3"));
            assert!(known.contains("light-platform"));
        }
        other => panic!("{other:?}"),
    }
    assert!(matches!(
        parse_list("rails2,rails2+baseline", 1),
        Err(StudyError::WhatIfTwice { item }) if item == "rails2+baseline"
    ));
    assert!(matches!(
        parse_list(" , ", 1),
        Err(StudyError::WhatIfCount { found: 0, .. })
    ));
    assert!(matches!(
        parse_list("baseline", 2),
        Err(StudyError::WhatIfCount {
            found: 1,
            expected: 2,
            ..
        })
    ));
}

/// A named study: the variants in the list's order with their overrides, listed by name in the
/// merged report, and the what-ifs change the physics.
#[test]
fn a_named_study_runs_each_what_if_and_lists_it_by_name() {
    let tmp = tempfile::tempdir().unwrap();
    let base = load(&quick_scenario(tmp.path()));
    let ws = parse_list("baseline,light-platform,anchored", 2).unwrap();
    let request = named(&ws);
    let m = plan::plan(&base, &request, LINEAR).unwrap();
    assert!(matches!(&m.design, Design::Named { whatif } if whatif.len() == 3));
    assert_eq!(m.keys(), [WHATIF_KEY]);
    assert_eq!(m.variants[0].overrides, []);
    assert_eq!(m.variants[1].overrides, ws[1].overrides());
    let dir = tmp.path().join("named");
    let (r, summary) = local_linear(&base, &request, &dir);
    assert!(summary.complete);
    let names: Vec<&str> = r.variants.iter().map(|v| v.values[0].as_str()).collect();
    assert_eq!(names, ["baseline", "light-platform", "anchored"]);
    let md = std::fs::read_to_string(dir.join("study.md")).unwrap();
    assert!(md.contains("3 named what-ifs"), "{md}");
    assert!(md.contains("`light-platform` (`machine.overrides.platform_mass_kg` = 2.4)"));
    let column =
        |k: usize| -> Vec<&String> { r.table.rows.iter().map(|row| &row[3 + k]).collect() };
    assert_ne!(column(0), column(1));
    assert_ne!(column(0), column(2));
}

/// The presets set each key once (joined, a key set twice would be ambiguous), and a preset is
/// marked compliant-only exactly when the runner refuses it on the rigid machine.
#[test]
fn preset_keys_are_unique_and_compliant_only_matches_the_runner() {
    let mut keys: Vec<&str> = PRESETS
        .iter()
        .flat_map(|p| p.overrides.iter().map(|(k, _)| *k))
        .collect();
    let n = keys.len();
    keys.sort_unstable();
    keys.dedup();
    assert_eq!(keys.len(), n, "{keys:?}");
    let dir = tempfile::tempdir().unwrap();
    // On the rigid machine (the compliant one, the default, takes every preset).
    let file = quick_scenario(dir.path());
    crate::common::make_rigid(&file);
    let base = load(&file);
    assert_eq!(base.scenario.machine.overrides.rigid, Some(true));
    for p in &PRESETS {
        let w = &parse_list(p.name, 1).unwrap()[0];
        let (sc, _) = study::variation::apply(&base, &w.overrides()).unwrap();
        let machine = deltatwin::job::scenario_machine(&sc).unwrap();
        let refused = deltatwin::sim::scenario_plant(&machine, &sc).is_err();
        assert_eq!(refused, p.compliant_only, "{}", p.name);
    }
}

/// Regression: a named manifest whose what-if list does not match its variants (edited by hand,
/// digest recomputed) would label the variants wrongly; it is refused on load.
#[test]
fn regression_a_named_manifest_whose_whatifs_do_not_match_its_variants_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let base = load(&quick_scenario(tmp.path()));
    let request = named(&parse_list("baseline,light-platform", 2).unwrap());
    let good = plan::plan(&base, &request, LINEAR).unwrap();
    let study_dir = tmp.path().join("study");
    for edit in [
        |m: &mut deltatwin::study::Manifest| {
            if let Design::Named { whatif } = &mut m.design {
                whatif.pop();
            }
        },
        |m: &mut deltatwin::study::Manifest| {
            if let Design::Named { whatif } = &mut m.design {
                whatif.swap(0, 1);
            }
        },
    ] {
        let mut m = good.clone();
        edit(&mut m);
        m.digest = m.content_digest();
        let _ = std::fs::remove_dir_all(&study_dir);
        std::fs::create_dir_all(&study_dir).unwrap();
        std::fs::write(
            study_dir.join(plan::MANIFEST_FILE),
            serde_json::to_string(&m).unwrap(),
        )
        .unwrap();
        let e = deltatwin::study::Manifest::load(&study_dir).unwrap_err();
        assert!(e.is_input() && e.to_string().contains("what-if"), "{e}");
    }
}
