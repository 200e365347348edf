//! Tests of `src/design/atlas/fit.rs` (`deltatwin::design::atlas::fit`).

/// The unit tests of `src/design/atlas/fit.rs`, moved here so that the crate's tests are one binary
/// (issue 11); they use its public API.
mod unit {
    use deltatwin::design::atlas::contour::Point;
    use deltatwin::design::atlas::fit::*;

    #[test]
    fn line_fit_recovers_a_line() {
        let pts: Vec<Point> = (0..10).map(|k| (k as f64, 1.5 * k as f64 - 2.0)).collect();
        let f = line_fit(&pts).unwrap();
        assert!((f.slope - 1.5).abs() < 1e-12 && (f.intercept + 2.0).abs() < 1e-12);
        assert!(f.rmse < 1e-12);
    }

    #[test]
    fn lm_respects_bounds_and_finds_interior_minimum() {
        // r = (x0 − 3, x1 − 5) with x1 ≤ 4: minimum at (3, 4).
        let res = |x: &[f64], r: &mut [f64]| {
            r[0] = x[0] - 3.0;
            r[1] = x[1] - 5.0;
        };
        let out = levenberg_marquardt(&res, &[0.0, 0.0], &[-10.0, -10.0], &[10.0, 4.0], 2);
        assert!(
            (out.x[0] - 3.0).abs() < 1e-8 && (out.x[1] - 4.0).abs() < 1e-12,
            "{out:?}"
        );
    }

    #[test]
    fn hyperbola_fit_improves_on_its_first_guess_within_bounds() {
        // A noisy rotated hyperbola, centre (0.5, 1.0), Ψ = 0.4, m = 0.8, f = 2, in a 100 × 100 box.
        let (dc, lc, psi, m, f) = (0.5, 1.0, 0.4, 0.8, 2.0);
        let mut pts = Vec::new();
        for k in 1..20_000 {
            let x = 0.005 * k as f64;
            let wobble = 0.02 * (k as f64 * 0.7).sin();
            let p = from_hyperbola_frame((x, m * x + f / x + wobble), dc, lc, psi);
            if p.0 >= 0.0 && p.1 >= 0.0 && p.0 <= 100.0 && p.1 <= 100.0 {
                pts.push(p);
            }
        }
        let fit = hyperbola_fit(&pts, 750, 160).unwrap();
        let mut near = pts.clone();
        near.sort_by(|a, b| (a.0 * a.0 + a.1 * a.1).total_cmp(&(b.0 * b.0 + b.1 * b.1)));
        near.truncate(160);
        let rms_at = |dc: f64, lc: f64, psi: f64, f: f64| {
            let sse: f64 = near
                .iter()
                .map(|&p| {
                    let (x, y) = to_hyperbola_frame(p, dc, lc, psi);
                    let r = y - (fit.guess_m * x * x + f) / x;
                    r * r
                })
                .sum();
            (sse / near.len() as f64).sqrt()
        };
        let guess = rms_at(fit.guess_dc, fit.guess_lc, fit.guess_psi, 1.0);
        assert!(fit.rmse <= guess, "{} > {}", fit.rmse, guess);
        assert!((fit.m - fit.guess_m).abs() <= 0.05 * fit.guess_m.abs() + 1e-15);
        assert!((0.1..=10.0).contains(&fit.f));
        assert!((fit.psi - fit.guess_psi).abs() <= 0.05 * fit.guess_psi.abs() + 1e-15);
        assert!((fit.dc - fit.guess_dc).abs() <= 0.05 * fit.guess_dc.abs() + 1e-15);
    }
}
