//! `deltatwin design …`: dimension synthesis (2.1.1), drive-train sizing (eq 2.47), bearings (eq 2.48).

use super::atlas;
use super::{CliError, CliResult, emit};
use clap::{Args, Subcommand};
use deltatwin::design::atlas::GridRange;
use deltatwin::design::{self, SynthesisSpec, bearing};
use deltatwin::kinematics::WorkArea;
use deltatwin::model::Machine;
use std::path::PathBuf;

#[derive(Args, Debug)]
#[command(args_conflicts_with_subcommands = true)]
pub struct DesignArgs {
    #[command(subcommand)]
    pub command: Option<DesignCommand>,
    #[command(flatten)]
    pub synth: SynthArgs,
}

#[derive(Subcommand, Debug)]
pub enum DesignCommand {
    /// Drive-train sizing: reflected inertia and achievable vertical acceleration (eq 2.47).
    Drive(DriveArgs),
    /// Cardan bearing checks from given forces (eq 2.48).
    Bearings(BearingArgs),
    /// Normalised design atlas of 2.1.2: ICN surfaces, contours, fits and laws (eqs 2.31–2.46).
    Atlas(atlas::AtlasArgs),
    /// Smallest proportions for a required ICN and square working area (2.1.2).
    Proportions(atlas::ProportionsArgs),
}

/// Grid search of thesis 2.1.1 (the default `design` action).
#[derive(Args, Debug)]
pub struct SynthArgs {
    /// Link lengths to try, mm, as FROM:TO:STEP.
    #[arg(long, allow_negative_numbers = true, default_value = "150:250:5", value_parser = super::parse_range)]
    pub link_mm: GridRange,
    /// Base radii (actuator axis radius s) to try, mm, as FROM:TO:STEP.
    #[arg(long, allow_negative_numbers = true, default_value = "250:500:10", value_parser = super::parse_range)]
    pub base_mm: GridRange,
    /// Platform joint radius b, mm (fixed in the thesis).
    #[arg(long, allow_negative_numbers = true, default_value_t = 250.0)]
    pub platform_mm: f64,
    /// Half side of the square working area, mm.
    #[arg(long, allow_negative_numbers = true, default_value_t = 20.0)]
    pub half_side_mm: f64,
    /// Grid step over the working area, mm.
    #[arg(long, allow_negative_numbers = true, default_value_t = 1.0)]
    pub grid_mm: f64,
    /// Required maximum ICN: Cmax must exceed this.
    #[arg(long, allow_negative_numbers = true, default_value_t = 0.9)]
    pub cmax: f64,
    /// Required minimum ICN: Cmin must exceed this.
    #[arg(long, allow_negative_numbers = true, default_value_t = 0.55)]
    pub cmin: f64,
    /// Print a JSON document instead of text.
    #[arg(long)]
    pub json: bool,
}

#[derive(Args, Debug)]
pub struct DriveArgs {
    /// Machine parameter file (its drive section and moving mass are used).
    #[arg(long, default_value = "models/delta_shaker.toml")]
    pub model: PathBuf,
    /// Payload on the platform, kg (thesis 2.2 design case: 200 kg).
    #[arg(long, default_value_t = 200.0)]
    pub payload_kg: f64,
    /// Total translating mass, kg, overriding the model's moving mass + payload.
    #[arg(long)]
    pub translating_kg: Option<f64>,
    #[arg(long)]
    pub json: bool,
}

#[derive(Args, Debug)]
pub struct BearingArgs {
    /// Machine parameter file (its bearings section is used).
    #[arg(long, default_value = "models/delta_shaker.toml")]
    pub model: PathBuf,
    /// Maximum axial link force, N (thesis 2.2 multibody: 3.70 kN).
    #[arg(long, default_value_t = 3700.0)]
    pub link_force_n: f64,
    /// Maximum radial force on the cardan's tapered bearings, N (thesis: 3.78 kN).
    #[arg(long, default_value_t = 3780.0)]
    pub cardan_radial_n: f64,
    /// Maximum axial force on the cardan's tapered bearings, N (thesis: 0.34 kN).
    #[arg(long, default_value_t = 340.0)]
    pub cardan_axial_n: f64,
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: DesignArgs) -> CliResult {
    match args.command {
        None => synth(args.synth),
        Some(DesignCommand::Drive(a)) => drive(a),
        Some(DesignCommand::Bearings(a)) => bearings(a),
        Some(DesignCommand::Atlas(a)) => atlas::run_atlas(a),
        Some(DesignCommand::Proportions(a)) => atlas::run_proportions(a),
    }
}

fn synth(a: SynthArgs) -> CliResult {
    let spec = SynthesisSpec {
        link_from_m: a.link_mm.from * 1e-3,
        link_to_m: a.link_mm.to * 1e-3,
        link_step_m: a.link_mm.step * 1e-3,
        base_from_m: a.base_mm.from * 1e-3,
        base_to_m: a.base_mm.to * 1e-3,
        base_step_m: a.base_mm.step * 1e-3,
        platform_radius_m: a.platform_mm * 1e-3,
        area: WorkArea {
            half_x_m: a.half_side_mm * 1e-3,
            half_y_m: a.half_side_mm * 1e-3,
            step_m: a.grid_mm * 1e-3,
        },
        cmax_min: a.cmax,
        cmin_min: a.cmin,
    };
    let r = design::synthesis::synthesize(&spec).map_err(CliError::input)?;
    emit(a.json, &r, || {
        let mut s = format!(
            "Grid search (thesis 2.1.1): {} pairs, {} discarded as unreachable, {} feasible (Cmax > {}, Cmin > {})\n",
            r.pairs_total,
            r.pairs_unreachable,
            r.feasible.len(),
            a.cmax,
            a.cmin
        );
        s += "   L mm    s mm   Cmin   Cmax\n";
        for p in &r.feasible {
            s += &format!(
                "  {:5.1}   {:5.1}  {:.3}  {:.3}\n",
                p.link_length_m * 1e3,
                p.base_radius_m * 1e3,
                p.cmin,
                p.cmax
            );
        }
        match r.choice {
            Some(c) => {
                s += &format!(
                    "choice (smallest L + s): L = {:.1} mm, s = {:.1} mm, Cmin = {:.3}, Cmax = {:.3}  (thesis: 215, 420, 0.55, 0.91)\n",
                    c.link_length_m * 1e3,
                    c.base_radius_m * 1e3,
                    c.cmin,
                    c.cmax
                )
            }
            None => s += "no pair meets the thresholds\n",
        }
        s
    })
}

fn drive(a: DriveArgs) -> CliResult {
    let m = Machine::load(&a.model).map_err(CliError::input)?;
    let translating = a
        .translating_kg
        .unwrap_or(m.moving_mass_kg() + a.payload_kg);
    let r = m.drive.size(translating).map_err(CliError::input)?;
    emit(a.json, &r, || {
        format!(
            "Drive train (thesis 2.2, eq 2.47), per actuator:\n\
             \x20 screw inertia (solid cylinder)   {:.4e} kg·m²\n\
             \x20 J_s = motor + screw + coupling   {:.4e} kg·m²\n\
             \x20 reflected mass J_s (2π/p)²        {:.1} kg\n\
             \x20 translating mass (total / 3)      {:.1} kg / {:.1} kg\n\
             \x20 max vertical acceleration (peak torque)     {:.2} m/s²\n\
             \x20 vertical acceleration at nominal torque     {:.2} m/s²\n\
             \x20 slider force: nominal {:.0} N, peak {:.0} N; speed at nominal rpm {:.3} m/s\n",
            r.screw_inertia_kgm2,
            r.rotary_inertia_kgm2,
            r.reflected_mass_kg,
            r.translating_mass_kg,
            r.mass_per_actuator_kg,
            r.max_vertical_accel_mps2,
            r.nominal_vertical_accel_mps2,
            r.nominal_force_n,
            r.peak_force_n,
            r.nominal_speed_mps
        )
    })
}

fn bearings(a: BearingArgs) -> CliResult {
    let m = Machine::load(&a.model).map_err(CliError::input)?;
    let ball = m
        .ball_bearing
        .check(bearing::ball_bearing_load(a.link_force_n))
        .map_err(CliError::input)?;
    let tapered = m
        .tapered_bearing
        .check(bearing::tapered_bearing_load(
            a.cardan_radial_n,
            a.cardan_axial_n,
        ))
        .map_err(CliError::input)?;
    let out = serde_json::json!({ "ball": ball, "tapered": tapered });
    emit(a.json, &out, || {
        let mut s = String::from("Cardan bearings (thesis 2.2, eq 2.48 P0 = 0.5 Fr + Y0 Fa):\n");
        for (c, thesis) in [
            (&ball, "thesis P0 0.93 kN, P 1.85 kN"),
            (&tapered, "thesis P0 1.85 kN, P 1.89 kN"),
        ] {
            s += &format!(
                "  {:<9} Fr {:7.0} N  Fa {:6.0} N  P0 {:7.0} N (C0/P0 {:5.1})  P {:7.0} N (C/P {:5.1})   [{thesis}]\n",
                c.designation,
                c.load.radial_n,
                c.load.axial_n,
                c.static_equivalent_n,
                c.static_safety,
                c.dynamic_equivalent_n,
                c.dynamic_safety
            );
        }
        s
    })
}
