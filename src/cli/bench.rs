//! `deltatwin bench twin|linear|atlas|step [--json]`: the speed of the workloads users run,
//! measured (never asserted), with the machine (cores, CPU model, load), the settings and the
//! crate version in the JSON so that a figure can be compared with another one later. The
//! criterion benches (`cargo bench`) stay for development; `bench twin` and `bench linear` run
//! the same workloads as `cargo bench --bench twin` and `--bench linear_plant`
//! ([`deltatwin::sim::bench::TwinWorkload`], [`deltatwin::sim::bench::LinearWorkload`]).
//!
//! Extension point: a workload is one [`Workload`] variant, its argument struct and one function
//! returning a [`Report`].

use super::{CliError, CliResult, emit};
use anyhow::anyhow;
use clap::{Args, Subcommand};
use deltatwin::design::atlas::{self, AtlasSpec, GridRange, Method};
use deltatwin::model::Machine;
use deltatwin::sim::bench::{LinearWorkload, PAYLOAD_COM_M, PAYLOAD_KG, TwinWorkload};
use serde::Serialize;
use serde_json::json;
use std::path::PathBuf;
use std::time::Instant;

#[derive(Args, Debug)]
pub struct BenchArgs {
    #[command(subcommand)]
    pub workload: Workload,
}

#[derive(Subcommand, Debug)]
pub enum Workload {
    /// The full compliant twin (servo, friction, 200 kg payload) on a three-axis multisine, one
    /// thread: µs per step and real-time factor.
    Twin(TwinArgs),
    /// The linear plant (`--plant linear`) of a scenario, the main job's by default, on a
    /// three-axis multisine (1–100 Hz, 1 m/s² RMS per axis), one thread: µs per step and
    /// real-time factor.
    Linear(LinearArgs),
    /// The normalised design atlas (2.1.2), all cores: positions per second.
    Atlas(AtlasBenchArgs),
    /// The compliant twin's step by its in-band response: the runner's path at several steps
    /// per lab sample against a finer reference, drive FRF and actuator forces line by line
    /// (1–100 Hz), with each step's cost.
    Step(StepArgs),
}

#[derive(clap::ValueEnum, Clone, Copy, Debug)]
pub enum Law {
    Added,
    Compensated,
    Centred,
}

#[derive(Args, Debug)]
pub struct StepArgs {
    /// Scenario whose machine variant and payload are used (its excitation is not); the
    /// compliant machine is forced (`machine.overrides.rigid = false`).
    #[arg(long, default_value = "scenarios/pseudo_random_3axis_unloaded.toml")]
    pub scenario: PathBuf,
    /// Simulation steps per lab sample of the cases, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "32,16,8,4")]
    pub oversampling: Vec<usize>,
    /// Steps per lab sample of the reference.
    #[arg(long, default_value_t = 64)]
    pub reference: usize,
    /// Highest line, Hz (lines every 1 Hz).
    #[arg(long, default_value_t = 100.0)]
    pub max_line_hz: f64,
    /// The springs' numerical-damping law in the reference and the cases: `centred` (the
    /// compliant machine's: each spring acts with `max(c, k h)`, the feet's damper centred,
    /// half explicit), `compensated` (the same without the centring) or `added` (rapier's own
    /// `c + k h`).
    #[arg(long, value_enum, default_value_t = Law::Centred)]
    pub numerical_damping: Law,
    #[arg(long)]
    pub json: bool,
}

#[derive(Args, Debug)]
pub struct TwinArgs {
    /// Machine model file.
    #[arg(long, default_value = "models/delta_shaker.toml")]
    pub model: PathBuf,
    /// Simulated duration of the multisine, s (0 < T ≤ 600).
    #[arg(long, default_value_t = 10.0)]
    pub duration_s: f64,
    #[arg(long)]
    pub json: bool,
}

#[derive(Args, Debug)]
pub struct LinearArgs {
    /// Scenario whose machine (model file, overrides, sensors' rate) the linear plant is built
    /// from; its excitation is not used.
    #[arg(long, default_value = "scenarios/pseudo_random_3axis_unloaded.toml")]
    pub scenario: PathBuf,
    /// 1 s periods of the multisine after a one-period lead-in (1 ≤ N ≤ 600).
    #[arg(long, default_value_t = 10)]
    pub periods: usize,
    #[arg(long)]
    pub json: bool,
}

#[derive(Args, Debug)]
pub struct AtlasBenchArgs {
    /// Normalised link lengths L, FROM:TO:STEP (default: the thesis grid).
    #[arg(long, default_value = "1:100:0.1", value_parser = super::parse_range)]
    pub l_range: GridRange,
    /// Normalised offsets D = s − b, FROM:TO:STEP.
    #[arg(long, default_value = "1:100:0.1", value_parser = super::parse_range)]
    pub d_range: GridRange,
    #[arg(long)]
    pub json: bool,
}

/// What every workload reports.
#[derive(Debug, Serialize)]
pub struct Report {
    pub workload: &'static str,
    pub crate_version: &'static str,
    pub machine: MachineInfo,
    pub settings: serde_json::Value,
    pub result: serde_json::Value,
}

/// The computer the figure was measured on.
#[derive(Debug, Serialize)]
pub struct MachineInfo {
    pub cores: usize,
    /// `model name` of `/proc/cpuinfo` (absent elsewhere).
    pub cpu_model: Option<String>,
    /// `/proc/loadavg` (1, 5, 15 min) before and after the measurement: the machine may be shared.
    pub load_average_before: Option<String>,
    pub load_average_after: Option<String>,
}

fn load_average() -> Option<String> {
    let s = std::fs::read_to_string("/proc/loadavg").ok()?;
    Some(s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
}

fn cpu_model() -> Option<String> {
    let s = std::fs::read_to_string("/proc/cpuinfo").ok()?;
    s.lines()
        .find(|l| l.starts_with("model name"))
        .and_then(|l| l.split_once(':'))
        .map(|(_, v)| v.trim().to_string())
}

/// Run `measure` between two readings of the machine's load.
fn measured<T>(
    measure: impl FnOnce() -> Result<T, CliError>,
) -> Result<(T, MachineInfo), CliError> {
    let before = load_average();
    let value = measure()?;
    let info = MachineInfo {
        cores: std::thread::available_parallelism().map_or(1, usize::from),
        cpu_model: cpu_model(),
        load_average_before: before,
        load_average_after: load_average(),
    };
    Ok((value, info))
}

pub fn run(a: BenchArgs) -> CliResult {
    match a.workload {
        Workload::Twin(t) => twin(t),
        Workload::Linear(t) => linear(t),
        Workload::Atlas(t) => atlas(t),
        Workload::Step(t) => step(t),
    }
}

fn twin(a: TwinArgs) -> CliResult {
    if !(a.duration_s > 0.0 && a.duration_s <= 600.0) {
        return Err(CliError::input(anyhow!(
            "--duration-s: expected 0 < T ≤ 600 s, found {}",
            a.duration_s
        )));
    }
    let machine = Machine::load(&a.model).map_err(CliError::input)?;
    let w = TwinWorkload::compliant(machine, a.duration_s).map_err(CliError::internal)?;
    let (t, machine) = measured(|| w.time_full_run().map_err(CliError::internal))?;
    let s = w.solver();
    let report = Report {
        workload: "twin",
        crate_version: env!("CARGO_PKG_VERSION"),
        machine,
        settings: json!({
            "model": a.model,
            "duration_s": a.duration_s,
            "dt_s": s.dt_s,
            "substeps": s.substeps,
            "pgs_iterations": s.pgs_iterations,
            "stabilization_iterations": s.stabilization_iterations,
            "payload_kg": PAYLOAD_KG,
            "payload_com_m": PAYLOAD_COM_M,
            "threads": 1,
        }),
        result: serde_json::to_value(t).map_err(CliError::internal)?,
    };
    emit(a.json, &report, || {
        let cpu = match (t.cpu_us_per_step, t.cpu_real_time_factor) {
            (Some(us), Some(rt)) => format!("; CPU time {us:.1} µs/step, {rt:.3}×"),
            _ => String::new(),
        };
        format!(
            "full compliant twin, {} kg payload, {:.1} s multisine at dt = 1/{:.0} s, {} substep(s), {} PGS iterations, one thread: wall clock {:.1} µs/step, real-time factor {:.3}{cpu}\n",
            PAYLOAD_KG,
            a.duration_s,
            1.0 / s.dt_s,
            s.substeps,
            s.pgs_iterations,
            t.us_per_step,
            t.real_time_factor
        )
    })
}

fn linear(a: LinearArgs) -> CliResult {
    if !(1..=600).contains(&a.periods) {
        return Err(CliError::input(anyhow!(
            "--periods: expected 1 ≤ N ≤ 600, found {}",
            a.periods
        )));
    }
    let scenario = deltatwin::scenario::Scenario::load(&a.scenario).map_err(CliError::input)?;
    // The workload's lines run to 100 Hz over a 1 s period: they must lie below the runner's
    // anti-alias pass band (0.4 of the lab rate) and the period be a whole number of samples.
    let fs_hz = scenario.scenario.sensors.rate_hz;
    if !(fs_hz >= 250.0 && fs_hz.fract() == 0.0) {
        return Err(CliError::input(anyhow!(
            "{}: sensors.rate_hz: expected a whole number ≥ 250 Hz (the workload's 100 Hz lines below 0.4 of the lab rate), found {fs_hz}",
            a.scenario.display()
        )));
    }
    let w = LinearWorkload::new(scenario, a.periods).map_err(CliError::from_fault)?;
    let machine = deltatwin::job::scenario_machine(&w.scenario).map_err(CliError::input)?;
    let (t, machine_info) = measured(|| w.time_full_run(&machine).map_err(CliError::from_fault))?;
    let report = Report {
        workload: "linear",
        crate_version: env!("CARGO_PKG_VERSION"),
        machine: machine_info,
        settings: json!({
            "scenario": a.scenario,
            "periods": a.periods,
            "lab_rate_hz": w.drive.fs_hz,
            "step_s": t.step_s,
            "threads": 1,
        }),
        result: serde_json::to_value(&t).map_err(CliError::internal)?,
    };
    emit(a.json, &report, || {
        let cpu = match (t.timing.cpu_us_per_step, t.timing.cpu_real_time_factor) {
            (Some(us), Some(rt)) => format!("; CPU time {us:.2} µs/step, {rt:.0}×"),
            _ => String::new(),
        };
        format!(
            "linear plant ({} states, {}), {:.0} s multisine at dt = 1/{:.0} s, one thread: wall clock {:.2} µs/step, real-time factor {:.0}{cpu}; building the plant {:.2} s\n",
            t.state_len,
            a.scenario.display(),
            t.timing.steps as f64 * t.step_s,
            1.0 / t.step_s,
            t.timing.us_per_step,
            t.timing.real_time_factor,
            t.build_s
        )
    })
}

fn atlas(a: AtlasBenchArgs) -> CliResult {
    let spec = AtlasSpec {
        link: a.l_range,
        offset: a.d_range,
        ..AtlasSpec::thesis()
    };
    let ((at, wall_s), machine) = measured(|| {
        let t0 = Instant::now();
        let at = atlas::compute(&spec, Method::Fast).map_err(CliError::input)?;
        Ok((at, t0.elapsed().as_secs_f64()))
    })?;
    let positions = at.stats.pairs as f64 * at.positions_per_pair as f64;
    let report = Report {
        workload: "atlas",
        crate_version: env!("CARGO_PKG_VERSION"),
        machine,
        settings: json!({
            "spec": spec,
            "threads": rayon::current_num_threads(),
            "simd": at.simd,
        }),
        result: json!({
            "wall_s": wall_s,
            "stats": at.stats,
            "positions_per_pair": at.positions_per_pair,
            // Positions of every pair's working area the surfaces stand for, per second.
            "points_per_s": positions / wall_s,
            // ICN evaluations actually made, per second.
            "evaluations_per_s": at.stats.evaluations as f64 / wall_s,
        }),
    };
    emit(a.json, &report, || {
        format!(
            "atlas, {} pairs × {} positions, {} threads: {:.2} s, {:.3e} points/s ({:.3e} evaluations/s)\n",
            at.stats.pairs,
            at.positions_per_pair,
            rayon::current_num_threads(),
            wall_s,
            positions / wall_s,
            at.stats.evaluations as f64 / wall_s
        )
    })
}

fn step(a: StepArgs) -> CliResult {
    use deltatwin::sim::plant::step_convergence::{BANDS_HZ, StepStudyOptions, step_convergence};
    let mut seen = std::collections::BTreeSet::new();
    let coarser = |os: &usize| (1..a.reference).contains(os) && seen.insert(*os);
    if !(2..=256).contains(&a.reference) || !a.oversampling.iter().all(coarser) {
        return Err(CliError::input(anyhow!(
            "--oversampling / --reference: expected a reference of 2..=256 steps per lab sample and distinct cases coarser than it, found {:?} and {}",
            a.oversampling,
            a.reference
        )));
    }
    let mut scenario = deltatwin::scenario::Scenario::load(&a.scenario).map_err(CliError::input)?;
    scenario.scenario.machine.overrides.rigid = Some(false);
    // Lines below the anti-alias filter's pass band edge (0.4 of the lab rate), so that none
    // aliases onto another or is cut by the decimator.
    let top_hz = 0.4 * scenario.scenario.sensors.rate_hz;
    if !(a.max_line_hz >= 1.0 && a.max_line_hz <= top_hz) {
        return Err(CliError::input(anyhow!(
            "--max-line-hz: expected 1 ≤ f ≤ {top_hz} Hz (0.4 × the scenario's sensors.rate_hz), found {}",
            a.max_line_hz
        )));
    }
    let machine = deltatwin::job::scenario_machine(&scenario).map_err(CliError::input)?;
    let options = StepStudyOptions {
        oversamplings: a.oversampling.clone(),
        reference_oversampling: a.reference,
        max_line_hz: a.max_line_hz,
        numerical_damping: match a.numerical_damping {
            Law::Compensated => deltatwin::sim::NumericalDamping::Compensated,
            Law::Added => deltatwin::sim::NumericalDamping::Added,
            Law::Centred => deltatwin::sim::NumericalDamping::Centred,
        },
        ..StepStudyOptions::issue()
    };
    let (study, machine_info) =
        measured(|| step_convergence(&machine, &scenario, &options).map_err(CliError::from_fault))?;
    let report = Report {
        workload: "step",
        crate_version: env!("CARGO_PKG_VERSION"),
        machine: machine_info,
        settings: json!({ "scenario": a.scenario, "threads": 1 }),
        result: serde_json::to_value(&study).map_err(CliError::internal)?,
    };
    emit(a.json, &report, || {
        let mut out = format!(
            "step convergence of the compliant twin ({}), lab rate {} Hz, lines 1–{} Hz, reference dt = 1/{:.0} s ({:.1} µs/step, {:.3}× real time)\n\
             complex errors vs the reference: drive FRF (centre accelerometer / command) and actuator forces, worst line and RMS over lines\n\
             the reference's two recorded periods differ by {:.3} % (drive FRF) and {:.3} % (forces) at the worst line: the floor of the comparison\n\n\
             | dt | drive FRF worst | RMS | {} | forces worst | RMS | force RMS | µs/step | × real time |\n|---|---|---|---|---|---|---|---|---|---|---|\n",
            a.scenario.display(),
            study.lab_rate_hz,
            a.max_line_hz,
            1.0 / study.reference.dt_s,
            study.reference.us_per_step,
            study.reference.real_time_factor,
            100.0 * study.reference_settling[0].worst,
            100.0 * study.reference_settling[1].worst,
            BANDS_HZ
                .iter()
                .map(|(lo, hi)| if hi.is_finite() {
                    format!("{lo:.0}–{hi:.0} Hz")
                } else {
                    format!("≥ {lo:.0} Hz")
                })
                .collect::<Vec<_>>()
                .join(" | "),
        );
        for c in &study.cases {
            let pct = |x: f64| format!("{:.2} %", 100.0 * x);
            out.push_str(&format!(
                "| 1/{:.0} | {} at {:.0} Hz | {} | {} | {} at {:.0} Hz | {} | {} | {:.1} | {:.3} |\n",
                1.0 / c.dt_s,
                pct(c.drive_frf.worst),
                c.drive_frf.worst_hz,
                pct(c.drive_frf.rms),
                c.drive_frf_by_band.iter().map(|b| format!("{} ({} RMS)", pct(b.worst), pct(b.rms))).collect::<Vec<_>>().join(" | "),
                pct(c.actuator_forces.worst),
                c.actuator_forces.worst_hz,
                pct(c.actuator_forces.rms),
                pct(c.actuator_force_rms_error.iter().fold(0.0f64, |m, e| m.max(e.abs()))),
                c.us_per_step,
                c.real_time_factor,
            ));
        }
        out
    })
}
