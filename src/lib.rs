//! # deltatwin
//!
//! A physics-simulation digital twin of the linear delta shaker built at Politecnico di Milano
//! to study foot-transmitted vibration in standing workers (the dissertation in `shared/seed`).
//!
//! Module map (each module's doc says what it owns, what it may use and which thesis sections
//! it implements):
//!
//! | module | owns |
//! |---|---|
//! | [`kinematics`] | geometry, IK, FK, Jacobian, ICN, workspace checks (2.1.1) |
//! | [`linear`] | linear structural model: assembly, constraints, modes, FRFs (issue 12) |
//! | [`exchange`] | file formats other tools read: state space `.npz`, UFF 58/55 (3.1; issue 12 item 7) |
//! | [`design`] | dimension synthesis, normalised atlas, drive-train sizing, bearings (2.1, 2.2) |
//! | [`model`] | URDF + parameter-file loading and validation (2.2, 2.3) |
//! | [`sim`] | the rapier3d-f64 world, actuators, trajectory, sensors (2.2, 3.x) |
//! | [`body`] | payload models: rigid, 2-DOF body, 7-DOF foot-ankle (Ch. IV) |
//! | [`signal`] | excitation signals, integration, resampling (2.2, 3.1, 3.2) |
//! | [`compensate`] | drive compensation from a measured FRF, as the lab controller (3.1.2, 3.2.1) |
//! | [`analysis`] | spectra, H1, coherence, harmonics, RMS, crosstalk (3.1, 3.2) |
//! | [`thesis`] | the dissertation's reported figures and the thesis-vs-twin row |
//! | [`scenario`] | scenario file schema and validation; the runner, one file per protocol |
//! | [`job`] | one scenario run end to end: recording, runner, report directory |
//! | [`record`] | Rerun `.rrd` logging |
//! | [`report`] | JSON / CSV / PNG results |
//! | [`study`] | what-if sweeps over variants (3.1.3, 4.5) |
//! | [`calibration`] | model updating to the thesis EMA on the linear model (issue 14) |
//!
//! Layers, lowest first (a module imports only from layers below it; `ARCHITECTURE.md` draws
//! them): `thesis`, `kinematics`, `signal` → `analysis` → `compensate`, `body`, `design`,
//! `model` → `record` → `scenario` (with the runner) → `sim` (implements the runner's `Plant`)
//! → `report` → `job` → `study` → the CLI.
//!
//! Rules: `kinematics`, `signal`, `analysis` and `body` are pure math (nalgebra) and know nothing
//! of rapier or rerun; `sim` is the only module that talks to rapier; `record` the only one that
//! talks to rerun; the binary only parses arguments and calls the library. SI units everywhere.

pub mod analysis;
pub mod body;
pub mod calibration;
pub mod compensate;
pub mod design;
pub mod exact_arrays;
pub mod exchange;
pub mod job;
pub mod kinematics;
pub mod limits;
pub mod linear;
pub mod model;
pub mod record;
pub mod report;
pub mod scenario;
pub mod signal;
pub mod sim;
pub mod study;
pub mod thesis;
