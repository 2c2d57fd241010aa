//! Two-level BVH: the traversal over the flattened buffers against brute force on real meshes
//! (Spot, the Stanford bunny and the crambin surface 1CRN) with random instance transforms.

use std::path::Path;
use std::sync::OnceLock;

use glam::{Mat3, Mat4, Quat, Vec3};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use vrt_core::accel::reference::{brute_force_any_hit, brute_force_closest_hit, brute_force_volume_intervals, hit_point_world};
use vrt_core::accel::{
    AccelError, AccelParams, BvhBuildParams, CwBvhNode, GpuInstance, GpuTriangle, InstanceKind, SceneAccel, TriHit, VolumeInterval, INVALID,
    TRAVERSAL_STACK_SIZE,
};
use vrt_core::{Mesh, MeshInstance, Scene, TransferFunction, Volume, VolumeInstance, VoxelData};

const BUNNY: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/data/meshes/bunny_npm.obj");
const CRN: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/data/meshes/1crn.obj");

/// Spot, bunny, 1crn (loaded once per test binary).
fn meshes() -> &'static [Mesh; 3] {
    static M: OnceLock<[Mesh; 3]> = OnceLock::new();
    M.get_or_init(|| {
        let bunny = vrt_core::io::load_obj(Path::new(BUNNY)).expect("bunny loads");
        let crn = vrt_core::io::load_obj(Path::new(CRN)).expect("1crn loads");
        [vrt_core::default_scene::spot_cow(), bunny, crn]
    })
}

fn unit_vec(rng: &mut StdRng) -> Vec3 {
    loop {
        let v = Vec3::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
        let l = v.length();
        if l > 0.05 && l <= 1.0 {
            return v / l;
        }
    }
}

fn random_rot(rng: &mut StdRng) -> Quat {
    Quat::from_axis_angle(unit_vec(rng), rng.random_range(0.0..std::f32::consts::TAU))
}

/// Rotation, non-uniform scale (with shear from a second rotation) and translation, sized so
/// the object is 1..3 world units across inside [-3, 3]^3.
fn random_transform(rng: &mut StdRng, lo: Vec3, hi: Vec3) -> Mat4 {
    let center = (lo + hi) * 0.5;
    let norm = 1.8 / (hi - lo).max_element();
    let scale = Vec3::new(rng.random_range(0.35..1.6), rng.random_range(0.35..1.6), rng.random_range(0.35..1.6)) * norm;
    let t = Vec3::new(rng.random_range(-3.0..3.0), rng.random_range(-3.0..3.0), rng.random_range(-3.0..3.0));
    Mat4::from_translation(t) * Mat4::from_quat(random_rot(rng)) * Mat4::from_scale(scale) * Mat4::from_quat(random_rot(rng)) * Mat4::from_translation(-center)
}

fn small_volume(name: &str, dims: [u32; 3], origin: Vec3, axes: Mat3) -> Volume {
    let n = (dims[0] * dims[1] * dims[2]) as usize;
    Volume::new(name, dims, VoxelData::U8((0..n).map(|i| (i % 251) as u8).collect()), origin, axes, "test")
}

/// A skewed grid (non-orthogonal axes) and an axis-aligned one.
fn test_volumes() -> Vec<Volume> {
    vec![
        small_volume(
            "skewed",
            [6, 5, 4],
            Vec3::new(0.3, -0.2, 0.1),
            Mat3::from_cols(Vec3::new(0.2, 0.0, 0.0), Vec3::new(0.06, 0.25, 0.0), Vec3::new(0.03, -0.05, 0.3)),
        ),
        vrt_core::bucky::bucky_ball(8),
    ]
}

fn add_volume_instance(s: &mut Scene, volume: usize, transform: Mat4, visible: bool) {
    s.volume_instances.push(VolumeInstance { volume, transform, transfer: TransferFunction::grey(0.0, 255.0, 1.0), visible, display: Default::default() });
}

fn add_mesh_instance(s: &mut Scene, mesh: usize, transform: Mat4, visible: bool) {
    s.mesh_instances.push(MeshInstance { mesh, transform, material_override: None, visible });
}

/// Random scene: `per_mesh` instances of each of Spot, bunny and 1crn (every fifth one
/// invisible), an empty mesh with an instance, and `volumes` volume instances.
fn random_scene(seed: u64, per_mesh: usize, volumes: usize) -> Scene {
    let mut rng = StdRng::seed_from_u64(seed);
    let mut s = Scene::default();
    if per_mesh > 0 {
        s.meshes.extend(meshes().iter().cloned());
        s.meshes.push(Mesh { name: "empty".into(), ..Default::default() });
        add_mesh_instance(&mut s, 3, Mat4::IDENTITY, true);
        let mut k = 0;
        for m in 0..3 {
            let (lo, hi) = s.meshes[m].bounds().unwrap();
            for _ in 0..per_mesh {
                let t = random_transform(&mut rng, lo, hi);
                add_mesh_instance(&mut s, m, t, k % 5 != 4);
                k += 1;
            }
        }
    }
    if volumes > 0 {
        s.volumes = test_volumes();
        for k in 0..volumes {
            let v = k % s.volumes.len();
            let (lo, hi) = s.volumes[v].world_bounds();
            let t = random_transform(&mut rng, lo, hi);
            add_volume_instance(&mut s, v, t, k % 5 != 3);
        }
    }
    s
}

/// A ray from a random point of [-6, 6]^3: half aimed near a random instance, half random; the
/// direction is not normalised.
fn random_ray(rng: &mut StdRng, targets: &[Vec3]) -> (Vec3, Vec3) {
    let o = Vec3::new(rng.random_range(-6.0..6.0), rng.random_range(-6.0..6.0), rng.random_range(-6.0..6.0));
    let len = rng.random_range(0.3..3.0);
    let d = if !targets.is_empty() && rng.random_bool(0.6) {
        let t = targets[rng.random_range(0..targets.len())] + unit_vec(rng) * rng.random_range(0.0..0.8);
        (t - o).try_normalize().unwrap_or(Vec3::X)
    } else {
        unit_vec(rng)
    };
    (o, d * len)
}

fn targets(s: &Scene) -> Vec<Vec3> {
    let mut v: Vec<Vec3> =
        s.mesh_instances.iter().filter_map(|mi| s.meshes[mi.mesh].bounds().map(|(lo, hi)| mi.transform.transform_point3((lo + hi) * 0.5))).collect();
    v.extend(s.volume_instances.iter().map(|vi| {
        let (lo, hi) = s.volumes[vi.volume].world_bounds();
        vi.transform.transform_point3((lo + hi) * 0.5)
    }));
    v
}

fn describe(h: &Option<TriHit>) -> String {
    match h {
        None => "miss".into(),
        Some(h) => format!("t={} inst={} tri={} mesh={} u={} v={}", h.t, h.instance, h.triangle, h.mesh, h.u, h.v),
    }
}

/// Closest hit against brute force: the same instance and triangle (then bit-identical t, u, v),
/// or a tie within 1e-4 relative. Returns whether it hit.
fn check_closest(s: &Scene, acc: &SceneAccel, o: Vec3, d: Vec3, t0: f32, t1: f32) -> bool {
    let (a, stats) = acc.trace_with_stats(o, d, t0, t1, false);
    let b = brute_force_closest_hit(s, o, d, t0, t1);
    assert!(stats.max_stack <= acc.stats.mesh_stack_needed, "stack {} > bound {}", stats.max_stack, acc.stats.mesh_stack_needed);
    let ctx = || format!("o={o:?} d={d:?} t=({t0}, {t1}): bvh {} / brute {}", describe(&a), describe(&b));
    match (a, b) {
        (None, None) => false,
        (Some(a), Some(b)) => {
            if (a.instance, a.triangle) == (b.instance, b.triangle) {
                assert_eq!(a, b, "{}", ctx());
            } else {
                assert!((a.t - b.t).abs() <= 1e-4 * b.t.abs().max(1e-6), "different triangle, not a tie: {}", ctx());
            }
            assert!(a.t > t0 && a.t < t1, "{}", ctx());
            assert!(s.mesh_instances[a.instance as usize].visible && s.mesh_instances[a.instance as usize].mesh == a.mesh as usize, "{}", ctx());
            // The reported (t, u, v) describe the same world point.
            let p_tri = hit_point_world(s, &a);
            let p_ray = o.as_dvec3() + d.as_dvec3() * a.t as f64;
            let tol = 1e-4 * (1.0 + o.length() as f64 + (a.t * d.length()) as f64);
            assert!((p_tri - p_ray).length() < tol, "hit point mismatch {p_tri:?} vs {p_ray:?}: {}", ctx());
            true
        }
        _ => panic!("closest hit disagrees: {}", ctx()),
    }
}

fn check_any(s: &Scene, acc: &SceneAccel, o: Vec3, d: Vec3, t0: f32, t1: f32) {
    let a = acc.any_hit(o, d, t0, t1);
    let b = brute_force_any_hit(s, o, d, t0, t1);
    assert_eq!(a, b, "any hit: o={o:?} d={d:?} t=({t0}, {t1})");
}

fn tol(t: f32) -> f32 {
    1e-4 * (1.0 + t.abs())
}

/// Volume intervals against the f64 brute force: matched by instance, ends within `tol`; an
/// interval only one side has must be nearly empty (a grazing ray). Returns the interval count.
fn check_intervals(s: &Scene, acc: &SceneAccel, o: Vec3, d: Vec3, t0: f32, t1: f32) -> usize {
    let (a, stats) = acc.volume_intervals_with_stats(o, d, t0, t1);
    let b = brute_force_volume_intervals(s, o, d, t0, t1);
    assert!(stats.max_stack <= acc.stats.volume_stack_needed);
    let ctx = || format!("o={o:?} d={d:?} t=({t0}, {t1}): bvh {a:?} / brute {b:?}");
    assert!(a.windows(2).all(|w| w[0].t_enter <= w[1].t_enter), "not sorted: {}", ctx());
    for x in &a {
        assert!(x.t_enter >= t0 && x.t_exit <= t1 && x.t_enter < x.t_exit, "{}", ctx());
        assert!(s.volume_instances[x.instance as usize].visible, "{}", ctx());
    }
    let cmp = |p: &[VolumeInterval], q: &[VolumeInterval]| {
        for x in p {
            match q.iter().find(|y| y.instance == x.instance) {
                Some(y) => {
                    assert!((x.t_enter - y.t_enter).abs() <= tol(x.t_enter) && (x.t_exit - y.t_exit).abs() <= tol(x.t_exit), "interval ends differ: {}", ctx())
                }
                None => assert!(x.t_exit - x.t_enter <= tol(x.t_exit), "interval missing: {}", ctx()),
            }
        }
    };
    cmp(&a, &b);
    cmp(&b, &a);
    a.len()
}

fn build(s: &Scene) -> SceneAccel {
    let acc = SceneAccel::build(s).expect("build");
    acc.check_layout().expect("layout");
    assert!(acc.stats.mesh_stack_needed as usize <= TRAVERSAL_STACK_SIZE);
    assert!(acc.stats.volume_stack_needed as usize <= TRAVERSAL_STACK_SIZE);
    assert_eq!(acc.gpu_bytes(), 80 * acc.nodes.len() + 48 * acc.triangles.len() + 112 * (acc.mesh_instances.len() + acc.volume_instances.len()));
    acc
}

/// Runs `n` random full rays and `n` random segment rays through all three checks; returns
/// (closest hits, rays with volume intervals).
fn run_rays(s: &Scene, acc: &SceneAccel, seed: u64, n: usize) -> (usize, usize) {
    let mut rng = StdRng::seed_from_u64(seed);
    let tg = targets(s);
    let (mut hits, mut vols) = (0, 0);
    for i in 0..2 * n {
        let (o, d) = random_ray(&mut rng, &tg);
        let (t0, t1) = if i < n {
            (0.0, f32::INFINITY)
        } else {
            let a = rng.random_range(0.0..4.0);
            (a, a + rng.random_range(0.05..5.0))
        };
        hits += check_closest(s, acc, o, d, t0, t1) as usize;
        check_any(s, acc, o, d, t0, t1);
        vols += (check_intervals(s, acc, o, d, t0, t1) > 0) as usize;
    }
    (hits, vols)
}

#[test]
fn layout_sizes() {
    assert_eq!(std::mem::size_of::<CwBvhNode>(), 80);
    assert_eq!(std::mem::size_of::<GpuTriangle>(), 48);
    assert_eq!(std::mem::size_of::<GpuInstance>(), 112);
    assert_eq!(TRAVERSAL_STACK_SIZE, 32);
}

#[test]
fn empty_scene() {
    let s = Scene::default();
    let acc = build(&s);
    assert!(acc.is_empty());
    assert_eq!((acc.mesh_tlas_root, acc.volume_tlas_root), (INVALID, INVALID));
    assert_eq!(acc.gpu_bytes(), 0);
    assert_eq!(acc.closest_hit(Vec3::ZERO, Vec3::X, 0.0, f32::INFINITY), None);
    assert!(!acc.any_hit(Vec3::ZERO, Vec3::X, 0.0, f32::INFINITY));
    assert!(acc.volume_intervals(Vec3::ZERO, Vec3::X, 0.0, f32::INFINITY).is_empty());
}

#[test]
fn only_empty_or_invisible_meshes() {
    let mut s = Scene::default();
    s.meshes.push(Mesh { name: "empty".into(), ..Default::default() });
    s.meshes.push(meshes()[0].clone());
    add_mesh_instance(&mut s, 0, Mat4::IDENTITY, true);
    add_mesh_instance(&mut s, 1, Mat4::IDENTITY, false);
    let acc = build(&s);
    assert_eq!(acc.blas_roots[0], INVALID);
    assert_eq!(acc.blas_roots[1], 0, "the non-empty mesh still gets a BLAS");
    assert_eq!(acc.mesh_tlas_root, INVALID);
    assert!(acc.mesh_instances.is_empty());
    assert_eq!(acc.triangle_count(), 5856);
    assert_eq!(acc.closest_hit(Vec3::new(0.0, 0.0, -5.0), Vec3::Z, 0.0, f32::INFINITY), None);
}

#[test]
fn single_mesh_instance_identity() {
    let mut s = Scene::default();
    s.meshes.push(meshes()[0].clone());
    add_mesh_instance(&mut s, 0, Mat4::IDENTITY, true);
    let acc = build(&s);
    assert_eq!(acc.mesh_instances.len(), 1);
    assert_eq!(acc.stats.mesh_tlas_node_count, 1);
    assert_eq!(acc.mesh_tlas_root, acc.stats.blas_node_count);
    // Straight through the middle of the cow: must hit.
    let h = acc.closest_hit(Vec3::new(0.0, 0.1, -5.0), Vec3::Z, 0.0, f32::INFINITY).expect("hits the cow");
    assert!(h.t > 3.0 && h.t < 5.0, "{h:?}");
    let (hits, _) = run_rays(&s, &acc, 11, 1500);
    assert!(hits > 500, "only {hits} hits");
}

#[test]
fn several_instances_of_each_mesh() {
    let s = random_scene(1, 4, 0);
    let acc = build(&s);
    assert_eq!(acc.mesh_instances.len(), s.mesh_instances.iter().filter(|m| m.visible && !s.meshes[m.mesh].indices.is_empty()).count());
    assert_eq!(acc.volume_tlas_root, INVALID);
    assert_eq!(acc.blas_roots[3], INVALID);
    let (hits, vols) = run_rays(&s, &acc, 2, 1200);
    assert!(hits > 500, "only {hits} hits");
    assert_eq!(vols, 0);
}

#[test]
fn meshes_and_volumes() {
    let s = random_scene(3, 3, 6);
    let acc = build(&s);
    let (hits, vols) = run_rays(&s, &acc, 4, 1200);
    assert!(hits > 400 && vols > 400, "{hits} hits, {vols} with volumes");
}

#[test]
fn many_instances() {
    // Enough instances for a TLAS of several levels.
    let s = random_scene(5, 16, 60);
    let acc = build(&s);
    assert!(acc.stats.mesh_tlas_depth >= 1 && acc.stats.volume_tlas_depth >= 1, "{:?}", acc.stats);
    run_rays(&s, &acc, 6, 400);
}

#[test]
fn only_volumes_rotated_scaled_and_camera_inside() {
    let s = random_scene(7, 0, 8);
    let acc = build(&s);
    assert_eq!(acc.mesh_tlas_root, INVALID);
    assert!(acc.closest_hit(Vec3::ZERO, Vec3::X, 0.0, f32::INFINITY).is_none());
    let (_, vols) = run_rays(&s, &acc, 8, 2000);
    assert!(vols > 800, "{vols}");
    // Origins inside boxes: the first interval of that instance starts at t_min.
    let mut rng = StdRng::seed_from_u64(9);
    let mut inside = 0;
    for _ in 0..2000 {
        let k = rng.random_range(0..s.volume_instances.len());
        let vi = &s.volume_instances[k];
        let u = Vec3::new(rng.random_range(0.02..0.98), rng.random_range(0.02..0.98), rng.random_range(0.02..0.98));
        let o = (vi.transform * s.volumes[vi.volume].unit_to_world()).transform_point3(u);
        let d = unit_vec(&mut rng) * rng.random_range(0.2..4.0);
        let t_min = if rng.random_bool(0.5) { 0.0 } else { 1e-3 };
        check_intervals(&s, &acc, o, d, t_min, f32::INFINITY);
        let iv = acc.volume_intervals(o, d, t_min, f32::INFINITY);
        let own = iv.iter().find(|x| x.instance == k as u32);
        if vi.visible {
            let own = own.expect("origin is inside this box");
            assert_eq!(own.t_enter, t_min);
            assert_eq!(iv[0].t_enter, t_min);
            inside += 1;
        } else {
            assert!(own.is_none());
        }
    }
    assert!(inside > 1000);
}

#[test]
fn single_volume_instance() {
    let mut s = Scene { volumes: test_volumes(), ..Default::default() };
    add_volume_instance(&mut s, 0, Mat4::from_rotation_y(0.7) * Mat4::from_scale(Vec3::new(2.0, 0.5, 1.0)), true);
    let acc = build(&s);
    assert_eq!(acc.volume_instances.len(), 1);
    assert_eq!(acc.volume_instances[0].blas_root, INVALID);
    assert_eq!(acc.volume_instances[0].kind_data, 0);
    // Through the box centre, from outside: one interval, entered after t_min.
    let c = (s.volume_instances[0].transform * s.volumes[0].unit_to_world()).transform_point3(Vec3::splat(0.5));
    let iv = acc.volume_intervals(c - Vec3::Z * 10.0, Vec3::Z, 0.0, f32::INFINITY);
    assert_eq!(iv.len(), 1);
    assert!(iv[0].t_enter > 8.0 && iv[0].t_exit < 12.0 && iv[0].t_enter < 10.0 && iv[0].t_exit > 10.0, "{iv:?}");
    // Clipped by the segment.
    let iv = acc.volume_intervals(c - Vec3::Z * 10.0, Vec3::Z, 9.9, 10.1);
    assert_eq!((iv[0].t_enter, iv[0].t_exit), (9.9, 10.1));
    run_rays(&s, &acc, 10, 1500);
}

#[test]
fn segments_pick_the_closest_inside() {
    // Two instances of the bunny, one behind the other along z: segments select which is hit.
    let mut s = Scene::default();
    s.meshes.push(meshes()[1].clone());
    let (lo, hi) = s.meshes[0].bounds().unwrap();
    let c = (lo + hi) * 0.5;
    add_mesh_instance(&mut s, 0, Mat4::from_translation(Vec3::new(0.0, 0.0, 0.0) - c), true);
    add_mesh_instance(&mut s, 0, Mat4::from_translation(Vec3::new(0.0, 0.0, 30.0) - c), true);
    let acc = build(&s);
    let o = Vec3::new(0.0, 0.0, -20.0);
    let near = acc.closest_hit(o, Vec3::Z, 0.0, f32::INFINITY).expect("near bunny");
    assert_eq!(near.instance, 0);
    let far = acc.closest_hit(o, Vec3::Z, 35.0, f32::INFINITY).expect("far bunny");
    assert_eq!(far.instance, 1);
    assert!(acc.closest_hit(o, Vec3::Z, 0.0, near.t).is_none(), "t_max is exclusive");
    assert!(acc.closest_hit(o, Vec3::Z, 27.0, 35.0).is_none());
    // Random segments through the whole set.
    let mut rng = StdRng::seed_from_u64(12);
    for _ in 0..3000 {
        let o = Vec3::new(rng.random_range(-6.0..6.0), rng.random_range(-2.0..8.0), rng.random_range(-20.0..-10.0)) - c * Vec3::new(0.0, 1.0, 0.0);
        let d = (Vec3::Z + unit_vec(&mut rng) * 0.15) * rng.random_range(0.5..2.0);
        let a = rng.random_range(0.0..40.0);
        let b = a + rng.random_range(0.1..30.0);
        check_closest(&s, &acc, o, d, a, b);
        check_any(&s, &acc, o, d, a, b);
    }
}

#[test]
fn axis_parallel_and_degenerate_rays() {
    let s = random_scene(13, 2, 3);
    let acc = build(&s);
    let mut rng = StdRng::seed_from_u64(14);
    let tg = targets(&s);
    let dirs = [Vec3::X, -Vec3::X, Vec3::Y, -Vec3::Y, Vec3::Z, -Vec3::Z, Vec3::new(1.0, 1.0, 0.0), Vec3::new(0.0, -1.0, 1.0), Vec3::new(-0.0, 0.0, 1.0)];
    for _ in 0..300 {
        let t = tg[rng.random_range(0..tg.len())];
        for d in dirs {
            let o = t - d * 8.0 + unit_vec(&mut rng) * 0.4;
            check_closest(&s, &acc, o, d, 0.0, f32::INFINITY);
            check_any(&s, &acc, o, d, 0.0, f32::INFINITY);
            check_intervals(&s, &acc, o, d, 0.0, f32::INFINITY);
        }
    }
    // A zero direction hits nothing (and does not panic).
    assert!(acc.closest_hit(Vec3::ZERO, Vec3::ZERO, 0.0, f32::INFINITY).is_none());
    // Empty segments.
    assert!(acc.closest_hit(tg[0] - Vec3::Z * 8.0, Vec3::Z, 5.0, 5.0).is_none());
    assert!(acc.volume_intervals(Vec3::ZERO, Vec3::Z, 3.0, 1.0).is_empty());
}

#[test]
fn other_presets_traverse_correctly() {
    // Leaves of 1 primitive, and a preset asking for spatial pre-splits, which the build turns
    // off: every triangle must sit in exactly one leaf (shadow and AO rays multiply the opacity
    // of every triangle they reach, so a duplicate would count twice).
    let s = random_scene(15, 2, 2);
    let triangles: usize = s.meshes.iter().map(|m| m.indices.len()).sum();
    for blas in [BvhBuildParams::fastest_build(), BvhBuildParams::fast_build(), BvhBuildParams::slow_build()] {
        let params = AccelParams { blas, tlas: BvhBuildParams::fastest_build(), parallel: false, ..Default::default() };
        let acc = SceneAccel::build_with(&s, &params).expect("build");
        acc.check_layout().expect("layout");
        assert_eq!(acc.triangles.len(), triangles, "pre_split {}: triangle references", blas.pre_split);
        run_rays(&s, &acc, 16, 600);
    }
}

#[test]
fn parallel_and_serial_builds_match() {
    let s = random_scene(17, 2, 2);
    let a = SceneAccel::build_with(&s, &AccelParams { parallel: true, ..Default::default() }).unwrap();
    let b = SceneAccel::build_with(&s, &AccelParams { parallel: false, ..Default::default() }).unwrap();
    assert_eq!(a.nodes, b.nodes);
    assert_eq!(a.triangles, b.triangles);
    assert_eq!(a.mesh_instances, b.mesh_instances);
    assert_eq!(a.volume_instances, b.volume_instances);
    assert_eq!(a.blas_roots, b.blas_roots);
}

#[test]
fn depth_fits_the_stack() {
    let s = random_scene(19, 10, 10);
    let acc = build(&s);
    let st = &acc.stats;
    assert_eq!(st.blas.len(), 3);
    for b in &st.blas {
        assert!(b.depth >= 1 && b.depth < 16, "{b:?}");
        assert_eq!(b.triangle_count as usize, s.meshes[b.mesh].indices.len());
    }
    assert_eq!(st.mesh_stack_needed, st.mesh_tlas_depth + 2 + st.max_blas_depth);
    assert!((st.mesh_stack_needed as usize) < TRAVERSAL_STACK_SIZE, "{st:?}");
    // A stack too small for these trees is refused.
    let err = SceneAccel::build_with(&s, &AccelParams { stack_size: 3, ..Default::default() }).unwrap_err();
    assert!(matches!(err, AccelError::TooDeep { stack_size: 3, .. }), "{err}");
}

#[test]
fn errors() {
    let mut s = Scene::default();
    let mut bad = meshes()[0].clone();
    bad.positions[17].y = f32::NAN;
    s.meshes.push(bad);
    add_mesh_instance(&mut s, 0, Mat4::IDENTITY, true);
    assert!(matches!(SceneAccel::build(&s), Err(AccelError::NonFiniteVertex { mesh: 0, vertex: 17, .. })));

    let mut s = Scene::default();
    let mut bad = meshes()[0].clone();
    bad.indices[5][2] = bad.positions.len() as u32;
    s.meshes.push(bad);
    assert!(matches!(SceneAccel::build(&s), Err(AccelError::IndexOutOfRange { mesh: 0, triangle: 5, .. })));

    let mut s = Scene::default();
    s.meshes.push(meshes()[0].clone());
    add_mesh_instance(&mut s, 1, Mat4::IDENTITY, true);
    assert!(matches!(SceneAccel::build(&s), Err(AccelError::BadReference { kind: InstanceKind::Mesh, instance: 0, target: 1, count: 1 })));

    let mut s = Scene::default();
    s.meshes.push(meshes()[0].clone());
    add_mesh_instance(&mut s, 0, Mat4::from_scale(Vec3::new(1.0, 0.0, 1.0)), true);
    assert!(matches!(SceneAccel::build(&s), Err(AccelError::BadTransform { kind: InstanceKind::Mesh, instance: 0, .. })));
    // ... but not when the instance is invisible.
    s.mesh_instances[0].visible = false;
    assert!(SceneAccel::build(&s).is_ok());

    let mut s = Scene { volumes: test_volumes(), ..Default::default() };
    add_volume_instance(&mut s, 5, Mat4::IDENTITY, true);
    assert!(matches!(SceneAccel::build(&s), Err(AccelError::BadReference { kind: InstanceKind::Volume, .. })));
    s.volume_instances[0].volume = 0;
    s.volume_instances[0].transform.w_axis.x = f32::INFINITY;
    assert!(matches!(SceneAccel::build(&s), Err(AccelError::BadTransform { kind: InstanceKind::Volume, .. })));
}

#[test]
fn default_scene_builds() {
    let s = vrt_core::default_scene();
    let acc = build(&s);
    assert_eq!(acc.mesh_instances.len(), 1);
    assert_eq!(acc.volume_instances.len(), 1);
    let cam = s.camera.eye;
    let h = acc.closest_hit(cam, (Vec3::new(0.2, 0.0, 0.0) - cam).normalize(), 0.0, f32::INFINITY);
    assert!(h.is_some(), "camera looks at the cow");
    let iv = acc.volume_intervals(cam, (Vec3::new(-0.9, 0.0, 0.0) - cam).normalize(), 0.0, f32::INFINITY);
    assert_eq!(iv.len(), 1);
    run_rays(&s, &acc, 21, 1000);
}

/// The unit cube [0,1]^3 as 12 triangles.
fn cube_mesh() -> Mesh {
    let p: Vec<Vec3> = (0..8).map(|i| Vec3::new((i & 1) as f32, ((i >> 1) & 1) as f32, ((i >> 2) & 1) as f32)).collect();
    let quads = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]];
    let indices = quads.iter().flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]]).collect();
    Mesh::from_triangles("cube", p, indices, Default::default())
}

#[test]
fn exact_edges_and_faces_of_an_axis_aligned_cube() {
    // Rays through edges, vertices and along face planes of boxes whose faces coincide with the
    // node bounds exactly: the padded node test must not cull what the triangle test accepts.
    let mut s = Scene::default();
    s.meshes.push(cube_mesh());
    add_mesh_instance(&mut s, 0, Mat4::IDENTITY, true);
    add_mesh_instance(&mut s, 0, Mat4::from_translation(Vec3::new(2.0, 0.0, 0.0)) * Mat4::from_scale(Vec3::new(0.5, 2.0, 1.0)), true);
    add_mesh_instance(&mut s, 0, Mat4::from_translation(Vec3::new(0.0, 3.0, 0.0)) * Mat4::from_rotation_z(std::f32::consts::FRAC_PI_2), true);
    let acc = build(&s);
    let coords = [-0.5, 0.0, 0.25, 0.5, 1.0, 1.5, 2.0, 2.25, 2.5, 3.0, 3.5, 4.0];
    let mut hits = 0;
    for &x in &coords {
        for &y in &coords {
            for (o, d) in [
                (Vec3::new(x, y, -2.0), Vec3::Z),
                (Vec3::new(x, y, 3.0), -Vec3::Z),
                (Vec3::new(-2.0, x, y * 0.25), Vec3::X),
                (Vec3::new(x, -2.0, y * 0.25), Vec3::Y),
                (Vec3::new(x, y, -2.0), Vec3::new(0.0, 0.0, 0.5)),
            ] {
                hits += check_closest(&s, &acc, o, d, 0.0, f32::INFINITY) as usize;
                check_any(&s, &acc, o, d, 0.0, f32::INFINITY);
                // Segments ending exactly on a face.
                check_closest(&s, &acc, o, d, 0.0, 2.0);
            }
        }
    }
    assert!(hits > 100, "{hits}");
}
