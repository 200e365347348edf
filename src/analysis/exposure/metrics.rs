//! The ISO 2631-1 metrics of one weighted history: RMS (eq. 1), crest factor, running RMS and
//! MTVV (eqs 5, 6), VDV (eq. 8).

/// Root mean square of `x` (0 for an empty slice).
pub fn rms(x: &[f64]) -> f64 {
    if x.is_empty() {
        return 0.0;
    }
    (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt()
}

/// Crest factor `max|x| / rms(x)`; 0 for a silent signal.
pub fn crest_factor(x: &[f64]) -> f64 {
    let r = rms(x);
    if r == 0.0 {
        return 0.0;
    }
    x.iter().fold(0.0f64, |m, v| m.max(v.abs())) / r
}

/// Running RMS with linear integration over `tau_s` (ISO 2631-1 eq. 5), one value per sample
/// from the first full window on: `out[k]` covers samples `k ..= k + N − 1`, `N = round(τ fs)`.
pub fn running_rms(x: &[f64], fs_hz: f64, tau_s: f64) -> Vec<f64> {
    let n = ((tau_s * fs_hz).round() as usize).max(1);
    if x.len() < n {
        return Vec::new();
    }
    // A fresh sum every window block keeps the subtraction error from accumulating.
    let mut out = Vec::with_capacity(x.len() - n + 1);
    let mut sum: f64 = x[..n].iter().map(|v| v * v).sum();
    out.push((sum.max(0.0) / n as f64).sqrt());
    for k in 1..=(x.len() - n) {
        if k % n == 0 {
            sum = x[k..k + n].iter().map(|v| v * v).sum();
        } else {
            sum += x[k + n - 1] * x[k + n - 1] - x[k - 1] * x[k - 1];
        }
        out.push((sum.max(0.0) / n as f64).sqrt());
    }
    out
}

/// Maximum transient vibration value: the maximum of [`running_rms`] (ISO 2631-1 eq. 7).
pub fn mtvv(x: &[f64], fs_hz: f64, tau_s: f64) -> f64 {
    running_rms(x, fs_hz, tau_s).into_iter().fold(0.0, f64::max)
}

/// Vibration dose value `[∫ x⁴ dt]^¼`, m/s^1.75 for `x` in m/s² (ISO 2631-1 eq. 8).
pub fn vdv(x: &[f64], fs_hz: f64) -> f64 {
    (x.iter().map(|v| (v * v) * (v * v)).sum::<f64>() / fs_hz).powf(0.25)
}
