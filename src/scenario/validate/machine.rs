//! Semantic checks of the machine part of a scenario: the what-if overrides and named
//! parameters (plausible ranges), what the linear plant cannot do (rigid machine, friction,
//! standing bodies, the design-force study), and the payload's mass and CoM height.
//!
//! May use the scenario's schema and [`super::V`] (the errors).

use super::*;

impl Scenario {
    pub(super) fn validate_overrides(&self, v: &V) -> Result<(), ScenarioError> {
        let o = &self.machine.overrides;
        if let Some(m) = o.platform_mass_kg {
            v.within("machine.overrides.platform_mass_kg", m, MASS_KG, "kg")?;
        }
        for (key, f) in [
            (
                "machine.overrides.rail_stiffness_factor",
                o.rail_stiffness_factor,
            ),
            (
                "machine.overrides.screw_stiffness_factor",
                o.screw_stiffness_factor,
            ),
            ("machine.overrides.link_mass_factor", o.link_mass_factor),
        ] {
            if let Some(f) = f {
                v.within(key, f, FACTOR, "(a factor)")?;
            }
        }
        if let Some(f) = o.coulomb_friction_n {
            v.within("machine.overrides.coulomb_friction_n", f, FRICTION_N, "N")?;
        }
        // The range of each named parameter is the model's own check (`model::checks`), made
        // when the machine is built; here only what no parameter may be.
        for (key, value) in &self.machine.parameters {
            if !value.is_finite() {
                return Err(v.err(
                    &format!("machine.parameters.\"{key}\""),
                    format!("{value}"),
                    "a finite number",
                ));
            }
        }
        Ok(())
    }

    /// What the linear plant cannot do, refused naming the key: it is the compliant machine's
    /// linear model (no rigid machine), without friction, with rigid payloads only, and it has
    /// no design-force study.
    pub(super) fn validate_plant(&self, v: &V) -> Result<(), ScenarioError> {
        if self.machine.plant != PlantKind::Linear {
            return Ok(());
        }
        let o = &self.machine.overrides;
        let linear = "with machine.plant = \"linear\"";
        if o.rigid == Some(true) {
            return Err(v.err(
                "machine.overrides.rigid",
                format!("true {linear}"),
                "unset or false: the linear plant is the compliant machine's linear model (or use plant = \"rapier\")",
            ));
        }
        if let Some(f) = o.coulomb_friction_n.filter(|&f| f != 0.0) {
            return Err(v.err(
                "machine.overrides.coulomb_friction_n",
                format!("{f} {linear}"),
                "unset or 0: the linear plant has no friction (use plant = \"rapier\")",
            ));
        }
        let kind = match self.payload {
            Payload::Standing { .. } => Some("standing"),
            Payload::TwoFeet { .. } => Some("two_feet"),
            _ => None,
        };
        if let Some(k) = kind {
            return Err(v.err(
                "payload.kind",
                format!("\"{k}\" {linear}"),
                "\"none\" or \"rigid\": the linear plant does not model a standing body or the feet (use plant = \"rapier\")",
            ));
        }
        if matches!(self.excitation, Excitation::DesignSets(_)) {
            return Err(v.err(
                "excitation.kind",
                format!("\"design_sets\" {linear}"),
                "a protocol other than design_sets: the design-force study of 2.2 runs on the rapier rigid design model",
            ));
        }
        Ok(())
    }

    pub(super) fn validate_payload(&self, v: &V) -> Result<(), ScenarioError> {
        match &self.payload {
            Payload::None => {}
            Payload::Rigid {
                mass_kg,
                com_height_m,
            } => {
                v.within("payload.mass_kg", *mass_kg, MASS_KG, "kg")?;
                v.within("payload.com_height_m", *com_height_m, COM_HEIGHT_M, "m")?;
            }
            Payload::Standing { mass_kg } | Payload::TwoFeet { mass_kg, .. } => {
                v.within("payload.mass_kg", *mass_kg, MASS_KG, "kg")?;
            }
        }
        Ok(())
    }
}
