//! The study's statistics against values computed by hand (and numpy's conventions).

use deltatwin::study::stats::{distribution, pearson, percentile, ranks, spearman, src};

#[test]
fn percentiles_follow_numpy_linear_interpolation() {
    // numpy.percentile([1, 2, 3, 4, 10], [5, 50, 95]) = [1.2, 3.0, 8.8]
    let s = [1.0, 2.0, 3.0, 4.0, 10.0];
    for (q, expect) in [
        (0.05, 1.2),
        (0.5, 3.0),
        (0.95, 8.8),
        (0.0, 1.0),
        (1.0, 10.0),
    ] {
        assert!((percentile(&s, q) - expect).abs() < 1e-12, "q {q}");
    }
    let d = distribution(&[4.0, 1.0, 10.0, 3.0, 2.0]).unwrap();
    assert_eq!((d.n, d.min, d.median, d.max), (5, 1.0, 3.0, 10.0));
    assert!((d.mean - 4.0).abs() < 1e-12);
    // Sample standard deviation: sqrt(((0)+(9)+(36)+(1)+(4)) / 4) = sqrt(12.5)
    assert!((d.std - 12.5f64.sqrt()).abs() < 1e-12);
    assert!(distribution(&[]).is_none());
    assert_eq!(distribution(&[7.0]).unwrap().std, 0.0);
}

#[test]
fn ranks_share_ties_and_spearman_sees_monotone_effects() {
    assert_eq!(ranks(&[10.0, 20.0, 20.0, 5.0]), [2.0, 3.5, 3.5, 1.0]);
    let x: Vec<f64> = (1..=20).map(f64::from).collect();
    let cubic: Vec<f64> = x.iter().map(|v| v.powi(3)).collect();
    let falling: Vec<f64> = x.iter().map(|v| (-v).exp()).collect();
    assert!((spearman(&x, &cubic).unwrap() - 1.0).abs() < 1e-12);
    assert!((spearman(&x, &falling).unwrap() + 1.0).abs() < 1e-12);
    // Pearson sees the cubic as less than perfectly linear.
    assert!(pearson(&x, &cubic).unwrap() < 0.95);
    assert!(spearman(&x, &[1.0; 20]).is_none());
    // A hand-worked case: x = 1..5, y = [2, 1, 4, 3, 5] → ρ = 1 − 6·Σd²/(n(n²−1)) = 0.8.
    let r = spearman(&[1.0, 2.0, 3.0, 4.0, 5.0], &[2.0, 1.0, 4.0, 3.0, 5.0]).unwrap();
    assert!((r - 0.8).abs() < 1e-12, "{r}");
}

#[test]
fn standardised_regression_recovers_a_linear_model() {
    // y = 3 x0 − 2 x1 exactly, on a non-degenerate design: SRC_j = b_j σ_j / σ_y, R² = 1.
    let x: Vec<Vec<f64>> = (0..12)
        .map(|i| {
            let t = f64::from(i);
            vec![t, (t * 7.0) % 5.0]
        })
        .collect();
    let y: Vec<f64> = x.iter().map(|r| 3.0 * r[0] - 2.0 * r[1]).collect();
    let (beta, r2) = src(&x, &y).unwrap();
    let sd = |v: Vec<f64>| distribution(&v).unwrap().std;
    let (s0, s1, sy) = (
        sd(x.iter().map(|r| r[0]).collect()),
        sd(x.iter().map(|r| r[1]).collect()),
        sd(y.clone()),
    );
    assert!((beta[0] - 3.0 * s0 / sy).abs() < 1e-9, "{beta:?}");
    assert!((beta[1] + 2.0 * s1 / sy).abs() < 1e-9, "{beta:?}");
    assert!((r2 - 1.0).abs() < 1e-12);
    // Too few samples for the columns: no fit.
    assert!(src(&x[..3], &y[..3]).is_none());
}
