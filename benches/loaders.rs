//! Volume and mesh loaders on the real files in `tests/data/`; throughput is the file size on disk
//! (compressed size for `.gz`).
//!
//! Run: `cargo bench --bench loaders` (add `-- --quick` for a shorter run).

use std::path::Path;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};

macro_rules! data {
    ($f:literal) => {
        concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/", $f)
    };
}

const VOLUMES: &[(&str, &str)] = &[
    ("mrc/EMD-3001.map", data!("EMD-3001.map")),
    ("mrc/h2o-elf-nstart-origin.mrc", data!("h2o-elf-nstart-origin.mrc")),
    ("ccp4gz/3pqr.ccp4.gz", data!("3pqr.ccp4.gz")),
    ("dx/esp.dx", data!("esp.dx")),
    ("cube/h2o-elf.cube", data!("h2o-elf.cube")),
    ("cube/3ek3-2fofc.cub", data!("3ek3-2fofc.cub")),
    ("nrrd/brain1_image.nrrd", data!("brain1_image.nrrd")),
];

const MESHES: &[(&str, &str)] = &[("obj/1crn.obj", data!("meshes/1crn.obj"))];

fn file_size(p: &str) -> u64 {
    std::fs::metadata(p).unwrap_or_else(|e| panic!("{p}: {e}")).len()
}

fn loaders(c: &mut Criterion) {
    let mut group = c.benchmark_group("load_volume");
    group.sample_size(10).warm_up_time(Duration::from_secs(1)).measurement_time(Duration::from_secs(3));
    for &(name, path) in VOLUMES {
        let p = Path::new(path);
        vrt::io::load_volume(p).unwrap_or_else(|e| panic!("{path}: {e}"));
        group.throughput(Throughput::Bytes(file_size(path)));
        group.bench_with_input(BenchmarkId::from_parameter(name), p, |b, p| b.iter(|| vrt::io::load_volume(std::hint::black_box(p)).expect("load_volume")));
    }
    group.finish();

    let mut group = c.benchmark_group("load_mesh");
    group.sample_size(10).warm_up_time(Duration::from_secs(1)).measurement_time(Duration::from_secs(3));
    for &(name, path) in MESHES {
        let p = Path::new(path);
        vrt::io::load_mesh(p).unwrap_or_else(|e| panic!("{path}: {e}"));
        group.throughput(Throughput::Bytes(file_size(path)));
        group.bench_with_input(BenchmarkId::from_parameter(name), p, |b, p| b.iter(|| vrt::io::load_mesh(std::hint::black_box(p)).expect("load_mesh")));
    }
    group.finish();
}

criterion_group!(benches, loaders);
criterion_main!(benches);
