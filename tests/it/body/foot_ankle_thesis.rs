//! Checks of the foot-ankle model against the figures of thesis Ch. IV: the apparent-mass
//! resonance of Table 25 (4.3.2) and the Monte Carlo COVs of 4.4.2. Tolerances are explicit for
//! what the twin reproduces; what it does not reproduce is pinned by regression tests so that it
//! cannot change silently.

use crate::common::table25_foot;
use deltatwin::body::foot_ankle::sensitivity::*;
use deltatwin::body::foot_ankle::*;

fn report(conv: RelativeAngleConvention, seed: u64) -> SensitivityReport {
    let f = FootAnkleFile::builtin();
    let opts = ModelOptions {
        convention: conv,
        ..Default::default()
    };
    let settings = MonteCarloSettings {
        sets: 100,
        relative_sd: 0.2,
        seed,
    };
    monte_carlo(
        &f.config(),
        &f.set("table25", "t").unwrap(),
        opts,
        &settings,
    )
    .unwrap()
}

#[test]
fn default_reading_reproduces_the_thesis_am_resonance_at_about_5_hz() {
    let m = table25_foot(ModelOptions::default());
    let (freq_hz, modulus) = apparent_mass_peak(&m, 0.5, 30.0).unwrap();
    assert!((4.5..=5.5).contains(&freq_hz), "{freq_hz} Hz");
    assert!(modulus > 1.1, "a resonance, not a plateau: {modulus}");
    // The faithful geometric reading does not: its peak is above 6 Hz.
    let g = table25_foot(ModelOptions {
        convention: RelativeAngleConvention::Geometric,
        ..Default::default()
    });
    assert!(apparent_mass_peak(&g, 0.5, 30.0).unwrap().0 > 6.0);
}

#[test]
fn monte_carlo_cov_reproduces_thesis_modulus_and_am_phase_for_several_seeds() {
    // Thesis 4.4.2: T modulus 9.2 ± 8.9, AM modulus 11.8 ± 4.8, AM phase 10.5 ± 5.5.
    // The tolerances cover the seed-to-seed spread of a 100-set Monte Carlo (seeds 1..=10 give
    // T modulus 8.5–9.9, AM modulus 10.2–12.4, AM phase 9.2–11.0).
    for seed in 1..=5 {
        let r = report(RelativeAngleConvention::SubtractedAnkle, seed);
        assert!(
            (r.t_modulus.mean - 9.2).abs() < 1.5,
            "seed {seed}: {:?}",
            r.t_modulus
        );
        assert!(
            (r.t_modulus.sd - 8.9).abs() < 2.0,
            "seed {seed}: {:?}",
            r.t_modulus
        );
        assert!(
            (r.am_modulus.mean - 11.8).abs() < 2.0,
            "seed {seed}: {:?}",
            r.am_modulus
        );
        assert!(
            (r.am_modulus.sd - 4.8).abs() < 1.5,
            "seed {seed}: {:?}",
            r.am_modulus
        );
        assert!(
            (r.am_phase.mean - 10.5).abs() < 2.0,
            "seed {seed}: {:?}",
            r.am_phase
        );
        assert!(
            (r.am_phase.sd - 5.5).abs() < 2.0,
            "seed {seed}: {:?}",
            r.am_phase
        );
    }
}

#[test]
fn regression_transmissibility_phase_cov_stays_pinned_above_the_thesis() {
    // Not reproduced: the thesis gives 22.8 ± 14; the twin gives ~33 ± 33 because the toe phase
    // at 20 and 100 Hz is within a few degrees of zero, so σ/|phase| is large (eq 4.19 divides
    // by the nominal value). Pinned for seed 1 so any change is seen.
    let r = report(RelativeAngleConvention::SubtractedAnkle, 1);
    assert!((r.t_phase.mean - 32.7).abs() < 0.1, "{:?}", r.t_phase);
    assert!((r.t_phase.sd - 33.3).abs() < 0.1, "{:?}", r.t_phase);
    assert!((r.t_modulus.mean - 8.6).abs() < 0.1, "{:?}", r.t_modulus);
    assert!((r.am_modulus.mean - 10.4).abs() < 0.1, "{:?}", r.am_modulus);
    assert!((r.am_phase.mean - 9.2).abs() < 0.1, "{:?}", r.am_phase);
    let toe = &r.functions[0];
    assert!(toe.phase_cov_pct[0] > 100.0, "{toe:?}");
}

#[test]
fn regression_other_angle_readings_stay_pinned_further_from_the_thesis_covs() {
    // Seed 1: geometric T phase 61.6 ± 180, subtracted T modulus 6.3 — both further from the
    // thesis than the default reading, which is one of the reasons it is the default.
    let g = report(RelativeAngleConvention::Geometric, 1);
    assert!((g.t_phase.mean - 61.6).abs() < 0.2, "{:?}", g.t_phase);
    assert!((g.am_modulus.mean - 8.7).abs() < 0.1, "{:?}", g.am_modulus);
    let s = report(RelativeAngleConvention::Subtracted, 1);
    assert!((s.t_modulus.mean - 6.3).abs() < 0.1, "{:?}", s.t_modulus);
}
