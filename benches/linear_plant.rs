//! Benchmark of the linear plant (issue 13 item 3): the compliant twin's linear model behind the
//! scenario runner (`machine.plant = "linear"`), the main job's scenario, driven by a three-axis
//! multisine (1–100 Hz, 1 m/s² RMS per axis, 1 s period) at the lab rate 1024 Hz: the workload of
//! `deltatwin bench linear` ([`deltatwin::sim::bench::LinearWorkload`], one code path).
//!
//! Criterion times one 2 s simulation (lead-in + one period: the whole `Plant::simulate`); after
//! the group one 11 s run (lead-in + 10 periods) is timed once and its µs per simulation step and real-time factor are
//! printed. Run: `cargo bench --bench linear_plant`.

use criterion::{Criterion, criterion_group};
use deltatwin::scenario::Scenario;
use deltatwin::sim::bench::LinearWorkload;
use std::hint::black_box;

fn workload(periods: usize) -> LinearWorkload {
    let sc = Scenario::load(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenarios/pseudo_random_3axis_unloaded.toml"
    ))
    .unwrap();
    LinearWorkload::new(sc, periods).unwrap()
}

fn bench(c: &mut Criterion) {
    let w = workload(1);
    let m = deltatwin::job::scenario_machine(&w.scenario).unwrap();
    let mut p = w.plant(&m).unwrap();
    c.bench_function("linear plant, 2 s (lead-in + 1 s multisine)", |b| {
        b.iter(|| black_box(w.run(&mut p).unwrap()))
    });
}

fn full_run() {
    let w = workload(10);
    let m = deltatwin::job::scenario_machine(&w.scenario).unwrap();
    let t = w.time_full_run(&m).unwrap();
    println!(
        "linear plant ({} states), {:.0} s multisine at dt = 1/{:.0} s, one thread: wall {:.2} µs/step, real-time factor {:.0} (simulated s per wall s); building the plant took {:.2} s",
        t.state_len,
        t.timing.steps as f64 * t.step_s,
        1.0 / t.step_s,
        t.timing.us_per_step,
        t.timing.real_time_factor,
        t.build_s
    );
    if let (Some(us), Some(rt)) = (t.timing.cpu_us_per_step, t.timing.cpu_real_time_factor) {
        println!(
            "  thread CPU time: {us:.2} µs/step, real-time factor {rt:.0} (simulated s per CPU s)"
        );
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10).measurement_time(std::time::Duration::from_secs(5));
    targets = bench
}

fn main() {
    benches();
    full_run();
    Criterion::default().configure_from_args().final_summary();
}
