//! Isosurface mesh style (lines where the surface crosses the voxel grid planes) against the
//! crossings of a CPU trilinear reference of the same field, and the zone around atoms.

mod common;

use common::*;
use glam::{Mat4, Vec3};
use vrt::molecule::{Atom, Element};
use vrt::{IsoStyle, Isosurface, Molecule, Scene, TransferFunction, Volume, VolumeDisplay};

const N: u32 = 16;
const R: f32 = 5.3; // sphere radius, voxels
const CENTRE: Vec3 = Vec3::new(7.37, 7.61, 7.53); // voxel coordinates
const SIZE: u32 = 128;
const HEIGHT: f32 = 0.8; // orthographic view height (world); the volume is 1 wide: 10 px a voxel
const WIDTH_PX: f32 = 1.5;
const COLOR: [f32; 3] = [1.0, 0.5, 0.25];

fn dist_field(x: u32, y: u32, z: u32) -> f32 {
    (Vec3::new(x as f32, y as f32, z as f32) - CENTRE).length().clamp(R - 3.0, R + 3.0)
}

fn sphere() -> Volume {
    field("sphere", N, dist_field)
}

/// Trilinear value of the field at voxel coordinate p (clamped as the sampler clamps).
fn trilinear(p: Vec3) -> f32 {
    let p = p.clamp(Vec3::ZERO, Vec3::splat(N as f32 - 1.0));
    let i = p.floor().min(Vec3::splat(N as f32 - 2.0));
    let f = p - i;
    let at = |dx: u32, dy: u32, dz: u32| dist_field(i.x as u32 + dx, i.y as u32 + dy, i.z as u32 + dz);
    let l = |a: f32, b: f32, t: f32| a + (b - a) * t;
    let x00 = l(at(0, 0, 0), at(1, 0, 0), f.x);
    let x10 = l(at(0, 1, 0), at(1, 1, 0), f.x);
    let x01 = l(at(0, 0, 1), at(1, 0, 1), f.x);
    let x11 = l(at(0, 1, 1), at(1, 1, 1), f.x);
    l(l(x00, x10, f.y), l(x01, x11, f.y), f.z)
}

/// Voxel coordinate of world point w (the volume fills [-0.5, 0.5]^3).
fn voxel_of(w: Vec3) -> Vec3 {
    (w + Vec3::splat(0.5)) * N as f32 - Vec3::splat(0.5)
}

fn scene(style: IsoStyle) -> Scene {
    let mut s = analytic_scene(SIZE);
    s.camera.projection = vrt::Projection::Orthographic { height: HEIGHT };
    let v = sphere();
    let tf = TransferFunction::constant(v.stats.min, v.stats.max, [0.0; 4]);
    let k = s.add_volume(v, Mat4::IDENTITY, tf);
    let iso = Isosurface { color: COLOR, specular: [0.0; 3], style, line_width: WIDTH_PX, ..Isosurface::new(R) };
    s.volume_instances[k].display = VolumeDisplay { isosurfaces: vec![iso], ..VolumeDisplay::isosurfaces(&[]) };
    s
}

/// World ray of pixel (x, y) of the orthographic camera looking down -z from z = 5.
fn pixel_ray(x: u32, y: u32) -> (Vec3, Vec3) {
    let px = HEIGHT / SIZE as f32;
    let wx = (x as f32 + 0.5 - SIZE as f32 * 0.5) * px;
    let wy = (SIZE as f32 * 0.5 - y as f32 - 0.5) * px;
    (Vec3::new(wx, wy, 5.0), Vec3::NEG_Z)
}

/// Crossings of level R along the ray inside the box (fine steps, then bisection).
fn crossings(o: Vec3, d: Vec3) -> Vec<Vec3> {
    let f = |t: f32| trilinear(voxel_of(o + d * t)) - R;
    let (t0, t1) = (4.5, 5.5);
    let h = 0.01 / N as f32;
    let mut out = Vec::new();
    let mut a = t0;
    let mut fa = f(a);
    while a < t1 {
        let b = a + h;
        let fb = f(b);
        if (fa >= 0.0) != (fb >= 0.0) {
            let (mut lo, mut hi, flo) = (a, b, fa);
            for _ in 0..40 {
                let m = 0.5 * (lo + hi);
                if (f(m) >= 0.0) == (flo >= 0.0) {
                    lo = m;
                } else {
                    hi = m;
                }
            }
            out.push(o + d * (0.5 * (lo + hi)));
        }
        a = b;
        fa = fb;
    }
    out
}

/// Screen distance in pixels from hit point w (world) to the nearest grid-plane crossing curve:
/// per axis, the distance of its voxel coordinate to the nearest integer over the rate at which
/// that coordinate changes per pixel along the surface (orthographic view down -z).
fn line_distance_px(w: Vec3) -> f32 {
    let v = voxel_of(w);
    let px_voxels = HEIGHT / SIZE as f32 * N as f32; // voxels per pixel across the screen
                                                     // Surface normal from central differences one voxel apart (as the renderer's gradient).
    let g = Vec3::new(
        trilinear(v + Vec3::X) - trilinear(v - Vec3::X),
        trilinear(v + Vec3::Y) - trilinear(v - Vec3::Y),
        trilinear(v + Vec3::Z) - trilinear(v - Vec3::Z),
    )
    .normalize();
    let mut best = f32::INFINITY;
    for a in 0..3 {
        let d = (v[a] - v[a].round()).abs();
        // x and y: the coordinate runs across the screen at one voxel per voxel; z: along the
        // surface z changes by |n_xy| / |n_z| per unit of screen distance.
        let rate = if a < 2 { 1.0 } else { (g.x * g.x + g.y * g.y).sqrt() / g.z.abs().max(1e-6) };
        best = best.min(d / (rate * px_voxels));
    }
    best
}

#[test]
fn mesh_style_draws_lines_at_the_grid_crossings() {
    let r = shared_renderer();
    let solid = render_color(r, &scene(IsoStyle::Solid));
    let mesh = render_color(r, &scene(IsoStyle::Mesh));
    let (mut on_ok, mut on_n, mut off_ok, mut off_n) = (0, 0, 0, 0);
    let half = 0.5 * WIDTH_PX;
    for y in 0..SIZE {
        for x in 0..SIZE {
            let (o, d) = pixel_ray(x, y);
            let v = voxel_of(o);
            // Away from the silhouette (the lines crowd there) and where the z rate is moderate.
            let rxy = ((v.x - CENTRE.x).powi(2) + (v.y - CENTRE.y).powi(2)).sqrt();
            if rxy > R - 1.0 {
                continue;
            }
            let hits = crossings(o, d);
            assert_eq!(hits.len(), 2, "pixel ({x}, {y}) should cross the sphere twice");
            let dist = hits.iter().map(|&h| line_distance_px(h)).fold(f32::INFINITY, f32::min);
            let p = mesh[(x + y * SIZE) as usize];
            if dist <= half - 0.3 {
                on_n += 1;
                // The front or back line, shaded as the solid surface there.
                if p[3] > 0.99 && (0..3).all(|c| (p[c] - COLOR[c]).abs() < 1e-3) {
                    on_ok += 1;
                }
            } else if dist >= half + 0.3 {
                off_n += 1;
                if p[3] < 1e-3 {
                    off_ok += 1;
                }
            }
        }
    }
    let cover = |img: &[[f32; 4]]| img.iter().filter(|p| p[3] > 0.5).count();
    let (cs, cm) = (cover(&solid), cover(&mesh));
    let ratio = cm as f32 / cs as f32;
    eprintln!("mesh style: {on_ok}/{on_n} line pixels drawn, {off_ok}/{off_n} gap pixels clear; coverage {cm} of the solid style's {cs} pixels ({ratio:.3})");
    assert!(on_n > 300 && off_n > 300, "too few classified pixels: {on_n} on, {off_n} off");
    assert!(on_ok as f32 >= 0.99 * on_n as f32, "line pixels drawn: {on_ok} of {on_n}");
    assert!(off_ok as f32 >= 0.99 * off_n as f32, "gap pixels clear: {off_ok} of {off_n}");
    assert!(ratio < 0.6, "mesh coverage {ratio} of the solid style's");
}

/// A tiny molecule with one carbon atom at world position c (hidden: only the zone uses it).
fn add_atom(s: &mut Scene, c: Vec3) {
    let k = s.add_molecule(Molecule::from_atoms("atom", vec![Atom::new(c, Element::C)], vec![]), Mat4::IDENTITY, vec![]);
    s.molecule_instances[k].visible = false;
}

/// Two blobs (spheres of radius 0.15 around (-0.25, 0, 0) and (0.25, 0, 0)) as an isosurface of
/// their distance field; returns the scene with an atom at the left blob's centre.
fn two_blobs() -> Scene {
    let n = 40;
    let mut s = analytic_scene(64);
    s.camera.projection = vrt::Projection::Orthographic { height: 1.0 };
    let voxel = 1.0 / n as f32;
    let at = |i: u32| -0.5 + (i as f32 + 0.5) * voxel;
    let v = field("blobs", n, |x, y, z| {
        let p = Vec3::new(at(x), at(y), at(z));
        let a = (p - Vec3::new(-0.25, 0.0, 0.0)).length();
        let b = (p - Vec3::new(0.25, 0.0, 0.0)).length();
        1.0 - a.min(b) / 0.15 // 0 on the spheres, > 0 inside
    });
    let tf = TransferFunction::constant(v.stats.min, v.stats.max, [0.0; 4]);
    let k = s.add_volume(v, Mat4::IDENTITY, tf);
    let iso = Isosurface { color: COLOR, specular: [0.0; 3], ..Isosurface::new(0.0) };
    s.volume_instances[k].display = VolumeDisplay { isosurfaces: vec![iso], ..VolumeDisplay::isosurfaces(&[]) };
    add_atom(&mut s, Vec3::new(-0.25, 0.0, 0.0));
    s
}

/// Covered pixels in the left and right halves of the image.
fn halves(img: &[[f32; 4]], size: u32) -> (usize, usize) {
    let mut out = (0, 0);
    for (i, p) in img.iter().enumerate() {
        if p[3] > 0.5 {
            if (i as u32 % size) < size / 2 {
                out.0 += 1;
            } else {
                out.1 += 1;
            }
        }
    }
    out
}

#[test]
fn zone_keeps_the_surface_near_the_atoms_only() {
    let r = shared_renderer();
    let full = two_blobs();
    let (l0, r0) = halves(&render_color(r, &full), 64);
    let mut zoned = two_blobs();
    vrt::zone::apply(&mut zoned, 0, &vrt::zone::Zone::new("all", 0.25)).expect("zone");
    let (l1, r1) = halves(&render_color(r, &zoned), 64);
    eprintln!("zone 0.25 around the left blob: left {l0} -> {l1} pixels, right {r0} -> {r1} pixels");
    // Both blobs drawn without the zone: discs of radius 0.15 (9.6 px): ~ 290 px each.
    assert!(l0 > 250 && r0 > 250, "without the zone: left {l0}, right {r0}");
    // The left blob lies inside the zone (its surface is 0.15 from the atom): unchanged.
    assert_eq!(l1, l0, "the blob inside the zone changed");
    // The right blob is 0.35 or more from the atom: gone.
    assert_eq!(r1, 0, "the blob outside the zone is drawn");
    // A zone that ends inside the left blob (0.1 < 0.15) cuts it down.
    let mut small = two_blobs();
    vrt::zone::apply(&mut small, 0, &vrt::zone::Zone::new("all", 0.1)).expect("zone");
    let (l2, _) = halves(&render_color(r, &small), 64);
    assert!(l2 < l0 * 6 / 10, "zone 0.1 should shrink the left blob: {l2} of {l0} pixels");
}

#[test]
fn zone_errors_name_the_problem() {
    let mut s = two_blobs();
    let e = vrt::zone::apply(&mut s, 0, &vrt::zone::Zone::new("element S", 3.0)).unwrap_err();
    assert!(e.to_string().contains("matches no atom"), "{e}");
    let e = vrt::zone::apply(&mut s, 0, &vrt::zone::Zone::new("all", -1.0)).unwrap_err();
    assert!(e.to_string().contains("distance"), "{e}");
    let e = vrt::zone::apply(&mut s, 0, &vrt::zone::Zone { molecule: 3, ..vrt::zone::Zone::new("all", 1.0) }).unwrap_err();
    assert!(e.to_string().contains("molecule 3"), "{e}");
}
