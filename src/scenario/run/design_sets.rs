//! Thesis 2.2, the design-force study (`design_sets` excitation): random 0.5–50 Hz multisines
//! on the rigid design model, the actuator forces' RMS and peaks against the thesis's 955 N,
//! 3.70 kN and Table 3. The study itself is the plant's ([`Plant::design_forces`]); this file
//! runs it and compares.

use super::{Plant, Results, RunError};
use crate::thesis::{self, Comparison};

/// Run the plant's 2.2 study with `sets` signal sets and compare it with the thesis.
pub fn run(
    plant: &mut dyn Plant,
    sets: usize,
    seed: u64,
) -> Result<(Results, Vec<Comparison>), RunError> {
    let study = plant.design_forces(sets, seed)?;
    let comparisons = design_force_comparisons(&study);
    Ok((Results::DesignForces { study }, comparisons))
}

/// Thesis 2.2 figures (955 N, 3.70 kN, Table 3) against a design-force study's JSON.
fn design_force_comparisons(study: &serde_json::Value) -> Vec<Comparison> {
    let mut out = Vec::new();
    let num = |k: &str| study.get(k).and_then(|v| v.as_f64());
    if let Some(v) = num("max_rms_actuator_force_n") {
        out.push(Comparison::reported(
            "2.2 max RMS actuator force",
            "N",
            thesis::DESIGN_MAX_RMS_ACTUATOR_N,
            v,
        ));
    }
    if let Some(v) = num("max_link_axial_force_n") {
        out.push(Comparison::reported(
            "2.2 max link axial force",
            "N",
            thesis::DESIGN_MAX_LINK_AXIAL_N,
            v,
        ));
    }
    if let Some(t) = study.get("table3_twin").and_then(|v| v.as_array()) {
        let names = ["Fx", "Fy", "Fz", "Mx", "My", "Mz"];
        let thesis_t3 = [1916.0, 1908.0, 282.0, 148.0, 181.0, 320.0];
        for (k, v) in t.iter().enumerate().take(6) {
            if let Some(v) = v.as_f64() {
                out.push(Comparison {
                    quantity: format!("Table 3 {}", names[k]),
                    unit: if k < 3 { "N".into() } else { "N·m".into() },
                    thesis: thesis_t3[k],
                    twin: v,
                    tolerance: None,
                });
            }
        }
    }
    out
}
