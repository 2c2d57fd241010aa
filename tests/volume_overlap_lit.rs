//! Lit DVR where two volumes overlap (issue 24 item 4): each volume's samples are lit in the
//! overlap as they are where it is marched alone.
//!
//! Two lit ramps (16^3, values 0..2 along x for A, along y for B; constant transfer functions,
//! so a constant extinction and an unlit colour each) fill the boxes [-1, 1]^3 (A) and the same
//! shifted by 0.5 along z (B). The orthographic camera looks down -z, so along one pixel's ray
//! x and y are constant: each volume's lit colour (its gradient, the light, the view direction)
//! is constant along the ray, and so is its extinction. The central rays then cross B alone for
//! 0.5, both for 1.5 and A alone for 0.5, and their colour has a closed form: the front-to-back
//! composite of those three segments, with extinctions adding in the overlap and colours mixing
//! in proportion to them. Each volume's lit colour and extinction per pixel are measured from a
//! render of that volume alone (colour = rgb / alpha, extinction = -ln(1 - alpha) / 2).
//! Metric: the largest per-channel difference over the pixels both boxes cover, at most 1e-3.
//! Before lit DVR was applied in overlaps the overlap segment was unlit (a difference of about
//! 0.1 here): the test fails then.

mod common;

use common::*;
use glam::{Mat4, Vec3};
use vrt::{Light, Scene};

const SIZE: u32 = 24;

fn ramp(axis: usize) -> vrt::Volume {
    field("ramp", 16, move |x, y, z| [x, y, z][axis] as f32 / 15.0 * 2.0)
}

fn scene(a: bool, b: bool) -> Scene {
    let mut s = analytic_scene(SIZE);
    s.settings.ambient = 0.3;
    s.settings.ao.enabled = false;
    s.lights.clear();
    s.lights.push(Light::Directional { direction: Vec3::new(-0.3, -0.4, -1.0).normalize(), color: [1.0; 3], intensity: 1.0 });
    if a {
        s.add_volume(ramp(0), scale(2.0), constant_tf(0.1, [0.9, 0.3, 0.2]));
        s.volume_instances.last_mut().expect("added").display.lit = true;
    }
    if b {
        s.add_volume(ramp(1), Mat4::from_translation(Vec3::new(0.0, 0.0, 0.5)) * scale(2.0), constant_tf(0.2, [0.2, 0.4, 0.9]));
        s.volume_instances.last_mut().expect("added").display.lit = true;
    }
    s
}

/// Front-to-back composite of segments (straight rgb, extinction per world length, length).
fn composite(segments: &[([f32; 3], f32, f32)]) -> [f32; 4] {
    let mut acc = [0.0f32; 4];
    for &(rgb, sigma, l) in segments {
        let alpha = 1.0 - (-sigma * l).exp();
        let w = 1.0 - acc[3];
        for k in 0..3 {
            acc[k] += w * rgb[k] * alpha;
        }
        acc[3] += w * alpha;
    }
    acc
}

#[test]
fn lit_dvr_in_two_overlapping_volumes_equals_the_closed_form_of_the_volumes_apart() {
    let r = shared_renderer();
    let alone_a = render_color(r, &scene(true, false));
    let alone_b = render_color(r, &scene(false, true));
    let both = render_color(r, &scene(true, true));
    let (mut worst, mut compared, mut lit_shift) = (0.0f32, 0, 0.0f32);
    for i in 0..both.len() {
        let (pa, pb) = (alone_a[i], alone_b[i]);
        if pa[3] < 0.05 || pb[3] < 0.05 {
            continue;
        }
        let colour = |p: [f32; 4]| [p[0] / p[3], p[1] / p[3], p[2] / p[3]];
        let (ca, cb) = (colour(pa), colour(pb));
        // Both boxes are 2 deep along the ray.
        let (sa, sb) = (-(1.0 - pa[3]).ln() / 2.0, -(1.0 - pb[3]).ln() / 2.0);
        let mix: [f32; 3] = std::array::from_fn(|k| (sa * ca[k] + sb * cb[k]) / (sa + sb));
        let expected = composite(&[(cb, sb, 0.5), (mix, sa + sb, 1.5), (ca, sa, 0.5)]);
        for k in 0..4 {
            worst = worst.max((both[i][k] - expected[k]).abs());
        }
        lit_shift = lit_shift.max((ca[0] - 0.9).abs()).max((cb[2] - 0.9).abs());
        compared += 1;
    }
    assert!(compared >= 100, "only {compared} pixels are covered by both boxes");
    // The lighting is really there: the lit colours are far from the transfer functions' own.
    assert!(lit_shift > 0.1, "lighting moved the colours by only {lit_shift}");
    assert!(worst <= 1e-3, "overlap differs from the closed form of the lit volumes by {worst} (over {compared} pixels)");
}
