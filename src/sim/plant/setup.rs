//! From the scenario to the twin's configuration: the overrides each machine honours (the
//! others refused with the key at fault), the payload's runtime parts, the compliant machine's
//! variants, the feet's parameter file, and the report's description of what was built.

use super::error::PlantError;
use super::{EDGE_RADIUS_M, TOP_SURFACE_M};
use crate::body::foot_ankle::{FootAnkleFile, ModelOptions};
use crate::body::standing::TwoDofParams;
use crate::model::Machine;
use crate::scenario::run::RunError;
use crate::scenario::{
    Excitation, LoadedScenario, Overrides, Payload as ScenarioPayload, ScenarioError,
};
use crate::sim::config::{BaseSupport, DriveMode, RigidPayload, TwinConfig};
use crate::sim::payload::{FeetLayout, FeetPayload};
use std::borrow::Cow;
use std::path::PathBuf;

/// A scenario-file error naming the key (exit 2).
pub(super) fn invalid(
    scenario: &LoadedScenario,
    key: String,
    found: &str,
    expected: &str,
) -> RunError {
    RunError::Scenario(ScenarioError::Invalid {
        path: scenario.path.clone(),
        key,
        found: found.into(),
        expected: expected.into(),
    })
}

/// Refuse the overrides the chosen machine cannot honour: the compliances and the servo exist
/// only in the compliant twin, and the design-force study (2.2) is the rigid design model.
pub(super) fn refuse_unsupported(
    scenario: &LoadedScenario,
    compliant: bool,
) -> Result<(), RunError> {
    let s = &scenario.scenario;
    let o = &s.machine.overrides;
    if compliant {
        if matches!(s.excitation, Excitation::DesignSets(_)) {
            return Err(invalid(
                scenario,
                "machine.overrides.rigid".into(),
                "unset or false (the compliant machine) with excitation.kind = \"design_sets\"",
                "true: the design-force study of 2.2 runs on the rigid design model",
            ));
        }
        return Ok(());
    }
    let unsupported: Vec<&str> = [
        (
            o.rail_stiffness_factor.is_some(),
            "machine.overrides.rail_stiffness_factor",
        ),
        (
            o.screw_stiffness_factor.is_some(),
            "machine.overrides.screw_stiffness_factor",
        ),
        (o.anchored_base.is_some(), "machine.overrides.anchored_base"),
        (
            o.coulomb_friction_n.is_some(),
            "machine.overrides.coulomb_friction_n",
        ),
        (
            o.link_mass_factor.is_some(),
            "machine.overrides.link_mass_factor",
        ),
    ]
    .into_iter()
    .filter_map(|(set, key)| set.then_some(key))
    .collect();
    if unsupported.is_empty() {
        return Ok(());
    }
    Err(invalid(
        scenario,
        unsupported.join(", "),
        "set on the rigid machine",
        "machine.overrides.rigid = false (the compliances and the servo exist only in the compliant twin)",
    ))
}

/// The scenario's payload as the twin's runtime parts: a rigid block in the platform's mass
/// group, the standing body built into the world, or the feet (mass, parameter file, set)
/// co-simulated by the plant.
pub(crate) struct PayloadParts {
    pub(crate) rigid: Option<RigidPayload>,
    pub(super) standing: Option<TwoDofParams>,
    pub(super) feet: Option<(f64, PathBuf, String)>,
}

impl PayloadParts {
    pub(crate) fn new(scenario: &LoadedScenario) -> Self {
        let mut parts = Self {
            rigid: None,
            standing: None,
            feet: None,
        };
        match &scenario.scenario.payload {
            ScenarioPayload::None => {}
            ScenarioPayload::Rigid {
                mass_kg,
                com_height_m,
            } => parts.rigid = Some(RigidPayload::block(*mass_kg, *com_height_m)),
            ScenarioPayload::Standing { mass_kg } => {
                parts.standing = Some(TwoDofParams::thesis_whole_body(*mass_kg));
            }
            ScenarioPayload::TwoFeet {
                mass_kg,
                params,
                set,
            } => parts.feet = Some((*mass_kg, scenario.resolve(params), set.clone())),
        }
        parts
    }
}

/// The compliant machine with the scenario's overrides: scaled compliances (on a copy of the
/// machine), anchored base, Coulomb friction, platform mass, lighter links.
pub(crate) fn compliant_config(
    machine: &mut Cow<'_, Machine>,
    scenario: &LoadedScenario,
) -> Result<TwinConfig, RunError> {
    let o: &Overrides = &scenario.scenario.machine.overrides;
    if machine.params.compliance.is_none() {
        return Err(RunError::plant_input(PlantError::MissingCompliance {
            file: scenario.path.clone(),
            key: "machine.overrides.rigid",
            value: match o.rigid {
                Some(false) => "false".into(),
                _ => "unset (the compliant machine is the default; set it true for the rigid design model)".into(),
            },
        }));
    }
    let mut c =
        TwinConfig::full(machine, RigidPayload::block(0.0, 0.0)).map_err(super::error::sim_err)?;
    apply_overrides(machine, &mut c, o);
    Ok(c)
}

/// Apply a variant's overrides to the compliant machine: the one code path of the what-ifs,
/// shared by the runner (`TwinPlant::new`) and the linear model (`deltatwin modal --compare`).
/// Compliance factors and the link mass factor change a copy of the machine (masses and
/// stiffnesses are the model file's); the base, the friction and the platform mass change the
/// configuration. The values are validated by the scenario (or fixed by the caller).
pub fn apply_overrides(machine: &mut Cow<'_, Machine>, config: &mut TwinConfig, o: &Overrides) {
    if (o.rail_stiffness_factor.is_some() || o.screw_stiffness_factor.is_some())
        && let Some(c) = machine.to_mut().params.compliance.as_mut()
    {
        if let Some(f) = o.rail_stiffness_factor {
            c.rail.vertex_stiffness_n_per_m *= f;
        }
        if let Some(f) = o.screw_stiffness_factor {
            c.screw.axial_stiffness_n_per_m *= f;
        }
    }
    if let Some(f) = o.link_mass_factor {
        scale_link_masses(machine.to_mut(), f);
        config.link_twist_inertia_kgm2 = config.link_twist_inertia_kgm2.map(|i| i * f);
    }
    if o.anchored_base == Some(true) {
        config.base = BaseSupport::Anchored;
    }
    if let (Some(fc), DriveMode::Servo(sp)) = (o.coulomb_friction_n, &mut config.drive) {
        sp.coulomb_friction_n = fc;
    }
    if o.platform_mass_kg.is_some() {
        config.platform_mass_kg = o.platform_mass_kg;
    }
}

/// Scale the mass and inertia of each chain's link and its two cardan crosses (the children of
/// the slider-side cardan joints and of the platform-side cardan's link-side joint).
fn scale_link_masses(machine: &mut Machine, factor: f64) {
    let r = machine.roles.clone();
    let parts: Vec<usize> = (0..3)
        .flat_map(|i| {
            [
                r.lower_cardans[i][0],
                r.lower_cardans[i][1],
                r.upper_cardans[i][0],
            ]
        })
        .map(|j| machine.joints[j].child)
        .collect();
    for b in parts {
        machine.bodies[b].mass_kg *= factor;
        machine.bodies[b].inertia_kgm2 *= factor;
    }
}

/// The feet at rest from their parameter file (`payload.params`, `payload.set`).
pub(super) fn load_feet(
    scenario: &LoadedScenario,
    (mass_kg, params, set): (f64, PathBuf, String),
    dt_s: f64,
) -> Result<FeetPayload, PlantError> {
    let file = scenario.path.clone();
    let label = params.display().to_string();
    let loaded = FootAnkleFile::load(&params).map_err(|source| PlantError::FeetParams {
        file: file.clone(),
        key: "payload.params",
        value: label.clone(),
        source: Box::new(source),
    })?;
    let elements = loaded
        .set(&set, &label)
        .map_err(|source| PlantError::FeetParams {
            file: file.clone(),
            key: "payload.set",
            value: set.clone(),
            source: Box::new(source),
        })?;
    FeetPayload::foot_model(
        &loaded.config(),
        &elements,
        ModelOptions::default(),
        mass_kg,
    )
    .and_then(|m| FeetPayload::new(m, dt_s, FeetLayout::default_on_platform()))
    .map_err(|source| PlantError::FeetModel {
        file,
        key: "payload",
        source,
    })
}

/// The seed-independent description of the plant for the report.
pub(super) fn describe(
    config: &TwinConfig,
    compliant: bool,
    oversampling: usize,
    feet: Option<&FeetPayload>,
) -> serde_json::Value {
    let feet_description = feet.map(|f| {
        let contacts: Vec<[[f64; 3]; 3]> = (0..2)
            .map(|i| f.contacts_local_m(i).map(|c| [c.x, c.y, c.z]))
            .collect();
        serde_json::json!({
            "model": "linear 7-DOF foot-ankle (thesis Ch. IV), one per foot, exact discretisation",
            "static_mass_per_foot_kg": f.model().static_mass_kg(),
            "options": f.model().options,
            "layout": f.layout(),
            "contacts_platform_frame_m": {"left_foot": contacts[0], "right_foot": contacts[1], "order": ["heel e", "forefoot f", "toe g"]},
            "coupling": "explicit co-simulation, forces of t_n applied over [t_n, t_n+1]",
            "design_forces": "the design-force study (2.2) runs without the feet",
        })
    });
    serde_json::json!({
        "plant": "rapier",
        "twin": if compliant {
            "rapier3d-f64 0.36, compliant machine (rail vertex springs, ball screws, the links' springs (`links`: folded into the rail and the screw, or split links), rubber feet or anchored base, servo actuators with reflected inertia and friction); stiffnesses calibrated to six EMA modes and the pitch's damping to its ζ 0.48; the structure's stiffness-proportional damping, the feet's loss factor and the friction levels assumed"
        } else {
            "rapier3d-f64 0.36, rigid machine (ideal joints, position-driven sliders)"
        },
        "drive": serde_json::to_value(config.drive).ok(),
        "base": config.base,
        "links": config.compliant.then_some(config.links),
        "solver": config.solver,
        "oversampling": oversampling,
        "platform_mass_kg": config.platform_mass_kg,
        "payload": config.payload,
        "feet": feet_description,
        "standing_body": config.standing_body.map(|p| serde_json::json!({
            "model": "Matsumoto–Griffin model 2a (2-DOF, vertical only): two Table 25 half bodies in parallel, ankle taken as the ground",
            "params": p,
            "contact": "platform top-surface centre, vertical force only (M1 free horizontally)",
            "coupling": "M1 and M2 are rapier bodies on implicit force-based motor springs",
            "recorded_as": "payload/standing/M1, payload/standing/M2",
            "design_forces": "the design-force study (2.2) runs without the body",
        })),
        "sensors": {
            "centre_height_above_tcp_m": TOP_SURFACE_M,
            "edge_radius_m": EDGE_RADIUS_M,
            "anti_alias": "windowed-sinc (Blackman) FIR, cut-off 0.5 fs_lab, zero phase",
        },
    })
}
