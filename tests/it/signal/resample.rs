//! Tests of `src/signal/resample.rs` (`deltatwin::signal::resample`).

/// The unit tests of `src/signal/resample.rs`, moved here so that the crate's tests are one binary
/// (issue 11); they use its public API.
mod unit {
    use deltatwin::signal::resample::*;

    /// The streaming decimator equals the batch one bit for bit, for lengths shorter and longer
    /// than the filter and not multiples of the factor.
    #[test]
    fn streaming_decimator_equals_batch() {
        for factor in [1usize, 3, 16] {
            let d = Decimator::new(factor).unwrap();
            for len in [1usize, 7, 50, 48 * factor + 1, 1000, 2049, 20000] {
                let x: Vec<f64> = (0..len)
                    .map(|i| (i as f64 * 0.37).sin() + 0.01 * (i % 7) as f64)
                    .collect();
                let mut s = StreamingDecimator::new(&d);
                x.iter().for_each(|&v| s.push(v));
                let a = d.apply(&x);
                let b = s.finish();
                assert_eq!(a.len(), b.len(), "factor {factor} len {len}");
                for (k, (u, v)) in a.iter().zip(&b).enumerate() {
                    assert_eq!(
                        u.to_bits(),
                        v.to_bits(),
                        "factor {factor} len {len} sample {k}"
                    );
                }
            }
        }
    }

    #[test]
    fn hermite_reproduces_a_quintic_exactly() {
        let f = |t: f64| {
            (
                1.0 + 2.0 * t - t * t + 0.5 * t.powi(3) - 3.0 * t.powi(4) + t.powi(5),
                2.0 - 2.0 * t + 1.5 * t * t - 12.0 * t.powi(3) + 5.0 * t.powi(4),
                -2.0 + 3.0 * t - 36.0 * t * t + 20.0 * t.powi(3),
            )
        };
        let (h, t0) = (0.3, 0.2);
        let (p0, v0, a0) = f(t0);
        let (p1, v1, a1) = f(t0 + h);
        for k in 0..=10 {
            let tau = k as f64 / 10.0;
            let (p, v, a) = hermite5(p0, v0, a0, p1, v1, a1, h, tau);
            let (pe, ve, ae) = f(t0 + tau * h);
            assert!(
                (p - pe).abs() < 1e-12 && (v - ve).abs() < 1e-11 && (a - ae).abs() < 1e-9,
                "tau {tau}"
            );
        }
    }

    fn tone(fs: f64, f: f64, n: usize) -> Vec<f64> {
        (0..n)
            .map(|k| (std::f64::consts::TAU * f * k as f64 / fs).sin())
            .collect()
    }

    fn amp(x: &[f64], fs: f64, f: f64) -> f64 {
        let (mut c, mut s) = (0.0, 0.0);
        for (k, v) in x.iter().enumerate() {
            let ph = std::f64::consts::TAU * f * k as f64 / fs;
            c += v * ph.cos();
            s += v * ph.sin();
        }
        2.0 * (c * c + s * s).sqrt() / x.len() as f64
    }

    #[test]
    fn decimator_passes_the_band_and_stops_aliases() {
        let d = Decimator::new(16).unwrap();
        let fs_in = 16384.0;
        let n = 16384 * 2;
        for f in [10.0, 100.0, 300.0, 400.0] {
            let y = d.apply(&tone(fs_in, f, n));
            let a = amp(&y[256..256 + 1024], 1024.0, f);
            assert!((a - 1.0).abs() < 1e-3, "{f} Hz: gain {a}");
        }
        // 700 Hz would alias to 324 Hz at 1024 Hz.
        let y = d.apply(&tone(fs_in, 700.0, n));
        let a = amp(&y[256..256 + 1024], 1024.0, 324.0);
        assert!(a < 3e-4, "alias {a}");
    }
}
