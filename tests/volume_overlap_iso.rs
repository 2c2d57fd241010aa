//! Isosurfaces where two volumes overlap (issue 24 item 4): a volume's isosurface inside a
//! region that a second volume's box also covers is found and shaded as where it is marched
//! alone.
//!
//! Volume A holds a distance field whose level R is a sphere (radius R voxels), drawn as a
//! semi-transparent isosurface (opacity 0.6, so the ray's second crossing shows too and both
//! count toward `max_layers`), no DVR. Volume B is a box with a fully transparent transfer
//! function covering about half of the sphere, front and back, so its box starts and ends
//! inside A along many rays. B adds nothing to the picture, so the render with B must equal
//! the render without it. Metric: the largest per-channel difference over all pixels, at most
//! 2e-3 (the crossings are refined to 5e-4 voxel on either step grid; what differs is where
//! the steps of A begin, at B's entry or exit). With and without empty-space skipping (with
//! it, B's walk skips its whole box; without, B steps on its own grid next to A's).
//! Before the overlap march walked each volume's segment, crossings inside overlaps were not
//! looked for: the surface was missing there (checked: a difference of 0.89 on that shader).

mod common;

use common::*;
use glam::{Mat4, Vec3};
use vrt::{Camera, Light, Scene, TransferFunction, VolumeDisplay};

const SIZE: u32 = 48;
const N: u32 = 32;
const R: f32 = 9.0; // sphere radius in voxels
const CENTRE: [f32; 3] = [15.7, 16.2, 15.4]; // voxel coordinates (voxel i's centre is at i)

/// B's box: [-0.5, 0.5]^3 scaled by 0.8 and moved by B_SHIFT.
const B_SCALE: f32 = 0.8;
const B_SHIFT: [f32; 3] = [0.42, 0.1, 0.05];

fn world_of(p: Vec3) -> Vec3 {
    (p + Vec3::splat(0.5)) / N as f32 - Vec3::splat(0.5)
}

fn scene(with_b: bool, ess: bool) -> Scene {
    let mut s = analytic_scene(SIZE);
    s.settings.ambient = 0.25;
    s.settings.empty_space_skipping = ess;
    s.lights.clear();
    s.lights.push(Light::Directional { direction: Vec3::new(-0.4, -0.5, -1.0).normalize(), color: [1.0; 3], intensity: 1.0 });
    s.camera = Camera::look_at(Vec3::new(0.9, 1.1, 2.2), Vec3::ZERO, Vec3::Y, 22.0);
    let c = Vec3::from(CENTRE);
    let sphere = field("sphere", N, |x, y, z| (Vec3::new(x as f32, y as f32, z as f32) - c).length().clamp(R - 4.0, R + 4.0));
    let tf = TransferFunction::constant(sphere.stats.min, sphere.stats.max, [0.0; 4]);
    let k = s.add_volume(sphere, Mat4::IDENTITY, tf);
    let mut d = VolumeDisplay::isosurfaces(&[R]);
    d.isosurfaces[0].color = [0.9, 0.6, 0.3];
    d.isosurfaces[0].opacity = 0.6;
    s.volume_instances[k].display = d;
    if with_b {
        s.add_volume(constant_volume(8, 1.0), Mat4::from_translation(Vec3::from(B_SHIFT)) * scale(B_SCALE), constant_tf(0.0, [0.2, 0.9, 0.3]));
    }
    s
}

/// The first hit of the ray (o, d) on the analytic sphere, if any.
fn sphere_hit(o: Vec3, d: Vec3) -> Option<Vec3> {
    let c = world_of(Vec3::from(CENTRE));
    let r = R / N as f32;
    let oc = o - c;
    let b = oc.dot(d);
    let disc = b * b - (oc.length_squared() - r * r);
    (disc > 0.0).then(|| o + d * (-b - disc.sqrt()))
}

fn inside_b(p: Vec3, margin: f32) -> bool {
    let q = (p - Vec3::from(B_SHIFT)).abs();
    q.max_element() < 0.5 * B_SCALE - margin
}

#[test]
fn an_isosurface_inside_an_overlap_equals_the_same_surface_alone() {
    let r = shared_renderer();
    // The pixels whose first sphere crossing lies well inside B's box (and, for the check's
    // power, those outside it): the analytic sphere, within a few voxels of the level set.
    let s = scene(false, true);
    let basis = s.camera.basis(1.0);
    let (mut in_b, mut out_b) = (0, 0);
    for y in 0..SIZE {
        for x in 0..SIZE {
            let (o, d) = basis.ray(x as f32, y as f32, SIZE, SIZE);
            if let Some(p) = sphere_hit(o, d) {
                if inside_b(p, 0.03) {
                    in_b += 1;
                } else if !inside_b(p, -0.03) {
                    out_b += 1;
                }
            }
        }
    }
    assert!(in_b >= 100 && out_b >= 100, "the sphere should lie half inside B: {in_b} pixels inside, {out_b} outside");
    for ess in [true, false] {
        let alone = render_color(r, &scene(false, ess));
        let both = render_color(r, &scene(true, ess));
        let shown = alone.iter().filter(|p| p[3] > 0.5).count();
        assert!(shown >= in_b + out_b, "skipping {ess}: the surface covers only {shown} pixels");
        let (mut worst, mut at) = (0.0f32, 0);
        for (i, (a, b)) in alone.iter().zip(&both).enumerate() {
            for k in 0..4 {
                if (a[k] - b[k]).abs() > worst {
                    (worst, at) = ((a[k] - b[k]).abs(), i);
                }
            }
        }
        eprintln!(
            "skipping {ess}: {shown} pixels show the surface, {in_b} with its first crossing inside B; worst channel difference {worst:.2e} at pixel {at}"
        );
        assert!(
            worst <= 2e-3,
            "skipping {ess}: with the transparent box B the surface differs by {worst} at pixel {} ({:?} alone, {:?} with B)",
            at,
            alone[at],
            both[at]
        );
    }
}
