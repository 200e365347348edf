//! Quantities the model derives from its parameter file (`models/delta_shaker.toml`,
//! `[compliance.bearings]`): the bearing radial stiffnesses from the stated loads and deflections.

use crate::common::machine;

#[test]
fn bearing_radial_stiffness_is_the_stated_load_over_its_deflection() {
    let m = machine();
    let b = m.params.compliance.expect("compliance section").bearings;
    // 1850 N / 6.5 µm and 1890 N (3.78 kN shared by two) / 2 µm.
    assert!((b.ball_radial_stiffness_n_per_m() - 1850.0 / 6.5e-6).abs() < 1.0);
    assert!((b.tapered_radial_stiffness_n_per_m() - 1890.0 / 2.0e-6).abs() < 1.0);
    println!(
        "bearing radial stiffness: BEP 7200 {:.3e} N/m, 32912 {:.3e} N/m",
        b.ball_radial_stiffness_n_per_m(),
        b.tapered_radial_stiffness_n_per_m()
    );
}
