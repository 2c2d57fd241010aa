//! Lit DVR (`VolumeDisplay::lit`): a constant field has zero gradient, so lighting leaves the
//! unlit colour exactly; a field with a gradient is lit (the image changes with the light).

mod common;

use common::*;
use glam::{Mat3, Vec3};
use vrt::{Light, Volume, VoxelData};

fn lit_scene(vol: Volume, lit: bool) -> vrt::Scene {
    let mut s = analytic_scene(24);
    s.add_volume(vol, scale(2.0), constant_tf(0.2, [0.8, 0.5, 0.3]));
    s.volume_instances[0].display.lit = lit;
    s.lights.push(Light::Directional { direction: Vec3::new(-0.3, -0.4, -1.0).normalize(), color: [1.0; 3], intensity: 1.0 });
    s.settings.ambient = 0.3;
    s
}

#[test]
fn a_constant_field_keeps_the_unlit_colour_exactly() {
    let r = shared_renderer();
    let unlit = render_color(r, &lit_scene(constant_volume(8, 1.0), false));
    let lit = render_color(r, &lit_scene(constant_volume(8, 1.0), true));
    let worst = unlit.iter().zip(&lit).flat_map(|(a, b)| (0..4).map(move |k| (a[k] - b[k]).abs())).fold(0.0f32, f32::max);
    assert!(unlit.iter().any(|c| c[3] > 0.5), "the box is visible");
    assert_eq!(worst, 0.0, "lighting a constant field changed a pixel by {worst}");
}

#[test]
fn a_ramp_is_lit() {
    let n = 16u32;
    let d: Vec<f32> = (0..n * n * n).map(|i| (i % n) as f32 / (n - 1) as f32 * 2.0).collect();
    let voxel = 1.0 / n as f32;
    let vol = || Volume::new("ramp", [n, n, n], VoxelData::F32(d.clone()), Vec3::splat(-0.5 + 0.5 * voxel), Mat3::from_diagonal(Vec3::splat(voxel)), "test");
    let r = shared_renderer();
    let unlit = render_color(r, &lit_scene(vol(), false));
    let lit = render_color(r, &lit_scene(vol(), true));
    let changed = unlit.iter().zip(&lit).filter(|(a, b)| (a[0] - b[0]).abs() > 0.02).count();
    // Alpha does not depend on lighting.
    let worst_alpha = unlit.iter().zip(&lit).map(|(a, b)| (a[3] - b[3]).abs()).fold(0.0f32, f32::max);
    assert!(changed > unlit.len() / 4, "lighting changed only {changed} of {} pixels", unlit.len());
    assert!(worst_alpha < 1e-6, "lighting changed alpha by {worst_alpha}");
}
