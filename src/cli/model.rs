//! `deltatwin model …`: load and validate a machine model, print its summary.

use super::{CliError, CliResult, emit};
use clap::{Args, Subcommand};
use deltatwin::model::Machine;
use std::path::PathBuf;

#[derive(Args, Debug)]
pub struct ModelArgs {
    #[command(subcommand)]
    pub command: ModelCommand,
}

#[derive(Subcommand, Debug)]
pub enum ModelCommand {
    /// Validate a model (URDF + parameter file) and print bodies, joints, moving mass and s, b, l.
    Check {
        /// The parameter file (.toml) or the URDF (its .toml beside it is read too).
        #[arg(default_value = "models/delta_shaker.toml")]
        path: PathBuf,
        #[arg(long)]
        json: bool,
    },
}

pub fn run(args: ModelArgs) -> CliResult {
    match args.command {
        ModelCommand::Check { path, json } => {
            let m = Machine::load(&path).map_err(CliError::input)?;
            let s = m.summary();
            emit(json, &s, || {
                format!(
                    "model `{}` ({} + {})\n\
                     \x20 bodies {}, URDF joints {}, loop closures {}\n\
                     \x20 total mass {:.2} kg, moving mass {:.2} kg (thesis 2.2: 32 kg)\n\
                     \x20 s = {:.1} mm, b = {:.1} mm, l = {:.1} mm (thesis: 420 / 250 / 215), actuators at {:.0}/{:.0}/{:.0}°\n\
                     \x20 home platform height {:.4} m, stroke {:.0} mm, cardan swing limit {:.1}°\n",
                    s.name,
                    s.urdf,
                    s.params,
                    s.bodies,
                    s.joints_urdf,
                    s.loop_closures,
                    s.total_mass_kg,
                    s.moving_mass_kg,
                    s.base_radius_mm,
                    s.platform_radius_mm,
                    s.link_length_mm,
                    s.actuator_angles_deg[0],
                    s.actuator_angles_deg[1],
                    s.actuator_angles_deg[2],
                    s.home_platform_height_m,
                    s.stroke_mm,
                    s.swing_max_deg
                )
            })
        }
    }
}
