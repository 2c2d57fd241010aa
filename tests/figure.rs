//! Figures (issue 27): tiles against the one-target render bit for bit (outlines, depth cue and
//! AO on), a sphere's outline against its analytic silhouette, the depth cue of a tilted plane
//! against its blend law, transparent and 16-bit output.

mod common;

use common::*;
use glam::{Mat4, Vec3};
use vrt::figure::FigureSettings;
use vrt::gpu::figure::{FigureImage, FigureRenderer, FigureRequest};
use vrt::molecule::{Atom, ColorBy, Element, Representation, Selection, Style};
use vrt::{Molecule, Scene};

fn figure(s: &Scene, fig: &FigureSettings) -> FigureImage {
    let r = shared_renderer();
    let p = r.prepare(s).expect("prepare");
    let fr = FigureRenderer::new(r).expect("figure pass");
    let req = FigureRequest { camera: &s.camera, settings: &s.settings, figure: fig, bounds: s.bounds() };
    fr.render_image(r, &p, &req).expect("figure").0
}

/// One white sphere of radius `radius` at the origin, seen by common::analytic_scene's
/// orthographic camera (view height 3) at `n x n`.
fn sphere_scene(n: u32, radius: f32) -> Scene {
    let mut s = analytic_scene(n);
    let mut rep = Representation::new(Style::Licorice);
    rep.color = ColorBy::Uniform([1.0, 1.0, 1.0]);
    rep.selection = Selection::parse("all").unwrap();
    rep.material.specular = [0.0; 3];
    rep.bond_radius = radius;
    s.add_molecule(Molecule::from_atoms("sphere", vec![Atom::new(Vec3::ZERO, Element::C)], vec![]), Mat4::IDENTITY, vec![rep]);
    s
}

#[test]
fn a_tiled_image_equals_the_one_target_render_bit_for_bit() {
    // The default scene (volume, meshes, AO on) at 256 x 256: one target against 4 tiles of 128
    // (each rendering a 3-pixel margin for the outline kernel), outlines and depth cue on.
    let mut s = vrt::default_scene();
    s.settings.width = 256;
    s.settings.height = 256;
    s.settings.ao.enabled = true;
    let base = FigureSettings { outline_width: 2, depth_cue: true, depth_cue_start: 0.3, ..Default::default() };
    let one = figure(&s, &base);
    let r = shared_renderer();
    let p = r.prepare(&s).unwrap();
    let fr = FigureRenderer::new(r).unwrap();
    let tiled_fig = FigureSettings { tile: 128, ..base.clone() };
    let req = FigureRequest { camera: &s.camera, settings: &s.settings, figure: &tiled_fig, bounds: s.bounds() };
    let (tiled, stats) = fr.render_image(r, &p, &req).unwrap();
    assert_eq!(stats.tiles, 4);
    let differ = one.pixels.iter().zip(&tiled.pixels).filter(|(a, b)| a.map(f32::to_bits) != b.map(f32::to_bits)).count();
    assert_eq!(differ, 0, "{differ} of {} pixels differ between the tiled and the one-target render", one.pixels.len());
    // The outlines are there (black, opaque) and so is the picture.
    let outline = one.pixels.iter().filter(|p| **p == [0.0, 0.0, 0.0, 1.0]).count();
    assert!(outline > 200, "only {outline} outline pixels");
    let plain = figure(&s, &FigureSettings::default());
    assert_ne!(plain.pixels, one.pixels);
}

#[test]
fn a_spheres_outline_is_a_ring_of_the_stated_width_at_its_silhouette() {
    let (n, radius) = (96u32, 0.8f32);
    let r_px = radius / 3.0 * n as f32; // 25.6 pixels
    for width in [1u32, 3] {
        let s = sphere_scene(n, radius);
        let fig = FigureSettings { outline_width: width, outline_color: [1.0, 0.0, 0.0], ..Default::default() };
        let img = figure(&s, &fig);
        let basis = s.camera.basis(1.0);
        let w = width as f32;
        let (mut count, mut bad) = (0usize, Vec::new());
        for y in 0..n {
            for x in 0..n {
                let (o, _) = basis.ray(x as f32, y as f32, n, n);
                let rho = Vec3::new(o.x, o.y, 0.0).length() / 3.0 * n as f32;
                let p = img.pixels[(y * n + x) as usize];
                let outline = p == [1.0, 0.0, 0.0, 1.0];
                count += outline as usize;
                // Inside the ring by more than half a pixel: outline; farther in: shaded
                // sphere; outside the disc: background.
                let expect = if rho < r_px - w - 0.5 {
                    Some(false)
                } else if rho > r_px - w + 1.0 && rho < r_px - 0.5 {
                    Some(true)
                } else if rho > r_px + 0.5 {
                    assert_eq!(p, [0.0; 4], "pixel {x},{y} outside the disc");
                    None
                } else {
                    None
                };
                if expect.is_some_and(|e| e != outline) {
                    bad.push((x, y, rho, outline));
                }
            }
        }
        assert!(bad.is_empty(), "width {width}: {} pixels wrong, e.g. {:?}", bad.len(), &bad[..bad.len().min(5)]);
        let ring = std::f32::consts::PI * (r_px * r_px - (r_px - w).powi(2));
        assert!((count as f32 - ring).abs() < 0.12 * ring, "width {width}: {count} outline pixels, the ring's area is {ring}");
    }
}

#[test]
fn the_depth_cue_of_a_tilted_plane_follows_the_blend_law() {
    // A plane through the origin tilted 40 degrees about x, seen down -z from z = 5
    // (orthographic): its view depth at world height y is 5 + y tan(40 deg).
    let n = 64u32;
    let mut s = analytic_scene(n);
    s.settings.background = [0.2, 0.3, 0.4, 1.0];
    let tilt = 40f32.to_radians();
    s.add_mesh(quad(flat([0.9, 0.6, 0.3], 1.0)), Mat4::from_rotation_x(-tilt) * Mat4::from_scale(Vec3::new(2.0, 2.0, 1.0)));
    let (start, end) = (0.25f32, 0.75f32);
    let fig = FigureSettings { depth_cue: true, depth_cue_start: start, depth_cue_end: end, ..Default::default() };
    let plain = figure(&s, &FigureSettings::default());
    let cued = figure(&s, &fig);
    let (lo, hi) = s.bounds().unwrap();
    let (near, far) = (5.0 - hi.z, 5.0 - lo.z);
    let basis = s.camera.basis(1.0);
    let (mut worst, mut graded) = (0.0f32, 0);
    for y in 0..n {
        for x in 0..n {
            let k = (y * n + x) as usize;
            let (o, _) = basis.ray(x as f32, y as f32, n, n);
            if o.y.abs() > 2.0 * tilt.cos() - 0.05 || o.x.abs() > 1.95 {
                continue; // off the plane or on its rim
            }
            let depth = 5.0 + o.y * tilt.tan();
            let f = (((depth - near) / (far - near) - start) / (end - start)).clamp(0.0, 1.0);
            if f > 0.05 && f < 0.95 {
                graded += 1;
            }
            for c in 0..4 {
                let expect = (1.0 - f) * plain.pixels[k][c] + f * s.settings.background[c];
                worst = worst.max((cued.pixels[k][c] - expect).abs());
            }
        }
    }
    assert!(graded > 500, "only {graded} pixels in the graded band");
    assert!(worst <= 1.0 / 255.0, "worst depth-cue error {worst} (> 1/255)");
}

#[test]
fn transparent_supersampled_16_bit_png() {
    let s = sphere_scene(32, 0.8);
    let fig = FigureSettings { transparent: true, supersample: 2, png16: true, ..Default::default() };
    let r = shared_renderer();
    let p = r.prepare(&s).unwrap();
    let fr = FigureRenderer::new(r).unwrap();
    let req = FigureRequest { camera: &s.camera, settings: &s.settings, figure: &fig, bounds: s.bounds() };
    let (img, stats) = fr.render_image(r, &p, &req).unwrap();
    assert_eq!(stats.rendered, [64, 64]);
    // The supersampled image is the 64 x 64 render box-filtered: check against that render.
    let mut big = s.clone();
    big.settings.width = 64;
    big.settings.height = 64;
    let b = figure(&big, &FigureSettings { transparent: true, ..Default::default() });
    assert_eq!(img.pixels, vrt::figure::box_filter(&b.pixels, 64, 64, 2));
    let dir = std::env::temp_dir().join(format!("vrt-figure-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("sphere16.png");
    fr.save_png(r, &p, &req, &path).unwrap();
    let png = image::open(&path).unwrap().into_rgba16();
    assert_eq!(png.dimensions(), (32, 32));
    // Corners: transparent background; centre: opaque white sphere (ambient 1).
    assert_eq!(png.get_pixel(0, 0).0, [0, 0, 0, 0]);
    let c = png.get_pixel(16, 16).0;
    assert_eq!(c[3], 65535);
    let k = (16 * 32 + 16) as usize;
    assert_eq!(c[0], (img.pixels[k][0] / img.pixels[k][3] * 65535.0).round() as u16);
    std::fs::remove_dir_all(&dir).ok();
}

/// A path-traced scene in the pipeline variant of `tests/path_trace.rs` (a volume and a mesh,
/// dense storage): a scattering box (albedo 0.8, up to 4 bounces) behind a grey square, under a
/// directional light and a uniform background environment, jitter on; 8 spp in frames of 2.
/// The box [-1, 1]^3 is stretched by `stretch` (the orthographic view is 3 high).
fn path_scene(w: u32, h: u32, stretch: Vec3) -> Scene {
    let mut s = analytic_scene(w);
    s.settings.height = h;
    s.settings.integrator = vrt::Integrator::Path;
    s.settings.background = [0.3, 0.3, 0.3, 1.0];
    s.settings.path.spp = 8;
    s.settings.path.samples_per_frame = 2;
    s.settings.path.max_bounces = 4;
    s.settings.path.albedo = 0.8;
    s.lights = vec![vrt::Light::Directional { direction: Vec3::new(-0.3, -0.5, -0.8).normalize(), color: [1.0; 3], intensity: 3.0 }];
    s.add_volume(constant_volume(8, 1.0), Mat4::from_scale(2.0 * stretch), constant_tf(0.3, [1.0, 0.8, 0.6]));
    s.add_mesh(quad(flat([0.6; 3], 1.0)), Mat4::from_translation(Vec3::new(0.6, 0.5, 1.5)) * scale(0.7));
    s
}

fn bits_differ(a: &FigureImage, b: &FigureImage) -> usize {
    a.pixels.iter().zip(&b.pixels).filter(|(p, q)| p.map(f32::to_bits) != q.map(f32::to_bits)).count()
}

/// With the path integrator every tile accumulates all `spp` samples (frames of 2 up to 8) and
/// the random numbers follow the whole image's pixel index, so 64x64 in four tiles of 32 equals
/// the one-target render bit for bit (and differs from a 2-spp render). Denoised, each tile
/// renders a margin of the filter's reach (65 pixels): 160x32 in five tiles of 32 (the first
/// and last render 97 columns, not the whole image) equals the one-target denoised render bit
/// for bit; the denoised picture differs from the noisy one.
#[test]
fn tiled_path_figures_accumulate_every_sample_and_denoise_across_tile_borders() {
    let s = path_scene(64, 64, Vec3::ONE);
    let tiled = FigureSettings { tile: 32, ..Default::default() };
    let one = figure(&s, &FigureSettings::default());
    let four = figure(&s, &tiled);
    let differ = bits_differ(&one, &four);
    assert_eq!(differ, 0, "{differ} of {} pixels differ between the tiled and the one-target path figure", one.pixels.len());
    let mut two = s.clone();
    two.settings.path.spp = 2;
    assert!(bits_differ(&one, &figure(&two, &FigureSettings::default())) > 1000, "8 spp look like 2 spp");
    let lit = one.pixels.iter().filter(|p| p[0] > 0.05).count();
    assert!(lit > 2000, "only {lit} lit pixels: the scene is not in the picture");

    // The view is 15 wide: the box stretched to [-3.5, 3.5] in x spans pixels 43 to 117,
    // across the tile borders at 64 and 96.
    let mut s = path_scene(160, 32, Vec3::new(3.5, 0.6, 1.0));
    s.settings.path.denoise = true;
    let one = figure(&s, &FigureSettings::default());
    let five = figure(&s, &tiled);
    let differ = bits_differ(&one, &five);
    assert_eq!(differ, 0, "{differ} of {} pixels differ between the tiled and the one-target denoised figure", one.pixels.len());
    let mut noisy = s.clone();
    noisy.settings.path.denoise = false;
    assert!(bits_differ(&one, &figure(&noisy, &FigureSettings::default())) > 500, "the denoiser changed nothing");
}
