//! Tests of `src/scenario/run/white_noise.rs` (`deltatwin::scenario::run::white_noise`).

/// The unit tests of `src/scenario/run/white_noise.rs`, moved here so that the crate's tests are one binary
/// (issue 11); they use its public API.
mod unit {
    use deltatwin::scenario::Axis as SAxis;
    use deltatwin::scenario::run::white_noise::*;

    /// Fig. 46's features on a synthetic |H1| at 0.1 Hz lines to 60 Hz, drive band top 50 Hz:
    /// one outlier line does not move a 1 Hz band mean much; the dip and the vertical rise are
    /// read in their bands; lines beyond the drive's band (no power: H1 is noise) are not.
    #[test]
    fn fig46_features_read_band_means_dip_and_rise_within_the_drive_band() {
        let f: Vec<f64> = (0..=600).map(|k| k as f64 * 0.1).collect();
        let horizontal: Vec<f64> = f
            .iter()
            .map(|&x| match x {
                x if (x - 14.1).abs() < 1e-9 => 1.19,
                x if (27.0..=37.0).contains(&x) => 0.8 - 0.01 * (x - 27.0).min(37.0 - x),
                _ => 1.02,
            })
            .collect();
        let vertical: Vec<f64> = f
            .iter()
            .map(|&x| {
                if x > 50.0 {
                    1.0e7
                } else if x > 37.0 {
                    1.5
                } else {
                    1.0
                }
            })
            .collect();
        let h1 = [horizontal.clone(), horizontal, vertical];
        let rows = fig46_features(&SAxis::ALL, &f, &h1, 50.0);
        let twin = |needle: &str| {
            rows.iter()
                .find(|c| c.quantity.contains(needle))
                .map(|c| c.twin)
                .unwrap()
        };
        // Band 14 Hz, [13.5, 14.5), holds nine lines at 1.02 and one at 1.19: mean 1.037.
        let dev = twin("1–15 Hz (X");
        assert!((dev - 0.17 / 10.0 - 0.02).abs() < 1e-9, "{dev}");
        assert!((twin("27–37 Hz (X") - 0.75).abs() < 1e-9);
        assert!((twin("above 37 Hz (Z") - 1.5).abs() < 1e-12);
        assert!((twin("1–15 Hz (Z") - 0.0).abs() < 1e-12);
    }
}
