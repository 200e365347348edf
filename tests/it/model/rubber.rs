//! `model::rubber`: the generalised Maxwell series of a constant loss factor (the hysteretic
//! feet, issue 14 item 1). The series' complex stiffness is re-evaluated here from its
//! branches (`k∞ + Σ k_b iωτ/(1 + iωτ)`), independently of `complex_ratio`.

use deltatwin::model::rubber::{MaxwellSeries, RubberError};
use nalgebra::Complex;

fn naive(s: &MaxwellSeries, f_hz: f64) -> Complex<f64> {
    let mut k = Complex::new(s.equilibrium_ratio, 0.0);
    for b in &s.branches {
        let iwt = Complex::new(0.0, std::f64::consts::TAU * f_hz * b.relaxation_time_s());
        k += iwt / (iwt + 1.0) * b.stiffness_ratio;
    }
    k
}

#[test]
fn rubber_series_holds_the_loss_factor_over_its_band() {
    let s = MaxwellSeries::constant_loss(0.1, 25.0, &[3.0, 30.0, 300.0]).unwrap();
    assert_eq!(s.branches.len(), 3);
    assert!(s.branches.iter().all(|b| b.stiffness_ratio > 0.0));
    // Normalised: the storage stiffness at the reference is 1.
    assert!((naive(&s, 25.0).re - 1.0).abs() < 1e-12);
    let mut worst: f64 = 0.0;
    for k in 0..=40 {
        let f = 3.0 * 100f64.powf(k as f64 / 40.0);
        let eta = naive(&s, f).im / naive(&s, f).re;
        assert!((s.loss_factor(f) - eta).abs() < 1e-12);
        worst = worst.max((eta / 0.1 - 1.0).abs());
    }
    println!("η over 3–300 Hz within {:.1} % of 0.1", 100.0 * worst);
    assert!(worst < 0.05, "{worst}");
    // Storage rises with frequency between the static and the instantaneous stiffness.
    let storage: Vec<f64> = [0.0, 1.0, 25.0, 100.0, 1e6]
        .iter()
        .map(|f| naive(&s, *f).re)
        .collect();
    assert!(storage.windows(2).all(|w| w[1] > w[0]), "{storage:?}");
    assert!((storage[0] - s.equilibrium_ratio).abs() < 1e-12);
    assert!((storage[4] - s.instantaneous_ratio()).abs() < 1e-6);
}

#[test]
fn rubber_series_refuses_bad_bands_and_loss_factors() {
    for freqs in [
        vec![],
        vec![30.0, 3.0],
        vec![3.0, f64::NAN],
        vec![-1.0, 3.0],
    ] {
        let e = MaxwellSeries::constant_loss(0.1, 25.0, &freqs).unwrap_err();
        assert!(
            matches!(e, RubberError::BadFrequencies { .. }),
            "{freqs:?}: {e}"
        );
    }
    for eta in [0.0, 1.0, f64::NAN] {
        let e = MaxwellSeries::constant_loss(eta, 25.0, &[3.0, 30.0]).unwrap_err();
        assert!(matches!(e, RubberError::BadLossFactor { .. }), "{eta}: {e}");
    }
    let e = MaxwellSeries::constant_loss(0.1, 0.0, &[3.0, 30.0]).unwrap_err();
    assert!(matches!(e, RubberError::BadReference { .. }), "{e}");
}
