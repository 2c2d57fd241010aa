//! Rays that cross more volume boxes than one interval list holds (`MAX_INTERVALS` = 8): the
//! march queries the next list past the eighth box, so every box is marched, in order, and
//! composites to the closed form; shadow rays do the same. Only more than eight boxes
//! overlapping at one point lose a box, and that is counted (`RenderTarget::read_lost_box_pixels`).

mod common;

use common::*;
use glam::{Mat4, Vec3};
use vrt::{Light, Scene};

const SIZE: u32 = 16;
const ALPHA: f32 = 0.08; // per voxel of 1/4

/// A constant box of 4^3 voxels spanning [-0.5, 0.5]^2 in x, y and [z0, z0 + depth] in z.
fn add_box(s: &mut Scene, z0: f32, depth: f32, rgb: [f32; 3]) {
    let t = Mat4::from_translation(Vec3::new(0.0, 0.0, z0 + 0.5 * depth)) * Mat4::from_scale(Vec3::new(1.0, 1.0, depth));
    s.add_volume(constant_volume(4, 1.0), t, constant_tf(ALPHA, rgb));
}

fn colour(k: usize, n: usize) -> [f32; 3] {
    let f = k as f32 / (n - 1).max(1) as f32;
    [f, 1.0 - f, 0.5]
}

/// Front-to-back composite of boxes (z0, depth, rgb) seen from +z: piecewise constant
/// extinction between box faces, overlapping boxes adding their extinctions and mixing their
/// colours in proportion. Extinction per world length: -ln(1 - ALPHA) per voxel edge, the
/// shortest edge of each box.
fn closed_form(boxes: &[(f32, f32, [f32; 3])]) -> [f32; 4] {
    let sigma = |depth: f32| -(1.0 - ALPHA).ln() / (depth.min(1.0) / 4.0);
    let mut ev: Vec<f32> = boxes.iter().flat_map(|b| [b.0, b.0 + b.1]).collect();
    ev.sort_by(|a, b| b.total_cmp(a)); // from the camera (high z) down
    let (mut acc, mut tr) = ([0.0f32; 3], 1.0f32);
    for w in ev.windows(2) {
        let (hi, lo) = (w[0], w[1]);
        if hi - lo <= 0.0 {
            continue;
        }
        let mid = 0.5 * (hi + lo);
        let (mut s, mut c) = (0.0f32, [0.0f32; 3]);
        for b in boxes.iter().filter(|b| b.0 < mid && mid < b.0 + b.1) {
            let sb = sigma(b.1);
            s += sb;
            (0..3).for_each(|k| c[k] += sb * b.2[k]);
        }
        if s > 0.0 {
            let a = 1.0 - (-s * (hi - lo)).exp();
            (0..3).for_each(|k| acc[k] += tr * a * c[k] / s);
            tr *= 1.0 - a;
        }
    }
    [acc[0], acc[1], acc[2], 1.0 - tr]
}

fn scene_of(boxes: &[(f32, f32, [f32; 3])]) -> Scene {
    let mut s = analytic_scene(SIZE);
    s.camera.eye = Vec3::new(0.0, 0.0, 60.0);
    s.settings.early_termination = 1.0;
    for &(z0, d, c) in boxes {
        add_box(&mut s, z0, d, c);
    }
    s
}

/// The centre pixels (inside every box's x, y extent).
fn centre(img: &[[f32; 4]]) -> Vec<[f32; 4]> {
    let mut out = Vec::new();
    for y in SIZE / 2 - 2..SIZE / 2 + 2 {
        for x in SIZE / 2 - 2..SIZE / 2 + 2 {
            out.push(img[(y * SIZE + x) as usize]);
        }
    }
    out
}

fn check(boxes: &[(f32, f32, [f32; 3])], what: &str) {
    let r = shared_renderer();
    let g = gpu();
    let s = scene_of(boxes);
    let p = r.prepare(&s).unwrap();
    let mut t = r.create_target(SIZE, SIZE).unwrap();
    t.clear_stats(&g.queue);
    r.render(&p, &mut t, &s.camera, &s.settings).unwrap();
    let img = t.read_color(&g.device, &g.queue).unwrap();
    assert_eq!(t.read_lost_box_pixels(&g.device, &g.queue).unwrap(), 0, "{what}: boxes reported lost");
    let want = closed_form(boxes);
    for px in centre(&img) {
        for k in 0..4 {
            assert!((px[k] - want[k]).abs() < 2e-3, "{what}: pixel {px:?} against the closed form {want:?} (channel {k}, allowed 2e-3)");
        }
    }
}

#[test]
fn ten_and_twenty_boxes_in_a_row_composite_to_the_closed_form() {
    for n in [10usize, 20] {
        let boxes: Vec<_> = (0..n).map(|k| (-12.0 + 1.2 * k as f32, 1.0, colour(k, n))).collect();
        check(&boxes, &format!("{n} boxes in a row"));
    }
}

#[test]
fn twelve_staggered_overlapping_boxes_composite_to_the_closed_form() {
    // Each box overlaps the next by half: two to three boxes at any point, twelve along the ray.
    let n = 12;
    let boxes: Vec<_> = (0..n).map(|k| (-6.0 + 0.5 * k as f32, 1.0, colour(k, n))).collect();
    check(&boxes, "12 staggered boxes");
}

#[test]
fn more_than_eight_boxes_overlapping_at_one_point_are_reported() {
    let r = shared_renderer();
    let g = gpu();
    let boxes: Vec<_> = (0..10).map(|k| (-0.5, 1.0, colour(k, 10))).collect();
    let s = scene_of(&boxes);
    let p = r.prepare(&s).unwrap();
    let mut t = r.create_target(SIZE, SIZE).unwrap();
    t.clear_stats(&g.queue);
    r.render(&p, &mut t, &s.camera, &s.settings).unwrap();
    let lost = t.read_lost_box_pixels(&g.device, &g.queue).unwrap();
    assert!(lost >= 16, "{lost} pixels reported lost boxes; the centre 4x4 at least meets ten overlapping boxes");
}

/// A shadow ray through twenty boxes in a row: a quad lit straight through them gets
/// T = exp(-sum sigma L) of light, seen through the same boxes.
#[test]
fn a_shadow_ray_through_twenty_boxes_is_attenuated_by_all_of_them() {
    let n = 20;
    let boxes: Vec<_> = (0..n).map(|k| (1.0 + 1.2 * k as f32, 1.0, [0.0; 3])).collect();
    let mut s = scene_of(&boxes);
    s.settings.ambient = 0.0;
    s.settings.shadows = true;
    s.settings.volume_shadows = true;
    s.add_mesh(quad(flat([1.0, 1.0, 1.0], 1.0)), Mat4::IDENTITY);
    s.lights.push(Light::Directional { direction: Vec3::new(0.0, 0.0, -1.0), color: [1.0; 3], intensity: 1.0 });
    let img = render_color(shared_renderer(), &s);
    let tr = 1.0 - closed_form(&boxes)[3];
    // The quad's colour: light through the boxes (tr) times the view through them (tr).
    let want = tr * tr;
    for px in centre(&img) {
        assert!((px[0] - want).abs() < 2e-3, "quad behind 20 boxes: {} against tr^2 = {want} (tr = {tr})", px[0]);
    }
}
