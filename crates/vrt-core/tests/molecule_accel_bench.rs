//! Molecule BLAS build: where the time goes for 1M atoms, and the obvhs presets compared by
//! build time against tree quality (SAH cost of the flattened tree, nodes visited and
//! primitives tested per ray by the CPU traversal).
//! Run with `cargo test -p vrt-core --release --test molecule_accel_bench -- --ignored --nocapture`.

use std::time::{Duration, Instant};

use glam::{Mat4, Vec3};
use obvhs::aabb::Aabb;
use vrt_core::accel::{AccelParams, BvhBuildParams, CwBvhNode, SceneAccel};
use vrt_core::molecule::{Representation, Style};
use vrt_core::Scene;

fn scene(atoms: u32, style: Style) -> Scene {
    let mut s = Scene::default();
    s.add_molecule(vrt_core::synthetic::protein_like_molecule(atoms, 3), Mat4::IDENTITY, vec![Representation::new(style)]);
    s
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

/// Surface area of the dequantised box of child `i` of `n`.
fn child_area(n: &CwBvhNode, i: usize) -> f32 {
    let scale = Vec3::from(n.e.map(|e| f32::from_bits((e as u32) << 23)));
    let p = n.p;
    let lo = p + scale * Vec3::new(n.child_min_x[i] as f32, n.child_min_y[i] as f32, n.child_min_z[i] as f32);
    let hi = p + scale * Vec3::new(n.child_max_x[i] as f32, n.child_max_y[i] as f32, n.child_max_z[i] as f32);
    let d = (hi - lo).max(Vec3::ZERO);
    2.0 * (d.x * d.y + d.y * d.z + d.z * d.x)
}

/// SAH cost of a flattened tree relative to its root box: every inner node costs 1 per
/// intersection (an 8-wide node test), every primitive 1, each weighted by the area of its box
/// over the root's.
fn sah_cost(nodes: &[CwBvhNode], root: u32) -> f64 {
    let n0 = &nodes[root as usize];
    let root_area: f64 = (0..8).filter(|&i| n0.child_meta[i] != 0).map(|i| child_area(n0, i) as f64).fold(0.0, f64::max).max(1e-30);
    let mut cost = 1.0;
    let mut stack = vec![root];
    while let Some(ni) = stack.pop() {
        let n = &nodes[ni as usize];
        for i in 0..8 {
            let meta = n.child_meta[i];
            if meta == 0 {
                continue;
            }
            let a = child_area(n, i) as f64 / root_area;
            if n.imask & (1 << i) != 0 {
                cost += a;
                stack.push(n.child_base_idx + (n.imask as u32 & ((1u32 << i) - 1)).count_ones());
            } else {
                cost += a * (meta >> 5).count_ones() as f64;
            }
        }
    }
    cost
}

#[test]
#[ignore = "benchmark; run with --release --ignored --nocapture"]
fn molecule_build_split() {
    for style in [Style::SpaceFilling, Style::BallAndStick] {
        let s = scene(1_000_000, style);
        let mut runs = Vec::new();
        let mut acc = SceneAccel::default();
        for _ in 0..5 {
            let t = Instant::now();
            acc = SceneAccel::build(&s).unwrap();
            runs.push((t.elapsed(), acc.stats.clone()));
        }
        runs.sort_by_key(|r| r.0);
        let (total, st) = &runs[runs.len() / 2];
        println!(
            "{:<15} median {:>7.1} ms: geometry {:>6.1}, boxes {:>6.1}, obvhs {:>6.1}, flatten {:>6.1}, molecule group {:>6.1}",
            style.name(),
            ms(*total),
            ms(st.molecule_geometry_time),
            ms(st.molecule_boxes_time),
            ms(st.molecule_blas_time),
            ms(st.molecule_flatten_time),
            ms(st.molecule_build_time)
        );
        // The obvhs stages on their own, for the default preset.
        let g = vrt_core::molecule::build_geometry(&s.molecules[0], &s.molecule_instances[0].representations);
        let boxes: Vec<Aabb> = vrt_core::accel::molecules::primitive_boxes(&g).into_iter().map(|(lo, hi)| Aabb::new(lo.into(), hi.into())).collect();
        let p = BvhBuildParams::fast_build();
        let t = Instant::now();
        let mut bvh2 = obvhs::ploc::PlocBuilder::with_capacity(boxes.len()).build(
            p.ploc_search_distance,
            &boxes,
            (0..boxes.len() as u32).collect(),
            p.sort_precision,
            p.search_depth_threshold,
        );
        let t_ploc = t.elapsed();
        let t = Instant::now();
        obvhs::bvh2::reinsertion::ReinsertionOptimizer::default().run(&mut bvh2, p.reinsertion_batch_ratio, None);
        let t_reinsert = t.elapsed();
        let t = Instant::now();
        let cw = obvhs::cwbvh::bvh2_to_cwbvh::bvh2_to_cwbvh(&bvh2, p.max_prims_per_leaf.clamp(1, 3), true, false);
        let t_convert = t.elapsed();
        println!(
            "{:<15} obvhs fast_build stages: ploc {:>6.1} ms, reinsertion {:>6.1} ms, bvh2_to_cwbvh {:>6.1} ms ({} nodes)",
            "",
            ms(t_ploc),
            ms(t_reinsert),
            ms(t_convert),
            cw.nodes.len()
        );
        let b = &acc.molecule_blas[0];
        println!(
            "{:<15} SAH of the BLAS {:.1} ({} nodes, depth {}); obvhs converting in one piece: {:.1} ({} nodes)",
            "",
            sah_cost(&acc.nodes, b.root),
            b.node_count,
            b.depth,
            sah_cost(&cw.nodes, 0),
            cw.nodes.len()
        );
    }
}

#[test]
#[ignore = "benchmark; run with --release --ignored --nocapture"]
fn molecule_blas_presets() {
    let presets = [
        ("fastest", BvhBuildParams::fastest_build()),
        ("very_fast", BvhBuildParams::very_fast_build()),
        ("fast", BvhBuildParams::fast_build()),
        ("medium", BvhBuildParams::medium_build()),
    ];
    println!(
        "{:<15} {:<10} {:>8} {:>7} {:>5} {:>9} {:>10} {:>8} {:>8} {:>8}",
        "molecule", "preset", "prims", "nodes", "depth", "SAH", "build", "nodes/r", "prims/r", "ns/ray"
    );
    for style in [Style::SpaceFilling, Style::BallAndStick] {
        let s = scene(1_000_000, style);
        let (lo, hi) = s.molecules[0].bounds().unwrap();
        let (c, r) = ((lo + hi) * 0.5, (hi - lo).length() * 0.5);
        // Rays from a sphere around the molecule towards points near its centre (a fixed
        // low-discrepancy set, so every preset sees the same rays).
        let rays: Vec<(Vec3, Vec3)> = (0..20_000)
            .map(|k| {
                let f = |x: f32| x.fract() * 2.0 - 1.0;
                let k = k as f32 + 0.5;
                let u = Vec3::new(f(k * 0.754_877_7), f(k * 0.569_840_3), f(k * 0.362_004_4)).normalize_or(Vec3::X);
                let v = Vec3::new(f(k * 0.412_454_6), f(k * 0.643_104_7), f(k * 0.236_068)) * 0.5;
                let o = c + u * 2.0 * r;
                let t = c + v * r;
                (o, (t - o).normalize())
            })
            .collect();
        for (pname, p) in presets {
            let params = AccelParams { molecule_blas: p, ..Default::default() };
            let mut best = Duration::MAX;
            let mut acc = SceneAccel::default();
            for _ in 0..3 {
                let t = Instant::now();
                acc = SceneAccel::build_with(&s, &params).unwrap();
                best = best.min(t.elapsed());
            }
            let b = &acc.molecule_blas[0];
            let sah = sah_cost(&acc.nodes, b.root);
            let (mut nodes, mut prims) = (0u64, 0u64);
            let t = Instant::now();
            for &(o, d) in &rays {
                let (_, st) = acc.trace_molecules_with_stats(o, d, 0.0, f32::INFINITY, false);
                nodes += st.nodes_visited as u64;
                prims += st.triangles_tested as u64;
            }
            let ns = t.elapsed().as_nanos() as f64 / rays.len() as f64;
            println!(
                "{:<15} {:<10} {:>8} {:>7} {:>5} {:>9.1} {:>8.1}ms {:>8.2} {:>8.2} {:>8.0}",
                style.name(),
                pname,
                b.sphere_count + b.cylinder_count,
                b.node_count,
                b.depth,
                sah,
                ms(best),
                nodes as f64 / rays.len() as f64,
                prims as f64 / rays.len() as f64,
                ns
            );
        }
    }
}
