//! Volume self-shadowing (`VolumeDisplay::shadows`), both ways of finding the light at a sample:
//! the precomputed light atlas (`ShadowMode::LightVolume`) and a shadow ray per sample
//! (`ShadowMode::Rays`, the reference). Closed forms: with no ambient term and one white
//! directional light, a sample's colour is scaled by the transmittance towards the light, so
//! - a constant box B lit along +x darkens itself: a pixel looking down -z at x0 sees
//!   rgb * exp(-sigma (0.5 - x0)) * (1 - exp(-sigma)) (every sample of the column has the same
//!   path to B's lit face);
//! - a second constant box A between B and the light scales every pixel of B by exp(-sigma_A d).
//!
//! The light atlas is interpolated trilinearly between texel centres, so the comparisons use
//! the pixels between the outermost centres (within half a voxel of a face the grid clamps).

mod common;

use common::*;
use std::sync::OnceLock;

use glam::{Mat4, Vec3};
use vrt::{Light, Scene, ShadowMode};

const N: u32 = 8;
const ALPHA_B: f32 = 0.1;
const ALPHA_A: f32 = 0.15;
const SIZE: u32 = 32;

/// B: the unit cube at the origin (N^3 voxels); A (optional): a box x in [1.5, 2.5], y, z in
/// [-1.5, 1.5], out of view, between B and a light travelling along -x.
fn scene(with_occluder: bool) -> Scene {
    let mut s = analytic_scene(SIZE);
    s.settings.ambient = 0.0;
    s.add_volume(constant_volume(N, 1.0), Mat4::IDENTITY, constant_tf(ALPHA_B, [0.9, 0.6, 0.3]));
    s.volume_instances[0].display.shadows = true;
    if with_occluder {
        let t = Mat4::from_translation(Vec3::new(2.0, 0.0, 0.0)) * Mat4::from_scale(Vec3::new(1.0, 3.0, 3.0));
        s.add_volume(constant_volume(N, 1.0), t, constant_tf(ALPHA_A, [0.2, 0.2, 0.2]));
    }
    s.lights.push(Light::Directional { direction: Vec3::new(-1.0, 0.0, 0.0), color: [1.0; 3], intensity: 1.0 });
    s
}

/// One renderer per mode for the whole binary: lavapipe compiles each pipeline variant once
/// (the shadow-ray megakernel takes it minutes). The light atlas is the default mode.
fn renderer_with(mode: ShadowMode) -> &'static vrt::Renderer {
    static RAYS: OnceLock<vrt::Renderer> = OnceLock::new();
    if mode == ShadowMode::LightVolume {
        return shared_renderer();
    }
    RAYS.get_or_init(|| {
        let mut r = renderer();
        r.shadow_mode = mode;
        r
    })
}

/// World x and y of pixel (px, py)'s centre (orthographic, view height 3).
fn pixel_xy(px: u32, py: u32) -> (f32, f32) {
    let h = 3.0 / SIZE as f32;
    (-1.5 + (px as f32 + 0.5) * h, 1.5 - (py as f32 + 0.5) * h)
}

/// Pixels well inside B: between the outermost light-grid texel centres.
fn inner_pixels() -> Vec<(usize, f32)> {
    let lim = 0.5 - 0.5 / N as f32 - 1e-3;
    let mut out = Vec::new();
    for py in 0..SIZE {
        for px in 0..SIZE {
            let (x, y) = pixel_xy(px, py);
            if x.abs() < lim && y.abs() < lim {
                out.push(((py * SIZE + px) as usize, x));
            }
        }
    }
    out
}

#[test]
fn a_constant_box_shadows_itself_as_the_closed_form() {
    let sigma = -(1.0 - ALPHA_B).ln() * N as f32; // per world length
    let pixels = inner_pixels();
    assert!(pixels.len() > 50, "{} pixels inside the box", pixels.len());
    for mode in [ShadowMode::Rays, ShadowMode::LightVolume] {
        let img = render_color(renderer_with(mode), &scene(false));
        let mut worst = 0.0f32;
        for &(i, x0) in &pixels {
            let expect = 0.9 * (-sigma * (0.5 - x0)).exp() * (1.0 - (-sigma).exp());
            worst = worst.max((img[i][0] - expect).abs() / expect);
        }
        assert!(worst < 0.02, "{mode:?}: self-shadowed box off the closed form by {:.2}% (allowed 2%)", worst * 100.0);
    }
}

#[test]
fn a_box_between_the_light_and_a_volume_darkens_it_by_exp_minus_sigma_d() {
    // A's path along the light is 1 world unit; its extinction per world length is
    // -ln(1 - alpha) per voxel of 1/N (its shortest edge).
    let expect = (1.0 - ALPHA_A).powi(N as i32);
    for mode in [ShadowMode::Rays, ShadowMode::LightVolume] {
        let r = renderer_with(mode);
        let lit = render_color(r, &scene(false));
        let shadowed = render_color(r, &scene(true));
        let mut worst = 0.0f32;
        for (i, _) in inner_pixels() {
            for k in 0..3 {
                worst = worst.max((shadowed[i][k] / lit[i][k] - expect).abs() / expect);
            }
            assert!((shadowed[i][3] - lit[i][3]).abs() < 1e-6, "shadows changed alpha");
        }
        assert!(worst < 0.02, "{mode:?}: the occluder darkened by a ratio off exp(-sigma d) = {expect:.4} by {:.2}% (allowed 2%)", worst * 100.0);
    }
}

#[test]
fn shadows_off_is_the_unlit_image_and_on_changes_only_colour() {
    let r = renderer_with(ShadowMode::LightVolume);
    let mut off = scene(true);
    off.volume_instances[0].display.shadows = false;
    let mut plain = scene(true);
    plain.lights.clear();
    plain.volume_instances[0].display.shadows = false;
    let a = render_color(r, &off);
    let b = render_color(r, &plain);
    assert_eq!(a, b, "with self-shadowing off, the lights must not change a DVR image");
    let on = render_color(r, &scene(true));
    assert!(on.iter().zip(&a).any(|(x, y)| (x[0] - y[0]).abs() > 0.05), "self-shadowing changed nothing");
}

/// Moving the light or editing the occluder's transfer function in place (Renderer::update)
/// rebuilds the light atlas: the image equals a fresh upload of the edited scene.
#[test]
fn the_light_atlas_follows_the_light_and_the_transfer_functions() {
    let r = renderer_with(ShadowMode::LightVolume);
    let g = gpu();
    let mut s = scene(true);
    let mut p = r.prepare(&s).unwrap();
    let mut t = r.create_target(SIZE, SIZE).unwrap();
    r.render(&p, &mut t, &s.camera, &s.settings).unwrap();
    let before = t.read_color(&g.device, &g.queue).unwrap();
    s.lights[0] = Light::Directional { direction: Vec3::new(-0.6, -0.8, 0.0), color: [1.0; 3], intensity: 1.0 };
    let up = r.update(&mut p, &s).unwrap();
    assert_eq!(up.writes, vec![vrt::GpuWrite::Lights]);
    r.render(&p, &mut t, &s.camera, &s.settings).unwrap();
    let moved = t.read_color(&g.device, &g.queue).unwrap();
    assert_ne!(before, moved, "moving the light changed nothing");
    assert_eq!(moved, render_color(r, &s), "after the light moved the image differs from a fresh upload");
    s.volume_instances[1].transfer = constant_tf(0.5, [0.2, 0.2, 0.2]);
    r.update(&mut p, &s).unwrap();
    r.render(&p, &mut t, &s.camera, &s.settings).unwrap();
    assert_eq!(t.read_color(&g.device, &g.queue).unwrap(), render_color(r, &s), "after the occluder's transfer function changed");
}

/// The light atlas against per-sample shadow rays on a field with structure (Gaussian blobs),
/// lit from an oblique light: the error the precomputation costs, stated and bounded.
#[test]
fn the_light_atlas_is_close_to_per_sample_shadow_rays() {
    let n = 32u32;
    let centres = [Vec3::new(0.3, 0.4, 0.5), Vec3::new(0.65, 0.6, 0.45), Vec3::new(0.5, 0.3, 0.7)];
    let d: Vec<f32> = (0..n * n * n)
        .map(|i| {
            let p = (Vec3::new((i % n) as f32, ((i / n) % n) as f32, (i / (n * n)) as f32) + 0.5) / n as f32;
            centres.iter().map(|c| (-(p - *c).length_squared() / 0.02).exp()).sum::<f32>()
        })
        .collect();
    let voxel = 1.0 / n as f32;
    let vol =
        vrt::Volume::new("blobs", [n, n, n], vrt::VoxelData::F32(d), Vec3::splat(-0.5 + 0.5 * voxel), glam::Mat3::from_diagonal(Vec3::splat(voxel)), "test");
    let mut s = analytic_scene(32);
    s.settings.ambient = 0.2;
    s.add_volume(vol, Mat4::from_scale(Vec3::splat(2.0)), vrt::TransferFunction::grey(0.1, 0.9, 0.5));
    s.volume_instances[0].display.shadows = true;
    s.lights.push(Light::Directional { direction: Vec3::new(-0.5, -0.6, -0.6).normalize(), color: [1.0; 3], intensity: 1.0 });
    let rays = render_color(renderer_with(ShadowMode::Rays), &s);
    let grid = render_color(renderer_with(ShadowMode::LightVolume), &s);
    let mut off = s.clone();
    off.volume_instances[0].display.shadows = false;
    let unshadowed = render_color(renderer_with(ShadowMode::LightVolume), &off);
    let shadow_effect = rays.iter().zip(&unshadowed).map(|(a, b)| (a[0] - b[0]).abs()).sum::<f32>() / rays.len() as f32;
    let mut errs: Vec<f32> = rays.iter().zip(&grid).map(|(a, b)| (0..3).map(|k| (a[k] - b[k]).abs()).fold(0.0, f32::max)).collect();
    let mean = errs.iter().sum::<f32>() / errs.len() as f32;
    errs.sort_by(f32::total_cmp);
    let p99 = errs[errs.len() * 99 / 100];
    eprintln!("light atlas vs shadow rays: mean {:.2}/255, p99 {:.2}/255, max {:.2}/255", mean * 255.0, p99 * 255.0, errs[errs.len() - 1] * 255.0);
    eprintln!("shadowing changes the image by {:.2}/255 on average", shadow_effect * 255.0);
    assert!(rays.iter().filter(|c| c[3] > 0.05).count() > 100, "the blobs are visible");
    assert!(shadow_effect > 10.0 * mean, "the shadows are too faint for the comparison to mean anything");
    assert!(
        mean * 255.0 < 1.0 && p99 * 255.0 < 4.0,
        "light atlas off the shadow rays: mean {:.2}/255 (allowed 1), p99 {:.2}/255 (allowed 4)",
        mean * 255.0,
        p99 * 255.0
    );
}
