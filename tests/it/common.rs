//! Helpers that several test modules share, so that each exists once: the shipped machine, the
//! `deltatwin` binary, a shipped scenario with machine overrides, a plant run to the end,
//! faded-in slider trajectories with their servo feed-forward, the platform accelerometer's
//! height, the Table 25 foot-ankle model, and the skip rule of the tests that need Python.
//!
//! Uses the library's public API only; the paths it names (`sim::TOP_SURFACE_M`,
//! `scenario::run::Plant`, …) are here once, so a module move in `src/` is fixed in one place.

use deltatwin::body::foot_ankle::{FootAnkleFile, FootAnkleModel, ModelOptions};
use deltatwin::model::Machine;
use deltatwin::scenario::run::{Channels, Plant};
use deltatwin::scenario::{LoadedScenario, Scenario};
use deltatwin::signal::DriveTrajectory;
use deltatwin::sim::TOP_SURFACE_M;
use deltatwin::sim::Twin;
use deltatwin::sim::trajectory::{Multisine, SliderTrajectory, smoothstep5};
use nalgebra::Point3;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The repository root (the package's manifest directory).
pub fn repo_root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// `rel` inside the repository.
pub fn repo_path(rel: &str) -> PathBuf {
    repo_root().join(rel)
}

/// The shipped machine, `models/delta_shaker.toml` (URDF + parameter file).
pub fn machine() -> Machine {
    Machine::load(repo_path("models/delta_shaker.toml")).unwrap()
}

/// The model file's machine with the cardans' outer axes as ideal pins (no Dahl friction, no
/// spring): for checks of something else that the cardans' friction torque would blur.
pub fn machine_with_free_cardans() -> Machine {
    let mut m = machine();
    let c = m.params.compliance.as_mut().unwrap();
    c.cardan.outer_axis_friction_torque_nm = 0.0;
    c.cardan.outer_axis_stiffness_nm_per_rad = 0.0;
    c.cardan.outer_axis_damping_nms_per_rad = 0.0;
    m
}

/// The full compliant twin of the shipped machine (its servo section) with payload `payload`.
pub fn full_twin(payload: deltatwin::sim::RigidPayload) -> deltatwin::sim::TwinConfig {
    deltatwin::sim::TwinConfig::full(&machine(), payload).unwrap()
}

/// The shipped machine's servo (`[compliance.servo]`).
pub fn servo() -> deltatwin::sim::ServoParams {
    deltatwin::sim::ServoParams::of(&machine()).unwrap()
}

// ---------------------------------------------------------------------------------------------
// The binary
// ---------------------------------------------------------------------------------------------

/// The `deltatwin` binary of this package, run from the repository root (so the shipped
/// `models/` and `scenarios/` resolve).
pub fn deltatwin() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_deltatwin"));
    c.current_dir(repo_root());
    c
}

/// `deltatwin <args>`, waited for.
pub fn run_deltatwin(args: &[&str]) -> Output {
    deltatwin().args(args).output().expect("run deltatwin")
}

/// The JSON on stdout of a run that must have succeeded (else its exit code and stderr).
pub fn stdout_json(out: &Output) -> serde_json::Value {
    assert!(
        out.status.success(),
        "exit {:?}, stderr: {}",
        out.status.code(),
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("valid JSON on stdout")
}

// ---------------------------------------------------------------------------------------------
// Scenarios and the runner's plant
// ---------------------------------------------------------------------------------------------

/// The model line of the shipped scenarios, after which a `[machine.overrides]` table goes.
const MODEL_LINE: &str = "model = \"../models/delta_shaker.toml\"\n";

/// `scenarios/sine_edges_x.toml` (the thesis's x sine test with edge accelerometers, 3.2.2a)
/// with `overrides` (TOML lines, e.g. `"rigid = false\n"`) as its `[machine.overrides]` table,
/// none if empty; parsed as if it were `scenarios/<file_name>`, so its relative model path
/// stays valid. Nothing is written.
pub fn sine_edges_x_with_overrides(overrides: &str, file_name: &str) -> LoadedScenario {
    let mut text = std::fs::read_to_string(repo_path("scenarios/sine_edges_x.toml")).unwrap();
    if !overrides.is_empty() {
        assert!(
            text.contains(MODEL_LINE),
            "sine_edges_x.toml lacks {MODEL_LINE:?}"
        );
        text = text.replace(
            MODEL_LINE,
            &format!("{MODEL_LINE}\n[machine.overrides]\n{overrides}"),
        );
    }
    let path = repo_path("scenarios").join(file_name);
    LoadedScenario {
        scenario: Scenario::parse(&text, &path).unwrap(),
        path,
    }
}

/// A scenario's text on the rigid design model (`[machine.overrides] rigid = true`, appended:
/// the compliant machine is the runner's default): for the checks of what the machine
/// carries, or of what the rigid machine refuses.
pub fn on_the_rigid_machine(text: String) -> String {
    assert!(
        !text.contains("[machine.overrides]"),
        "overrides already set"
    );
    text + "\n[machine.overrides]\nrigid = true\n"
}

/// The scenario file `path` rewritten on the rigid design model ([`on_the_rigid_machine`]).
pub fn make_rigid(path: &Path) {
    let text = std::fs::read_to_string(path).unwrap();
    std::fs::write(path, on_the_rigid_machine(text)).unwrap();
}

/// `plant` driven along `drive` to the end (never interrupted).
pub fn simulate_to_end(plant: &mut impl Plant, stage: &str, drive: &DriveTrajectory) -> Channels {
    plant
        .simulate(stage, drive, &mut |_| ControlFlow::Continue(()))
        .unwrap()
}

// ---------------------------------------------------------------------------------------------
// Driving the twin directly
// ---------------------------------------------------------------------------------------------

/// A vertical multisine of `lines` lines at 1, 2, … Hz (period 1 s), 1 m/s² RMS, Schroeder
/// phases: the apparent-mass excitation of the payload tests.
pub fn vertical_schroeder(lines: usize) -> Multisine {
    Multisine::schroeder(2, 1.0, lines, 1.0)
}

/// Slider set-points at step `dt_s` for `total_s` from t = 0 along `signal`'s displacement,
/// faded in over `lead_s` by a quintic smoothstep (starts at rest).
pub fn faded_in_trajectory(
    m: &Machine,
    signal: &Multisine,
    lead_s: f64,
    dt_s: f64,
    total_s: f64,
) -> SliderTrajectory {
    SliderTrajectory::from_fn(
        |t| signal.displacement_m(t) * smoothstep5(t / lead_s),
        &m.geometry,
        &m.limits,
        dt_s,
        0.0,
        (total_s / dt_s).round() as usize,
    )
    .unwrap()
}

/// The servo feed-forward at set-point `n` of `q` (step `dt_s`): slider velocity and
/// acceleration by central differences, for [`Twin::step_with`]. Needs `0 < n < q.len() − 1`.
pub fn feed_forward(q: &[[f64; 3]], n: usize, dt_s: f64) -> ([f64; 3], [f64; 3]) {
    let v = std::array::from_fn(|i| (q[n + 1][i] - q[n - 1][i]) / (2.0 * dt_s));
    let a = std::array::from_fn(|i| (q[n + 1][i] - 2.0 * q[n][i] + q[n - 1][i]) / (dt_s * dt_s));
    (v, a)
}

/// Height of the platform centre's top surface, where the plant's accelerometer sits, m.
pub fn platform_top_centre_z_m(twin: &Twin, m: &Machine) -> f64 {
    (twin.link_pose(m.roles.platform) * Point3::new(0.0, 0.0, TOP_SURFACE_M)).z
}

// ---------------------------------------------------------------------------------------------
// The foot-ankle model
// ---------------------------------------------------------------------------------------------

/// The built-in foot-ankle model with the Table 25 parameters (thesis 4.3.2).
pub fn table25_foot(options: ModelOptions) -> FootAnkleModel {
    let f = FootAnkleFile::builtin();
    FootAnkleModel::new(&f.config(), &f.set("table25", "t").unwrap(), options).unwrap()
}

// ---------------------------------------------------------------------------------------------
// Tests that need Python
// ---------------------------------------------------------------------------------------------

/// Whether `python3 -c <check>` succeeds; if not, why.
fn python_check(check: &str) -> Result<(), String> {
    let out = Command::new("python3")
        .args(["-c", check])
        .output()
        .map_err(|e| format!("python3 not runnable: {e}"))?;
    if out.status.success() {
        Ok(())
    } else {
        Err(format!(
            "`python3 -c {check:?}` failed: {}",
            String::from_utf8_lossy(&out.stderr).trim()
        ))
    }
}

/// The rule for a test that needs Python (`check` tells whether the packages are there): true
/// runs it; without them the test is skipped with a notice, unless the environment variable
/// `CI` is set, where their absence is a failure that says how to install them.
pub fn python_or_skip(check: &str, what: &str, install: &str) -> bool {
    let Err(why) = python_check(check) else {
        return true;
    };
    if std::env::var_os("CI").is_some() {
        panic!("CI is set but {what} cannot run: {why}. Install with: {install}");
    }
    // Written to the stderr handle directly: libtest captures `eprintln!` of passing tests,
    // and a skip must be visible.
    use std::io::Write;
    let _ = writeln!(
        std::io::stderr(),
        "NOTICE: skipping {what} ({why}); set CI to make this a failure"
    );
    false
}

/// A shipped scenario shortened for a test (`edit` applied to its text, the model path made
/// absolute), written into `dir`; returns its path.
pub fn shortened_scenario(file: &str, dir: &Path, edit: impl Fn(String) -> String) -> PathBuf {
    let text = edit(std::fs::read_to_string(repo_path(file)).unwrap())
        .replace("../models/", &format!("{}/", repo_path("models").display()));
    let path = dir.join("shortened.toml");
    std::fs::write(&path, text).unwrap();
    path
}

// ---------------------------------------------------------------------------------------------
// Fuzzing the loaders (issue 16)
// ---------------------------------------------------------------------------------------------

/// Tokens a hostile or careless user puts into files: extreme and non-numbers, structure
/// characters, other sections' keys.
const FUZZ_TOKENS: &[&str] = &[
    "nan",
    "inf",
    "-inf",
    "1e308",
    "-1e308",
    "1e-300",
    "0",
    "-0",
    "-1",
    "1e12",
    "2",
    "0.5",
    "\"",
    "'",
    "[",
    "]",
    "{",
    "}",
    "=",
    ",",
    "\n",
    "\n[",
    "#",
    "<",
    ">",
    "/>",
    "</",
    "\"\"",
    "[[",
    "]]",
    "true",
    "18446744073709551616",
    "kind = \"sine\"",
    "kind = \"multisine\"",
    "kind = \"design_sets\"",
    "rigid = true",
    "\u{feff}",
    "\u{0}",
    "é",
    "<link name=\"x\">",
];

/// One edit of a text: delete a byte range, insert a token, or replace a number by a token.
#[derive(Debug, Clone)]
pub enum FuzzEdit {
    Delete { at: usize, len: usize },
    Insert { at: usize, token: usize },
    ReplaceNumber { nth: usize, token: usize },
}

/// Up to `max_edits` random edits of `base`, applied in order (positions taken modulo the
/// text's current length, on character boundaries).
pub fn fuzzed(base: String, max_edits: usize) -> impl proptest::strategy::Strategy<Value = String> {
    use proptest::prelude::*;
    let edit = prop_oneof![
        (any::<usize>(), 1usize..64).prop_map(|(at, len)| FuzzEdit::Delete { at, len }),
        (any::<usize>(), 0..FUZZ_TOKENS.len())
            .prop_map(|(at, token)| FuzzEdit::Insert { at, token }),
        (any::<usize>(), 0..FUZZ_TOKENS.len())
            .prop_map(|(nth, token)| FuzzEdit::ReplaceNumber { nth, token }),
    ];
    proptest::collection::vec(edit, 1..=max_edits)
        .prop_map(move |edits| edits.iter().fold(base.clone(), apply_edit))
}

fn apply_edit(mut t: String, e: &FuzzEdit) -> String {
    let boundary = |t: &str, at: usize| {
        let mut i = at % (t.len() + 1);
        while !t.is_char_boundary(i) {
            i -= 1;
        }
        i
    };
    match *e {
        FuzzEdit::Delete { at, len } => {
            let a = boundary(&t, at);
            let b = boundary(&t, a + len.min(t.len() - a));
            t.replace_range(a..b.max(a), "");
        }
        FuzzEdit::Insert { at, token } => {
            let a = boundary(&t, at);
            t.insert_str(a, FUZZ_TOKENS[token]);
        }
        FuzzEdit::ReplaceNumber { nth, token } => {
            let numbers: Vec<(usize, usize)> = number_spans(&t);
            if !numbers.is_empty() {
                let (a, b) = numbers[nth % numbers.len()];
                t.replace_range(a..b, FUZZ_TOKENS[token]);
            }
        }
    }
    t
}

/// Byte spans of the decimal numbers in `t`.
fn number_spans(t: &str) -> Vec<(usize, usize)> {
    let b = t.as_bytes();
    let mut spans = Vec::new();
    let mut i = 0;
    while i < b.len() {
        if b[i].is_ascii_digit() {
            let start = i;
            while i < b.len() && (b[i].is_ascii_digit() || b"._eE-+".contains(&b[i])) {
                i += 1;
            }
            spans.push((start, i));
        } else {
            i += 1;
        }
    }
    spans
}
