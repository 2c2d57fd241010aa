//! Issue 14 on the GPU: scenes whose BVH obvhs builds too deep (coincident triangles, a fan
//! polygon, coincident instances) render, and their GPU closest hits match the CPU traversal;
//! PNG pixels carry straight alpha; a far-away scene is re-centred and renders like a near one.

mod common;

use common::*;
use glam::{Mat4, Vec3};
use vrt::{Camera, Material, Mesh, MeshInstance, Scene};

/// Per pixel, the GPU's closest-hit instance/triangle/t (debug mode) against the CPU traversal;
/// returns (pixels that agree, pixels the CPU hits).
fn gpu_vs_cpu(s: &Scene) -> (f64, usize) {
    let mut r = renderer();
    r.debug_hits = true;
    let img = render_color(&r, s);
    let accel = vrt::accel::SceneAccel::build(s).unwrap();
    let basis = s.camera.basis(s.settings.width as f32 / s.settings.height as f32);
    let (w, h) = (s.settings.width, s.settings.height);
    let (mut agree, mut hits) = (0usize, 0usize);
    for y in 0..h {
        for x in 0..w {
            let (o, d) = basis.ray(x as f32, y as f32, w, h);
            let cpu = accel.closest_hit(o, d, 0.0, f32::INFINITY);
            let g = img[(y * w + x) as usize];
            let (gi, gd) = (g[0].to_bits(), g[2]);
            let same = match cpu {
                None => gi == u32::MAX,
                // Coincident triangles tie: any of them at the same t agrees.
                Some(c) => {
                    hits += 1;
                    gi != u32::MAX && (gd - c.t).abs() <= 1e-4 * c.t.max(1.0)
                }
            };
            agree += usize::from(same);
        }
    }
    (agree as f64 / (w * h) as f64, hits)
}

fn camera_scene(meshes: Vec<Mesh>, instances: usize) -> Scene {
    let mut s = Scene::default();
    s.settings.width = 48;
    s.settings.height = 40;
    s.meshes = meshes;
    for i in 0..instances {
        s.mesh_instances.push(MeshInstance { mesh: i % s.meshes.len(), transform: Mat4::IDENTITY, material_override: None, visible: true });
    }
    s.camera = Camera::look_at(Vec3::new(0.3, 0.4, 3.0), Vec3::ZERO, Vec3::Y, 45.0);
    s
}

#[test]
fn coincident_triangles_render_like_the_cpu_traversal() {
    let p = vec![Vec3::new(-1.0, -1.0, 0.0), Vec3::new(1.0, -1.0, 0.0), Vec3::new(0.0, 1.0, 0.2)];
    let dups = Mesh::from_triangles("dups", p, vec![[0, 1, 2]; 300], Material::default());
    let s = camera_scene(vec![dups], 1);
    let acc = vrt::accel::SceneAccel::build(&s).expect("builds (was: BLAS depth 34 too deep)");
    assert!(acc.stats.max_blas_depth <= 15, "{:?}", acc.stats);
    let (frac, hits) = gpu_vs_cpu(&s);
    assert!(hits > 200, "the triangle covers part of the image ({hits} hits)");
    assert!(frac >= 0.999, "GPU and CPU agree on {:.3}% of pixels", frac * 100.0);
}

#[test]
fn fan_polygon_and_coincident_instances_render_like_the_cpu_traversal() {
    let n = 800;
    let p: Vec<Vec3> = (0..n)
        .map(|i| {
            let a = i as f32 / n as f32 * std::f32::consts::TAU;
            Vec3::new(a.cos(), a.sin(), 0.0)
        })
        .collect();
    let idx: Vec<[u32; 3]> = (1..n as u32 - 1).map(|i| [0, i, i + 1]).collect();
    let fan = Mesh::from_triangles("fan", p, idx, Material::default());
    let s = camera_scene(vec![fan], 300);
    let (frac, hits) = gpu_vs_cpu(&s);
    assert!(hits > 200, "{hits} hits");
    assert!(frac >= 0.999, "GPU and CPU agree on {:.3}% of pixels", frac * 100.0);
}

/// With a background alpha below 1 the PNG bytes are straight alpha: a miss shows the
/// background colour itself (not colour x alpha, which every PNG reader shows too dark).
#[test]
fn png_pixels_have_straight_alpha() {
    let r = renderer();
    let g = gpu();
    let mut s = analytic_scene(16);
    // Premultiplied, as `RenderSettings::background` is: 0.6, 0.4, 0.2 at alpha 0.5.
    s.settings.background = [0.3, 0.2, 0.1, 0.5];
    let p = r.prepare(&s).unwrap();
    let mut t = r.create_target(16, 16).unwrap();
    r.render(&p, &mut t, &s.camera, &s.settings).unwrap();
    let px = t.read_rgba8(&g.device, &g.queue).unwrap();
    let c = t.read_color(&g.device, &g.queue).unwrap();
    assert!((c[0][0] - 0.3).abs() < 1e-6, "the float buffer is premultiplied ({:?})", c[0]);
    for p in px.chunks_exact(4) {
        assert_eq!(p, [153, 102, 51, 128], "straight alpha: 0.6, 0.4, 0.2 at alpha 0.5");
    }
}

/// A volume 2^17 voxels from the origin: `recenter` moves the scene (camera included) and the
/// image equals that of the same scene at the origin.
#[test]
fn far_scene_is_recentred_and_renders_like_a_near_one() {
    let r = renderer();
    let mut near = analytic_scene(24);
    near.add_volume(constant_volume(8, 1.0), scale(1.0), constant_tf(0.5, [1.0, 0.8, 0.6]));
    let mut far = near.clone();
    let off = Vec3::new(1.0, -1.0, 0.5) * (1u32 << 17) as f32 / 8.0;
    far.volume_instances[0].transform = Mat4::from_translation(off);
    far.camera.eye += off;
    far.camera.target += off;
    let c = vrt::placement::recenter(&mut far).expect("far enough to move");
    assert!((c.as_vec3() - off).length() < 1e-2, "moved by the scene centre {c}");
    let a = render_color(&r, &near);
    let b = render_color(&r, &far);
    let worst = a.iter().zip(&b).map(|(x, y)| (0..4).map(|k| (x[k] - y[k]).abs()).fold(0.0, f32::max)).fold(0.0, f32::max);
    assert!(worst < 0.02, "re-centred image differs by {worst}");
    assert!(a.iter().any(|p| p[3] > 0.3), "the volume is visible");
}
