//! Pre-integrated transfer functions (`RenderSettings::preintegrate`, docs/rendering-model.md) on the GPU (lavapipe in CI), against the emission-absorption integral
//! computed on the CPU in f64 by fine quadrature of the same model: the texel field as the
//! sampler interpolates it, the LUT's piecewise-linear extinction and colour.

mod common;

use common::*;
use glam::{Mat4, Vec3};
use vrt::{Camera, ControlPoint, Light, Projection, Scene, TransferFunction, Volume, VoxelData};

/// Edge of the ramp volume in voxels.
const N: u32 = 32;
/// Image size of the ramp tests.
const PX: u32 = 32;
/// One 8-bit level.
const LEVEL: f32 = 1.0 / 255.0;

/// An N^3 ramp over [-0.5, 0.5]^3 whose value falls by 8 per voxel along z, from 248 at z = 0 to
/// 0 at z = N - 1: a camera on +z sees it rise along its rays. Linear along every ray (trilinear
/// filtering reproduces a linear field) except the clamped half voxel at each z face. f32 data,
/// so it lives in the R16Float atlas: lavapipe filters R8Unorm textures to 8-bit results (the
/// value between two voxels moves in whole levels), which would be tested instead of the march.
fn ramp_volume() -> Volume {
    let mut d = Vec::with_capacity((N * N * N) as usize);
    for z in 0..N {
        for _ in 0..N * N {
            d.push(((N - 1 - z) * 8) as f32);
        }
    }
    let voxel = 1.0 / N as f32;
    Volume::new("ramp", [N, N, N], VoxelData::F32(d), Vec3::splat(-0.5 + 0.5 * voxel), glam::Mat3::from_diagonal(Vec3::splat(voxel)), "test")
}

/// The value of the ramp at unit position uz along z, as the sampler interpolates it: between
/// the voxels' values as the atlas stores them (normalised, rounded to f16).
fn ramp_value(uz: f64) -> f64 {
    use vrt::precision::{atlas_value_range, f16_to_f32, f32_to_f16};
    static TEXELS: std::sync::OnceLock<(Vec<f64>, f64, f64)> = std::sync::OnceLock::new();
    let (texels, lo, range) = TEXELS.get_or_init(|| {
        let v = ramp_volume();
        let (lo, range) = atlas_value_range(&v);
        let t = (0..N).map(|z| f16_to_f32(f32_to_f16((v.value(0, 0, z) - lo) / range)) as f64).collect();
        (t, lo as f64, range as f64)
    });
    let zc = (uz * N as f64 - 0.5).clamp(0.0, (N - 1) as f64);
    let z0 = (zc.floor() as usize).min(N as usize - 2);
    let f = zc - z0 as f64;
    lo + range * (texels[z0] * (1.0 - f) + texels[z0 + 1] * f)
}

fn cp(value: f32, rgba: [f32; 4]) -> ControlPoint {
    ControlPoint::new(value, rgba)
}

/// Alpha rising from 0.05 to 0.6 across one voxel's change of value (200 to 208), held for one
/// voxel's change and falling back as steeply: blue haze around an orange shell. Its edges lie
/// more than two voxels from either face, where the field's clamped half voxel breaks its
/// linearity (pre-integration assumes the value linear over each step).
fn steep_tf() -> TransferFunction {
    TransferFunction::new(vec![
        cp(0.0, [0.2, 0.4, 1.0, 0.05]),
        cp(200.0, [0.2, 0.4, 1.0, 0.05]),
        cp(208.0, [1.0, 0.5, 0.1, 0.6]),
        cp(216.0, [1.0, 0.5, 0.1, 0.6]),
        cp(224.0, [0.2, 0.4, 1.0, 0.05]),
        cp(255.0, [0.2, 0.4, 1.0, 0.05]),
    ])
}

/// Alpha and colour linear in the value from 24 to 208, constant outside: steps leave the
/// domain at both ends (the clamped parts are exact), and the field's clamped half voxel at
/// either face (below 8, above 240) lies more than two voxels from where the function varies.
fn linear_tf() -> TransferFunction {
    TransferFunction::new(vec![cp(24.0, [0.0, 0.0, 1.0, 0.0]), cp(208.0, [1.0, 1.0, 0.0, 0.5])])
}

/// An orthographic view of the unit box from a tilted direction: rays enter through the top and
/// the sides and cross the ramp at different lengths and grid phases.
fn ramp_scene(tf: TransferFunction, step: f32, preint: bool) -> Scene {
    let mut s = analytic_scene(PX);
    s.add_volume(ramp_volume(), Mat4::IDENTITY, tf);
    s.camera = Camera { eye: Vec3::new(1.3, 0.9, 5.0), target: Vec3::ZERO, up: Vec3::Y, projection: Projection::Orthographic { height: 1.3 } };
    s.settings.step_size = step;
    s.settings.preintegrate = preint;
    // A fixed step grid: the adaptive step has its own test below.
    s.settings.adaptive_step = 0.0;
    s
}

/// Entry and exit t of the ray (o, d) through the box [-0.5, 0.5]^3 (None: a miss).
fn box_span(o: Vec3, d: Vec3) -> Option<(f64, f64)> {
    let (mut t0, mut t1) = (0.0f64, f64::INFINITY);
    for a in 0..3 {
        let (o, d) = (o[a] as f64, d[a] as f64);
        if d.abs() < 1e-12 {
            if !(-0.5..=0.5).contains(&o) {
                return None;
            }
            continue;
        }
        let (mut a0, mut a1) = ((-0.5 - o) / d, (0.5 - o) / d);
        if a0 > a1 {
            std::mem::swap(&mut a0, &mut a1);
        }
        t0 = t0.max(a0);
        t1 = t1.min(a1);
    }
    (t1 > t0).then_some((t0, t1))
}

/// The emission-absorption integral (premultiplied RGBA) of every pixel of `s` (one volume, the
/// identity transform, an 8-bit volume whose value along a ray is `value(unit position)`), in f64
/// with `steps` midpoint pieces per ray: colour and extinction from the LUT the GPU uses
/// (interpolated linearly between its entries, extinction per voxel).
fn reference_image(s: &Scene, value: impl Fn(Vec3) -> f64, steps: usize) -> Vec<[f64; 4]> {
    let lut = vrt::gpu::scene_gpu::lut_entries(&s.volume_instances[0].transfer);
    let (lo, hi) = s.volume_instances[0].transfer.domain();
    let n = lut.len();
    let voxels_per_world = s.volumes[0].dims[0] as f64;
    let lookup = |v: f64| -> ([f64; 3], f64) {
        let x = ((v - lo as f64) / (hi - lo) as f64).clamp(0.0, 1.0) * (n - 1) as f64;
        let i = (x.floor() as usize).min(n - 2);
        let f = x - i as f64;
        let m = |k: usize| lut[i][k] as f64 * (1.0 - f) + lut[i + 1][k] as f64 * f;
        ([m(0), m(1), m(2)], m(3) * voxels_per_world)
    };
    let (w, h) = (s.settings.width, s.settings.height);
    let basis = s.camera.basis(w as f32 / h as f32);
    let mut out = Vec::with_capacity((w * h) as usize);
    for y in 0..h {
        for x in 0..w {
            let (o, d) = basis.ray(x as f32, y as f32, w, h);
            let mut acc = [0.0f64; 4];
            if let Some((t0, t1)) = box_span(o, d) {
                let dt = (t1 - t0) / steps as f64 * d.length() as f64;
                let mut trans = 1.0f64;
                for k in 0..steps {
                    let t = t0 + (t1 - t0) * (k as f64 + 0.5) / steps as f64;
                    let p = o + d * t as f32;
                    let (rgb, sigma) = lookup(value(p + Vec3::splat(0.5)));
                    let a = 1.0 - (-sigma * dt).exp();
                    for c in 0..3 {
                        acc[c] += trans * a * rgb[c];
                    }
                    trans *= 1.0 - a;
                }
                acc[3] = 1.0 - trans;
            }
            out.push(acc);
        }
    }
    out
}

/// Largest difference over pixels and channels, and its mean.
fn errors(img: &[[f32; 4]], reference: &[[f64; 4]]) -> (f64, f64) {
    let mut worst = 0.0f64;
    let mut sum = 0.0f64;
    for (a, b) in img.iter().zip(reference) {
        for k in 0..4 {
            let e = (a[k] as f64 - b[k]).abs();
            worst = worst.max(e);
            sum += e;
        }
    }
    (worst, sum / (4 * img.len()) as f64)
}

fn ramp_errors(tf: &TransferFunction, step: f32, preint: bool) -> (f64, f64) {
    let s = ramp_scene(tf.clone(), step, preint);
    let reference = reference_image(&s, |u| ramp_value(u.z as f64), 20_000);
    let covered = reference.iter().filter(|c| c[3] > 0.0).count();
    assert!(covered > (PX * PX) as usize / 2, "the box should cover most pixels, covered {covered}");
    let img = render_color(shared_renderer(), &s);
    errors(&img, &reference)
}

#[test]
fn steep_transfer_function_matches_the_exact_integral_at_long_steps() {
    let tf = steep_tf();
    for step in [0.5f32, 1.0, 2.0] {
        let (worst, mean) = ramp_errors(&tf, step, true);
        eprintln!("steep TF, pre-integrated, step {step}: max error {worst:.5} ({:.2} levels), mean {mean:.6}", worst / LEVEL as f64);
        assert!(worst < LEVEL as f64, "step {step}: max error {worst} >= 1/255");
    }
    // The midpoint rule misses the one-voxel rise at step 2 (so the comparison above can fail).
    let (worst, mean) = ramp_errors(&tf, 2.0, false);
    eprintln!("steep TF, midpoint, step 2: max error {worst:.5} ({:.2} levels), mean {mean:.6}", worst / LEVEL as f64);
    assert!(worst > 3.0 * LEVEL as f64, "the midpoint rule at step 2 should be off by more than 3/255, was {worst}");
}

#[test]
fn linear_ramp_matches_the_exact_integral() {
    let tf = linear_tf();
    for step in [0.5f32, 1.0, 2.0] {
        let (worst, mean) = ramp_errors(&tf, step, true);
        eprintln!("linear TF, pre-integrated, step {step}: max error {worst:.5} ({:.2} levels), mean {mean:.6}", worst / LEVEL as f64);
        assert!(worst < LEVEL as f64, "step {step}: max error {worst} >= 1/255");
    }
}

/// Largest difference of the pre-integrated image of a constant box (tilted orthographic rays)
/// from exp(-sigma L) (alpha) and its constant colour times 1 - exp(-sigma L), with `display`.
fn constant_box_error(step: f32, display: vrt::VolumeDisplay) -> f64 {
    let alpha = 0.2f32;
    let mut s = analytic_scene(24);
    let k = s.add_volume(constant_volume(8, 1.0), Mat4::IDENTITY, constant_tf(alpha, [0.3, 0.6, 0.9]));
    s.volume_instances[k].display = display;
    s.camera = Camera { eye: Vec3::new(1.3, 0.9, 5.0), target: Vec3::ZERO, up: Vec3::Y, projection: Projection::Orthographic { height: 1.7 } };
    s.settings.step_size = step;
    s.settings.preintegrate = true;
    let img = render_color(shared_renderer(), &s);
    let basis = s.camera.basis(1.0);
    let sigma = -(1.0 - alpha as f64).ln() * 8.0;
    let mut worst = 0.0f64;
    for y in 0..24 {
        for x in 0..24 {
            let (o, d) = basis.ray(x as f32, y as f32, 24, 24);
            let l = box_span(o, d).map_or(0.0, |(a, b)| (b - a) * d.length() as f64);
            let t = (-sigma * l).exp();
            let c = img[(y * 24 + x) as usize];
            let expect = [0.3 * (1.0 - t), 0.6 * (1.0 - t), 0.9 * (1.0 - t), 1.0 - t];
            for k in 0..4 {
                worst = worst.max((c[k] as f64 - expect[k]).abs());
            }
        }
    }
    worst
}

#[test]
fn constant_box_is_unchanged() {
    for step in [0.37f32, 1.0, 2.0] {
        let worst = constant_box_error(step, Default::default());
        eprintln!("constant box, pre-integrated, step {step}: max error {worst:.6}");
        assert!(worst < 1e-3, "step {step}: max error {worst} >= 1e-3");
    }
    // The isosurface march (march_one_iso) with a level the constant field never crosses.
    let mut iso = vrt::VolumeDisplay::isosurfaces(&[5.0]);
    iso.dvr = true;
    let worst = constant_box_error(2.0, iso);
    eprintln!("constant box, isosurface march, pre-integrated, step 2: max error {worst:.6}");
    assert!(worst < 1e-3, "isosurface march: max error {worst} >= 1e-3");
}

#[test]
fn overlaps_and_shadow_rays_keep_their_closed_forms() {
    let r = shared_renderer();
    // Two overlapping constant boxes (the overlap loop): extinctions add, colours mix by them.
    let (mut s, acc) = overlapping_boxes();
    s.settings.preintegrate = true;
    s.settings.step_size = 2.0;
    let c = render_color(r, &s)[8 * 16 + 8];
    for k in 0..4 {
        assert!((c[k] - acc[k]).abs() < 1e-3, "overlap, channel {k}: {} vs {}", c[k], acc[k]);
    }
    // A box between a quad and the light (and the camera): the quad is lit by exp(-sigma L)
    // through the shadow ray's march (interval_optical_depth) and seen through exp(-sigma L).
    let n = 32u32;
    let mut s = analytic_scene(n);
    s.settings.preintegrate = true;
    s.settings.step_size = 2.0;
    s.settings.shadows = true;
    s.settings.ambient = 0.0;
    let alpha = 0.15f32;
    s.add_volume(constant_volume(8, 1.0), Mat4::from_translation(Vec3::new(0.0, 0.0, 1.0)), constant_tf(alpha, [0.0; 3]));
    s.add_mesh(quad(flat([1.0, 1.0, 1.0], 1.0)), Mat4::IDENTITY);
    s.lights.push(Light::Directional { direction: Vec3::new(0.0, 0.0, -1.0), color: [1.0; 3], intensity: 1.0 });
    let t = (-(-(1.0 - alpha).ln() * 8.0)).exp();
    let centre = (n / 2 * n + n / 2) as usize;
    let img = render_color(r, &s);
    assert!((img[centre][0] - t * t).abs() < 1e-3, "shadowed through the box: {} vs exp(-2 sigma L) = {}", img[centre][0], t * t);
}

/// Four Gaussian blobs of different widths on a 48^3 f32 grid (values up to about 1).
fn blobs() -> Volume {
    let centres = [(0.3f32, 0.35, 0.4, 0.12), (0.65, 0.6, 0.5, 0.09), (0.5, 0.3, 0.7, 0.06), (0.4, 0.7, 0.3, 0.15)];
    field("blobs", 48, |x, y, z| {
        let p = (Vec3::new(x as f32, y as f32, z as f32) + 0.5) / 48.0;
        centres.iter().map(|&(cx, cy, cz, r)| (-(p - Vec3::new(cx, cy, cz)).length_squared() / (2.0 * r * r)).exp()).sum()
    })
}

/// A smooth transfer function (opacity rising over most of the blobs' range) and a sharp one
/// (opacity 0 to 0.6 over 0.04 of it: a surface-like threshold, as used for cryo-EM maps).
fn blob_tf(sharp: bool) -> TransferFunction {
    if sharp {
        TransferFunction::new(vec![cp(0.48, [0.2, 0.3, 0.8, 0.0]), cp(0.52, [1.0, 0.8, 0.5, 0.6]), cp(1.2, [1.0, 1.0, 1.0, 0.6])])
    } else {
        TransferFunction::new(vec![
            cp(0.15, [0.2, 0.3, 0.8, 0.0]),
            cp(0.4, [0.9, 0.6, 0.3, 0.15]),
            cp(0.7, [1.0, 0.85, 0.6, 0.5]),
            cp(1.2, [1.0, 1.0, 1.0, 0.8]),
        ])
    }
}

fn blob_scene(sharp: bool, step: f32, preint: bool, adaptive: bool) -> Scene {
    let mut s = analytic_scene(64);
    s.add_volume(blobs(), Mat4::IDENTITY, blob_tf(sharp));
    s.camera = Camera::look_at(Vec3::new(0.9, 0.7, 1.6), Vec3::ZERO, Vec3::Y, 45.0);
    s.settings.step_size = step;
    s.settings.preintegrate = preint;
    s.settings.adaptive_step = if adaptive { vrt::settings::DEFAULT_ADAPTIVE_STEP } else { 0.0 };
    s
}

/// Differences of the image at `step` from `reference`: (largest, 99th percentile over pixels
/// of the largest over premultiplied RGBA channels, mean over pixels and channels).
fn blob_errors(sharp: bool, step: f32, preint: bool, adaptive: bool, reference: &[[f64; 4]]) -> (f64, f64, f64) {
    let (img, samples) = render_color_and_samples(shared_renderer(), &blob_scene(sharp, step, preint, adaptive));
    let (worst, mean) = errors(&img, reference);
    let mut per_pixel: Vec<f64> = img.iter().zip(reference).map(|(a, b)| (0..4).map(|k| (a[k] as f64 - b[k]).abs()).fold(0.0, f64::max)).collect();
    per_pixel.sort_by(f64::total_cmp);
    let p99 = per_pixel[per_pixel.len() * 99 / 100];
    eprintln!(
        "blobs, {} TF, step {step}, preint {preint}, adaptive {adaptive}: max {worst:.5} ({:.2} levels), p99 {p99:.5} ({:.2} levels), mean {mean:.6}, {samples} samples",
        if sharp { "sharp" } else { "smooth" },
        worst / LEVEL as f64,
        p99 / LEVEL as f64
    );
    (worst, p99, mean)
}

/// The midpoint rule at step 0.05 (converged to well below a level here).
fn blob_reference(sharp: bool) -> Vec<[f64; 4]> {
    render_color(shared_renderer(), &blob_scene(sharp, 0.05, false, false)).iter().map(|c| c.map(|x| x as f64)).collect()
}

#[test]
fn blobs_with_a_sharp_transfer_function_at_step_2_stay_closer_to_the_fine_image() {
    // A smooth field (not linear along a step) with a sharp transfer function: what
    // pre-integration is for. The largest error is not compared: it sits on silhouettes where a
    // blob's peak grazes the threshold between two step ends, which either rule can miss (the
    // field is sampled at step 2 either way).
    let reference = blob_reference(true);
    let (_, pre_p99, pre_mean) = blob_errors(true, 2.0, true, false, &reference);
    let (_, mid_p99, mid_mean) = blob_errors(true, 2.0, false, false, &reference);
    let (_, ad_p99, ad_mean) = blob_errors(true, 2.0, true, true, &reference);
    let (_, mid_ad_p99, mid_ad_mean) = blob_errors(true, 2.0, false, true, &reference);
    assert!(pre_mean < 0.5 * mid_mean, "pre-integration at step 2 should halve the mean error: {pre_mean} vs midpoint {mid_mean}");
    assert!(pre_p99 < 0.5 * mid_p99, "and the 99th percentile: {pre_p99} vs {mid_p99}");
    assert!(ad_mean < 0.5 * mid_ad_mean && ad_p99 < 0.5 * mid_ad_p99, "adaptive step: {ad_p99}/{ad_mean} vs midpoint {mid_ad_p99}/{mid_ad_mean}");
}

#[test]
fn blobs_with_a_smooth_transfer_function_at_step_2_are_no_better_than_the_midpoint_rule() {
    // A smooth field with a smooth transfer function: the error is the field's curvature over a
    // step, which pre-integration (the value linear between the step's two ends, like the
    // trapezoid rule) does not remove; its mean error is about the midpoint rule's, up to twice
    // it (the trapezoid rule's error is twice the midpoint rule's).
    let reference = blob_reference(false);
    let (pre_max, _, pre_mean) = blob_errors(false, 2.0, true, false, &reference);
    let (mid_max, _, mid_mean) = blob_errors(false, 2.0, false, false, &reference);
    let (pre1_max, _, pre1_mean) = blob_errors(false, 1.0, true, false, &reference);
    assert!(pre_mean < 2.5 * mid_mean && pre_max < 1.2 * mid_max, "pre-integrated {pre_max}/{pre_mean} vs midpoint {mid_max}/{mid_mean}");
    assert!(pre1_mean < 0.5 * pre_mean && pre1_max < 0.5 * pre_max, "halving the step should cut the error: {pre1_max}/{pre1_mean}");
}

#[test]
fn transfer_and_step_edits_rebuild_the_tables() {
    let r = shared_renderer();
    let g = gpu();
    let s = ramp_scene(linear_tf(), 1.0, true);
    let mut p = r.prepare(&s).expect("prepare");
    assert!(p.preint_ready(), "the scene asked for pre-integration: {:?}", p.preint_unavailable());
    let mut t = r.create_target(PX, PX).expect("target");
    let first = r.render(&p, &mut t, &s.camera, &s.settings).expect("render");
    assert!(first.preintegrated && first.preint_built, "the first frame builds the tables");
    let again = r.render(&p, &mut t, &s.camera, &s.settings).expect("render");
    assert!(again.preintegrated && !again.preint_built, "an unchanged frame does not rebuild them");
    // A new transfer function (update) and a new step: the image is that of a fresh upload.
    let mut s2 = s;
    s2.volume_instances[0].transfer = steep_tf();
    s2.settings.step_size = 2.0;
    let up = r.update(&mut p, &s2).expect("update");
    assert!(!up.is_full(), "a transfer-function edit is rewritten in place: {up:?}");
    let fi = r.render(&p, &mut t, &s2.camera, &s2.settings).expect("render");
    assert!(fi.preint_built, "the edit rebuilds the tables");
    let edited = t.read_color(&g.device, &g.queue).expect("read");
    let fresh = render_color(r, &s2);
    let worst = edited.iter().zip(&fresh).flat_map(|(a, b)| (0..4).map(move |k| (a[k] - b[k]).abs())).fold(0.0f32, f32::max);
    assert!(worst < 1e-5, "edited and freshly prepared images differ by {worst}");
    // Turning pre-integration on for a scene prepared without it prepares it again.
    s2.settings.preintegrate = false;
    let mut p_off = r.prepare(&s2).expect("prepare");
    assert!(!p_off.preint_ready() && !p_off.needs_prepare(&s2));
    s2.settings.preintegrate = true;
    assert!(p_off.needs_prepare(&s2), "turning pre-integration on needs the tables");
    assert!(r.update(&mut p_off, &s2).expect("update").is_full());
    assert!(p_off.preint_ready());
}

#[test]
fn too_many_transfer_functions_fall_back_to_the_midpoint_rule() {
    // More distinct LUTs than tables fit (MAX_TABLES): a clear reason, and frames keep the
    // midpoint rule (the same image as with pre-integration off), no error.
    let r = shared_renderer();
    let count = vrt::gpu::passes::preintegration::MAX_TABLES + 1;
    let mut s = analytic_scene(16);
    let v = s.add_volume(constant_volume(4, 1.0), Mat4::IDENTITY, constant_tf(0.1, [1.0, 1.0, 1.0]));
    let volume = s.volume_instances[v].volume;
    s.volume_instances.clear();
    for k in 0..count {
        let x = (k % 16) as f32 * 0.2 - 1.5;
        let y = (k / 16) as f32 * 0.2 - 1.0;
        let transform = Mat4::from_translation(Vec3::new(x, y, 0.0)) * scale(0.15);
        s.volume_instances.push(vrt::VolumeInstance {
            volume,
            transform,
            transfer: constant_tf(0.1 + 0.5 * k as f32 / count as f32, [1.0, 0.5, 0.2]),
            visible: true,
            display: Default::default(),
        });
    }
    s.settings.preintegrate = true;
    let p = r.prepare(&s).expect("prepare");
    let why = p.preint_unavailable().expect("too many LUTs for the tables");
    assert!(why.contains("pre-integration tables"), "{why}");
    let mut t = r.create_target(16, 16).expect("target");
    let fi = r.render(&p, &mut t, &s.camera, &s.settings).expect("render");
    assert!(!fi.preintegrated);
    let with = t.read_color(&gpu().device, &gpu().queue).expect("read");
    let mut off = s.clone();
    off.settings.preintegrate = false;
    let without = render_color(r, &off);
    assert_eq!(with, without, "the fallback is the midpoint rule");
}
