//! Tests of `src/body/foot_ankle/geometry.rs` (`deltatwin::body::foot_ankle::geometry`).

/// The unit tests of `src/body/foot_ankle/geometry.rs`, moved here so that the crate's tests are one binary
/// (issue 11); they use its public API.
mod unit {
    use deltatwin::body::foot_ankle::geometry::*;

    use deltatwin::body::foot_ankle::params::FootAnkleFile;

    #[test]
    fn outputs_match_eqs_4_12_to_4_16_at_reference() {
        let cfg = FootAnkleFile::builtin().config();
        let g = Geometry::new(&cfg);
        let q = g.q0;
        let s = &cfg.segments;
        let (l1, l2, l3, l4) = (s.s1.length_m, s.s2.length_m, s.s3.length_m, s.s4.length_m);
        let ya = q[Y_A];
        let y1 = ya - l3 * q[TH2].cos() - l2 * q[TH3].cos() + l1 * q[TH4].sin();
        let y2 = ya - l3 * q[TH2].cos() - l2 * q[TH3].cos();
        let y3 = ya - l3 * q[TH2].cos();
        let y4 = ya - l4 / 2.0 * q[TH1].cos();
        assert!((g.toe.position(&q).y - y1).abs() < 1e-15);
        assert!((g.forefoot.position(&q).y - y2).abs() < 1e-15);
        assert!((g.midfoot.position(&q).y - y3).abs() < 1e-15);
        assert!((g.s4_mid.position(&q).y - y4).abs() < 1e-15);
        // The foot's length from heel to toe tip is plausible (thesis 4.1: 25.8 ± 2.0 cm).
        let len = g.heel.position(&q).x - g.toe.position(&q).x;
        assert!((0.22..0.28).contains(&len), "foot length {len}");
        // Toes point forward (−x) from the forefoot.
        assert!(g.toe.position(&q).x < g.forefoot.position(&q).x);
    }

    #[test]
    fn jacobian_matches_finite_difference_of_position() {
        let g = Geometry::new(&FootAnkleFile::builtin().config());
        let q = g.q0;
        for pt in [&g.heel, &g.forefoot, &g.toe, &g.s2_mid] {
            let j = pt.jacobian(&q);
            for (i, ji) in j.iter().enumerate() {
                let h = 1e-6;
                let mut qp = q;
                qp[i] += h;
                let mut qm = q;
                qm[i] -= h;
                let fd = (pt.position(&qp) - pt.position(&qm)) / (2.0 * h);
                assert!((fd - ji).norm() < 1e-8, "dof {i}: {fd} vs {ji}");
            }
        }
    }
}
