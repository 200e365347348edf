//! The integration tests of `deltatwin`, one test binary whose modules mirror `src/` (a single
//! binary links the library, rapier and rerun once instead of once per test file).
//!
//! | module | tests |
//! |---|---|
//! | [`kinematics`] | IK/FK/Jacobian/ICN properties over the thesis workspace (2.1.1) |
//! | [`design`] | the normalised atlas against the SVD and eq 2.37 (2.1.2) |
//! | [`model`] | quantities derived from the model parameter file (2.3) |
//! | [`linear`] | the state-space form against the second-order solves (issue 12) |
//! | [`exchange`] | the `.npz` state space in scipy, UFF 58/55 in pyuff, the UFF reader |
//! | [`sim`] | the rapier twin: statics, tracking, inverse dynamics, compliance, payloads, sensors, modal test, design forces (2.2, 3.x) |
//! | [`body`] | the 7-DOF foot-ankle model: stepper, fit, thesis figures (Ch. IV) |
//! | [`signal`] | multisines, integration, random streams, white noise (2.2, 3.1, 3.2) |
//! | [`analysis`] | spectra, H1, harmonics, metrics against oracles and scipy; the modal fit (LSCF, LSFD, MAC) (3.1, 3.2) |
//! | [`scenario`] | scenario files and the runner on a linear test plant |
//! | [`record`] | the `.rrd` read back by the Python Rerun SDK |
//! | [`study`] | studies: plans (grids, Latin hypercube, Monte Carlo), shards and resumption, merges (1 shard = 4 shards = local, bit for bit), statistics, sbatch scripts |
//! | [`calibration`] | bounded least squares, MAC pairing, targets refusals, the calibrated model |
//! | [`cli`] | the `deltatwin` binary end to end: outputs, exit codes, refusals |
//!
//! [`architecture`] checks the layers of `ARCHITECTURE.md` on the source's imports.
//!
//! [`common`] holds the helpers several modules share (the shipped model, the binary, scenario
//! edits, trajectories, the Python skip rule).
//!
//! Run all: `cargo test --release --test it`; one module: `cargo test --release --test it sim::`;
//! with the printed tables: append `-- --nocapture`.

mod architecture;
mod common;

mod analysis;
mod body;
mod calibration;
mod cli;
mod compensate;
mod design;
mod exchange;
mod kinematics;
mod linear;
mod model;
mod record;
mod report;
mod scenario;
mod signal;
mod sim;
mod study;
