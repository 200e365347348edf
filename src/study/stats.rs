//! The statistics of a sampled study: each quantity's distribution over the variants, and its
//! sensitivity to each spread key — Spearman's rank correlation (monotone effects, robust to
//! outliers) and the standardised regression coefficients of a linear fit with its R² (SRCs
//! rank the keys' linear effects when R² is near 1; Saltelli et al., *Global Sensitivity
//! Analysis*, 2008, §1.2.5). Written here rather than taken from a crate: each is a few lines
//! over nalgebra, and the statistics crates would bring their own linear algebra.

use nalgebra::{DMatrix, DVector};
use serde::Serialize;

/// A quantity's distribution over the variants that gave a finite value.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Distribution {
    pub n: usize,
    pub mean: f64,
    /// Sample standard deviation (n − 1); 0 for one value.
    pub std: f64,
    pub min: f64,
    pub p05: f64,
    pub median: f64,
    pub p95: f64,
    pub max: f64,
}

/// Percentile `q` ∈ [0, 1] of sorted values, linear between order statistics (Hyndman–Fan
/// type 7, numpy's default).
pub fn percentile(sorted: &[f64], q: f64) -> f64 {
    let h = (sorted.len() - 1) as f64 * q;
    let (lo, hi) = (h.floor() as usize, h.ceil() as usize);
    sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo])
}

/// The distribution of `values`; `None` when empty.
pub fn distribution(values: &[f64]) -> Option<Distribution> {
    if values.is_empty() {
        return None;
    }
    let mut s = values.to_vec();
    s.sort_by(f64::total_cmp);
    let n = s.len();
    let mean = s.iter().sum::<f64>() / n as f64;
    let var = if n > 1 {
        s.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64
    } else {
        0.0
    };
    Some(Distribution {
        n,
        mean,
        std: var.sqrt(),
        min: s[0],
        p05: percentile(&s, 0.05),
        median: percentile(&s, 0.5),
        p95: percentile(&s, 0.95),
        max: s[n - 1],
    })
}

/// Ranks 1..n, ties given their mean rank.
pub fn ranks(values: &[f64]) -> Vec<f64> {
    let mut order: Vec<usize> = (0..values.len()).collect();
    order.sort_by(|&a, &b| values[a].total_cmp(&values[b]));
    let mut r = vec![0.0; values.len()];
    let mut i = 0;
    while i < order.len() {
        let mut j = i;
        while j + 1 < order.len() && values[order[j + 1]] == values[order[i]] {
            j += 1;
        }
        let mean_rank = (i + j) as f64 / 2.0 + 1.0;
        for &k in &order[i..=j] {
            r[k] = mean_rank;
        }
        i = j + 1;
    }
    r
}

/// Pearson's correlation; `None` when either side is constant.
pub fn pearson(x: &[f64], y: &[f64]) -> Option<f64> {
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for (a, b) in x.iter().zip(y) {
        sxy += (a - mx) * (b - my);
        sxx += (a - mx).powi(2);
        syy += (b - my).powi(2);
    }
    (sxx > 0.0 && syy > 0.0).then(|| sxy / (sxx * syy).sqrt())
}

/// Spearman's rank correlation; `None` when either side is constant.
pub fn spearman(x: &[f64], y: &[f64]) -> Option<f64> {
    pearson(&ranks(x), &ranks(y))
}

/// Standardised regression coefficients of `y` on the columns of `x` (rows = samples) and the
/// fit's R²; `None` with fewer than columns + 2 samples, or a constant `y` or column.
pub fn src(x: &[Vec<f64>], y: &[f64]) -> Option<(Vec<f64>, f64)> {
    let (n, p) = (y.len(), x.first()?.len());
    if n < p + 2 {
        return None;
    }
    let standardise = |v: Vec<f64>| -> Option<Vec<f64>> {
        let d = distribution(&v)?;
        (d.std > 0.0).then(|| v.iter().map(|a| (a - d.mean) / d.std).collect())
    };
    let ys = DVector::from_vec(standardise(y.to_vec())?);
    let mut xs = DMatrix::zeros(n, p);
    for j in 0..p {
        let col = standardise(x.iter().map(|row| row[j]).collect())?;
        xs.set_column(j, &DVector::from_vec(col));
    }
    let beta = xs.clone().svd(true, true).solve(&ys, 1e-12).ok()?;
    let residual = &ys - &xs * &beta;
    let r2 = 1.0 - residual.norm_squared() / ys.norm_squared();
    Some((beta.iter().copied().collect(), r2))
}
