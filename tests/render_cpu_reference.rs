//! The GPU triangle traversal against the CPU traversal of the same flattened BVH: per pixel, the
//! closest-hit instance, triangle and t of the primary ray.

mod common;

use common::*;
use glam::{Mat4, Quat, Vec3};
use vrt::{Camera, Scene};

fn hits_scene() -> Scene {
    let mut s = Scene::default();
    s.settings.width = 96;
    s.settings.height = 72;
    let cow = vrt::default_scene::spot_cow();
    s.meshes.push(cow);
    // Several instances with rotations, non-uniform scales and translations, overlapping.
    let mut seed = 12345u32;
    let mut rnd = || {
        seed = seed.wrapping_mul(1664525).wrapping_add(1013904223);
        (seed >> 8) as f32 / (1u32 << 24) as f32
    };
    for _ in 0..6 {
        let t = Mat4::from_scale_rotation_translation(
            Vec3::new(0.6 + 0.8 * rnd(), 0.6 + 0.8 * rnd(), 0.6 + 0.8 * rnd()),
            Quat::from_euler(glam::EulerRot::XYZ, rnd() * 6.0, rnd() * 6.0, rnd() * 6.0),
            Vec3::new(rnd() * 2.4 - 1.2, rnd() * 1.6 - 0.8, rnd() * 1.6 - 0.8),
        );
        s.mesh_instances.push(vrt::MeshInstance { mesh: 0, transform: t, material_override: None, visible: true });
    }
    s.camera = Camera::look_at(Vec3::new(0.5, 0.7, 4.5), Vec3::ZERO, Vec3::Y, 45.0);
    s
}

#[test]
fn gpu_closest_hits_match_cpu_traversal() {
    let mut r = renderer();
    r.debug_hits = true;
    let s = hits_scene();
    let img = render_color(&r, &s);
    let accel = vrt::accel::SceneAccel::build(&s).unwrap();
    let basis = s.camera.basis(s.settings.width as f32 / s.settings.height as f32);
    let (w, h) = (s.settings.width, s.settings.height);
    let mut agree = 0usize;
    let mut hits = 0usize;
    for y in 0..h {
        for x in 0..w {
            let (o, d) = basis.ray(x as f32, y as f32, w, h);
            let cpu = accel.closest_hit(o, d, 0.0, f32::INFINITY);
            let g = img[(y * w + x) as usize];
            let (gi, gt, gd) = (g[0].to_bits(), g[1].to_bits(), g[2]);
            let same = match cpu {
                None => gi == u32::MAX,
                Some(c) => {
                    hits += 1;
                    (gi == c.instance && gt == c.triangle && (gd - c.t).abs() <= 1e-4 * c.t.max(1.0))
                        // a tie between neighbouring triangles at the same t counts as agreement
                        || (gi != u32::MAX && (gd - c.t).abs() <= 1e-5 * c.t.max(1.0))
                }
            };
            agree += usize::from(same);
        }
    }
    let n = (w * h) as usize;
    assert!(hits > n / 5, "the instances should cover much of the image, hit {hits} of {n}");
    let frac = agree as f64 / n as f64;
    assert!(frac >= 0.999, "GPU and CPU agree on {:.4}% of pixels (need 99.9%)", frac * 100.0);
}
