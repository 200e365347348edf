//! Benchmark of the full twin (issue 3): compliant rails and screws, servo actuators with
//! reflected inertia and friction, 200 kg payload (CoM 0.5 m), a 10 s three-axis multisine
//! (2.2 recipe with T = 10 s), one thread, at the compliant twin's default step (1/32000 s,
//! chosen for its stiffest spring) and PGS iterations (4).
//!
//! Criterion times chunks of 1600 steps (0.05 s of simulated time) taken from the 10 s
//! trajectory; after the criterion group one full 10 s run is timed once and its µs/step and
//! real-time factor are printed. Run: `cargo bench --bench twin`.

use criterion::{Criterion, criterion_group};
use deltatwin::model::Machine;
use deltatwin::sim::trajectory::{SliderTrajectory, smoothstep5};
use deltatwin::sim::{Multisine, RigidPayload as Payload, Twin, TwinConfig};
use std::hint::black_box;
use std::time::Instant;

const DURATION_S: f64 = 10.0;
const CHUNK: usize = 1600;

fn setup() -> (Machine, TwinConfig, SliderTrajectory) {
    let m = Machine::load(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/models/delta_shaker.toml"
    ))
    .unwrap();
    let cfg = TwinConfig::full(Payload::block(200.0, 0.5));
    let sig = Multisine::design_2_2(22, DURATION_S, 0.5, 30.0);
    let dt = cfg.solver.dt_s;
    let steps = (DURATION_S / dt).round() as usize;
    // Fade in over 0.5 s so the servo starts from rest.
    let traj = SliderTrajectory::from_fn(
        |t| sig.displacement_m(t) * smoothstep5(t / 0.5),
        &m.geometry,
        &m.limits,
        dt,
        0.0,
        steps,
    )
    .unwrap();
    (m, cfg, traj)
}

/// Step the twin through `q[range]` with central-difference velocity/acceleration set-points.
fn drive(twin: &mut Twin, q: &[[f64; 3]], dt: f64, from: usize, to: usize) {
    for n in from.max(1)..to.min(q.len() - 1) {
        let v: [f64; 3] = std::array::from_fn(|i| (q[n + 1][i] - q[n - 1][i]) / (2.0 * dt));
        let a: [f64; 3] =
            std::array::from_fn(|i| (q[n + 1][i] - 2.0 * q[n][i] + q[n - 1][i]) / (dt * dt));
        twin.step_with(&q[n], &v, &a);
    }
    black_box(twin.actuator_forces_n());
}

fn bench(c: &mut Criterion) {
    let (m, cfg, traj) = setup();
    let dt = cfg.solver.dt_s;
    let mut twin = Twin::new(&m, &cfg).unwrap();
    let mut at = 1usize;
    c.bench_function("full twin, 1600 steps of a 10 s multisine", |b| {
        b.iter(|| {
            if at + CHUNK >= traj.q_m.len() {
                twin = Twin::new(&m, &cfg).unwrap();
                at = 1;
            }
            drive(&mut twin, &traj.q_m, dt, at, at + CHUNK);
            at += CHUNK;
        })
    });
}

fn full_run() {
    let (m, cfg, traj) = setup();
    let dt = cfg.solver.dt_s;
    let mut twin = Twin::new(&m, &cfg).unwrap();
    let t0 = Instant::now();
    drive(&mut twin, &traj.q_m, dt, 1, traj.q_m.len());
    let wall = t0.elapsed().as_secs_f64();
    let steps = traj.q_m.len() - 2;
    println!(
        "full twin, 10 s multisine at dt = 1/{:.0} s, {} PGS iterations, one thread: {:.1} µs/step, real-time factor {:.3} (simulated s per wall s)",
        1.0 / dt,
        cfg.solver.pgs_iterations,
        wall / steps as f64 * 1e6,
        DURATION_S / wall
    );
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10).measurement_time(std::time::Duration::from_secs(15));
    targets = bench
}

fn main() {
    benches();
    full_run();
    Criterion::default().configure_from_args().final_summary();
}
