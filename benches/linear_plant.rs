//! Benchmark of the linear plant (issue 13 item 3): the compliant twin's linear model behind the
//! scenario runner (`machine.plant = "linear"`), the main job's scenario, driven by a 10 s
//! three-axis multisine (1–100 Hz, 1 m/s² RMS per axis, 1 s period) at the lab rate 1024 Hz.
//!
//! Criterion times one 1 s simulation (the whole `Plant::simulate`: set-points, exact steps,
//! outputs, anti-alias decimation); after the group one 10 s run is timed once and its µs per
//! simulation step and real-time factor are printed. Run: `cargo bench --bench linear_plant`.

use criterion::{Criterion, criterion_group};
use deltatwin::model::Machine;
use deltatwin::scenario::run::Plant;
use deltatwin::scenario::{PlantKind, Scenario};
use deltatwin::signal::DriveTrajectory;
use deltatwin::sim::LinearPlant;
use deltatwin::sim::linear_plant::LINEAR_OVERSAMPLING;
use std::hint::black_box;
use std::ops::ControlFlow;
use std::time::Instant;

const FS_HZ: f64 = 1024.0;

/// One 1 s period per axis: 100 lines at 1..=100 Hz, phases from a fixed recurrence, scaled to
/// 1 m/s² RMS; `periods` periods after a one-period fade-in.
fn drive(periods: usize) -> DriveTrajectory {
    let n = FS_HZ as usize;
    let period: [Vec<f64>; 3] = std::array::from_fn(|axis| {
        let amp = (2.0f64 / 100.0).sqrt();
        (0..n)
            .map(|k| {
                let t = k as f64 / FS_HZ;
                (1..=100)
                    .map(|l| {
                        let phase = (l * l + 7 * axis) as f64 * 0.618;
                        amp * (std::f64::consts::TAU * l as f64 * t + phase).sin()
                    })
                    .sum()
            })
            .collect()
    });
    DriveTrajectory::from_periodic(&period, FS_HZ, 1, periods).unwrap()
}

fn plant(m: &Machine) -> LinearPlant<'_> {
    let sc = Scenario::load(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenarios/pseudo_random_3axis_unloaded.toml"
    ))
    .unwrap()
    .with_plant(PlantKind::Linear)
    .unwrap();
    LinearPlant::new(m, &sc).unwrap()
}

fn machine() -> Machine {
    Machine::load(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/models/delta_shaker.toml"
    ))
    .unwrap()
}

fn bench(c: &mut Criterion) {
    let m = machine();
    let mut p = plant(&m);
    let d = drive(1);
    c.bench_function("linear plant, 2 s (fade-in + 1 s multisine)", |b| {
        b.iter(|| {
            let ch = p
                .simulate("bench", &d, &mut |_| ControlFlow::Continue(()))
                .unwrap();
            black_box(ch.samples)
        })
    });
}

/// This thread's CPU time, s (Linux `schedstat`; `None` elsewhere): on a shared machine the
/// wall time counts the other jobs too, so both are printed.
fn thread_cpu_s() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: f64 = s.split_whitespace().next()?.parse().ok()?;
    Some(ns * 1e-9)
}

fn full_run() {
    let m = machine();
    let t0 = Instant::now();
    let mut p = plant(&m);
    let build = t0.elapsed().as_secs_f64();
    let d = drive(10);
    let (t0, c0) = (Instant::now(), thread_cpu_s());
    let ch = p
        .simulate("bench", &d, &mut |_| ControlFlow::Continue(()))
        .unwrap();
    let wall = t0.elapsed().as_secs_f64();
    let cpu = c0.zip(thread_cpu_s()).map(|(a, b)| b - a);
    let steps = (ch.samples - 1) * LINEAR_OVERSAMPLING;
    let sim_s = (ch.samples - 1) as f64 / FS_HZ;
    println!(
        "linear plant ({} states), {sim_s:.0} s multisine at dt = 1/{:.0} s, one thread: wall {:.2} µs/step, real-time factor {:.0} (simulated s per wall s); building the plant took {build:.2} s",
        p.settings()["state_len"],
        FS_HZ * LINEAR_OVERSAMPLING as f64,
        wall / steps as f64 * 1e6,
        sim_s / wall
    );
    if let Some(cpu) = cpu {
        println!(
            "  thread CPU time: {:.2} µs/step, real-time factor {:.0} (simulated s per CPU s)",
            cpu / steps as f64 * 1e6,
            sim_s / cpu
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
