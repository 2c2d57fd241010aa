//! Colour by a second volume (`VolumeDisplay::color_by`): the colouring volume sampled at the
//! same world point through the colour map replaces the RGB of the DVR samples and the colour of
//! the isosurfaces, and leaves opacity alone.
//!
//! The analytic scenes use no lights and ambient 1, so an opaque isosurface pixel is exactly its
//! albedo and a DVR pixel of one colour `c` along the ray is `c * alpha` (premultiplied).

mod common;

use std::path::Path;

use common::*;
use glam::{Mat3, Mat4, Vec3};
use vrt::gpu::GpuWrite;
use vrt::{ColorByVolume, ColorMap, Isosurface, Scene, Volume, VolumeDisplay};

const SIZE: u32 = 32;
const OWN_RGB: [f32; 3] = [0.8, 0.5, 0.3];

/// A scene with one constant DVR box [-1, 1]^3 (8^3 voxels, alpha 0.2 per voxel) and `colour`
/// as a second volume (index 1, no instance), with the given colour-by settings.
fn dvr_scene(colour: Volume, map: ColorMap, range: Option<[f32; 2]>) -> Scene {
    let mut s = analytic_scene(SIZE);
    s.add_volume(constant_volume(8, 1.0), scale(2.0), constant_tf(0.2, OWN_RGB));
    s.volumes.push(colour);
    s.volume_instances[0].display.color_by = Some(ColorByVolume { volume: 1, map, range });
    s
}

/// World x of pixel column `px` (orthographic, height 3, square image looking down -z).
fn pixel_x(px: u32) -> f32 {
    (2.0 * (px as f32 + 0.5) / SIZE as f32 - 1.0) * 1.5
}

fn unpremultiply(c: [f32; 4]) -> [f32; 3] {
    [c[0] / c[3], c[1] / c[3], c[2] / c[3]]
}

fn max_diff(a: [f32; 3], b: [f32; 3]) -> f32 {
    (0..3).map(|k| (a[k] - b[k]).abs()).fold(0.0, f32::max)
}

#[test]
fn a_constant_colouring_volume_gives_the_colour_maps_colour_in_dvr() {
    // 13 in [0, 40]: t = 0.325, between rainbow's yellow (0.25) and green (0.5): (0.7, 1, 0).
    let expect = ColorMap::Rainbow.eval(13.0 / 40.0);
    assert!(max_diff(expect, [0.7, 1.0, 0.0]) < 1e-6);
    let r = shared_renderer();
    let plain = {
        let mut s = dvr_scene(constant_volume(4, 13.0), ColorMap::Rainbow, Some([0.0, 40.0]));
        s.volume_instances[0].display.color_by = None;
        render_color(r, &s)
    };
    let coloured = render_color(r, &dvr_scene(constant_volume(4, 13.0), ColorMap::Rainbow, Some([0.0, 40.0])));
    // Closed form of the alpha: 1 - 0.8^(2 / (2 / 8)) through the box.
    let alpha = 1.0 - 0.8f32.powi(8);
    let mut inside = 0;
    for (p, c) in plain.iter().zip(&coloured) {
        assert_eq!(p[3], c[3], "colouring changed the opacity");
        if c[3] > 0.5 {
            inside += 1;
            assert!((c[3] - alpha).abs() < 2e-3, "alpha {} vs closed form {alpha}", c[3]);
            let d = max_diff(unpremultiply(*c), expect);
            assert!(d < 1e-3, "pixel {:?} vs the colour map's {expect:?} (off by {d})", unpremultiply(*c));
            assert!(max_diff(unpremultiply(*p), OWN_RGB) < 1e-3, "without colour-by the own colour");
        }
    }
    assert!(inside > 100, "the box covers {inside} pixels");
}

#[test]
fn a_constant_colouring_volume_gives_the_colour_maps_colour_on_isosurfaces() {
    // An opaque sphere of radius 5 voxels (of 16) at the centre; colouring volume constant 0.3 in
    // [0, 1] through viridis.
    let n = 16u32;
    let c = (n as f32 - 1.0) / 2.0;
    let sphere = field("sphere", n, |x, y, z| (Vec3::new(x as f32, y as f32, z as f32) - Vec3::splat(c)).length());
    let expect = ColorMap::Viridis.eval(0.3);
    let r = shared_renderer();
    for colour_by in [false, true] {
        let mut s = analytic_scene(SIZE);
        s.add_volume(sphere.clone(), scale(2.0), constant_tf(0.0, OWN_RGB));
        s.volumes.push(constant_volume(4, 0.3));
        s.volume_instances[0].display = VolumeDisplay::isosurfaces(&[5.0]);
        let own = s.volume_instances[0].display.isosurfaces[0].color;
        if colour_by {
            s.volume_instances[0].display.color_by = Some(ColorByVolume { volume: 1, map: ColorMap::Viridis, range: Some([0.0, 1.0]) });
        }
        let img = render_color(r, &s);
        let want = if colour_by { expect } else { own };
        let hits: Vec<&[f32; 4]> = img.iter().filter(|p| p[3] > 0.999).collect();
        assert!(hits.len() > 50, "the sphere covers {} pixels", hits.len());
        for p in hits {
            let d = max_diff([p[0], p[1], p[2]], want);
            assert!(d < 1e-4, "colour_by {colour_by}: isosurface pixel {p:?} vs {want:?}");
        }
    }
}

#[test]
fn a_ramp_colouring_volume_gives_the_colour_map_ramp_across_the_image() {
    // Colouring volume 16^3 with value = voxel x index (0..15), over the same box as the DVR
    // volume; range [0, 15] through rainbow. Along each (z-parallel) ray the colour is constant,
    // so pixel colour / alpha = rainbow(t(x)) with t = clamp(index(x), 0, 15) / 15.
    let n = 16u32;
    let ramp = field("ramp", n, |x, _, _| x as f32);
    let img = render_color(shared_renderer(), &dvr_scene(ramp, ColorMap::Rainbow, Some([0.0, 15.0])));
    let mut checked = 0;
    let mut worst = 0.0f32;
    for py in 0..SIZE {
        for px in 0..SIZE {
            let c = img[(py * SIZE + px) as usize];
            if c[3] < 0.5 {
                continue;
            }
            let local_x = pixel_x(px) / 2.0; // the instance scales the unit box by 2
            let index = ((local_x + 0.5) * n as f32 - 0.5).clamp(0.0, (n - 1) as f32);
            let expect = ColorMap::Rainbow.eval(index / (n - 1) as f32);
            let d = max_diff(unpremultiply(c), expect);
            worst = worst.max(d);
            // Tolerance: the atlas's R16Float values (2^-11 relative) and the texture unit's
            // 8-bit interpolation weights, times rainbow's slope of 4 per unit t.
            assert!(d < 0.01, "pixel ({px}, {py}) at x {:.3}: {:?} vs rainbow {expect:?}", pixel_x(px), unpremultiply(c));
            checked += 1;
        }
    }
    assert!(checked > 300, "checked {checked} pixels");
    eprintln!("ramp: {checked} pixels, worst channel error {worst}");
    // Both ends of the map are on screen: red at the left, blue at the right.
    let row = (SIZE / 2 * SIZE) as usize;
    let left = unpremultiply(img[row + 6]);
    let right = unpremultiply(img[row + SIZE as usize - 7]);
    assert!(left[0] > 0.9 && left[2] < 0.1 && right[2] > 0.9 && right[0] < 0.1, "left {left:?}, right {right:?}");
}

#[test]
fn outside_the_colouring_volumes_box_the_own_colour_stays() {
    // The colouring volume covers only x < 0 of the DVR box (its unit box squeezed to the left
    // half by its own placement): the right half keeps the transfer function's colour.
    let mut colour = constant_volume(4, 0.0);
    colour.override_placement(Some(Vec3::new(-0.5 + 0.125 / 2.0, -0.5 + 0.125, -0.5 + 0.125)), Some(Vec3::new(0.125, 0.25, 0.25))).unwrap();
    let img = render_color(shared_renderer(), &dvr_scene(colour, ColorMap::BlueWhiteRed, Some([0.0, 1.0])));
    let (mut left, mut right) = (0, 0);
    for py in 0..SIZE {
        for px in 0..SIZE {
            let c = img[(py * SIZE + px) as usize];
            let x = pixel_x(px);
            if c[3] < 0.5 || x.abs() < 0.1 {
                continue;
            }
            let rgb = unpremultiply(c);
            if x < 0.0 {
                assert!(max_diff(rgb, [0.0, 0.0, 1.0]) < 1e-3, "x {x}: {rgb:?} should be the map's blue");
                left += 1;
            } else {
                assert!(max_diff(rgb, OWN_RGB) < 1e-3, "x {x}: {rgb:?} should be the own colour");
                right += 1;
            }
        }
    }
    assert!(left > 100 && right > 100, "{left} left, {right} right pixels");
}

#[test]
fn changing_the_map_or_range_rewrites_in_place_and_matches_a_fresh_upload() {
    let r = shared_renderer();
    let g = gpu();
    let ramp = field("ramp", 16, |x, _, _| x as f32);
    let mut s = dvr_scene(ramp, ColorMap::Rainbow, None);
    let mut p = r.prepare(&s).expect("prepare");
    let render = |p: &vrt::PreparedScene, s: &Scene| {
        let mut t = r.create_target(SIZE, SIZE).expect("target");
        r.render(p, &mut t, &s.camera, &s.settings).expect("render");
        t.read_rgba8(&g.device, &g.queue).expect("read")
    };
    // The colour map: its LUT and the record.
    s.volume_instances[0].display.color_by.as_mut().unwrap().map = ColorMap::Viridis;
    let u = r.update(&mut p, &s).expect("update");
    assert!(!u.is_full() && u.writes.contains(&GpuWrite::ColorByVolume(0)) && u.writes.contains(&GpuWrite::VolumeInfo(0)), "{:?}", u.writes);
    assert_eq!(render(&p, &s), render(&r.prepare(&s).unwrap(), &s), "after a colour-map change");
    // The range: the record only.
    s.volume_instances[0].display.color_by.as_mut().unwrap().range = Some([3.0, 9.0]);
    let u = r.update(&mut p, &s).expect("update");
    assert_eq!(u.writes, vec![GpuWrite::VolumeInfo(0), GpuWrite::ColorByVolume(0)]);
    assert_eq!(render(&p, &s), render(&r.prepare(&s).unwrap(), &s), "after a range change");
    // Another colouring volume (or none): the scene is prepared again.
    s.volume_instances[0].display.color_by = None;
    assert!(r.update(&mut p, &s).expect("update").is_full());
}

fn repo(rel: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

/// Pixels of an image that are clearly red (hue near 0) and clearly blue (hue near 240).
fn red_and_blue(img: &[[f32; 4]]) -> (usize, usize, usize) {
    let mut red = 0;
    let mut blue = 0;
    let mut covered = 0;
    for c in img.iter().filter(|c| c[3] > 0.99) {
        covered += 1;
        let [r, g, b] = [c[0], c[1], c[2]];
        if r > 0.3 && g < 0.5 * r && b < 0.5 * r {
            red += 1;
        }
        if b > 0.3 && r < 0.5 * b && g < 0.8 * b {
            blue += 1;
        }
    }
    (red, blue, covered)
}

#[test]
fn betagal_coloured_by_its_local_resolution_spans_the_map() {
    let mut s = vrt::scene_file::load_scene(&repo("tests/data/scenes/betagal_local_resolution.toml")).expect("scene");
    assert_eq!(s.volumes.len(), 2);
    assert_eq!(s.volumes[1].voxel_size(), Vec3::splat(3.54));
    assert!(s.volume_instances[1].visible.eq(&false));
    s.settings.width = 64;
    s.settings.height = 48;
    s.settings.background = [0.0; 4]; // surface pixels are the opaque ones
    let r = shared_renderer();
    let img = render_color(r, &s);
    let (red, blue, covered) = red_and_blue(&img);
    eprintln!("betaGal: {covered} surface pixels, {red} red, {blue} blue");
    assert!(covered > 400, "the surface covers {covered} pixels");
    assert!(red >= 5 && blue >= 5, "{red} red and {blue} blue of {covered} surface pixels: the colours should span the map");
    // With the header's 1 A voxels the local-resolution box covers only a corner of betaGal:
    // most of the surface keeps its own grey-blue colour.
    let header = vrt::io::load_volume(&repo("tests/data/localResolution.mrc.gz")).expect("localResolution");
    assert_eq!(header.voxel_size(), Vec3::ONE);
    let own = Isosurface::new(0.04).color;
    let greyish = |img: &[[f32; 4]]| {
        img.iter()
            .filter(|c| c[3] > 0.99)
            .filter(|c| {
                let k = c[0] / own[0];
                (c[1] / own[1] - k).abs() < 0.05 * k.max(0.1) && (c[2] / own[2] - k).abs() < 0.05 * k.max(0.1)
            })
            .count()
    };
    let overlaid = greyish(&img);
    s.volumes[1] = header;
    let wrong = render_color(r, &s);
    let misplaced = greyish(&wrong);
    eprintln!("own-coloured pixels: {overlaid} overlaid, {misplaced} with the header's voxel size");
    assert!(overlaid * 20 < covered, "{overlaid} of {covered} pixels keep the own colour though the maps overlay");
    assert!(misplaced * 2 > covered, "with the header's voxel size only {misplaced} of {covered} pixels keep the own colour");
}

#[test]
fn scene_file_keys_parse_and_round_trip() {
    let text = r#"
[[volumes]]
builtin = "bucky"
size = 8
isosurfaces = [{ level = 10.0 }]
color_by = { volume = 1, map = "viridis", range = [0.5, 2.5] }

[[volumes]]
builtin = "bucky"
size = 4
visible = false
voxel_size = 0.5
origin = [1.0, 2.0, 3.0]

[[volumes]]
builtin = "bucky"
size = 4
instances = [{ color_by = { volume = 0 } }]
"#;
    let s = vrt::scene_file::load_scene_str(text, Path::new("."), Path::new("x.toml")).expect("parse");
    assert_eq!(s.volume_instances[0].display.color_by, Some(ColorByVolume { volume: 1, map: ColorMap::Viridis, range: Some([0.5, 2.5]) }));
    assert_eq!(s.volume_instances[2].display.color_by, Some(ColorByVolume::new(0)), "defaults: rainbow over min..max");
    let v = &s.volumes[1];
    assert_eq!((v.voxel_size(), v.origin), (Vec3::splat(0.5), Vec3::new(1.0, 2.0, 3.0)));
    assert_eq!(v.placement_override, vrt::PlacementOverride { origin: Some(Vec3::new(1.0, 2.0, 3.0)), voxel_size: Some(Vec3::splat(0.5)) });
    // Saved and loaded again: the same colouring and placement.
    let saved = vrt::scene_file::scene_to_string(&s, Path::new("."), Path::new("x.toml")).expect("save");
    assert!(saved.contains("voxel_size = 0.5") && saved.contains("color_by"), "{saved}");
    let back = vrt::scene_file::load_scene_str(&saved, Path::new("."), Path::new("x.toml")).expect("reload");
    for (a, b) in s.volume_instances.iter().zip(&back.volume_instances) {
        assert_eq!(a.display.color_by, b.display.color_by);
    }
    assert_eq!((back.volumes[1].axes, back.volumes[1].origin), (Mat3::from_diagonal(Vec3::splat(0.5)), Vec3::new(1.0, 2.0, 3.0)));
    // Names of the colour maps.
    for m in ColorMap::ALL {
        let t = format!("[[volumes]]\nbuiltin = \"bucky\"\nsize = 4\ncolor_by = {{ volume = 0, map = \"{}\" }}\n", m.name());
        let s = vrt::scene_file::load_scene_str(&t, Path::new("."), Path::new("x.toml")).expect("map name");
        assert_eq!(s.volume_instances[0].display.color_by.unwrap().map, m);
    }
}

#[test]
fn bad_colour_by_input_gives_clear_errors() {
    let load = |t: &str| vrt::scene_file::load_scene_str(t, Path::new("."), Path::new("bad.toml")).unwrap_err().to_string();
    // An index past the volumes.
    let e = load("[[volumes]]\nbuiltin = \"bucky\"\nsize = 4\ncolor_by = { volume = 5 }\n");
    assert!(e.contains("bad.toml") && e.contains("color_by.volume = 5") && e.contains("1 [[volumes]]"), "{e}");
    // A colouring volume that cannot be read.
    let e = load("[[volumes]]\nbuiltin = \"bucky\"\nsize = 4\ncolor_by = { volume = 1 }\n[[volumes]]\nfile = \"no_such_localres.mrc\"\n");
    assert!(e.contains("bad.toml") && e.contains("no_such_localres.mrc"), "{e}");
    // An unknown colour map, an empty range, a bad voxel size.
    let e = load("[[volumes]]\nbuiltin = \"bucky\"\nsize = 4\ncolor_by = { volume = 0, map = \"jet\" }\n");
    assert!(e.contains("jet") && e.contains("rainbow"), "{e}");
    let e = load("[[volumes]]\nbuiltin = \"bucky\"\nsize = 4\ncolor_by = { volume = 0, range = [2.0, 1.0] }\n");
    assert!(e.contains("range"), "{e}");
    let e = load("[[volumes]]\nbuiltin = \"bucky\"\nsize = 4\nvoxel_size = [1.0, 0.0, 1.0]\n");
    assert!(e.contains("voxel_size") && e.contains("builtin bucky"), "{e}");
    // Through the API: the renderer refuses an index past the scene's volumes.
    let mut s = analytic_scene(8);
    s.add_volume(constant_volume(4, 1.0), Mat4::IDENTITY, constant_tf(0.1, [1.0; 3]));
    s.volume_instances[0].display.color_by = Some(ColorByVolume::new(3));
    let e = shared_renderer().prepare(&s).map(|_| ()).unwrap_err().to_string();
    assert!(e.contains("color_by names volume 3") && e.contains("1 volumes"), "{e}");
    // The command line: an unreadable --color-by-volume file is named.
    let args = vrt::cli::render::VolumeArgs { color_by_volume: Some("no_such_colour.mrc".into()), ..Default::default() };
    let mut s = analytic_scene(8);
    s.add_volume(constant_volume(4, 1.0), Mat4::IDENTITY, constant_tf(0.1, [1.0; 3]));
    let e = format!("{:#}", args.apply(&mut s).unwrap_err());
    assert!(e.contains("--color-by-volume no_such_colour.mrc"), "{e}");
    let args = vrt::cli::render::VolumeArgs { color_range: Some("5,1".into()), ..Default::default() };
    assert!(format!("{:#}", args.apply(&mut s).unwrap_err()).contains("--color-range \"5,1\""));
    let args = vrt::cli::render::VolumeArgs { color_map: Some("viridis".into()), ..Default::default() };
    assert!(format!("{:#}", args.apply(&mut s).unwrap_err()).contains("need --color-by-volume"));
}
