//! Tests of `deltatwin::model`.

mod fuzz;
mod named;
mod params;
mod rubber;

/// The unit tests of `src/model/mod.rs`, moved here so that the crate's tests are one binary
/// (issue 11); they use its public API.
mod unit {
    use deltatwin::model::*;
    use std::path::PathBuf;

    fn model_path() -> PathBuf {
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("models/delta_shaker.toml")
    }

    #[test]
    fn thesis_model_geometry_comes_from_the_urdf() {
        let m = Machine::load(model_path()).unwrap();
        let g = m.geometry;
        assert!((g.base_radius_m - 0.420).abs() < 1e-9);
        assert!((g.platform_radius_m - 0.250).abs() < 1e-9);
        assert!((g.link_length_m - 0.215).abs() < 1e-9);
        let deg = g.actuator_angles_rad.map(f64::to_degrees);
        for (d, e) in deg.iter().zip([0.0, 120.0, 240.0]) {
            assert!((d - e).abs() < 1e-9, "{deg:?}");
        }
        assert_eq!(m.joints.iter().filter(|j| j.loop_closure).count(), 2);
    }

    #[test]
    fn moving_mass_is_the_thesis_32_kg() {
        let m = Machine::load(model_path()).unwrap();
        assert!(
            (m.moving_mass_kg() - 32.0).abs() < 0.5,
            "{}",
            m.moving_mass_kg()
        );
    }

    #[test]
    fn loading_the_urdf_path_finds_the_parameter_file() {
        let p = model_path().with_extension("urdf");
        assert!(Machine::load(p).is_ok());
    }
}
