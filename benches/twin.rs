//! Benchmark of the full twin (issue 3): compliant rails and screws, servo actuators with
//! reflected inertia and friction, 200 kg payload (CoM 0.5 m), a 10 s three-axis multisine
//! (2.2 recipe with T = 10 s), one thread, at the compliant twin's default step and PGS
//! iterations. The workload is `deltatwin::sim::bench::TwinWorkload`, the same one
//! `deltatwin bench twin` runs.
//!
//! Criterion times chunks of 1600 steps (0.05 s of simulated time) taken from the 10 s
//! trajectory; after the criterion group one full 10 s run is timed once and its µs/step and
//! real-time factor are printed. Run: `cargo bench --bench twin`.

use criterion::{Criterion, criterion_group};
use deltatwin::model::Machine;
use deltatwin::sim::bench::TwinWorkload;

const DURATION_S: f64 = 10.0;
const CHUNK: usize = 1600;

fn setup() -> TwinWorkload {
    let m = Machine::load(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/models/delta_shaker.toml"
    ))
    .unwrap();
    TwinWorkload::compliant(m, DURATION_S).unwrap()
}

fn bench(c: &mut Criterion) {
    let w = setup();
    let mut twin = w.twin().unwrap();
    let mut at = 1usize;
    c.bench_function("full twin, 1600 steps of a 10 s multisine", |b| {
        b.iter(|| {
            if at + CHUNK >= w.trajectory.q_m.len() {
                twin = w.twin().unwrap();
                at = 1;
            }
            w.drive(&mut twin, at, at + CHUNK);
            at += CHUNK;
        })
    });
}

fn full_run() {
    let w = setup();
    let t = w.time_full_run().unwrap();
    println!(
        "full twin, 10 s multisine at dt = 1/{:.0} s, {} PGS iterations, one thread: {:.1} µs/step, real-time factor {:.3} (simulated s per wall s); CPU time {:.1?} µs/step",
        1.0 / w.solver().dt_s,
        w.solver().pgs_iterations,
        t.us_per_step,
        t.real_time_factor,
        t.cpu_us_per_step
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
