//! BLAS preset comparison (build time against traversal cost) on Spot, the bunny and 1CRN.
//! Run with `cargo test -p vrt-core --release --test accel_bench -- --ignored --nocapture`.

use std::path::Path;
use std::time::{Duration, Instant};

use glam::{Mat4, Vec3};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use vrt_core::accel::{AccelParams, BvhBuildParams, SceneAccel};
use vrt_core::{Mesh, MeshInstance, Scene};

fn mesh(name: &str) -> Mesh {
    if name == "spot" {
        return vrt_core::default_scene::spot_cow();
    }
    let path = format!("{}/../../tests/data/meshes/{name}.obj", env!("CARGO_MANIFEST_DIR"));
    vrt_core::io::load_obj(Path::new(&path)).expect("mesh loads")
}

fn unit_vec(rng: &mut StdRng) -> Vec3 {
    loop {
        let v = Vec3::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
        if v.length() > 0.05 && v.length() <= 1.0 {
            return v.normalize();
        }
    }
}

#[test]
#[ignore = "benchmark; run with --release --ignored --nocapture"]
fn blas_presets() {
    let presets = [
        ("fastest", BvhBuildParams::fastest_build()),
        ("very_fast", BvhBuildParams::very_fast_build()),
        ("fast", BvhBuildParams::fast_build()),
        ("medium", BvhBuildParams::medium_build()),
        ("slow", BvhBuildParams::slow_build()),
    ];
    println!(
        "{:<10} {:<10} {:>6} {:>6} {:>5} {:>11} {:>11} {:>8} {:>8} {:>9}",
        "mesh", "preset", "tris", "nodes", "depth", "core build", "total build", "nodes/r", "tris/r", "ns/ray"
    );
    for name in ["spot", "bunny_npm", "1crn"] {
        let m = mesh(name);
        let (lo, hi) = m.bounds().unwrap();
        let (c, r) = ((lo + hi) * 0.5, (hi - lo).length() * 0.5);
        let mut s = Scene::default();
        s.meshes.push(m);
        s.mesh_instances.push(MeshInstance { mesh: 0, transform: Mat4::IDENTITY, material_override: None, visible: true });
        // Rays from a sphere around the mesh towards points near its centre.
        let mut rng = StdRng::seed_from_u64(1);
        let rays: Vec<(Vec3, Vec3)> = (0..100_000)
            .map(|_| {
                let o = c + unit_vec(&mut rng) * 2.0 * r;
                let t = c + unit_vec(&mut rng) * rng.random_range(0.0..0.7) * r;
                (o, (t - o).normalize())
            })
            .collect();
        for (pname, p) in presets {
            let params = AccelParams { blas: p, parallel: false, ..Default::default() };
            // Best of 5 builds.
            let mut best = (Duration::MAX, Duration::MAX);
            let mut acc = SceneAccel::default();
            for _ in 0..5 {
                let t = Instant::now();
                acc = SceneAccel::build_with(&s, &params).unwrap();
                let total = t.elapsed();
                best = (best.0.min(acc.stats.blas[0].build_time), best.1.min(total));
            }
            let (mut nodes, mut tris) = (0u64, 0u64);
            let t = Instant::now();
            for &(o, d) in &rays {
                let (_, st) = acc.trace_with_stats(o, d, 0.0, f32::INFINITY, false);
                nodes += st.nodes_visited as u64;
                tris += st.triangles_tested as u64;
            }
            let ns = t.elapsed().as_nanos() as f64 / rays.len() as f64;
            let b = &acc.stats.blas[0];
            println!(
                "{:<10} {:<10} {:>6} {:>6} {:>5} {:>9.2}ms {:>9.2}ms {:>8.2} {:>8.2} {:>9.0}",
                name,
                pname,
                b.triangle_count,
                b.node_count,
                b.depth,
                best.0.as_secs_f64() * 1e3,
                best.1.as_secs_f64() * 1e3,
                nodes as f64 / rays.len() as f64,
                tris as f64 / rays.len() as f64,
                ns
            );
        }
    }
}
