//! Criterion benchmark of the normalised atlas (thesis 2.1.2) on a sub-grid with the thesis's
//! working square (101 × 101 positions): the fast kernel, all threads. The full-grid wall time
//! is reported by `deltatwin design atlas` (timing block of atlas.json) and the numpy ratio by
//! `benches/peers/atlas_numpy.py`.

use criterion::{Criterion, criterion_group, criterion_main};
use deltatwin::design::atlas::{self, AtlasSpec, GridRange, Method};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let spec = AtlasSpec {
        link: GridRange::new(20.0, 24.0, 0.1),
        offset: GridRange::new(1.0, 20.0, 0.1),
        ..AtlasSpec::thesis()
    };
    let mut g = c.benchmark_group("atlas");
    g.sample_size(10);
    g.bench_function("fast 41x191 pairs, 101x101 square", |b| {
        b.iter(|| black_box(atlas::compute(black_box(&spec), Method::Fast).unwrap()))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
