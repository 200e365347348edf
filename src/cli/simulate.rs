//! `deltatwin simulate …`: runs of the rapier twin (thesis 2.2).

use super::{CliError, CliResult, emit};
use clap::{Args, Subcommand, ValueEnum};
use deltatwin::model::Machine;
use deltatwin::sim::periodic::{amplitude_at, rms};
use deltatwin::sim::{
    DesignForceOptions, Multisine, RigidPayload, SimError, SolverSettings, TwinConfig,
    design_force_study, record_periodic,
};
use serde::Serialize;
use std::path::PathBuf;

#[derive(Args, Debug)]
pub struct SimulateArgs {
    #[command(subcommand)]
    pub command: SimulateCommand,
}

#[derive(Subcommand, Debug)]
pub enum SimulateCommand {
    /// The design-force study of 2.2: N sets × 2 s multisine on the rigid machine, max RMS
    /// actuator force, max link axial force and joint-reaction maxima vs the thesis.
    DesignForces(DesignForcesArgs),
    /// One sine on one axis through the rigid twin: acceleration amplitude error and forces.
    Sine(SineArgs),
    /// Virtual experimental modal analysis of the compliant twin (thesis 3.1): hammer hits on
    /// the platform and the structure, H1 FRFs, modes with labels vs the thesis's EMA table.
    Ema(EmaArgs),
}

#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum BaseArg {
    /// On its seven rubber feet (as tested in the thesis).
    Feet,
    /// Bolted to the ground (the thesis's what-if: first structure mode 25 → 34 Hz).
    Anchored,
}

#[derive(Args, Debug)]
pub struct EmaArgs {
    #[arg(long, default_value = "models/delta_shaker.toml")]
    pub model: PathBuf,
    #[arg(long, value_enum, default_value = "feet")]
    pub base: BaseArg,
    /// Rigid payload on the platform, kg (thesis EMA: none).
    #[arg(long, default_value_t = 0.0)]
    pub payload_kg: f64,
    #[arg(long, default_value_t = 0.5)]
    pub com_height_m: f64,
    /// Simulation rate, Hz (default: the compliant twin's, 32000 Hz).
    #[arg(long, default_value_t = 32000.0)]
    pub rate_hz: f64,
    /// Record length after each hit, s (frequency resolution 1/record).
    #[arg(long, default_value_t = 2.0)]
    pub record_s: f64,
    /// PGS iterations of the solver (default: the twin's default).
    #[arg(long)]
    pub pgs_iterations: Option<usize>,
    /// Peak force of each hammer hit (a 0.5 ms half-sine), N. A friction-held mode depends on
    /// it: the harder the hit, the further the cardans' Dahl elements reach into their
    /// pre-sliding range and the lower the platform's pitch (README, "The cardans' damping law").
    #[arg(long, default_value_t = 200.0)]
    pub peak_force_n: f64,
    /// Highest model order (denominator degree) of the pole fit (default: 44 poly-reference,
    /// 80 with `--scalar`; at most 200).
    #[arg(long, value_parser = clap::value_parser!(u32).range(2..=200))]
    pub max_order: Option<u32>,
    /// Fit the poles with the scalar common-denominator LSCF instead of the poly-reference
    /// estimator (a matrix denominator over the four hits).
    #[arg(long)]
    pub scalar: bool,
    /// Most damped pole reported as a mode (default: 0.7 poly-reference, 0.3 with `--scalar`).
    #[arg(long)]
    pub max_damping_ratio: Option<f64>,
    /// Write the full result (FRF curve, modes, the fit and its stabilisation data) as JSON here.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Write the fit's stabilisation diagram (PNG) here.
    #[arg(long)]
    pub stabilisation_png: Option<PathBuf>,
    #[arg(long)]
    pub json: bool,
}

#[derive(Args, Debug)]
pub struct DesignForcesArgs {
    /// Machine parameter file.
    #[arg(long, default_value = "models/delta_shaker.toml")]
    pub model: PathBuf,
    /// Number of signal sets (thesis: 25).
    #[arg(long, default_value_t = 25)]
    pub sets: usize,
    /// Seed of the first set (set k uses seed + k).
    #[arg(long, default_value_t = 22)]
    pub seed: u64,
    /// Rigid payload mass, kg (thesis: 200).
    #[arg(long, default_value_t = 200.0)]
    pub payload_kg: f64,
    /// Payload CoM height above the TCP, m (not in the thesis; first assumption 0).
    #[arg(long, default_value_t = 0.0)]
    pub com_height_m: f64,
    /// Platform + wedges mass, kg (thesis design model: 20). Ignored with --model-masses.
    #[arg(long, default_value_t = 20.0)]
    pub platform_kg: f64,
    /// Use the model's own masses (moving parts 32.4 kg, thesis "later 32 kg") instead of the
    /// 20 kg design platform.
    #[arg(long)]
    pub model_masses: bool,
    /// Simulation rate, Hz.
    #[arg(long, default_value_t = 16000.0)]
    pub rate_hz: f64,
    #[arg(long)]
    pub json: bool,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum Axis {
    X,
    Y,
    Z,
}

#[derive(Args, Debug)]
pub struct SineArgs {
    #[arg(long, default_value = "models/delta_shaker.toml")]
    pub model: PathBuf,
    #[arg(long, value_enum, default_value = "x")]
    pub axis: Axis,
    /// Frequency, Hz.
    #[arg(long, default_value_t = 10.0)]
    pub freq_hz: f64,
    /// Acceleration amplitude, m/s².
    #[arg(long, default_value_t = 5.0)]
    pub amp_mps2: f64,
    /// Rigid payload, kg, CoM at --com-height-m.
    #[arg(long, default_value_t = 200.0)]
    pub payload_kg: f64,
    #[arg(long, default_value_t = 0.5)]
    pub com_height_m: f64,
    #[arg(long, default_value_t = 16000.0)]
    pub rate_hz: f64,
    #[arg(long)]
    pub json: bool,
}

fn sim_err(e: SimError) -> CliError {
    match e {
        SimError::InvalidSetting { .. }
        | SimError::InvalidOscillator { .. }
        | SimError::InvalidPlatformMass { .. }
        | SimError::InvalidPayload { .. }
        | SimError::InvalidStudy { .. }
        | SimError::InvalidModalOptions { .. }
        | SimError::PoseOutsideWorkspace { .. }
        | SimError::InvalidPoseMove { .. }
        | SimError::InvalidLinkTwistInertia { .. }
        | SimError::MissingCompliance
        | SimError::NeedsMultibody { .. }
        | SimError::UnsupportedJoint { .. }
        | SimError::MultibodyJointRefused { .. }
        | SimError::LoopNotThroughBase { .. }
        | SimError::JointUnreachable { .. }
        | SimError::ImpactFrf { .. }
        | SimError::Trajectory { .. } => CliError::input(e),
        _ => CliError::internal(e),
    }
}

fn solver(rate_hz: f64) -> SolverSettings {
    SolverSettings {
        dt_s: 1.0 / rate_hz,
        ..SolverSettings::default()
    }
}

pub fn run(args: SimulateArgs) -> CliResult {
    match args.command {
        SimulateCommand::DesignForces(a) => design_forces(a),
        SimulateCommand::Sine(a) => sine(a),
        SimulateCommand::Ema(a) => ema(a),
    }
}

fn design_forces(a: DesignForcesArgs) -> CliResult {
    deltatwin::limits::Limit::Sets
        .check("--sets", a.sets, a.sets as f64, "signal sets")
        .map_err(CliError::input)?;
    let m = Machine::load(&a.model).map_err(CliError::input)?;
    let mut opts = DesignForceOptions::thesis();
    opts.sets = a.sets;
    opts.seed = a.seed;
    opts.twin.payload = Some(RigidPayload::block(a.payload_kg, a.com_height_m));
    opts.twin.platform_mass_kg = if a.model_masses {
        None
    } else {
        Some(a.platform_kg)
    };
    opts.twin.solver = solver(a.rate_hz);
    let r = design_force_study(&m, &opts).map_err(sim_err)?;
    emit(a.json, &r, || {
        let t = &r.table3_twin;
        let th = &r.thesis_table3;
        let peak_d = r.sets.iter().fold([0.0f64; 3], |acc, s| {
            std::array::from_fn(|i| acc[i].max(s.peak_displacement_m[i]))
        });
        let peak_q = r
            .sets
            .iter()
            .flat_map(|s| s.peak_stroke_m)
            .fold(0.0, f64::max);
        let peak_sw = r
            .sets
            .iter()
            .flat_map(|s| s.peak_swing_deg)
            .fold(0.0, f64::max);
        format!(
            "design-force study (thesis 2.2): {} sets × {} s, {}–{} Hz, payload {:.0} kg at CoM {:.2} m, platform body {:.1} kg\n\
             \x20 solver: dt = 1/{:.0} s, {} substep(s), {} PGS iterations\n\
             \x20 max RMS actuator force  {:8.1} N   (thesis 955 N)\n\
             \x20 max link axial force    {:8.1} N   (thesis 3700 N)\n\
             \x20 slider-side cardan reaction maxima (actuator frame: x radial, y tangential, z vertical):\n\
             \x20   Fx {:7.1} N (1916)  Fy {:7.1} N (1908)  Fz {:7.1} N (282)\n\
             \x20   Mx {:7.1} N·m (148)  My {:7.1} N·m (181)  Mz {:7.1} N·m (320)   [thesis Table 3 in brackets, {:?}]\n\
             \x20 same, pin frame (z = pin axis, x = link in the pin's normal plane): Fx {:.1} Fy {:.1} Fz {:.1} N, Mx {:.1} My {:.1} Mz {:.1} N·m\n\
             \x20 independent inverse dynamics: max relative RMS difference {:.2e}\n\
             \x20 peaks over all sets: displacement {:.1}/{:.1}/{:.1} mm, slider travel {:.1} mm, swing {:.1}°\n",
            r.sets.len(),
            opts.duration_s,
            opts.f_min_hz,
            opts.f_max_hz,
            a.payload_kg,
            a.com_height_m,
            r.platform_body_mass_kg,
            1.0 / r.solver.dt_s,
            r.solver.substeps,
            r.solver.pgs_iterations,
            r.max_rms_actuator_force_n,
            r.max_link_axial_force_n,
            t[0],
            t[1],
            t[2],
            t[3],
            t[4],
            t[5],
            th,
            r.table3_twin_pin_frame[0],
            r.table3_twin_pin_frame[1],
            r.table3_twin_pin_frame[2],
            r.table3_twin_pin_frame[3],
            r.table3_twin_pin_frame[4],
            r.table3_twin_pin_frame[5],
            r.max_id_relative_rms_error,
            peak_d[0] * 1e3,
            peak_d[1] * 1e3,
            peak_d[2] * 1e3,
            peak_q * 1e3,
            peak_sw
        )
    })
}

#[derive(Serialize)]
struct SineSummary {
    solver: SolverSettings,
    axis: usize,
    freq_hz: f64,
    amp_mps2: f64,
    simulated_amp_mps2: f64,
    amplitude_error: f64,
    rms_actuator_force_n: [f64; 3],
    max_link_axial_force_n: f64,
    final_state_hash: String,
}

fn sine(a: SineArgs) -> CliResult {
    let m = Machine::load(&a.model).map_err(CliError::input)?;
    if !(a.freq_hz > 0.0 && a.freq_hz.is_finite() && a.amp_mps2.is_finite()) {
        return Err(CliError::input(anyhow::anyhow!(
            "frequency must be > 0 Hz and amplitude finite (got {} Hz, {} m/s²)",
            a.freq_hz,
            a.amp_mps2
        )));
    }
    // The twin is sampled at its step rate: a sine at or above half of it is aliased, and its
    // "simulated amplitude" would be a number about nothing.
    if !(a.rate_hz.is_finite() && a.freq_hz < 0.5 * a.rate_hz) {
        return Err(CliError::input(anyhow::anyhow!(
            "--freq-hz {} Hz: expected below the simulation's Nyquist frequency, half of --rate-hz {} Hz",
            a.freq_hz,
            a.rate_hz
        )));
    }
    let axis = a.axis as usize;
    let mut cfg = TwinConfig::design(RigidPayload::block(a.payload_kg, a.com_height_m));
    cfg.solver = solver(a.rate_hz);
    let sig = Multisine::sine(axis, a.freq_hz, a.amp_mps2);
    let periods = (0.2 * a.freq_hz).ceil().max(1.0) as usize;
    let run = record_periodic(&m, &cfg, &sig, 1.0 / a.freq_hz, periods, 0.1).map_err(sim_err)?;
    let acc: Vec<f64> = run.platform_accel_mps2.iter().map(|v| v[axis]).collect();
    let amp = amplitude_at(&run.time_s, &acc, a.freq_hz);
    let s = SineSummary {
        solver: run.solver,
        axis,
        freq_hz: a.freq_hz,
        amp_mps2: a.amp_mps2,
        simulated_amp_mps2: amp,
        amplitude_error: amp / a.amp_mps2 - 1.0,
        rms_actuator_force_n: std::array::from_fn(|i| {
            rms(run.actuator_force_n.iter().map(|f| f[i]))
        }),
        max_link_axial_force_n: run
            .link_axial_force_n
            .iter()
            .flat_map(|f| f.iter().map(|v| v.abs()))
            .fold(0.0, f64::max),
        final_state_hash: format!("{:016x}", run.final_state_hash),
    };
    emit(a.json, &s, || {
        format!(
            "sine {:.1} Hz, {:.2} m/s² on axis {}: simulated {:.4} m/s² ({:+.3} %), RMS actuator forces {:.1}/{:.1}/{:.1} N, max link axial {:.1} N, state {}\n",
            s.freq_hz,
            s.amp_mps2,
            ["x", "y", "z"][axis],
            s.simulated_amp_mps2,
            s.amplitude_error * 100.0,
            s.rms_actuator_force_n[0],
            s.rms_actuator_force_n[1],
            s.rms_actuator_force_n[2],
            s.max_link_axial_force_n,
            s.final_state_hash
        )
    })
}

#[derive(Serialize)]
struct EmaRow {
    mode: &'static str,
    fem_hz: f64,
    ema_hz: Vec<f64>,
    /// Twin modes with the same label, Hz.
    twin_hz: Vec<f64>,
}

#[derive(Serialize)]
struct EmaSummary {
    base: &'static str,
    /// Highest model order, the estimator and the stable orders a selected pole needs.
    max_order: usize,
    estimator: &'static str,
    min_stable_orders: usize,
    solver: SolverSettings,
    link_spring: Option<deltatwin::sim::bushing::LinkSpring>,
    modes: Vec<deltatwin::sim::modal::Mode>,
    thesis: Vec<EmaRow>,
}

fn ema(a: EmaArgs) -> CliResult {
    use deltatwin::sim::bushing::LinkSpring;
    use deltatwin::sim::modal::{Hit, ModalOptions, virtual_ema_observed};
    use deltatwin::sim::{BaseSupport, DriveMode, ServoParams};
    use deltatwin::thesis::EMA_MODES;
    let m = Machine::load(&a.model).map_err(CliError::input)?;
    let mut cfg = TwinConfig::full(&m, RigidPayload::block(a.payload_kg, a.com_height_m))
        .map_err(CliError::input)?;
    if a.payload_kg == 0.0 {
        cfg.payload = None;
    }
    // Keep the compliant twin's solver settings (its PGS iterations), change the step only.
    cfg.solver.dt_s = solver(a.rate_hz).dt_s;
    if let Some(n) = a.pgs_iterations {
        cfg.solver.pgs_iterations = n;
    }
    cfg.base = match a.base {
        BaseArg::Feet => BaseSupport::RubberFeet,
        BaseArg::Anchored => BaseSupport::Anchored,
    };
    // A pure Coulomb friction would stick the nuts at rest (a stuck velocity motor is a rigid
    // lock, hiding nothing), so the EMA runs without it; a Dahl element stays: its pre-sliding
    // stiffness is what a hammer's small amplitude sees, and the linear model has it too.
    if let DriveMode::Servo(sp) = &mut cfg.drive
        && sp.nut_dahl().is_none()
    {
        *sp = ServoParams {
            coulomb_friction_n: 0.0,
            ..*sp
        };
    }
    if let Some(z) = a.max_damping_ratio.filter(|z| !(*z > 0.0 && *z < 1.0)) {
        return Err(CliError::input(anyhow::anyhow!(
            "--max-damping-ratio {z} must be above 0 and below 1"
        )));
    }
    // Each hit records `record_s / dt` steps of 13 channels: bound them before simulating.
    let steps = a.record_s / cfg.solver.dt_s;
    deltatwin::limits::Limit::RunSamples
        .check("--record-s", a.record_s, steps, "simulation steps")
        .map_err(CliError::input)?;
    if !(a.peak_force_n.is_finite() && a.peak_force_n > 0.0 && a.peak_force_n <= 1.0e5) {
        return Err(CliError::input(anyhow::anyhow!(
            "--peak-force-n {} must be above 0 and at most 1e5 N (a modal hammer's range)",
            a.peak_force_n
        )));
    }
    let opts = ModalOptions {
        record_s: a.record_s,
        peak_force_n: a.peak_force_n,
        ..if a.scalar {
            ModalOptions::scalar()
        } else {
            ModalOptions::default()
        }
    };
    let opts = ModalOptions {
        max_order: a.max_order.map_or(opts.max_order, |o| o as usize),
        max_damping_ratio: a.max_damping_ratio.unwrap_or(opts.max_damping_ratio),
        ..opts
    };
    let shown = super::progress::CountProgress::new(a.json, "EMA steps");
    let test = virtual_ema_observed(&m, &cfg, &Hit::default_set(&m), &opts, &|d, t| {
        shown.report(d, t)
    })
    .map_err(sim_err)?;
    shown.finish();
    if let Some(path) = &a.stabilisation_png {
        let curve: Vec<(f64, f64)> = test
            .freq_hz
            .iter()
            .copied()
            .zip(test.summed_frf.iter().copied())
            .collect();
        deltatwin::report::modal_fit::write_stabilisation_png(
            path,
            &test.fit,
            "virtual EMA: LSCF stabilisation",
            &curve,
        )
        .map_err(CliError::internal)?;
    }
    // The spring the twin was built with, from the same parameters (no second twin).
    let link_spring = m
        .params
        .compliance
        .as_ref()
        .map(|c| LinkSpring::new(&c.link, &c.bearings));
    if let Some(path) = &a.out {
        deltatwin::report::write_json(path, &test).map_err(CliError::internal)?;
    }
    let thesis = EMA_MODES
        .iter()
        .map(|(mode, fem, ema)| EmaRow {
            mode,
            fem_hz: *fem,
            ema_hz: ema.to_vec(),
            twin_hz: test
                .modes
                .iter()
                .filter(|md| md.label == *mode)
                .map(|md| md.freq_hz)
                .collect(),
        })
        .collect();
    let s = EmaSummary {
        max_order: opts.max_order,
        estimator: if opts.poly_reference {
            "poly-reference LSCF"
        } else {
            "LSCF"
        },
        min_stable_orders: opts.min_stable_orders,
        base: match a.base {
            BaseArg::Feet => "rubber feet",
            BaseArg::Anchored => "anchored",
        },
        solver: cfg.solver,
        link_spring,
        modes: test.modes.clone(),
        thesis,
    };
    emit(a.json, &s, || {
        let mut out = format!(
            "virtual EMA, base on {}; poles by {} (orders 2–{}), stable over ≥ {} orders:\n",
            s.base, s.estimator, s.max_order, s.min_stable_orders
        );
        out += "  f (Hz)  zeta    label                                   px   py   pz   prx  pry  prz | sx   sy   sz   srx  sry  srz\n";
        for md in &s.modes {
            out += &format!(
                "  {:6.2}  {:.4}  {:<38}",
                md.freq_hz, md.damping_ratio, md.label
            );
            for (i, p) in md.participation.iter().enumerate() {
                out += &format!("{}{:4.2}", if i == 6 { " | " } else { " " }, p);
            }
            out += "\n";
        }
        out += "thesis (FEM / EMA) vs twin:\n";
        for r in &s.thesis {
            out += &thesis_mode_row(r.mode, r.fem_hz, &r.ema_hz, &r.twin_hz);
        }
        out
    })
}

/// One row of the thesis's FEM / EMA table beside the twin's frequencies (`—` where none).
pub(super) fn thesis_mode_row(mode: &str, fem_hz: f64, ema_hz: &[f64], twin_hz: &[f64]) -> String {
    let ema: Vec<String> = ema_hz.iter().map(|v| format!("{v}")).collect();
    let twin: Vec<String> = twin_hz.iter().map(|v| format!("{v:.1}")).collect();
    format!(
        "  {:<38} FEM {:5.1}  EMA {:<9}  twin {}\n",
        mode,
        fem_hz,
        ema.join("/"),
        if twin.is_empty() {
            "—".to_string()
        } else {
            twin.join(", ")
        }
    )
}
