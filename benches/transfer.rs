//! Transfer-function LUTs and macrocell ranges (the CPU work done before a volume upload), on a
//! 128^3 synthetic density (`synthetic::gaussian_atoms(128, 500, 7)`).
//!
//! Run: `cargo bench --bench transfer` (add `-- --quick` for a shorter run).

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use vrt::gpu::scene_gpu::{lut_entries, macrocell_ranges};
use vrt::{Preset, TransferFunction};

const PRESETS: &[(&str, Preset)] = &[("grey", Preset::Grey), ("density", Preset::Density), ("diverging", Preset::Diverging)];

fn transfer(c: &mut Criterion) {
    let volume = vrt::synthetic::gaussian_atoms(128, 500, 7);
    let stats = volume.stats;

    let mut group = c.benchmark_group("transfer");
    group.warm_up_time(Duration::from_secs(1)).measurement_time(Duration::from_secs(2));
    group.throughput(Throughput::Elements(1024));
    for &(name, preset) in PRESETS {
        let tf = TransferFunction::preset(preset, &stats);
        group.bench_with_input(BenchmarkId::new("lut_1024", name), &tf, |b, tf| b.iter(|| black_box(tf).lut(1024)));
        group.bench_with_input(BenchmarkId::new("lut_entries", name), &tf, |b, tf| b.iter(|| lut_entries(black_box(tf))));
    }
    group.finish();

    let mut group = c.benchmark_group("macrocells");
    group.sample_size(10).warm_up_time(Duration::from_secs(1)).measurement_time(Duration::from_secs(3));
    let [nx, ny, nz] = volume.dims;
    group.throughput(Throughput::Elements(nx as u64 * ny as u64 * nz as u64));
    group.bench_function("macrocell_ranges/gaussian_atoms_128", |b| b.iter(|| macrocell_ranges(black_box(&volume))));
    group.finish();
}

criterion_group!(benches, transfer);
criterion_main!(benches);
