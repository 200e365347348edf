//! The merge: complete and partial sets, a sampled study's distributions and sensitivities.

use super::{LINEAR, grid, load, local_linear, make_plant, no_pending, quick_scenario, quiet};
use deltatwin::study::plan;
use deltatwin::study::shard;
use deltatwin::study::{self, DesignRequest, Sampling, Shard, SpreadSpec, StudyError};

#[test]
fn merge_refuses_an_incomplete_set_unless_partial() {
    let tmp = tempfile::tempdir().unwrap();
    let base = load(&quick_scenario(tmp.path()));
    let dir = tmp.path().join("study");
    let manifest = plan::plan(&base, &grid("16.8,2.4", "1.0,2.0"), LINEAR).unwrap();
    manifest.save(&dir).unwrap();
    shard::run_shard(
        &dir,
        Shard { index: 0, count: 2 },
        &make_plant,
        &quiet,
        &mut no_pending,
    )
    .unwrap();
    let e = study::merge::merge(&dir, false).unwrap_err();
    assert!(
        matches!(
            e,
            StudyError::Incomplete {
                missing: 2,
                of: 4,
                ..
            }
        ),
        "{e}"
    );
    assert!(e.is_input());
    assert!(e.to_string().contains("v0001, v0003"), "{e}");
    assert!(
        !dir.join("study.md").exists(),
        "nothing written for a refused merge"
    );
    let r = study::merge::merge(&dir, true).unwrap();
    assert_eq!(r.missing, ["v0001", "v0003"]);
    assert_eq!(r.table.header[3..], ["v0000", "v0002"]);
    let md = std::fs::read_to_string(dir.join("study.md")).unwrap();
    assert!(
        md.contains("Partial merge: 2 of 4 variants have no result"),
        "{md}"
    );
}

#[test]
fn sampled_study_reports_distributions_and_sensitivities() {
    let tmp = tempfile::tempdir().unwrap();
    let base = load(&quick_scenario(tmp.path()));
    let dir = tmp.path().join("study");
    let request = DesignRequest::Sampled {
        method: Sampling::LatinHypercube,
        samples: 12,
        seed: 5,
        spread: vec![
            SpreadSpec {
                key: "machine.overrides.platform_mass_kg".into(),
                rel: 0.5,
            },
            SpreadSpec {
                key: "machine.overrides.rail_stiffness_factor".into(),
                rel: 0.2,
            },
        ],
        reseed: false,
    };
    let text = std::fs::read_to_string(&base.path).unwrap().replace(
        "[machine]\n",
        "[machine]\noverrides = { platform_mass_kg = 16.8 }\n",
    );
    std::fs::write(&base.path, text).unwrap();
    let base = load(&base.path);
    let (r, summary) = local_linear(&base, &request, &dir);
    assert!(summary.complete && r.complete());
    assert!(!r.stats.is_empty());
    for s in &r.stats {
        let d = &s.distribution;
        assert_eq!(d.n, 12, "{}", s.quantity);
        assert!(d.min <= d.p05 && d.p05 <= d.median && d.median <= d.p95 && d.p95 <= d.max);
        assert!(
            s.spearman
                .iter()
                .flatten()
                .all(|r| (-1.0..=1.0).contains(r))
        );
    }
    // The drive forces grow with the platform's mass: a monotone effect the ranks must see.
    let force = r
        .stats
        .iter()
        .find(|s| s.quantity.contains("actuator") && s.quantity.contains("force"))
        .unwrap_or_else(|| {
            panic!(
                "an actuator force among {:?}",
                r.stats.iter().map(|s| &s.quantity).collect::<Vec<_>>()
            )
        });
    let rho_mass = force.spearman[0].unwrap();
    assert!(rho_mass > 0.9, "ρ(force, mass) = {rho_mass}");
    let md = std::fs::read_to_string(dir.join("study.md")).unwrap();
    assert!(
        md.contains("## Sensitivities") && md.contains("Latin-hypercube"),
        "{md}"
    );
    let png = image::open(dir.join("study.png")).unwrap();
    assert!(png.width() > 500 && png.height() > 300);
}

#[test]
fn per_frequency_quantities_are_curves_over_frequency() {
    use deltatwin::study::figures::split_frequency;
    assert_eq!(
        split_frequency("platform RMS x at 20 Hz"),
        Some(("platform RMS x".into(), 20.0))
    );
    assert_eq!(
        split_frequency("edge X_y+ (x at 12.5 Hz)"),
        Some(("edge X_y+ (x)".into(), 12.5))
    );
    assert_eq!(
        split_frequency("|H1| z at 5 Hz"),
        Some(("|H1| z".into(), 5.0))
    );
    assert_eq!(split_frequency("resonance x"), None);
    assert_eq!(split_frequency("seen at dawn Hz"), None);
}
