//! BVH build time (`SceneAccel::build`) for one mesh instance of increasing size, and for 1M-atom
//! molecules (analytic spheres and cylinders).
//!
//! Run: `cargo bench --bench bvh_build` (add `-- --quick` for a shorter run).

use std::time::Duration;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use glam::Mat4;
use vrt::accel::SceneAccel;
use vrt::{Material, Mesh, Scene};

fn scene_with(mesh: Mesh) -> Scene {
    let mut scene = Scene::default();
    scene.add_mesh(mesh, Mat4::IDENTITY);
    scene
}

fn bvh_build(c: &mut Criterion) {
    let cases: Vec<(&str, Mesh)> = vec![
        ("spot_5.8k", vrt::default_scene::spot_cow()),
        ("torus_70k", vrt::synthetic::torus(1.0, 0.3, 250, 140, Material::default())),
        ("torus_1m", vrt::synthetic::torus(1.0, 0.3, 1000, 500, Material::default())),
    ];
    let mut group = c.benchmark_group("bvh_build");
    group.sample_size(10).warm_up_time(Duration::from_secs(1)).measurement_time(Duration::from_secs(3));
    for (name, mesh) in cases {
        let tris = mesh.triangle_count() as u64;
        let scene = scene_with(mesh);
        // Sanity check once outside the timed loop.
        let accel = SceneAccel::build(&scene).expect("BVH build");
        assert_eq!(accel.triangle_count() as u64, tris);
        group.throughput(Throughput::Elements(tris));
        group.bench_with_input(BenchmarkId::new("SceneAccel::build", name), &scene, |b, scene| {
            b.iter(|| SceneAccel::build(std::hint::black_box(scene)).expect("BVH build"))
        });
    }
    group.finish();
}

/// The molecule group: one BLAS over 1M analytic spheres (space-filling) and over 1M spheres
/// plus ~1M bond cylinders (ball-and-stick) of a synthetic protein-like molecule.
fn molecule_bvh_build(c: &mut Criterion) {
    use vrt::molecule::{Representation, Style};
    let mut group = c.benchmark_group("molecule_bvh_build");
    group.sample_size(10).warm_up_time(Duration::from_secs(1)).measurement_time(Duration::from_secs(5));
    let m = vrt::synthetic::protein_like_molecule(1_000_000, 3);
    for (name, style) in [("spheres_1m", Style::SpaceFilling), ("ball_and_stick_1m", Style::BallAndStick)] {
        let mut scene = Scene::default();
        scene.add_molecule(m.clone(), Mat4::IDENTITY, vec![Representation::new(style)]);
        let accel = SceneAccel::build(&scene).expect("BVH build");
        let prims = (accel.spheres.len() + accel.cylinders.len()) as u64;
        assert!(accel.spheres.len() == 1_000_000);
        group.throughput(Throughput::Elements(prims));
        group.bench_with_input(BenchmarkId::new("SceneAccel::build", name), &scene, |b, scene| {
            b.iter(|| SceneAccel::build(std::hint::black_box(scene)).expect("BVH build"))
        });
    }
    group.finish();
}

criterion_group!(benches, bvh_build, molecule_bvh_build);
criterion_main!(benches);
