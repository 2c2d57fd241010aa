//! Analytic image-formation tests on the GPU (lavapipe in CI): every expected value is computed
//! in closed form, so a wrong march, composite or traversal fails them.

mod common;

use common::*;
use glam::{Mat4, Quat, Vec3};
use vrt::{Camera, Light, Projection};

/// Length of the ray (o, d) inside the world box `m * [0,1]^3` (slab method in unit space).
fn box_length(m: &Mat4, o: Vec3, d: Vec3) -> f32 {
    let inv = m.inverse();
    let uo = inv.transform_point3(o);
    let ud = inv.transform_vector3(d);
    let (mut t0, mut t1) = (0.0f32, f32::INFINITY);
    for a in 0..3 {
        let (o, d) = (uo[a], ud[a]);
        if d.abs() < 1e-12 {
            if !(0.0..=1.0).contains(&o) {
                return 0.0;
            }
            continue;
        }
        let (mut a0, mut a1) = ((0.0 - o) / d, (1.0 - o) / d);
        if a0 > a1 {
            std::mem::swap(&mut a0, &mut a1);
        }
        t0 = t0.max(a0);
        t1 = t1.min(a1);
    }
    (t1 - t0).max(0.0) * d.length()
}

#[test]
fn constant_box_transmittance_is_exp_minus_sigma_l() {
    let r = shared_renderer();
    let mut s = analytic_scene(48);
    let n = 8;
    let alpha = 0.2f32; // opacity per voxel
                        // A rotated, non-uniformly scaled box seen in perspective: L varies across the image.
    let transform =
        Mat4::from_scale_rotation_translation(Vec3::new(2.0, 1.6, 1.2), Quat::from_euler(glam::EulerRot::XYZ, 0.4, 0.7, 0.2), Vec3::new(0.1, -0.05, 0.0));
    let vol = constant_volume(n, 1.0);
    let unit_to_world = transform * vol.unit_to_world();
    s.add_volume(vol, transform, constant_tf(alpha, [1.0, 1.0, 1.0]));
    s.camera = Camera::look_at(Vec3::new(0.3, 0.4, 4.0), Vec3::ZERO, Vec3::Y, 45.0);
    s.settings.step_size = 0.37; // an awkward step: the result must not depend on it
    let reference = vrt::gpu::renderer::instance_reference_length(&s, 0);
    let sigma = -(1.0 - alpha).ln() / reference;
    let img = render_color(r, &s);
    let basis = s.camera.basis(1.0);
    let mut worst = 0.0f32;
    let mut inside = 0;
    for y in 0..48 {
        for x in 0..48 {
            let (o, d) = basis.ray(x as f32, y as f32, 48, 48);
            let l = box_length(&unit_to_world, o, d);
            let expect = (-sigma * l).exp();
            let got = 1.0 - img[(y * 48 + x) as usize][3];
            worst = worst.max((got - expect).abs());
            inside += usize::from(l > 0.0);
        }
    }
    assert!(inside > 400, "the box should cover many pixels, covered {inside}");
    assert!(worst < 1e-3, "worst transmittance error {worst} >= 1e-3");
}

#[test]
fn transmittance_does_not_depend_on_step_size() {
    let r = shared_renderer();
    let mut s = analytic_scene(16);
    s.add_volume(constant_volume(8, 1.0), scale(2.0), constant_tf(0.3, [1.0, 0.5, 0.2]));
    let mut out = Vec::new();
    for step in [0.1, 0.5, 1.0, 2.5] {
        s.settings.step_size = step;
        out.push(render_color(r, &s));
    }
    // Orthographic through a 2-unit box: L = 2 = 8 voxels, T = 0.7^8.
    let expect = 0.7f32.powi(8);
    for img in &out {
        let c = img[8 * 16 + 8];
        assert!((1.0 - c[3] - expect).abs() < 1e-4, "T = {} expected {expect}", 1.0 - c[3]);
    }
}

#[test]
fn miss_shows_background_exactly() {
    let r = shared_renderer();
    let mut s = analytic_scene(32);
    s.settings.background = [0.2, 0.3, 0.4, 1.0];
    s.add_volume(constant_volume(4, 1.0), scale(0.5), constant_tf(0.5, [1.0, 1.0, 1.0]));
    s.add_mesh(quad(flat([1.0, 0.0, 0.0], 1.0)), Mat4::from_translation(Vec3::new(0.0, 0.0, -1.0)) * scale(0.3));
    let img = render_color(r, &s);
    for &(x, y) in &[(0, 0), (31, 0), (0, 31), (31, 31), (2, 16)] {
        assert_eq!(img[y * 32 + x], [0.2, 0.3, 0.4, 1.0], "pixel ({x},{y}) must be the background exactly");
    }
}

#[test]
fn opaque_triangle_in_front_hides_the_volume() {
    let r = shared_renderer();
    let mut with = analytic_scene(32);
    with.add_volume(constant_volume(8, 1.0), scale(1.0), constant_tf(0.5, [0.0, 1.0, 0.0]));
    with.add_mesh(quad(flat([0.8, 0.1, 0.1], 1.0)), Mat4::from_translation(Vec3::new(0.0, 0.0, 1.0)));
    let mut without = analytic_scene(32);
    without.add_mesh(quad(flat([0.8, 0.1, 0.1], 1.0)), Mat4::from_translation(Vec3::new(0.0, 0.0, 1.0)));
    let a = render_color(r, &with);
    let b = render_color(r, &without);
    // The quad spans [-1, 1]^2 = the middle two thirds of the 3-unit view.
    for y in 8..24 {
        for x in 8..24 {
            let i = y * 32 + x;
            assert_eq!(a[i], b[i], "pixel ({x},{y}): the volume behind an opaque quad must not show");
            assert_eq!(a[i], [0.8, 0.1, 0.1, 1.0]);
        }
    }
}

#[test]
fn triangle_inside_box_is_attenuated_by_the_front_segment() {
    let r = shared_renderer();
    let mut s = analytic_scene(32);
    let alpha = 0.15;
    // Box [-1,1]^3 (8 voxels of 0.25); quad at z = 0.3: front segment 0.7 long.
    s.add_volume(constant_volume(8, 1.0), scale(2.0), constant_tf(alpha, [0.2, 0.4, 1.0]));
    s.add_mesh(quad(flat([1.0, 0.5, 0.0], 1.0)), Mat4::from_translation(Vec3::new(0.0, 0.0, 0.3)) * scale(0.5));
    let img = render_color(r, &s);
    let sigma = -(1.0f32 - alpha).ln() / 0.25;
    let t = (-sigma * 0.7).exp();
    let expect = [0.2 * (1.0 - t) + t * 1.0, 0.4 * (1.0 - t) + t * 0.5, 1.0 * (1.0 - t), 1.0];
    let c = img[16 * 32 + 16];
    for k in 0..4 {
        assert!((c[k] - expect[k]).abs() < 1e-3, "channel {k}: {} vs {}", c[k], expect[k]);
    }
    // Outside the quad but inside the box: the whole 2-unit path.
    let t2 = (-sigma * 2.0).exp();
    let c = img[16 * 32 + 6];
    assert!((1.0 - c[3] - t2).abs() < 1e-3, "box-only pixel T {} vs {t2}", 1.0 - c[3]);
}

#[test]
fn translucent_stacks_composite_in_depth_order() {
    let r = shared_renderer();
    let red = flat([1.0, 0.0, 0.0], 0.5);
    let blue = flat([0.0, 0.0, 1.0], 0.5);
    let mut s = analytic_scene(16);
    s.add_mesh(quad(red), Mat4::from_translation(Vec3::new(0.0, 0.0, 0.5)));
    s.add_mesh(quad(blue), Mat4::IDENTITY);
    let front = render_color(r, &s)[8 * 16 + 8];
    // red over blue: (0.5 * red) + (1 - 0.5) * (0.5 * blue)
    let expect = [0.5, 0.0, 0.25, 0.75];
    for k in 0..4 {
        assert!((front[k] - expect[k]).abs() < 1e-5, "red over blue channel {k}: {}", front[k]);
    }
    // From behind: blue over red.
    s.camera = Camera { eye: Vec3::new(0.0, 0.0, -5.0), target: Vec3::ZERO, up: Vec3::Y, projection: Projection::Orthographic { height: 3.0 } };
    let back = render_color(r, &s)[8 * 16 + 8];
    let expect = [0.25, 0.0, 0.5, 0.75];
    for k in 0..4 {
        assert!((back[k] - expect[k]).abs() < 1e-5, "blue over red channel {k}: {}", back[k]);
    }
    // With transparency off both are opaque: the front one wins.
    s.settings.transparency = false;
    let opaque = render_color(r, &s)[8 * 16 + 8];
    assert_eq!(opaque, [0.0, 0.0, 1.0, 1.0]);
}

#[test]
fn translucent_triangle_in_front_inside_and_behind_a_volume() {
    let r = shared_renderer();
    let alpha = 0.1f32;
    let sigma = -(1.0f32 - alpha).ln() / 0.25; // box [-1,1]^3 of 8 voxels
    let vc = [0.0f32, 1.0, 0.0];
    let tri = [1.0f32, 0.0, 0.0];
    let op = 0.4f32;
    for (z, front_len, back_len) in [(1.5f32, 0.0f32, 2.0f32), (0.25, 0.75, 1.25), (-1.5, 2.0, 0.0)] {
        let mut s = analytic_scene(16);
        s.add_volume(constant_volume(8, 1.0), scale(2.0), constant_tf(alpha, vc));
        s.add_mesh(quad(flat(tri, op)), Mat4::from_translation(Vec3::new(0.0, 0.0, z)) * scale(0.6));
        let c = render_color(r, &s)[8 * 16 + 8];
        // front volume segment, then the triangle, then the back segment
        let mut acc = [0.0f32; 4];
        let mut over = |rgb: [f32; 3], a: f32| {
            let w = 1.0 - acc[3];
            for k in 0..3 {
                acc[k] += w * rgb[k] * a;
            }
            acc[3] += w * a;
        };
        over(vc, 1.0 - (-sigma * front_len).exp());
        over(tri, op);
        over(vc, 1.0 - (-sigma * back_len).exp());
        for k in 0..4 {
            assert!((c[k] - acc[k]).abs() < 1e-3, "quad at z={z}: channel {k} {} vs {}", c[k], acc[k]);
        }
    }
}

#[test]
fn shadow_rays_darken_points_in_shadow() {
    let r = shared_renderer();
    let mut s = analytic_scene(32);
    s.settings.shadows = true;
    s.settings.ambient = 0.1;
    // Ground quad at z = 0 seen from +z; an occluder above its left half; light straight down -z.
    s.add_mesh(quad(flat([1.0, 1.0, 1.0], 1.0)), Mat4::IDENTITY);
    s.add_mesh(quad(flat([0.0, 0.0, 1.0], 1.0)), Mat4::from_translation(Vec3::new(-0.5, 0.0, 0.5)) * scale(0.3));
    s.lights.push(Light::Directional { direction: Vec3::new(0.0, 0.0, -1.0), color: [1.0; 3], intensity: 1.0 });
    // Look from the side so the occluder does not cover the shadowed spot.
    s.camera = Camera { eye: Vec3::new(0.0, -5.0, 5.0), target: Vec3::ZERO, up: Vec3::Z, projection: Projection::Orthographic { height: 3.5 } };
    let img = render_color(r, &s);
    let basis = s.camera.basis(1.0);
    // Find pixels whose ray hits the ground at known points.
    let pixel_of = |p: Vec3| -> usize {
        let mut best = (f32::INFINITY, 0usize);
        for y in 0..32 {
            for x in 0..32 {
                let (o, d) = basis.ray(x as f32, y as f32, 32, 32);
                let t = -o.z / d.z;
                let q = o + d * t;
                let e = q.distance(p);
                if e < best.0 {
                    best = (e, y * 32 + x);
                }
            }
        }
        best.1
    };
    let shadowed = img[pixel_of(Vec3::new(-0.5, 0.0, 0.0))];
    let lit = img[pixel_of(Vec3::new(0.6, 0.0, 0.0))];
    assert!((shadowed[0] - 0.1).abs() < 1e-3, "shadowed point shows only ambient 0.1, got {:?}", shadowed);
    assert!((lit[0] - 1.1).abs() < 1e-3, "lit point shows ambient 0.1 + diffuse 1.0, got {:?}", lit);
    s.settings.shadows = false;
    let img = render_color(r, &s);
    let unshadowed = img[pixel_of(Vec3::new(-0.5, 0.0, 0.0))];
    assert!((unshadowed[0] - 1.1).abs() < 1e-3, "without shadow rays the same point is lit, got {:?}", unshadowed);
}

#[test]
fn overlapping_volumes_are_marched_together() {
    let r = shared_renderer();
    // Two constant boxes overlapping over 1.5 of a central ray (common::overlapping_boxes).
    let (s, acc) = overlapping_boxes();
    let c = render_color(r, &s)[8 * 16 + 8];
    // The optical depth is the sum of both boxes' over their 2 units each.
    let (s1, s2) = (-(1.0f32 - 0.1).ln() / 0.25, -(1.0f32 - 0.2).ln() / 0.25);
    let t = (-(s1 + s2) * 2.0).exp();
    assert!((1.0 - c[3] - t).abs() < 1e-3, "T {} vs {t}", 1.0 - c[3]);
    for k in 0..4 {
        assert!((c[k] - acc[k]).abs() < 1e-3, "channel {k}: {} vs {}", c[k], acc[k]);
    }
}

#[test]
fn set_lights_changes_lighting_without_a_new_upload() {
    let r = shared_renderer();
    let g = gpu();
    let mut s = analytic_scene(8);
    s.settings.ambient = 0.1;
    s.add_mesh(quad(flat([1.0, 1.0, 1.0], 1.0)), Mat4::IDENTITY);
    s.lights.push(Light::Directional { direction: Vec3::new(0.0, 0.0, -1.0), color: [1.0; 3], intensity: 1.0 });
    let mut p = r.prepare(&s).unwrap();
    let mut t = r.create_target(8, 8).unwrap();
    r.render(&p, &mut t, &s.camera, &s.settings).unwrap();
    let lit = t.read_color(&g.device, &g.queue).unwrap()[4 * 8 + 4];
    assert!((lit[0] - 1.1).abs() < 1e-4, "{lit:?}");
    r.set_lights(&mut p, &[Light::Directional { direction: Vec3::new(0.0, 0.0, -1.0), color: [1.0; 3], intensity: 0.5 }]).unwrap();
    r.render(&p, &mut t, &s.camera, &s.settings).unwrap();
    let half = t.read_color(&g.device, &g.queue).unwrap()[4 * 8 + 4];
    assert!((half[0] - 0.6).abs() < 1e-4, "{half:?}");
    let two = [s.lights[0], s.lights[0]];
    assert!(r.set_lights(&mut p, &two).is_err(), "more lights than prepared is an error");
}

#[test]
fn translucent_occluder_casts_a_partial_shadow() {
    let r = shared_renderer();
    let mut s = analytic_scene(16);
    s.settings.shadows = true;
    s.settings.ambient = 0.1;
    // Receiver at z = 0, a large occluder of opacity 0.3 at z = 0.5, light straight down; seen
    // through the occluder from above: pixel = 0.3 * black + 0.7 * (0.1 + 0.7 * 1.0).
    s.add_mesh(quad(flat([1.0, 1.0, 1.0], 1.0)), Mat4::IDENTITY);
    s.add_mesh(quad(flat([0.0, 0.0, 0.0], 0.3)), Mat4::from_translation(Vec3::new(0.0, 0.0, 0.5)) * scale(10.0));
    s.lights.push(Light::Directional { direction: Vec3::new(0.0, 0.0, -1.0), color: [1.0; 3], intensity: 1.0 });
    let c = render_color(r, &s)[8 * 16 + 8];
    let expect = 0.7 * (0.1 + 0.7);
    assert!((c[0] - expect).abs() < 1e-4, "got {c:?}, expected red {expect}");
}

/// Volumes cast shadows: a white quad under a black constant box, lit straight down through the
/// box and seen straight down through it. The view ray and the shadow ray each cross the box
/// (L = 1), so the quad shows albedo * exp(-2 sigma L); with volume shadows off exp(-sigma L);
/// outside the box's footprint the albedo exactly. Within 1e-3.
#[test]
fn volumes_cast_shadows_of_exp_minus_sigma_l() {
    let r = shared_renderer();
    let n = 32u32;
    let mut s = analytic_scene(n);
    s.settings.shadows = true;
    s.settings.ambient = 0.0;
    let alpha = 0.15f32;
    // The box [-0.5, 0.5]^2 x [0.5, 1.5], between the quad (z = 0) and both camera and light.
    s.add_volume(constant_volume(8, 1.0), Mat4::from_translation(Vec3::new(0.0, 0.0, 1.0)), constant_tf(alpha, [0.0; 3]));
    s.add_mesh(quad(flat([1.0, 1.0, 1.0], 1.0)), Mat4::IDENTITY);
    s.lights.push(Light::Directional { direction: Vec3::new(0.0, 0.0, -1.0), color: [1.0; 3], intensity: 1.0 });
    let sigma = -(1.0 - alpha).ln() / vrt::gpu::renderer::instance_reference_length(&s, 0);
    let t = (-sigma * 1.0).exp();
    let centre = (n / 2 * n + n / 2) as usize; // x = y = 0.047: under the box
    let outside = (n / 2 * n + 6) as usize; // x = -0.89: on the quad, beside the box
    let img = render_color(r, &s);
    assert!((img[centre][0] - t * t).abs() < 1e-3, "shadowed through the box: {} vs exp(-2 sigma L) = {}", img[centre][0], t * t);
    assert!((img[outside][0] - 1.0).abs() < 1e-3, "beside the box the quad is fully lit: {}", img[outside][0]);
    s.settings.volume_shadows = false;
    let img = render_color(r, &s);
    assert!((img[centre][0] - t).abs() < 1e-3, "volume shadows off: {} vs exp(-sigma L) = {}", img[centre][0], t);
}
