//! The identification of 4.3 on synthetic data: curves from a known parameter set (Table 25),
//! seeded noise added, then the two-stage fit must find parameters that reproduce the curves to
//! the noise level and recover the parameters the curves are sensitive to.

use crate::common::table25_foot;
use deltatwin::body::foot_ankle::fit::*;
use deltatwin::body::foot_ankle::params::ELEMENT_PARAM_NAMES;
use deltatwin::body::foot_ankle::*;

fn truth_model() -> FootAnkleModel {
    table25_foot(ModelOptions::default())
}

/// Normalised sensitivity of e² to each parameter at the truth: |∂r/∂ln p| (column norms).
fn sensitivities(m: &FootAnkleModel, obj: &Objective) -> [f64; 16] {
    let p = m.elements.to_array();
    let r0 = obj.residuals(m).unwrap();
    std::array::from_fn(|i| {
        let mut q = p;
        q[i] *= 1.01;
        let mi = m.with_elements(&ElementParams::from_array(&q)).unwrap();
        let ri = obj.residuals(&mi).unwrap();
        (ri.iter()
            .zip(&r0)
            .map(|(a, b)| (a - b).powi(2))
            .sum::<f64>())
        .sqrt()
            / 0.01f64.ln_1p()
    })
}

#[test]
fn two_stage_fit_recovers_table25_from_noisy_synthetic_curves() {
    let truth = truth_model();
    let clean = MeasuredData::synthetic(&truth).unwrap();
    let noisy = add_noise(&clean, 0.01, 42);
    let obj = Objective::new(&noisy, Weighting::Balanced, "synthetic").unwrap();
    let e_truth = obj.error(&truth);
    let p = truth.elements.to_array();
    let settings = FitSettings {
        population: 48,
        generations: 150,
        lower: std::array::from_fn(|i| p[i] / 3.0),
        upper: std::array::from_fn(|i| p[i] * 3.0),
        seed: 3,
        ..Default::default()
    };
    let t0 = std::time::Instant::now();
    let rep = fit(&truth, &obj, &settings, None).unwrap();
    let s = sensitivities(&truth, &obj);
    let smax = s.iter().cloned().fold(0.0, f64::max);
    eprintln!(
        "fit: e_truth {e_truth:.4e}, e_global {:.4e}, e_final {:.4e}, {} evals, {:.2} s",
        rep.error_global,
        rep.error_final,
        rep.evaluations,
        t0.elapsed().as_secs_f64()
    );
    let got = rep.params.to_array();
    for i in 0..16 {
        eprintln!(
            "  {:<4} truth {:>10.3e} fitted {:>10.3e} ratio {:.3} sensitivity {:.2e}",
            ELEMENT_PARAM_NAMES[i],
            p[i],
            got[i],
            got[i] / p[i],
            s[i] / smax
        );
    }
    for e in &rep.errors {
        eprintln!(
            "  eps {} mod {:.4} phase {:.4}",
            e.function, e.modulus, e.phase_rad
        );
    }
    // The curves are reproduced to the noise level (1 % of the modulus per component).
    assert!(
        rep.error_final <= 1.02 * e_truth,
        "{} vs {e_truth}",
        rep.error_final
    );
    for e in &rep.errors {
        assert!(e.modulus < 0.02 && e.phase_rad < 0.03, "{e:?}");
    }
    // The parameters the curves are sensitive to (≥ 5 % of the most sensitive one) are
    // recovered within 10 %; the others (k_a, k_c, k_g, c_a, c_c, c_f: < 0.5 %) are not
    // identifiable from these curves and are not checked.
    let mut checked = 0;
    for i in 0..16 {
        if s[i] / smax >= 0.05 {
            checked += 1;
            let ratio = got[i] / p[i];
            assert!(
                (ratio - 1.0).abs() < 0.10,
                "{}: fitted {} truth {}",
                ELEMENT_PARAM_NAMES[i],
                got[i],
                p[i]
            );
        }
    }
    assert!(checked >= 8, "only {checked} identifiable parameters");
}

#[test]
fn fit_is_deterministic_for_a_seed_and_refuses_a_two_member_population() {
    let truth = truth_model();
    let data = add_noise(&MeasuredData::synthetic(&truth).unwrap(), 0.02, 5);
    let obj = Objective::new(&data, Weighting::TransmissibilityOnly, "synthetic").unwrap();
    let p = truth.elements.to_array();
    let settings = FitSettings {
        population: 16,
        generations: 10,
        lower: std::array::from_fn(|i| p[i] / 2.0),
        upper: std::array::from_fn(|i| p[i] * 2.0),
        lm_iterations: 5,
        seed: 11,
        ..Default::default()
    };
    let a = fit(&truth, &obj, &settings, None).unwrap();
    let b = fit(&truth, &obj, &settings, None).unwrap();
    assert_eq!(a.params, b.params);
    // Transmissibility-only: no AM in the errors.
    assert!(a.errors.iter().all(|e| e.function != "AM"));
    let bad = FitSettings {
        population: 2,
        ..settings
    };
    assert!(matches!(
        fit(&truth, &obj, &bad, None),
        Err(FitError::Setting { .. })
    ));
}
