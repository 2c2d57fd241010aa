//! Ambient occlusion: analytic expectations for volume AO (read back from the precomputed AO
//! volume) and surface AO, convergence of progressive AO, and agreement of the strategies.

mod common;

use common::*;
use glam::{Mat4, Vec3};
use vrt::{AoMode, ControlPoint, Scene, TransferFunction, Volume};

const N: u32 = 24;

/// Opaque (alpha 0.99 per voxel) where the value passes 0.5, transparent below.
fn step_tf() -> TransferFunction {
    TransferFunction::new(vec![
        ControlPoint { value: 0.0, rgba: [1.0, 1.0, 1.0, 0.0], albedo: None },
        ControlPoint { value: 0.45, rgba: [1.0, 1.0, 1.0, 0.0], albedo: None },
        ControlPoint { value: 0.55, rgba: [1.0, 1.0, 1.0, 0.99], albedo: None },
        ControlPoint { value: 1.0, rgba: [1.0, 1.0, 1.0, 0.99], albedo: None },
    ])
}

fn volume_from(f: impl Fn(u32, u32, u32) -> f32) -> Volume {
    field("ao", N, f)
}

fn ao_scene(v: Volume) -> Scene {
    let mut s = analytic_scene(8);
    s.settings.ao.enabled = true;
    s.settings.ao.directions = 128;
    s.settings.ao.steps = 16;
    s.settings.ao.radius_voxels = 5.0;
    s.add_volume(v, scale(2.0), step_tf());
    s
}

/// Occlusion volume of instance 0 after one frame (which builds it).
fn occlusion(s: &Scene) -> Vec<f32> {
    let g = gpu();
    let r = renderer();
    let p = r.prepare(s).unwrap();
    let mut t = r.create_target(8, 8).unwrap();
    r.render(&p, &mut t, &s.camera, &s.settings).unwrap();
    let _ = g;
    r.read_ao_volume(&p, 0).unwrap()
}

fn at(v: &[f32], x: u32, y: u32, z: u32) -> f32 {
    v[(x + N * (y + N * z)) as usize]
}

#[test]
fn unoccluded_sample_has_ao_exactly_one() {
    // A dense block in one corner; the opposite corner is farther than the AO radius from it.
    let s = ao_scene(volume_from(|x, y, z| if x < 6 && y < 6 && z < 6 { 1.0 } else { 0.0 }));
    let occ = occlusion(&s);
    assert_eq!(at(&occ, 20, 20, 20), 0.0, "far from any density the occlusion must be exactly 0 (AO = 1)");
    assert!(at(&occ, 7, 3, 3) > 0.05, "next to the block there is occlusion");
}

#[test]
fn deep_inside_an_opaque_ball_is_fully_occluded() {
    let c = N as f32 / 2.0;
    let s = ao_scene(volume_from(|x, y, z| {
        let p = Vec3::new(x as f32 + 0.5, y as f32 + 0.5, z as f32 + 0.5) - Vec3::splat(c);
        if p.length() < 10.0 {
            1.0
        } else {
            0.0
        }
    }));
    let occ = occlusion(&s);
    let o = at(&occ, N / 2, N / 2, N / 2);
    assert!(o > 0.97, "occlusion at the centre of an opaque ball {o} should be close to 1");
}

#[test]
fn point_on_an_opaque_half_space_is_half_occluded() {
    // Value 1 below the plane z = N/2, 0.5 on it, 0 above; the transfer function is transparent
    // up to 0.5 and opaque just past it, so the voxel centre on the plane bounds an opaque
    // half-space and is itself transparent.
    let mut s = ao_scene(volume_from(|_, _, z| match z.cmp(&(N / 2)) {
        std::cmp::Ordering::Less => 1.0,
        std::cmp::Ordering::Equal => 0.5,
        std::cmp::Ordering::Greater => 0.0,
    }));
    s.volume_instances[0].transfer = TransferFunction::new(vec![
        ControlPoint { value: 0.0, rgba: [1.0, 1.0, 1.0, 0.0], albedo: None },
        ControlPoint { value: 0.5, rgba: [1.0, 1.0, 1.0, 0.0], albedo: None },
        ControlPoint { value: 0.52, rgba: [1.0, 1.0, 1.0, 0.99], albedo: None },
        ControlPoint { value: 1.0, rgba: [1.0, 1.0, 1.0, 0.99], albedo: None },
    ]);
    let occ = occlusion(&s);
    let on = at(&occ, N / 2, N / 2, N / 2);
    // 128 spherical-Fibonacci directions split the sphere into halves to about 1/128; grazing
    // downward rays that reach too little density, the LUT's linear ramp and 8-bit storage
    // take off a few hundredths more: tolerance 0.05.
    assert!((on - 0.5).abs() < 0.05, "occlusion on the plane {on} should be 0.5 +- 0.05");
    assert!(at(&occ, N / 2, N / 2, N / 2 + 3) < on, "above the plane is less occluded");
}

#[test]
fn translucent_occluder_occludes_by_its_opacity() {
    let r = renderer();
    let a = 0.4f32;
    let mut s = analytic_scene(16);
    s.settings.ao.enabled = true;
    s.settings.ao.directions = 64;
    s.settings.ao.surface_radius = 10.0;
    // White receiver at z = 0; a large black translucent occluder just above it, between it and
    // the camera: every AO ray from the receiver crosses the occluder.
    s.add_mesh(quad(flat([1.0, 1.0, 1.0], 1.0)), Mat4::IDENTITY);
    s.add_mesh(quad(flat([0.0, 0.0, 0.0], a)), Mat4::from_translation(Vec3::new(0.0, 0.0, 0.05)) * scale(20.0));
    let with = render_color(&r, &s)[8 * 16 + 8];
    s.settings.ao.enabled = false;
    let without = render_color(&r, &s)[8 * 16 + 8];
    // Seen through the occluder both carry (1 - a); AO multiplies the receiver by (1 - a).
    let ratio = with[0] / without[0];
    assert!((without[0] - (1.0 - a)).abs() < 1e-4, "without AO: {}", without[0]);
    assert!((ratio - (1.0 - a)).abs() < 0.01, "AO factor {ratio}, expected 1 - a = {}", 1.0 - a);
}

#[test]
fn unoccluded_surface_has_ao_exactly_one() {
    let r = renderer();
    let mut s = analytic_scene(16);
    s.add_mesh(quad(flat([0.7, 0.6, 0.5], 1.0)), Mat4::IDENTITY);
    s.settings.ao.enabled = true;
    let with = render_color(&r, &s);
    s.settings.ao.enabled = false;
    let without = render_color(&r, &s);
    assert_eq!(with, without, "nothing above a lone quad: AO must change nothing");
}

fn bucky_ao_scene() -> Scene {
    let mut s = vrt::default_scene::thesis_scene(32, 0, 1);
    s.settings.width = 40;
    s.settings.height = 30;
    s.settings.ao.enabled = true;
    s.settings.ao.steps = 6;
    s.settings.ao.radius_voxels = 3.0;
    s
}

fn render_mode(s: &Scene, mode: AoMode, frames: u32) -> Vec<[f32; 4]> {
    let g = gpu();
    let mut r = renderer();
    r.ao_mode = mode;
    let p = r.prepare(s).unwrap();
    let mut t = r.create_target(s.settings.width, s.settings.height).unwrap();
    for _ in 0..frames {
        r.render(&p, &mut t, &s.camera, &s.settings).unwrap();
    }
    t.read_color(&g.device, &g.queue).unwrap()
}

fn mean_abs(a: &[[f32; 4]], b: &[[f32; 4]]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (0..3).map(|k| (x[k] - y[k]).abs() as f64).sum::<f64>() / 3.0).sum::<f64>() / a.len() as f64
}

#[test]
fn progressive_ao_converges_as_one_over_sqrt_n() {
    let s = bucky_ao_scene();
    // High-sample reference: 64 frames x 16 random directions (1024 per sample, error about 1/6
    // of the 32-frame single-direction estimate). A 1024-direction `Full` frame was not used:
    // on lavapipe it drifts from the 64/256-direction results (see the closing notes).
    let reference = render_mode(&s, AoMode::Progressive { directions_per_frame: 16 }, 64);
    let errs: Vec<f64> = [2u32, 8, 32].iter().map(|&n| mean_abs(&render_mode(&s, AoMode::Progressive { directions_per_frame: 1 }, n), &reference)).collect();
    eprintln!("progressive AO mean error at 2, 8, 32 frames: {errs:?}");
    assert!(errs[0] > 1e-4, "the one-direction estimate should be noisy");
    // Ideal 1/sqrt(n): a factor 2 per 4x frames; accept 1.6 to 2.6 (noise of the estimate).
    for w in errs.windows(2) {
        let ratio = w[0] / w[1];
        assert!((1.6..2.6).contains(&ratio), "error ratio per 4x frames {ratio:.2}, expected about 2 ({errs:?})");
    }
}

#[test]
fn precomputed_and_progressive_agree() {
    let mut s = bucky_ao_scene();
    s.settings.ao.directions = 64;
    let pre = render_mode(&s, AoMode::Precomputed, 1);
    let full = render_mode(&s, AoMode::Full, 1);
    let prog = render_mode(&s, AoMode::Progressive { directions_per_frame: 4 }, 64);
    let d_full = mean_abs(&pre, &full);
    let d_prog = mean_abs(&pre, &prog);
    let noao = {
        let mut s2 = s.clone();
        s2.settings.ao.enabled = false;
        render_mode(&s2, AoMode::Full, 1)
    };
    let effect = mean_abs(&full, &noao);
    eprintln!("precomputed vs full {d_full:.4}, vs progressive {d_prog:.4}; AO effect {effect:.4}");
    assert!(effect > 0.005, "AO must visibly change the image (mean {effect})");
    assert!(d_full < 0.2 * effect && d_prog < 0.25 * effect, "strategies disagree: {d_full:.4} / {d_prog:.4} against an AO effect of {effect:.4}");
}

/// A surface seen through a translucent layer gets fewer AO directions (in proportion to the
/// light that still reaches the eye from it, at least 4), so its coarser AO costs the pixel about
/// what the first layer's direction count does: the pixel error (the layer's weight times the AO
/// difference from the full-direction AO of the same surface seen directly) stays within 0.03.
#[test]
fn surface_ao_behind_a_translucent_layer_agrees_with_direct_ao() {
    let r = renderer();
    let n = 32u32;
    let mut s = analytic_scene(n);
    s.settings.ao.enabled = true;
    s.settings.ao.directions = 16;
    s.settings.ao.surface_radius = 0.5;
    // White floor at z = 0 with an opaque wall standing on it in the x = 0 plane (edge-on to the
    // camera, between two pixel columns): floor points next to the wall are occluded.
    s.add_mesh(quad(flat([1.0, 1.0, 1.0], 1.0)), Mat4::IDENTITY);
    s.add_mesh(quad(flat([0.0, 0.0, 0.0], 1.0)), Mat4::from_rotation_y(std::f32::consts::FRAC_PI_2));
    let ratios = |s: &mut vrt::Scene| {
        s.settings.ao.enabled = true;
        let with = render_color(&r, s);
        s.settings.ao.enabled = false;
        let without = render_color(&r, s);
        let px = |x: u32| ((n / 2) * n + x) as usize;
        [px(n / 2), px(n / 2 + 1), px(n / 2 + 6)].map(|i| with[i][0] / without[i][0])
    };
    let direct = ratios(&mut s);
    // A black sheet of opacity 0.9 above the floor, beyond the AO radius: the floor is now the
    // second layer, weighted 0.1, and gets max(4, 16 * 0.1) directions.
    s.add_mesh(quad(flat([0.0, 0.0, 0.0], 0.9)), Mat4::from_translation(Vec3::new(0.0, 0.0, 0.6)) * scale(3.0));
    let through = ratios(&mut s);
    assert!(direct[0] < 0.85, "the wall should occlude the floor next to it: AO {direct:?}");
    assert!(direct[2] > direct[0], "farther from the wall is less occluded: {direct:?}");
    for k in 0..3 {
        assert!(through[k].is_finite() && 0.1 * (through[k] - direct[k]).abs() <= 0.03, "AO through the sheet {through:?} against direct {direct:?}");
    }
    assert!(through[0] < 0.85 && through[2] > 0.95, "seen through the sheet the wall still occludes: {through:?}");
}
