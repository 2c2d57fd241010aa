//! The path tracer's single-scattering albedo per transfer-function point
//! (`ControlPoint::albedo`) against closed forms, on the pipeline variant of
//! `tests/path_trace.rs` (a volume and a tiny far-off mesh, dense storage, no isosurfaces), so
//! that llvmpipe's shader cache from that binary serves this one too.

mod common;

use common::path::*;
use common::*;
use glam::{Mat4, Vec3};
use vrt::{ControlPoint, Light, TransferFunction};

/// Two points of one colour and opacity at values 0 and 2 (as `constant_tf`), with the albedos
/// given.
fn tf_with_albedo(lo: f32, hi: f32, alpha: f32, albedo: [Option<f32>; 2]) -> TransferFunction {
    let rgba = [1.0, 1.0, 1.0, alpha];
    TransferFunction::new(vec![ControlPoint { value: lo, rgba, albedo: albedo[0] }, ControlPoint { value: hi, rgba, albedo: albedo[1] }])
}

/// Albedo per transfer-function point:
/// - white furnace (background 1, 8 spp, up to 256 bounces): a box whose transfer function
///   gives albedo 1 at both its points renders 1 at every pixel (bound 1e-3) although the
///   volume's own albedo is 0 and the frame's 0.3; the same box without point albedos renders
///   its transmittance only (mean below 0.9), so the points' value is the one used; point
///   albedos of 0.5 updated in place (`Renderer::update`: the LUTs rewritten, no new upload)
///   draw the same picture as a fresh upload, bit for bit, between the two;
/// - single scattering (`max_bounces` 1) in an optically thin slab (sigma H = 0.3, extinction
///   uniform) under a 45-degree directional light, its field a step in x (value 0 for x < 0, 1
///   for x > 0, over 16 voxels: the trilinear ramp spans |x| < 0.25): the transfer function's
///   point at 0 gives albedo 0.3 and its point at 1 none, the volume's own albedo 0.8, so the
///   left region scatters 0.3 and the right 0.8 of the albedo-1 closed form
///   `sigma E p(45 deg) int_0^H exp(-sigma s) exp(-sigma (H - s) / cos 45) ds`. Per region (pixels
///   with |x| > 0.4, 32x32 pixels at 256 spp) the mean is within 5 standard errors of the
///   closed form and within 2%.
#[test]
fn per_point_albedo() {
    let r = shared_renderer();
    let furnace = |albedo: [Option<f32>; 2]| {
        let mut s = pt_scene(16);
        s.settings.background = [1.0; 4];
        s.settings.path.max_bounces = 256;
        s.settings.path.spp = 8;
        s.settings.path.samples_per_frame = 8;
        s.settings.path.albedo = 0.3;
        s.add_volume(constant_volume(8, 1.0), scale(2.0), tf_with_albedo(0.0, 2.0, 0.5, albedo));
        s.volume_instances[0].display.albedo = Some(0.0);
        s
    };
    let mean = |img: &[[f32; 4]]| img.iter().map(|p| p[0] as f64).sum::<f64>() / img.len() as f64;
    let mut s = furnace([Some(1.0), Some(1.0)]);
    let mut prepared = r.prepare(&s).expect("prepare");
    for (i, px) in render_prepared(r, &prepared, &s).iter().enumerate() {
        assert!((px[0] - 1.0).abs() < 1e-3, "point albedo 1: pixel {i} = {px:?}, not 1");
    }
    let plain = mean(&render_still(r, &furnace([None, None])));
    eprintln!("furnace without point albedos (the volume's 0): mean {plain:.4}");
    assert!(plain < 0.9, "the volume's albedo 0 should darken the box: mean {plain}");
    // Another point albedo, updated in place (the LUTs and the record rewritten, no new
    // upload), draws what a fresh upload draws, to the byte, and darker than albedo 1.
    for p in &mut s.volume_instances[0].transfer.points {
        p.albedo = Some(0.5);
    }
    let u = r.update(&mut prepared, &s).expect("update");
    assert!(u.writes.contains(&vrt::GpuWrite::Lut(0)) && !u.writes.contains(&vrt::GpuWrite::Full), "{:?}", u.writes);
    let updated = render_prepared(r, &prepared, &s);
    assert_eq!(updated, render_still(r, &s), "the updated albedo LUT draws otherwise than a fresh upload");
    let half = mean(&updated);
    eprintln!("furnace with point albedos 0.5 (updated in place): mean {half:.4}");
    assert!(half < 0.95 && half > plain, "albedo 0.5: mean {half} (albedo 0: {plain})");

    // The step slab.
    let (h, sigma, e) = (0.2f32, 1.5f32, 2.0f32);
    let (a_left, a_volume) = (0.3f64, 0.8f64);
    let mut s = pt_scene(32);
    let step = field("step", 16, |x, _, _| if x < 8 { 0.0 } else { 1.0 });
    s.add_volume(step, Mat4::from_scale(Vec3::new(8.0, 8.0, h)), constant_tf(0.0, [1.0; 3]));
    let reference = vrt::gpu::renderer::instance_reference_length(&s, 0);
    s.volume_instances[0].transfer = tf_with_albedo(0.0, 1.0, 1.0 - (-sigma * reference).exp(), [Some(a_left as f32), None]);
    s.volume_instances[0].display.albedo = Some(a_volume as f32);
    let c = std::f32::consts::FRAC_1_SQRT_2;
    s.lights = vec![Light::Directional { direction: Vec3::new(c, 0.0, c), color: [1.0; 3], intensity: e }];
    s.settings.path.max_bounces = 1;
    s.settings.path.spp = 256;
    s.settings.path.samples_per_frame = 64;
    let k = sigma * (1.0 - 1.0 / c);
    let integral = (-sigma * h / c).exp() * (1.0 - (-k * h).exp()) / k;
    let hg = 1.0 / (4.0 * std::f32::consts::PI);
    let unit = (sigma * e * hg * integral) as f64;
    let img = render_still(r, &s);
    // Pixel centres' x in world units (view 3 wide, column 0 at the left).
    let x_of = |i: usize| ((i % 32) as f32 + 0.5) / 32.0 * 3.0 - 1.5;
    for (name, albedo, side) in [("left (point albedo 0.3)", a_left, -1.0f32), ("right (volume albedo 0.8)", a_volume, 1.0)] {
        let px: Vec<f64> = (0..img.len()).filter(|&i| x_of(i) * side > 0.4).map(|i| img[i][0] as f64).collect();
        let (mean, se) = mean_se(&px);
        let want = albedo * unit;
        eprintln!("{name}: {mean:.5} +- {se:.5} over {} pixels vs {want:.5} ({:.2}%)", px.len(), (mean / want - 1.0) * 100.0);
        assert!(px.len() > 300, "{name}: {} pixels", px.len());
        assert!((mean - want).abs() < 5.0 * se && (mean / want - 1.0).abs() < 0.02, "{name}: {mean} +- {se} vs closed form {want}");
    }
    // A bad point albedo is refused naming the key and the point.
    let mut bad = s.clone();
    bad.volume_instances[0].transfer.points[1].albedo = Some(1.5);
    let err = r.prepare(&bad).err().expect("albedo 1.5 prepared").to_string();
    assert!(err.contains("albedo") && err.contains("point 1"), "{err:?}");
}
