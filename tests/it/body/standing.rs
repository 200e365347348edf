//! Tests of `src/body/standing.rs` (`deltatwin::body::standing`).

/// The unit tests of `src/body/standing.rs`, moved here so that the crate's tests are one binary
/// (issue 11); they use its public API.
mod unit {
    use deltatwin::body::standing::*;

    /// Regression: the apparent mass had the wrong sign (−M at low frequency) and the stepping
    /// test compared moduli only, so it passed. The quasi-static limit is the static mass.
    #[test]
    fn apparent_mass_tends_to_the_static_mass_at_low_frequency() {
        let p = TwoDofParams::thesis_whole_body(70.0);
        let (re, im) = p.apparent_mass(std::f64::consts::TAU * 0.01);
        assert!((re / 70.0 - 1.0).abs() < 1e-4, "{re}");
        assert!(im.abs() < 1e-2 * 70.0, "{im}");
    }

    /// Steady-state force under a sinusoidal ground motion equals the analytic apparent mass
    /// (1 % amplitude) at 2, 6 and 15 Hz with a 1/16000 s step.
    #[test]
    fn stepping_matches_apparent_mass() {
        let p = TwoDofParams::thesis_half_body();
        for f in [2.0, 6.0, 15.0] {
            let mut b = TwoDofBody::new(p);
            let w = std::f64::consts::TAU * f;
            let dt = 1.0 / 16000.0;
            let x0 = 1e-3;
            let n = (20.0 / f / dt) as usize;
            let (mut c, mut s, mut cnt) = (0.0, 0.0, 0usize);
            for k in 1..=n {
                let t = k as f64 * dt;
                let force = b.step(x0 * (w * t).sin(), x0 * w * (w * t).cos(), dt);
                if t > 10.0 / f {
                    // Dynamic part of the force on the ground (sign: body on ground).
                    let dynf = -(force + b.static_mass_kg() * GRAVITY_MPS2);
                    c += dynf * (w * t).cos();
                    s += dynf * (w * t).sin();
                    cnt += 1;
                }
            }
            let amp = 2.0 * (c * c + s * s).sqrt() / cnt as f64;
            let (re, im) = p.apparent_mass(w);
            let expected = (re * re + im * im).sqrt() * w * w * x0;
            assert!(
                (amp / expected - 1.0).abs() < 0.01,
                "{f} Hz: {amp} vs {expected}"
            );
        }
    }

    #[test]
    fn at_rest_carries_its_weight() {
        let mut b = TwoDofBody::new(TwoDofParams::thesis_half_body());
        let f = b.step(0.0, 0.0, 1e-3);
        assert!((f + 0.968 * 35.0 * GRAVITY_MPS2).abs() < 1e-9);
    }
}
