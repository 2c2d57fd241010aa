//! Planes drawn in 3D (`vrt::planes`): a ramp's slice shows its values through the colour map,
//! thick slabs take the maximum or mean, and planes are depth-correct with meshes and DVR.

mod common;

use common::*;
use glam::{Mat4, Vec3};
use vrt::planes::{PlaneColor, PlaneSpec, Planes};
use vrt::slice::SlabMode;
use vrt::{ColorMap, Scene, TransferFunction, VolumeDisplay};

const N: u32 = 32;
const SIZE: u32 = 64;

/// World x of pixel column x (orthographic, 3 world units across: the analytic scene's camera).
fn pixel_x(x: u32) -> f32 {
    (x as f32 + 0.5 - SIZE as f32 * 0.5) * 3.0 / SIZE as f32
}

/// The unit box [-0.5, 0.5]^3 scaled by 2 (so it fills two thirds of the view).
fn ramp_scene(f: impl Fn(u32, u32, u32) -> f32, planes: Planes) -> Scene {
    let mut s = analytic_scene(SIZE);
    let v = field("ramp", N, f);
    let tf = TransferFunction::constant(v.stats.min, v.stats.max, [0.0; 4]);
    let k = s.add_volume(v, scale(2.0), tf);
    s.volume_instances[k].display = VolumeDisplay { dvr: false, ..Default::default() };
    vrt::planes::add(&mut s, k, planes).expect("planes");
    s
}

/// Voxel x coordinate of world x (the scaled box spans [-1, 1]).
fn voxel_x(wx: f32) -> f32 {
    (wx + 1.0) * 0.5 * N as f32 - 0.5
}

#[test]
fn ramp_slice_shows_the_colour_map_of_its_values() {
    let r = shared_renderer();
    for (map, range) in [(ColorMap::Viridis, [0.0, 31.0]), (ColorMap::Grey, [8.0, 24.0]), (ColorMap::Rainbow, [4.0, 28.0])] {
        let planes = Planes { colormap: map, range: Some(range), ..Planes::axes("z") };
        let s = ramp_scene(|x, _, _| x as f32, planes);
        let img = render_color(r, &s);
        let (mut worst, mut n) = (0.0f32, 0);
        for y in 0..SIZE {
            for x in 0..SIZE {
                let wx = pixel_x(x);
                let wy = -pixel_x(y);
                let p = img[(x + y * SIZE) as usize];
                if wx.abs() > 0.99 || wy.abs() > 0.99 {
                    if wx.abs() > 1.01 || wy.abs() > 1.01 {
                        assert!(p[3] < 1e-6, "{map}: pixel ({x}, {y}) outside the box is drawn: {p:?}");
                    }
                    continue;
                }
                // The trilinear ramp is the voxel x coordinate, held at the edge voxels.
                let v = voxel_x(wx).clamp(0.0, N as f32 - 1.0);
                let want = map.eval((v - range[0]) / (range[1] - range[0]));
                assert!((p[3] - 1.0).abs() < 1e-6, "{map}: plane pixel ({x}, {y}) not opaque: {p:?}");
                for c in 0..3 {
                    worst = worst.max((p[c] - want[c]).abs());
                }
                n += 1;
            }
        }
        eprintln!("{map} over {range:?}: {n} plane pixels, largest channel error {worst:.2e}");
        assert!(n > 1500, "{map}: only {n} plane pixels");
        // f16 storage of the ramp (11 bits of 31) and the 257-entry LUT: well under 1/255.
        assert!(worst < 2e-3, "{map}: largest channel error {worst}");
    }
}

#[test]
fn slabs_take_the_max_or_mean_along_the_normal() {
    let r = shared_renderer();
    // Value = z index; the z plane at index 10.
    for (slab, mode, want) in
        [(1, SlabMode::Max, 10.0), (5, SlabMode::Max, 12.0), (5, SlabMode::Mean, 10.0), (4, SlabMode::Mean, 10.0), (7, SlabMode::Max, 13.0)]
    {
        let planes = Planes { range: Some([0.0, 31.0]), slab, slab_mode: mode, position: Some([0.0, 0.0, 10.0]), ..Planes::axes("z") };
        let s = ramp_scene(|_, _, z| z as f32, planes);
        let img = render_color(r, &s);
        let p = img[(SIZE / 2 + SIZE / 2 * SIZE) as usize];
        let g = want / 31.0;
        eprintln!("slab {slab} {mode:?}: grey {:.5}, expected {g:.5}", p[0]);
        assert!((p[0] - g).abs() < 2e-3, "slab {slab} {mode:?}: grey {} expected {g}", p[0]);
    }
}

#[test]
fn orthoplanes_and_an_arbitrary_plane_are_drawn() {
    let r = shared_renderer();
    let s = ramp_scene(|x, _, _| x as f32, Planes::axes("xyz"));
    assert_eq!(s.planes[0].mesh_instances.len(), 3);
    let img = render_color(r, &s);
    let covered = img.iter().filter(|p| p[3] > 0.5).count();
    // Seen along -z, the z plane covers the box's square (2/3 of the view each way).
    assert!(covered > 1700, "orthoplanes cover {covered} pixels");
    // A tilted plane through the centre: its polygon is a hexagon or quad inside the box.
    let tilted = Planes { planes: vec![PlaneSpec { point: [0.0; 3], normal: [1.0, 1.0, 1.0] }], ..Default::default() };
    let s = ramp_scene(|x, _, _| x as f32, tilted);
    let poly = &s.meshes[s.mesh_instances[s.planes[0].mesh_instances[0]].mesh];
    assert_eq!(poly.positions.len(), 6, "the plane x + y + z = 1.5 (unit space) cuts the cube in a hexagon");
    let img = render_color(r, &s);
    assert!(img.iter().filter(|p| p[3] > 0.5).count() > 1000);
}

#[test]
fn a_plane_hides_the_mesh_behind_it_and_not_the_one_in_front() {
    let r = shared_renderer();
    let planes = Planes { color: PlaneColor::Map, colormap: ColorMap::Grey, range: Some([0.0, 31.0]), ..Planes::axes("z") };
    let mut s = ramp_scene(|_, _, _| 15.5, planes);
    // A red square behind the plane (z = -0.5) and a small green one in front (z = 0.5).
    s.add_mesh(quad(flat([1.0, 0.0, 0.0], 1.0)), Mat4::from_translation(Vec3::new(0.0, 0.0, -0.5)) * scale(0.8));
    s.add_mesh(quad(flat([0.0, 1.0, 0.0], 1.0)), Mat4::from_translation(Vec3::new(0.6, 0.0, 0.5)) * scale(0.2));
    let img = render_color(r, &s);
    let grey = 15.5 / 31.0;
    let (mut red, mut green, mut plane) = (0, 0, 0);
    for y in 0..SIZE {
        for x in 0..SIZE {
            let p = img[(x + y * SIZE) as usize];
            let (wx, wy) = (pixel_x(x), -pixel_x(y));
            if p[0] > 0.9 && p[1] < 0.1 {
                red += 1;
                // Red only outside the plane's square (the red quad reaches 0.8 < 1: none).
                assert!(wx.abs() > 1.0 || wy.abs() > 1.0, "the red mesh shows through the plane at ({x}, {y})");
            }
            if p[1] > 0.9 && p[0] < 0.1 {
                green += 1;
            }
            if (p[0] - grey).abs() < 2e-3 && (p[1] - grey).abs() < 2e-3 {
                plane += 1;
            }
        }
    }
    eprintln!("plane over meshes: {plane} plane pixels, {green} green (in front), {red} red (behind)");
    assert_eq!(red, 0, "the mesh behind the plane is hidden");
    // The green square (0.4 wide, ~8.5 px) lies in front of the plane.
    assert!(green > 50, "the mesh in front of the plane is drawn: {green} pixels");
    assert!(plane > 1500, "the plane is drawn: {plane} pixels");
}

#[test]
fn dvr_in_front_of_a_plane_composites_over_it() {
    let r = shared_renderer();
    // Constant value 15.5 with DVR alpha a per voxel (voxel = 2/32 world), a grey plane at z = 0:
    // the ray crosses half the box (1 world = 16 voxels) in front of the plane.
    let a = 0.05f32;
    let planes = Planes { range: Some([0.0, 31.0]), ..Planes::axes("z") };
    let mut s = ramp_scene(|_, _, _| 15.5, planes);
    s.volume_instances[0].display.dvr = true;
    s.volume_instances[0].transfer = TransferFunction::constant(0.0, 31.0, [0.2, 0.4, 1.0, a]);
    let img = render_color(r, &s);
    let p = img[(SIZE / 2 + SIZE / 2 * SIZE) as usize];
    let t = (1.0 - a).powf(16.0);
    let grey = 15.5 / 31.0;
    let want = [0.2 * (1.0 - t) + grey * t, 0.4 * (1.0 - t) + grey * t, 1.0 * (1.0 - t) + grey * t];
    eprintln!("DVR over a plane: {p:?}, closed form {want:?} (transmittance {t:.4})");
    for c in 0..3 {
        assert!((p[c] - want[c]).abs() < 5e-3, "channel {c}: {} expected {}", p[c], want[c]);
    }
}
