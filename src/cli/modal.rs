//! `deltatwin modal`: the compliant twin's linear model (issue 12 items 2, 3, 5): mode table
//! with damping, strain-energy holder and MAC labels, the thesis table twin vs FEM vs EMA, and
//! `modal frf` (set-points → platform-centre acceleration, CSV); `modal export` (state space as
//! `.npz`, FRFs and modes as UFF: [`super::modal_export`]), `modal grid` (linear models over the
//! workspace: [`super::modal_grid`]) and `modal --compare` (what-ifs: [`super::modal_compare`]).

use super::simulate::BaseArg;
use super::{CliError, CliResult, emit};
use anyhow::Context;
use clap::{Args, Subcommand};
use deltatwin::linear::{LinearModel, LinearOptions, Mode, assemble, frf, modes};
use deltatwin::model::Machine;
use deltatwin::scenario::Overrides;
use deltatwin::sim::linear::{CardanFriction, DriveModel, LinearBuild, twin_structures_at};
use deltatwin::sim::plant::apply_overrides;
use deltatwin::sim::pose::{PoseMove, pose_setpoints};
use deltatwin::sim::{BaseSupport, RigidPayload as Payload, SolverSettings, TwinConfig};
use serde::Serialize;
use std::path::PathBuf;

#[derive(Args, Debug)]
pub struct ModalArgs {
    #[command(subcommand)]
    pub command: Option<ModalCommand>,
    #[command(flatten)]
    pub common: CommonArgs,
    /// What-ifs side by side, paired to the first by MAC: a comma list of variants, each a
    /// `+`-joined set of baseline, anchored, light-platform, rails2, screw2, light-links
    /// (e.g. `baseline,anchored,light-platform+rails2`).
    #[arg(long, value_name = "VARIANTS")]
    pub compare: Option<String>,
    /// Also write the mode table as `modes.csv` (one row per mode: frequencies, damping, label,
    /// MAC, strain-energy holder, the 12-coordinate shape) and `modal.json` (what `--json`
    /// prints) in this directory.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

#[derive(Subcommand, Debug)]
pub enum ModalCommand {
    /// Drive FRF: slider set-points → platform-centre (TCP) acceleration, CSV in --out.
    Frf(FrfArgs),
    /// The state-space model as .npz (scipy.signal, Rattlesnake), FRFs as UFF 58, modes as UFF 55.
    Export(super::modal_export::ExportArgs),
    /// The linear model at a grid of poses over the nominal workspace: the modes paired to
    /// home's by MAC and their spread, the Cartesian drive FRF's deviation from home's, and
    /// optionally each pose's state-space model (.npz); files in --out.
    Grid(super::modal_grid::GridArgs),
    /// Poles, damping and residues of imported FRFs (LSCF + stabilisation + LSFD), from a
    /// UFF 58 file (`.uff` / `.unv`) or FRF.csv:
    /// header `freq_hz,<name>_re,<name>_im,...` (a name `RESPONSE/REFERENCE` names the input),
    /// one row per line, frequencies ≥ 0 strictly increasing, ≥ 8 rows, ≤ 1 GiB, `#`
    /// comments; --out DIR writes stabilisation.png, modes.csv (residues per FRF) and fit.json.
    Fit(super::modal_fit::FitArgs),
}

#[derive(Args, Debug, Clone)]
pub struct CommonArgs {
    #[arg(long, default_value = "models/delta_shaker.toml")]
    pub model: PathBuf,
    #[arg(long, value_enum, default_value = "feet")]
    pub base: BaseArg,
    /// Rigid payload on the platform, kg, CoM 0.5 m above the TCP (thesis EMA: none).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub payload_kg: f64,
    /// Step whose numerical damping k·h of rapier's force-based springs is added, s (0: none;
    /// default: the compliant twin's step).
    #[arg(long, default_value_t = SolverSettings::COMPLIANT_DT_S, allow_negative_numbers = true)]
    pub step_s: f64,
    /// The nuts: the twin's servo (reflected mass, loop, the load feedforward if the model
    /// file's servo has one) or exact displacement sources on the base.
    #[arg(long, value_enum, default_value = "servo")]
    pub drive: DriveArg,
    /// The pre-sliding friction elements (the cardans' outer axes and the nuts): `presliding`
    /// (small amplitude, a hammer test: each element its tangent spring; the default) or
    /// `sliding` (the drive's swing: no spring, and no damping from the cardans' LuGre law; the
    /// default of `modal frf`, a drive FRF).
    #[arg(long, value_enum)]
    pub cardan_friction: Option<CardanFrictionArg>,
    /// The pose linearised about: the platform's offset from home, m, as `X,Y,Z`, inside the
    /// model file's nominal workspace (±0.02 / ±0.02 / ±0.03 m); the twin is moved there by its
    /// servo (a 0.25 s ramp, a 0.25 s rest) before it is read. Default: home. The pre-sliding
    /// elements enter as their tangent springs σ0 as at home; after the move they have slid
    /// (their tangent is 0 one way and 2σ0 the other), so at a pose σ0 is the average.
    #[arg(
        long,
        value_name = "X,Y,Z",
        value_delimiter = ',',
        allow_hyphen_values = true
    )]
    pub pose_m: Option<Vec<f64>>,
    /// A named number of the model file changed for this run, `KEY=VALUE` with KEY its dotted
    /// TOML path (e.g. `compliance.feet.loss_factor=0.2`), repeatable; the machine is checked as
    /// any loaded one (an unknown key or a non-physical value exits 2 naming it).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Highest mode listed, Hz.
    #[arg(long, default_value_t = 200.0)]
    pub max_freq_hz: f64,
    #[arg(long)]
    pub json: bool,
}

#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum DriveArg {
    Servo,
    Source,
}

#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum CardanFrictionArg {
    Presliding,
    Sliding,
}

#[derive(Args, Debug)]
pub struct FrfArgs {
    #[command(flatten)]
    pub common: CommonArgs,
    #[arg(long)]
    pub out: PathBuf,
    #[arg(long, default_value_t = 1.0)]
    pub from_hz: f64,
    #[arg(long, default_value_t = 100.0)]
    pub to_hz: f64,
    #[arg(long, default_value_t = 1000)]
    pub lines: usize,
}

pub fn run(a: ModalArgs) -> CliResult {
    // The subcommands take their own model flags: flags given before one would be dropped.
    let dropped = parent_flags(&a.common);
    if a.out.is_some() && (a.command.is_some() || a.compare.is_some()) {
        return Err(CliError::input(anyhow::anyhow!(
            "--out before a subcommand or with --compare: the mode table's --out writes the table alone (give the subcommand its own --out)"
        )));
    }
    match (a.command, a.compare) {
        (None, None) => table(&a.common, a.out.as_deref()),
        (None, Some(list)) => super::modal_compare::compare(&a.common, &list),
        (Some(_), Some(_)) => Err(CliError::input(anyhow::anyhow!(
            "--compare compares the mode tables: give it without `frf`, `export` or `fit`"
        ))),
        (Some(_), None) if !dropped.is_empty() => Err(CliError::input(anyhow::anyhow!(
            "{} before a subcommand {} not used: give the model flags after the subcommand",
            dropped.join(", "),
            if dropped.len() > 1 { "are" } else { "is" }
        ))),
        (Some(ModalCommand::Frf(f)), None) => drive_frf(&f),
        (Some(ModalCommand::Export(e)), None) => super::modal_export::export(&e),
        (Some(ModalCommand::Fit(f)), None) => super::modal_fit::run(&f),
        (Some(ModalCommand::Grid(g)), None) => super::modal_grid::run(&g),
    }
}

/// The model flags set away from their defaults (the flags `modal` takes before a subcommand
/// would otherwise drop without a word).
fn parent_flags(c: &CommonArgs) -> Vec<&'static str> {
    let mut set = Vec::new();
    if c.model != std::path::Path::new("models/delta_shaker.toml") {
        set.push("--model");
    }
    if !matches!(c.base, BaseArg::Feet) {
        set.push("--base");
    }
    if c.payload_kg != 0.0 {
        set.push("--payload-kg");
    }
    if c.step_s != SolverSettings::COMPLIANT_DT_S {
        set.push("--step-s");
    }
    if !matches!(c.drive, DriveArg::Servo) {
        set.push("--drive");
    }
    if c.cardan_friction.is_some() {
        set.push("--cardan-friction");
    }
    if c.pose_m.is_some() {
        set.push("--pose-m");
    }
    if !c.set.is_empty() {
        set.push("--set");
    }
    if c.max_freq_hz != 200.0 {
        set.push("--max-freq-hz");
    }
    if c.json {
        set.push("--json");
    }
    set
}

/// The model file with the `--set` values in place (checked like any loaded machine).
pub(super) fn machine(c: &CommonArgs) -> Result<Machine, CliError> {
    use deltatwin::model::named::{ModelSource, NamedValue};
    let context = || format!("model {}", c.model.display());
    if c.set.is_empty() {
        return Machine::load(&c.model)
            .with_context(context)
            .map_err(CliError::input);
    }
    let values = c
        .set
        .iter()
        .map(|kv| {
            let parsed = kv
                .split_once('=')
                .and_then(|(k, v)| Some((k.trim(), v.trim().parse::<f64>().ok()?)))
                .filter(|(k, v)| !k.is_empty() && v.is_finite());
            parsed
                .map(|(key, value)| NamedValue {
                    key: key.to_string(),
                    value,
                    comment: None,
                })
                .ok_or_else(|| {
                    CliError::input(anyhow::anyhow!(
                        "--set {kv:?}: expected KEY=VALUE with a dotted model-file key and a finite number"
                    ))
                })
        })
        .collect::<Result<Vec<_>, _>>()?;
    for (i, v) in values.iter().enumerate() {
        if values[..i].iter().any(|w| w.key == v.key) {
            return Err(CliError::input(anyhow::anyhow!(
                "--set {}: the key is given twice (one value per key)",
                v.key
            )));
        }
    }
    ModelSource::read(&c.model)
        .and_then(|src| src.machine_with(&values))
        .with_context(|| format!("{} with --set {}", context(), c.set.join(" --set ")))
        .map_err(CliError::input)
}

/// The linear model of the twin the common flags describe.
pub(super) fn build(c: &CommonArgs) -> Result<LinearModel, CliError> {
    build_variant(c, &Overrides::default())
}

/// The linear model with a variant's overrides, applied by the runner's own code path
/// ([`deltatwin::sim::plant::apply_overrides`]).
pub(super) fn build_variant(c: &CommonArgs, o: &Overrides) -> Result<LinearModel, CliError> {
    let regime = c.cardan_friction.unwrap_or(CardanFrictionArg::Presliding);
    let mut models = build_regimes(c, o, &[regime])?;
    Ok(models.remove(0))
}

/// The linear models of one moved twin with the cardans' friction in each of `regimes` (the
/// pose move made once; `c.cardan_friction` is not read).
pub(super) fn build_regimes(
    c: &CommonArgs,
    o: &Overrides,
    regimes: &[CardanFrictionArg],
) -> Result<Vec<LinearModel>, CliError> {
    if !(c.payload_kg.is_finite() && c.payload_kg >= 0.0) {
        return Err(CliError::input(anyhow::anyhow!(
            "--payload-kg {} must be finite and ≥ 0",
            c.payload_kg
        )));
    }
    if !(c.step_s.is_finite() && c.step_s >= 0.0) {
        return Err(CliError::input(anyhow::anyhow!(
            "--step-s {} must be finite and ≥ 0",
            c.step_s
        )));
    }
    let m = machine(c)?;
    let mut cfg =
        TwinConfig::full(&m, Payload::block(c.payload_kg, 0.5)).map_err(CliError::input)?;
    if c.payload_kg == 0.0 {
        cfg.payload = None;
    }
    cfg.base = match c.base {
        BaseArg::Feet => BaseSupport::RubberFeet,
        BaseArg::Anchored => BaseSupport::Anchored,
    };
    let mut m = std::borrow::Cow::Borrowed(&m);
    apply_overrides(&mut m, &mut cfg, o);
    // The twin stores each spring under its step's numerical-damping law (compensated:
    // c − min(c, k h)) and the model adds k·h of `--step-s`: build at that step so the two agree,
    // and with `--step-s 0` (no numerical part) store the stated damping.
    if c.step_s > 0.0 {
        cfg.solver.dt_s = c.step_s;
    } else {
        cfg.solver.numerical_damping = deltatwin::sim::NumericalDamping::Added;
    }
    let drive = match c.drive {
        DriveArg::Servo => DriveModel::Servo,
        DriveArg::Source => DriveModel::DisplacementSource,
    };
    let builds: Vec<LinearBuild> = regimes
        .iter()
        .map(|r| LinearBuild {
            drive,
            cardan_friction: match r {
                CardanFrictionArg::Presliding => CardanFriction::PreSliding,
                CardanFrictionArg::Sliding => CardanFriction::Sliding,
            },
        })
        .collect();
    let pose = pose_move(c, &m, cfg.solver.dt_s)?;
    let structures = twin_structures_at(&m, &cfg, &builds, &pose).map_err(CliError::input)?;
    let opts = LinearOptions {
        numerical_damping_step_s: (c.step_s > 0.0).then_some(c.step_s),
    };
    structures
        .iter()
        .map(|s| assemble(s, opts).map_err(CliError::internal))
        .collect()
}

/// The offset of `--pose-m`, m (home without it).
pub(super) fn pose_offset_m(c: &CommonArgs) -> Result<[f64; 3], CliError> {
    match c.pose_m.as_deref() {
        None => Ok([0.0; 3]),
        Some(&[x, y, z]) => Ok([x, y, z]),
        Some(v) => Err(CliError::input(anyhow::anyhow!(
            "--pose-m: expected three numbers X,Y,Z (m from home), found {} ({v:?})",
            v.len()
        ))),
    }
}

/// The move to `--pose-m` (home without it), checked against the workspace and the hard limits.
fn pose_move(c: &CommonArgs, m: &Machine, dt_s: f64) -> Result<PoseMove, CliError> {
    let offset_m = pose_offset_m(c)?;
    let flag = || format!("--pose-m {},{},{}", offset_m[0], offset_m[1], offset_m[2]);
    pose_setpoints(m, offset_m)
        .with_context(flag)
        .map_err(CliError::input)?;
    let pose = PoseMove::to(offset_m);
    // The move is stepped at the build's step (`--step-s`, or the twin's own with `--step-s 0`):
    // bound its steps (a tiny step would not end).
    if !pose.is_home() {
        let steps = (PoseMove::RAMP_S + PoseMove::HOLD_S) / dt_s;
        deltatwin::limits::Limit::RunSamples
            .check("--step-s", c.step_s, steps, "steps of the move to --pose-m")
            .map_err(CliError::input)?;
    }
    Ok(pose)
}

#[derive(Serialize)]
struct ModeRow {
    freq_hz: f64,
    damped_freq_hz: f64,
    undamped_freq_hz: Option<f64>,
    damping_ratio: f64,
    label: &'static str,
    mac: f64,
    holder: String,
    holder_share: f64,
    dominant: Vec<&'static str>,
    shape: [f64; 12],
    /// Every spring's share of the mode's strain energy (issue 12 item 3: which element holds
    /// each mode), largest first; the shares sum to 1.
    strain_energy: Vec<ElementShare>,
}

#[derive(Serialize)]
struct ElementShare {
    element: String,
    share: f64,
}

#[derive(Serialize)]
struct ThesisRow {
    mode: &'static str,
    fem_hz: f64,
    ema_hz: Vec<f64>,
    twin_hz: Vec<f64>,
}

#[derive(Serialize)]
struct ModalSummary {
    base: &'static str,
    /// The pose linearised about: the platform's offset from home, m.
    pose_offset_m: [f64; 3],
    numerical_damping_step_s: Option<f64>,
    dof: usize,
    modes: Vec<ModeRow>,
    thesis: Vec<ThesisRow>,
}

fn row(model: &LinearModel, md: &Mode) -> ModeRow {
    use deltatwin::sim::modal::COORDINATES;
    let (hi, share) = md
        .energy_share
        .iter()
        .enumerate()
        .fold((0, 0.0), |b, (i, &e)| if e > b.1 { (i, e) } else { b });
    let mut idx: Vec<usize> = (0..12).collect();
    idx.sort_by(|&i, &j| md.shape[j].abs().total_cmp(&md.shape[i].abs()));
    ModeRow {
        freq_hz: md.freq_hz,
        damped_freq_hz: md.damped_freq_hz,
        undamped_freq_hz: md.undamped_freq_hz,
        damping_ratio: md.damping_ratio,
        label: md.label.label,
        mac: md.label.mac,
        holder: model
            .structure
            .springs
            .get(hi)
            .map(|s| s.name.clone())
            .unwrap_or_default(),
        holder_share: share,
        dominant: idx
            .iter()
            .take(2)
            .filter(|&&i| md.shape[i].abs() > 0.3)
            .map(|&i| COORDINATES[i])
            .collect(),
        shape: md.shape,
        strain_energy: strain_energy(model, md),
    }
}

/// The springs' shares of a mode's strain energy, largest first (ties in spring order).
fn strain_energy(model: &LinearModel, md: &Mode) -> Vec<ElementShare> {
    let mut out: Vec<ElementShare> = md
        .energy_share
        .iter()
        .zip(&model.structure.springs)
        .map(|(share, sp)| ElementShare {
            element: sp.name.clone(),
            share: *share,
        })
        .collect();
    out.sort_by(|a, b| b.share.total_cmp(&a.share));
    out
}

/// The thesis EMA rows with the twin's modes paired to them as `deltatwin calibrate` pairs
/// (MAC with the row's template on its subsystem × the subsystem's strain-energy share; one
/// mode per EMA frequency), so the table shows what the calibration fitted.
fn thesis_rows(
    model: &LinearModel,
    ms: &[Mode],
    pitch_pivot_m: Option<nalgebra::Vector3<f64>>,
) -> Vec<ThesisRow> {
    use deltatwin::calibration::ModeTarget;
    use deltatwin::calibration::objective::{TwinModes, pair};
    use deltatwin::linear::TEMPLATES;
    use deltatwin::thesis::EMA_MODES;
    let tm = TwinModes::new(&model.structure, ms.to_vec(), pitch_pivot_m);
    let mut targets = Vec::new();
    for (mode, _, ema) in EMA_MODES.iter() {
        if TEMPLATES.iter().any(|(n, c)| n == mode && !c.is_empty()) {
            for f in ema.iter() {
                targets.push(ModeTarget {
                    name: mode.to_string(),
                    template: mode.to_string(),
                    freq_hz: *f,
                    damping_ratio: None,
                    min_mac: None,
                    weight: 1.0,
                    note: String::new(),
                });
            }
        }
    }
    let pairs = pair(&tm, &targets);
    EMA_MODES
        .iter()
        .map(|(mode, fem, ema)| ThesisRow {
            mode,
            fem_hz: *fem,
            ema_hz: ema.to_vec(),
            twin_hz: targets
                .iter()
                .zip(&pairs)
                .filter(|(t, _)| t.name == *mode)
                .filter_map(|(_, p)| p.mode.map(|m| ms[m].freq_hz))
                .collect(),
        })
        .collect()
}

/// The mode table as CSV (the `csv` crate: quoted where a field needs it), one row per mode.
fn modes_csv(rows: &[ModeRow]) -> Result<Vec<u8>, CliError> {
    use deltatwin::sim::modal::COORDINATES;
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut head: Vec<String> = [
        "freq_hz",
        "damped_freq_hz",
        "damping_ratio",
        "label",
        "label_mac",
        "holder",
        "holder_share",
    ]
    .map(String::from)
    .to_vec();
    head.extend(
        COORDINATES
            .iter()
            .map(|c| format!("shape_{}", c.replace(' ', "_"))),
    );
    w.write_record(&head).map_err(CliError::internal)?;
    for r in rows {
        let mut rec = vec![
            r.freq_hz.to_string(),
            r.damped_freq_hz.to_string(),
            r.damping_ratio.to_string(),
            r.label.to_string(),
            r.mac.to_string(),
            r.holder.clone(),
            r.holder_share.to_string(),
        ];
        rec.extend(r.shape.iter().map(|v| v.to_string()));
        w.write_record(&rec).map_err(CliError::internal)?;
    }
    w.into_inner()
        .map_err(|e| CliError::internal(anyhow::anyhow!("{e}")))
}

fn table(c: &CommonArgs, out: Option<&std::path::Path>) -> CliResult {
    let model = build(c)?;
    let ms = modes(&model, Some(c.max_freq_hz)).map_err(CliError::internal)?;
    let rows: Vec<ModeRow> = ms.iter().map(|m| row(&model, m)).collect();
    // The platform's pitch centre at the pose linearised about, as `deltatwin calibrate` takes
    // it (the link lines' meeting point).
    let m = machine(c)?;
    let tcp = m.home_platform_m + nalgebra::Vector3::from(pose_offset_m(c)?);
    let pivot = deltatwin::calibration::objective::pitch_pivot_m(&m, &tcp);
    let thesis = thesis_rows(&model, &ms, pivot);
    let s = ModalSummary {
        base: match c.base {
            BaseArg::Feet => "rubber feet",
            BaseArg::Anchored => "anchored",
        },
        pose_offset_m: pose_offset_m(c)?,
        numerical_damping_step_s: model.options.numerical_damping_step_s,
        dof: model.dof_r(),
        modes: rows,
        thesis,
    };
    if let Some(dir) = out {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("creating {}", dir.display()))
            .map_err(CliError::internal)?;
        write_file(&dir.join("modes.csv"), &modes_csv(&s.modes)?)?;
        let json = serde_json::to_vec_pretty(&s).map_err(CliError::internal)?;
        write_file(&dir.join("modal.json"), &json)?;
    }
    emit(c.json, &s, || {
        let [x, y, z] = s.pose_offset_m.map(|v| v * 1e3);
        let pose = if s.pose_offset_m == [0.0; 3] {
            "at home".to_string()
        } else {
            format!("about the pose {x:+.1}, {y:+.1}, {z:+.1} mm from home")
        };
        let mut out = format!(
            "linear model of the compliant twin, base {}, {pose}, {} DOF:\n",
            s.base, s.dof
        );
        out += "  f (Hz)  fd (Hz) zeta    label                               MAC   holder (share)     dominant\n";
        for r in &s.modes {
            out += &format!(
                "  {:6.2}  {:6.2}  {:.4}  {:<34} {:.2}  {:<9} {:4.2}   {}\n",
                r.freq_hz,
                r.damped_freq_hz,
                r.damping_ratio,
                r.label,
                r.mac,
                r.holder,
                r.holder_share,
                r.dominant.join(", ")
            );
        }
        out += "thesis (FEM / EMA) vs linear twin (paired as `deltatwin calibrate` pairs):\n";
        for r in &s.thesis {
            out += &super::simulate::thesis_mode_row(r.mode, r.fem_hz, &r.ema_hz, &r.twin_hz);
        }
        out
    })
}

/// Most lines `modal frf` computes (bounds the work and the files, as `modal export`'s grid).
const MAX_FRF_LINES: usize = 100_000;

fn drive_frf(a: &FrfArgs) -> CliResult {
    let grid_ok = a.from_hz.is_finite()
        && a.to_hz.is_finite()
        && a.from_hz >= 0.0
        && a.to_hz > a.from_hz
        && (2..=MAX_FRF_LINES).contains(&a.lines);
    if !grid_ok {
        return Err(CliError::input(anyhow::anyhow!(
            "frequency grid --from-hz {} --to-hz {} --lines {}: need 0 ≤ from < to and 2 to {MAX_FRF_LINES} lines",
            a.from_hz,
            a.to_hz,
            a.lines
        )));
    }
    // A drive FRF: the drive's swing slides the cardans' friction unless asked otherwise; the
    // hammer FRFs: a hammer's small amplitude, pre-sliding (as `modal` and `modal export` take
    // it) unless `--cardan-friction` says otherwise. One pose move for both.
    let regimes = match a.common.cardan_friction {
        Some(r) => vec![r],
        None => vec![CardanFrictionArg::Sliding, CardanFrictionArg::Presliding],
    };
    let models = build_regimes(&a.common, &Overrides::default(), &regimes)?;
    let (model, hammer_model) = (&models[0], models.last().unwrap_or(&models[0]));
    let df = (a.to_hz - a.from_hz) / (a.lines - 1) as f64;
    let f: Vec<f64> = (0..a.lines).map(|i| a.from_hz + df * i as f64).collect();
    let h = frf(model, &f).map_err(CliError::input)?;
    std::fs::create_dir_all(&a.out)
        .with_context(|| format!("creating {}", a.out.display()))
        .map_err(CliError::internal)?;
    let path = a.out.join("drive_frf.csv");
    let csv = drive_csv(&f, &h);
    write_file(&path, csv.as_bytes())?;
    let hammer = a.out.join("hammer_frf.csv");
    let hammer_text = hammer_csv(hammer_model, &f)?;
    write_file(&hammer, hammer_text.as_bytes())?;
    let pose = pose_offset_m(&a.common)?;
    let png = a.out.join("drive_frf.png");
    let m = machine(&a.common)?;
    let c = super::modal_grid::cartesian_frf(model, &m, pose, &f)?;
    let figure = fig46(&f, &c, pose);
    let bytes = deltatwin::report::plot::render_png_bytes(&figure).map_err(CliError::internal)?;
    write_file(&png, &bytes)?;
    if a.common.json {
        let summary = serde_json::json!({
            "csv": path.display().to_string(),
            "hammer_csv": hammer.display().to_string(),
            "png": png.display().to_string(),
            "lines": f.len(),
            "pose_offset_m": pose,
        });
        println!("{summary}");
    } else {
        println!(
            "drive FRF (set-points → TCP acceleration, (m/s²)/m) on {} lines, pose {pose:?} m from home: {}; the Cartesian drive FRF as Fig. 46: {}; hammer FRFs (platform-centre forces → accelerations, (m/s²)/N): {}",
            f.len(),
            path.display(),
            png.display(),
            hammer.display()
        );
    }
    Ok(())
}

/// The drive FRF's CSV: set-point `i` → TCP acceleration `o`, real and imaginary parts.
fn drive_csv(f: &[f64], h: &[nalgebra::DMatrix<nalgebra::Complex<f64>>]) -> String {
    let axes = ["x", "y", "z"];
    let mut csv = String::from("freq_hz");
    for o in axes {
        for i in 1..=3 {
            csv += &format!(",a{o}_per_q{i}_re,a{o}_per_q{i}_im");
        }
    }
    csv.push('\n');
    for (fk, hk) in f.iter().zip(h) {
        csv += &format!("{fk}");
        for o in 0..3 {
            for i in 0..3 {
                let v = hk[(o, i)];
                csv += &format!(",{},{}", v.re, v.im);
            }
        }
        csv.push('\n');
    }
    csv
}

/// The hammer FRFs: the accelerances from a force at the platform centre along x, y, z to the
/// TCP's and the platform centre's accelerations ((m/s²)/N), from the state space `modal export`
/// writes (the same inputs and outputs).
fn hammer_csv(model: &LinearModel, f: &[f64]) -> Result<String, CliError> {
    let (spec, _, _) = super::modal_export::spec(model);
    let ss = deltatwin::linear::state_space(model, &spec).map_err(CliError::internal)?;
    let h = ss.freq_response(f).map_err(CliError::internal)?;
    let find = |name: &str, list: &[deltatwin::linear::state_space::Signal]| {
        list.iter().position(|s| s.name == name).ok_or_else(|| {
            CliError::internal(anyhow::anyhow!("the state space has no signal {name:?}"))
        })
    };
    let axes = ["x", "y", "z"];
    let mut cols = Vec::new();
    let mut head = String::from("freq_hz");
    for at in ["platform TCP", "platform centre"] {
        for o in axes {
            for i in axes {
                let out = find(&format!("{at} accel {o}"), &ss.outputs)?;
                let inp = find(&format!("hammer force platform centre {i}"), &ss.inputs)?;
                let tag = if at == "platform TCP" {
                    "tcp"
                } else {
                    "centre"
                };
                head += &format!(",{tag}_a{o}_per_f{i}_re,{tag}_a{o}_per_f{i}_im");
                cols.push((out, inp));
            }
        }
    }
    let mut csv = head + "\n";
    for (fk, hk) in f.iter().zip(&h) {
        csv += &format!("{fk}");
        for &(o, i) in &cols {
            csv += &format!(",{},{}", hk[(o, i)].re, hk[(o, i)].im);
        }
        csv.push('\n');
    }
    Ok(csv)
}

fn write_file(path: &std::path::Path, bytes: &[u8]) -> CliResult {
    deltatwin::report::write_atomic(path, bytes)
        .with_context(|| format!("writing {}", path.display()))
        .map_err(CliError::internal)
}

/// Fig. 46's view of the linear model: the Cartesian drive FRF's modulus and phase per axis
/// (commanded platform acceleration → TCP acceleration, `C = H J / (−ω²)`), the ideal 1 beside.
fn fig46(
    f: &[f64],
    c: &[nalgebra::Matrix3<nalgebra::Complex<f64>>],
    pose: [f64; 3],
) -> deltatwin::report::plot::Figure {
    use deltatwin::report::plot::{Figure, Panel, Series};
    let axis = |i: usize, g: fn(nalgebra::Complex<f64>) -> f64| -> Vec<(f64, f64)> {
        // 0 Hz has no acceleration ratio (C = H J / (−ω²)): the lines above it.
        f.iter()
            .zip(c)
            .filter(|(fk, _)| **fk > 0.0)
            .map(|(fk, ck)| (*fk, g(ck[(i, i)])))
            .collect()
    };
    let series = |g: fn(nalgebra::Complex<f64>) -> f64| -> Vec<Series> {
        ["x", "y", "z"]
            .iter()
            .enumerate()
            .map(|(i, n)| Series {
                name: format!("{n}→{n}"),
                points: axis(i, g),
                color: None,
            })
            .collect()
    };
    let mut modulus = series(|v| v.norm());
    modulus.push(Series {
        name: "ideal".into(),
        points: vec![(f[0].max(f[1] * 1e-3), 1.0), (f[f.len() - 1], 1.0)],
        color: Some((120, 120, 120)),
    });
    let [x, y, z] = pose.map(|v| v * 1e3);
    Figure {
        title: format!(
            "linear model: Cartesian drive FRF (cf. thesis Fig. 46), pose ({x:+.0}, {y:+.0}, {z:+.0}) mm"
        ),
        rows: 2,
        cols: 1,
        panels: vec![
            Panel {
                title: "|C_ii| (measured / commanded platform acceleration)".into(),
                x_label: "frequency (Hz)".into(),
                y_label: "|C|".into(),
                series: modulus,
                ..Panel::default()
            },
            Panel {
                title: "phase".into(),
                x_label: "frequency (Hz)".into(),
                y_label: "deg".into(),
                series: series(|v| v.arg().to_degrees()),
                ..Panel::default()
            },
        ],
        width_px: 1000,
        height_px: 800,
    }
}
