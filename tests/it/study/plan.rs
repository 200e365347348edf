//! The plan: grids, samples, the sealed manifest.

use super::{LINEAR, grid, load, quick_scenario};
use deltatwin::model::named::ModelSource;
use deltatwin::study::plan::{self, Design};
use deltatwin::study::{DesignRequest, Manifest, Sampling, SpreadSpec, StudyError};
use proptest::prelude::*;

fn sampled(method: Sampling, samples: usize, seed: u64, keys: &[(&str, f64)]) -> DesignRequest {
    DesignRequest::Sampled {
        method,
        samples,
        seed,
        spread: keys
            .iter()
            .map(|(k, rel)| SpreadSpec {
                key: k.to_string(),
                rel: *rel,
            })
            .collect(),
        reseed: false,
    }
}

#[test]
fn grid_is_the_full_factorial_first_key_slowest() {
    let dir = tempfile::tempdir().unwrap();
    let base = load(&quick_scenario(dir.path()));
    let m = plan::plan(&base, &grid("16.8,2.4", "1.0,2.0,4.0"), LINEAR).unwrap();
    let rows: Vec<(String, Vec<String>)> = m
        .variants
        .iter()
        .map(|v| {
            (
                v.id.clone(),
                v.overrides.iter().map(|o| o.value.clone()).collect(),
            )
        })
        .collect();
    let expect = [
        ("v0000", ["16.8", "1.0"]),
        ("v0001", ["16.8", "2.0"]),
        ("v0002", ["16.8", "4.0"]),
        ("v0003", ["2.4", "1.0"]),
        ("v0004", ["2.4", "2.0"]),
        ("v0005", ["2.4", "4.0"]),
    ];
    assert_eq!(rows.len(), expect.len());
    for ((id, values), (eid, evalues)) in rows.iter().zip(expect) {
        assert_eq!(id, eid);
        assert_eq!(values, &evalues.map(String::from));
    }
    // Every variant keeps the scenario's seed, and the variants' scenarios all differ.
    assert!(m.variants.iter().all(|v| v.seed == 21));
    let mut hashes: Vec<&str> = m
        .variants
        .iter()
        .map(|v| v.scenario_sha256.as_str())
        .collect();
    hashes.sort();
    hashes.dedup();
    assert_eq!(hashes.len(), 6);
}

#[test]
fn plan_is_deterministic_from_its_inputs() {
    let dir = tempfile::tempdir().unwrap();
    let base = load(&quick_scenario(dir.path()));
    let req = |seed| {
        sampled(
            Sampling::LatinHypercube,
            16,
            seed,
            &[
                ("machine.overrides.rail_stiffness_factor", 0.2),
                ("machine.overrides.screw_stiffness_factor", 0.1),
            ],
        )
    };
    let a = plan::plan(&base, &req(7), LINEAR).unwrap();
    let b = plan::plan(&base, &req(7), LINEAR).unwrap();
    assert_eq!(a, b);
    assert_eq!(a.digest, a.content_digest());
    let c = plan::plan(&base, &req(8), LINEAR).unwrap();
    assert_ne!(a.variants[0].overrides, c.variants[0].overrides);
    assert_ne!(a.digest, c.digest);
}

#[test]
fn spread_nominal_comes_from_the_scenario_the_model_or_a_factor() {
    let dir = tempfile::tempdir().unwrap();
    let path = quick_scenario(dir.path());
    let text = std::fs::read_to_string(&path).unwrap().replace(
        "[machine]\n",
        "[machine]\noverrides = { platform_mass_kg = 10.0 }\n",
    );
    std::fs::write(&path, text).unwrap();
    let base = load(&path);
    let key = "compliance.link.twist_stiffness_nm_per_rad";
    let model_value = ModelSource::read(base.resolve(&base.scenario.machine.model))
        .unwrap()
        .get(key)
        .unwrap();
    let m = plan::plan(
        &base,
        &sampled(
            Sampling::MonteCarlo,
            4,
            1,
            &[
                ("machine.overrides.platform_mass_kg", 0.2),
                (&format!("machine.parameters.{key}"), 0.2),
                ("machine.overrides.link_mass_factor", 0.2),
            ],
        ),
        LINEAR,
    )
    .unwrap();
    let Design::Sampled { spread, .. } = &m.design else {
        panic!("a sampled design")
    };
    let nominals: Vec<f64> = spread.iter().map(|s| s.nominal).collect();
    assert_eq!(nominals, [10.0, model_value, 1.0]);
    // Every value within nominal × (1 ± rel).
    for v in &m.variants {
        for (o, s) in v.overrides.iter().zip(spread) {
            let x: f64 = o.value.parse().unwrap();
            assert!((x / s.nominal - 1.0).abs() <= s.rel, "{} = {x}", o.key);
        }
    }
    // A key with no nominal anywhere is refused, naming it.
    let e = plan::plan(
        &base,
        &sampled(
            Sampling::MonteCarlo,
            4,
            1,
            &[("machine.overrides.coulomb_friction_n", 0.2)],
        ),
        LINEAR,
    )
    .unwrap_err();
    assert!(
        matches!(e, StudyError::NoNominal { ref key } if key.ends_with("coulomb_friction_n")),
        "{e}"
    );
}

#[test]
fn a_bad_variant_value_is_refused_before_anything_runs() {
    let dir = tempfile::tempdir().unwrap();
    let base = load(&quick_scenario(dir.path()));
    let e = plan::plan(&base, &grid("16.8,-1.0", "1.0"), LINEAR).unwrap_err();
    assert!(e.is_input());
    assert!(e.to_string().contains("platform_mass_kg"), "{e}");
    // A misspelt key is refused like any unknown scenario key.
    let typo = DesignRequest::Grid(vec![
        deltatwin::study::Variation::parse("machine.overrides.platfrom_mass_kg=2.4").unwrap(),
    ]);
    assert!(plan::plan(&base, &typo, LINEAR).is_err());
}

#[test]
fn reseed_gives_each_variant_its_own_seed_and_keeps_the_parameters() {
    let dir = tempfile::tempdir().unwrap();
    let base = load(&quick_scenario(dir.path()));
    let keys = [("machine.overrides.rail_stiffness_factor", 0.2)];
    let common = plan::plan(&base, &sampled(Sampling::MonteCarlo, 5, 3, &keys), LINEAR).unwrap();
    let DesignRequest::Sampled {
        method,
        samples,
        seed,
        spread,
        ..
    } = sampled(Sampling::MonteCarlo, 5, 3, &keys)
    else {
        unreachable!()
    };
    let reseeded = plan::plan(
        &base,
        &DesignRequest::Sampled {
            method,
            samples,
            seed,
            spread,
            reseed: true,
        },
        LINEAR,
    )
    .unwrap();
    let mut seeds: Vec<u64> = reseeded.variants.iter().map(|v| v.seed).collect();
    assert!(seeds.iter().all(|&s| s != 21));
    seeds.sort();
    seeds.dedup();
    assert_eq!(seeds.len(), 5);
    for (a, b) in common.variants.iter().zip(&reseeded.variants) {
        assert_eq!(
            a.overrides[0], b.overrides[0],
            "the parameters do not move with reseed"
        );
        assert_eq!(b.overrides[1].key, "scenario.seed");
    }
}

#[test]
fn regression_manifest_edited_by_hand_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let base = load(&quick_scenario(dir.path()));
    let m = plan::plan(&base, &grid("16.8,2.4", "1.0"), LINEAR).unwrap();
    let study = dir.path().join("study");
    m.save(&study).unwrap();
    assert_eq!(Manifest::load(&study).unwrap(), m);
    let file = study.join(plan::MANIFEST_FILE);
    let text = std::fs::read_to_string(&file).unwrap();
    std::fs::write(&file, text.replacen("\"2.4\"", "\"3.4\"", 1)).unwrap();
    let e = Manifest::load(&study).unwrap_err();
    assert!(e.is_input());
    let msg = e.to_string();
    assert!(
        msg.contains("manifest.json") && msg.contains("digest"),
        "{msg}"
    );
    // Not JSON at all: refused the same way.
    std::fs::write(&file, "{ not json").unwrap();
    assert!(
        Manifest::load(&study)
            .unwrap_err()
            .to_string()
            .contains("not a study manifest")
    );
}

#[test]
fn a_second_plan_into_the_same_directory_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let base = load(&quick_scenario(dir.path()));
    let study = dir.path().join("study");
    let a = plan::plan(&base, &grid("16.8,2.4", "1.0"), LINEAR).unwrap();
    deltatwin::study::save_plan(&study, &a).unwrap();
    // The same plan again is kept (a resumed local study); another one is refused.
    deltatwin::study::save_plan(&study, &a).unwrap();
    let b = plan::plan(&base, &grid("16.8,2.5", "1.0"), LINEAR).unwrap();
    let e = deltatwin::study::save_plan(&study, &b).unwrap_err();
    assert!(matches!(e, StudyError::PlanMismatch { .. }), "{e}");
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    /// Latin hypercube: for every key, exactly one sample in each of the `n` equal strata of
    /// nominal × (1 ± rel).
    #[test]
    fn latin_hypercube_puts_one_sample_in_each_stratum(n in 2usize..24, seed in 0u64..1000) {
        let dir = tempfile::tempdir().unwrap();
        let base = load(&quick_scenario(dir.path()));
        let keys = [
            ("machine.overrides.rail_stiffness_factor", 0.3),
            ("machine.overrides.screw_stiffness_factor", 0.5),
        ];
        let m = plan::plan(&base, &sampled(Sampling::LatinHypercube, n, seed, &keys), LINEAR)
            .unwrap();
        prop_assert_eq!(m.variants.len(), n);
        for (j, (_, rel)) in keys.iter().enumerate() {
            let mut strata: Vec<usize> = m
                .variants
                .iter()
                .map(|v| {
                    let x: f64 = v.overrides[j].value.parse().unwrap();
                    let u = ((x - 1.0) / rel + 1.0) / 2.0;
                    ((u * n as f64).floor() as usize).min(n - 1)
                })
                .collect();
            strata.sort();
            prop_assert_eq!(strata, (0..n).collect::<Vec<_>>());
        }
    }
}

#[test]
fn regression_a_key_given_twice_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let base = load(&quick_scenario(dir.path()));
    let twice = DesignRequest::Grid(vec![
        deltatwin::study::Variation::parse("machine.overrides.platform_mass_kg=16.8").unwrap(),
        deltatwin::study::Variation::parse("machine.overrides.platform_mass_kg=2.4").unwrap(),
    ]);
    let e = plan::plan(&base, &twice, LINEAR).unwrap_err();
    assert!(matches!(e, StudyError::DuplicateKey { .. }), "{e}");
}

/// A parameter-file value out of the model's range is refused at plan time, not in every task.
#[test]
fn regression_a_parameter_value_out_of_range_is_refused_at_plan_time() {
    let dir = tempfile::tempdir().unwrap();
    let base = load(&quick_scenario(dir.path()));
    let bad = DesignRequest::Grid(vec![
        deltatwin::study::Variation::parse(
            "machine.parameters.compliance.link.twist_stiffness_nm_per_rad=7.0e4,-5.0",
        )
        .unwrap(),
    ]);
    let e = plan::plan(&base, &bad, LINEAR).unwrap_err();
    assert!(
        e.is_input() && e.to_string().contains("twist_stiffness_nm_per_rad"),
        "{e}"
    );
}

/// A digest recomputed by hand does not let a malformed manifest through: an id that names a
/// path outside `variants/`, or no variants at all.
#[test]
fn regression_a_resealed_manifest_with_a_bad_id_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let base = load(&quick_scenario(dir.path()));
    let study = dir.path().join("study");
    let good = plan::plan(&base, &grid("16.8,2.4", "1.0"), LINEAR).unwrap();
    for edit in [
        |m: &mut Manifest| m.variants[1].id = "../../escape".into(),
        |m: &mut Manifest| m.variants.clear(),
        |m: &mut Manifest| m.scenario.sha256 = "é".into(),
    ] {
        let mut m = good.clone();
        edit(&mut m);
        m.digest = m.content_digest();
        let _ = std::fs::remove_dir_all(&study);
        std::fs::create_dir_all(&study).unwrap();
        std::fs::write(
            study.join(plan::MANIFEST_FILE),
            serde_json::to_string(&m).unwrap(),
        )
        .unwrap();
        let e = Manifest::load(&study).unwrap_err();
        assert!(
            e.is_input() && e.to_string().contains("manifest.json"),
            "{e}"
        );
    }
}
