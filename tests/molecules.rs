//! Molecules on the GPU: analytic spheres and capped cylinders against their closed forms (disc
//! radius, silhouette width, hit distance, normals through Lambert shading), the GPU traversal
//! against the CPU one, a sphere inside a constant-density box, and the analytic shadow of a
//! sphere on a plane.

mod common;

use common::*;
use glam::{Mat4, Quat, Vec3};
use vrt::molecule::{Atom, ColorBy, Element, Representation, Selection, Style};
use vrt::{Camera, Light, Molecule, Projection, Scene};

/// A representation of one flat white colour, no specular highlight.
fn white(style: Style, bond_radius: f32) -> Representation {
    let mut r = Representation::new(style);
    r.color = ColorBy::Uniform([1.0, 1.0, 1.0]);
    r.selection = Selection::parse("all").unwrap();
    r.material.specular = [0.0; 3];
    r.bond_radius = bond_radius;
    r
}

fn molecule(points: &[Vec3], bonds: Vec<[u32; 2]>) -> Molecule {
    Molecule::from_atoms("test", points.iter().map(|&p| Atom::new(p, Element::C)).collect(), bonds)
}

/// Lit by one directional light shining along -z (from the camera), no ambient: a surface
/// with normal n shows n.z exactly (Lambert, white albedo).
fn lambert_scene(size: u32) -> Scene {
    let mut s = analytic_scene(size);
    s.settings.ambient = 0.0;
    s.lights.push(Light::Directional { direction: Vec3::new(0.0, 0.0, -1.0), color: [1.0; 3], intensity: 1.0 });
    s
}

fn render_hits(s: &Scene) -> Vec<[f32; 4]> {
    let mut r = renderer();
    r.debug_hits = true;
    render_color(&r, s)
}

#[test]
fn orthographic_sphere_is_a_disc_of_the_exact_radius_with_exact_depth_and_normals() {
    let n = 64u32;
    for (transform, radius, centre) in [
        (Mat4::IDENTITY, 0.8f32, Vec3::ZERO),
        // An instance transform (uniform scale 0.5, rotation, translation): world radius 0.7.
        (Mat4::from_scale_rotation_translation(Vec3::splat(0.5), Quat::from_rotation_y(0.7), Vec3::new(0.2, -0.1, 0.3)), 1.4, Vec3::new(0.4, 0.2, -0.2)),
    ] {
        let mut s = lambert_scene(n);
        s.add_molecule(molecule(&[centre], vec![]), transform, vec![white(Style::Licorice, radius)]);
        let world_c = transform.transform_point3(centre);
        let world_r = radius * transform.x_axis.truncate().length();
        let img = render_color(&renderer(), &s);
        let hits = render_hits(&s);
        let basis = s.camera.basis(1.0);
        let (mut inside, mut worst_shade, mut worst_t) = (0, 0.0f32, 0.0f32);
        for y in 0..n {
            for x in 0..n {
                let (o, _) = basis.ray(x as f32, y as f32, n, n);
                let rho = Vec3::new(o.x - world_c.x, o.y - world_c.y, 0.0).length();
                let k = (y * n + x) as usize;
                if (rho - world_r).abs() < 2e-3 {
                    continue; // on the rim: either answer is right
                }
                if rho < world_r {
                    inside += 1;
                    let nz = (1.0 - (rho / world_r).powi(2)).sqrt();
                    worst_shade = worst_shade.max((img[k][0] - nz).abs());
                    let t = (o.z - world_c.z) - world_r * nz;
                    assert_eq!(hits[k][3], 1.0, "pixel {x},{y}: a molecule hit");
                    worst_t = worst_t.max((hits[k][2] - t).abs());
                } else {
                    assert_eq!(img[k], [0.0; 4], "pixel {x},{y} (rho {rho}) lies outside the disc of radius {world_r}");
                    assert_eq!(hits[k][0].to_bits(), u32::MAX, "pixel {x},{y}: no hit outside the disc");
                }
            }
        }
        let expect = std::f32::consts::PI * (world_r / 3.0 * n as f32).powi(2);
        assert!((inside as f32 - expect).abs() < 0.05 * expect, "{inside} pixels inside the disc, expected about {expect}");
        // n.z = cos of the normal's angle to the view: 2e-3 is well under a degree everywhere
        // but at the very rim.
        assert!(worst_shade < 2e-3, "worst Lambert (normal) error {worst_shade}");
        assert!(worst_t < 1e-4 * 5.0, "worst hit distance error {worst_t}");
    }
}

#[test]
fn cylinder_silhouette_width_and_side_normals_are_exact() {
    let n = 64u32;
    let r = 0.3f32;
    let mut s = lambert_scene(n);
    // A bond along x from -1 to 1 (licorice: spheres of the same radius at both atoms).
    s.add_molecule(molecule(&[Vec3::new(-1.0, 0.0, 0.0), Vec3::new(1.0, 0.0, 0.0)], vec![[0, 1]]), Mat4::IDENTITY, vec![white(Style::Licorice, r)]);
    let img = render_color(&renderer(), &s);
    let basis = s.camera.basis(1.0);
    let mut worst = 0.0f32;
    let mut columns = 0;
    for x in 0..n {
        let (o, _) = basis.ray(x as f32, 0.0, n, n);
        if o.x.abs() > 0.9 {
            continue;
        }
        columns += 1;
        for y in 0..n {
            let (o, _) = basis.ray(x as f32, y as f32, n, n);
            let c = img[(y * n + x) as usize];
            if (o.y.abs() - r).abs() < 2e-3 {
                continue;
            }
            if o.y.abs() < r {
                worst = worst.max((c[0] - (1.0 - (o.y / r).powi(2)).sqrt()).abs());
            } else {
                assert_eq!(c, [0.0; 4], "pixel {x},{y} (y = {}) is outside the cylinder of radius {r}", o.y);
            }
        }
    }
    assert!(columns > 30);
    assert!(worst < 2e-3, "worst side-normal error {worst}");
}

#[test]
fn cylinder_caps_are_flat_discs_facing_the_axis() {
    // Sticks only (ball-and-stick with no balls), seen along the bond axis: the near cap is a
    // disc of the bond radius whose normal is the axis, so Lambert shows exactly 1.
    let n = 48u32;
    let r = 0.5f32;
    let mut s = lambert_scene(n);
    let mut rep = white(Style::BallAndStick, r);
    rep.atom_scale = 0.0;
    s.add_molecule(molecule(&[Vec3::new(0.1, 0.0, -1.0), Vec3::new(0.1, 0.0, 0.5)], vec![[0, 1]]), Mat4::IDENTITY, vec![rep]);
    let img = render_color(&renderer(), &s);
    let hits = render_hits(&s);
    let basis = s.camera.basis(1.0);
    let mut inside = 0;
    for y in 0..n {
        for x in 0..n {
            let (o, _) = basis.ray(x as f32, y as f32, n, n);
            let rho = Vec3::new(o.x - 0.1, o.y, 0.0).length();
            let k = (y * n + x) as usize;
            if (rho - r).abs() < 2e-3 {
                continue;
            }
            if rho < r {
                inside += 1;
                assert!((img[k][0] - 1.0).abs() < 1e-5, "cap pixel {x},{y}: {:?}", img[k]);
                assert!((hits[k][2] - (5.0 - 0.5)).abs() < 1e-5, "cap at z = 0.5: t {}", hits[k][2]);
            } else {
                assert_eq!(img[k], [0.0; 4]);
            }
        }
    }
    assert!(inside > 100);
}

/// A pseudo-random compact molecule: `n` atoms in a ball of radius `r`, bonds between close pairs.
fn random_molecule(n: usize, r: f32, seed: u32) -> Molecule {
    let mut seed = seed;
    let mut rnd = || {
        seed = seed.wrapping_mul(1664525).wrapping_add(1013904223);
        (seed >> 8) as f32 / (1u32 << 24) as f32
    };
    let mut pts = Vec::new();
    while pts.len() < n {
        let p = Vec3::new(rnd() * 2.0 - 1.0, rnd() * 2.0 - 1.0, rnd() * 2.0 - 1.0) * r;
        if p.length() <= r {
            pts.push(p);
        }
    }
    let mut bonds = Vec::new();
    for i in 0..n {
        for j in i + 1..n {
            if pts[i].distance(pts[j]) < 0.35 * r {
                bonds.push([i as u32, j as u32]);
            }
        }
    }
    molecule(&pts, bonds)
}

#[test]
fn gpu_molecule_hits_match_the_cpu_traversal() {
    let mut s = Scene::default();
    s.settings.width = 96;
    s.settings.height = 72;
    // Two representations of one molecule, two instances, and a mesh (both surface groups).
    let mut sticks = white(Style::Licorice, 0.05);
    sticks.color = ColorBy::Chain;
    let mut balls = white(Style::BallAndStick, 0.03);
    balls.atom_scale = 0.06;
    s.add_molecule(random_molecule(120, 1.0, 7), Mat4::IDENTITY, vec![sticks, balls]);
    s.molecule_instances.push(vrt::MoleculeInstance {
        molecule: 0,
        transform: Mat4::from_scale_rotation_translation(Vec3::new(0.7, 1.2, 0.9), Quat::from_rotation_z(0.8), Vec3::new(0.9, 0.3, -0.5)),
        representations: vec![white(Style::SpaceFilling, 0.0)],
        assembly: None,
        visible: true,
    });
    s.add_mesh(quad(flat([0.5; 3], 1.0)), Mat4::from_translation(Vec3::new(0.0, 0.0, -1.2)) * scale(2.0));
    s.camera = Camera::look_at(Vec3::new(0.6, 0.8, 4.2), Vec3::ZERO, Vec3::Y, 45.0);
    let img = render_hits(&s);
    let accel = vrt::accel::SceneAccel::build(&s).unwrap();
    accel.check_layout().unwrap();
    let basis = s.camera.basis(s.settings.width as f32 / s.settings.height as f32);
    let (w, h) = (s.settings.width, s.settings.height);
    let (mut agree, mut mol_pixels) = (0usize, 0usize);
    for y in 0..h {
        for x in 0..w {
            let (o, d) = basis.ray(x as f32, y as f32, w, h);
            let tri = accel.closest_hit(o, d, 0.0, f32::INFINITY);
            let mol = accel.closest_molecule_hit(o, d, 0.0, f32::INFINITY);
            let g = img[(y * w + x) as usize];
            let (gi, gp, gt, kind) = (g[0].to_bits(), g[1].to_bits(), g[2], g[3]);
            let close = |t: f32| (gt - t).abs() <= 1e-4 * t.max(1.0);
            let same = match (tri, mol) {
                (None, None) => gi == u32::MAX,
                (Some(tr), m) if m.is_none_or(|m| tr.t < m.t) => kind == 0.0 && gi == tr.instance && gp == tr.triangle && close(tr.t),
                (_, Some(m)) => {
                    mol_pixels += 1;
                    (kind == 1.0 && gi == m.instance && gp == m.prim_ref && close(m.t)) || (gi != u32::MAX && (gt - m.t).abs() <= 1e-5 * m.t.max(1.0))
                }
                _ => unreachable!(),
            };
            agree += usize::from(same);
        }
    }
    let total = (w * h) as usize;
    assert!(mol_pixels > total / 10, "the molecules should cover much of the image ({mol_pixels} of {total})");
    assert!(agree as f64 >= 0.999 * total as f64, "{agree} of {total} pixels agree (need 99.9%)");
}

#[test]
fn sphere_inside_a_constant_box_is_attenuated_by_the_front_segment() {
    let n = 48u32;
    let mut s = analytic_scene(n);
    let alpha = 0.2f32;
    // Box [-1, 1]^3 of 8 voxels (0.25 each), black emission: it only absorbs.
    s.add_volume(constant_volume(8, 1.0), scale(2.0), constant_tf(alpha, [0.0; 3]));
    let radius = 0.45f32;
    s.add_molecule(molecule(&[Vec3::ZERO], vec![]), Mat4::IDENTITY, vec![white(Style::Licorice, radius)]);
    let sigma = -(1.0 - alpha).ln() / 0.25;
    let img = render_color(&renderer(), &s);
    let basis = s.camera.basis(1.0);
    let (mut worst, mut count) = (0.0f32, 0);
    for y in 0..n {
        for x in 0..n {
            let (o, _) = basis.ray(x as f32, y as f32, n, n);
            let rho = Vec3::new(o.x, o.y, 0.0).length();
            if rho >= radius - 0.01 || o.x.abs() > 1.0 || o.y.abs() > 1.0 {
                continue;
            }
            // Ambient 1, white: the sphere shows 1, seen through the box from z = 1 down to it.
            let front = 1.0 - (radius * radius - rho * rho).sqrt();
            let expect = (-sigma * front).exp();
            worst = worst.max((img[(y * n + x) as usize][0] - expect).abs());
            count += 1;
        }
    }
    assert!(count > 50);
    assert!(worst < 1e-3, "worst attenuation error {worst}");
}

#[test]
fn sphere_over_a_plane_casts_the_analytic_shadow() {
    let n = 64u32;
    let mut s = analytic_scene(n);
    s.settings.shadows = true;
    s.settings.ambient = 0.2;
    // Ground quad z = 0 (side 3); sphere of radius 0.35 at height 0.6; an oblique light.
    s.add_mesh(quad(flat([1.0; 3], 1.0)), scale(1.5));
    let (c, r) = (Vec3::new(-0.3, 0.1, 0.6), 0.35f32);
    s.add_molecule(molecule(&[c], vec![]), Mat4::IDENTITY, vec![white(Style::Licorice, r)]);
    let theta = 0.5f32;
    let towards_ground = Vec3::new(theta.sin(), 0.0, -theta.cos());
    s.lights.push(Light::Directional { direction: towards_ground, color: [1.0; 3], intensity: 1.0 });
    s.camera = Camera { eye: Vec3::new(0.0, 0.0, 5.0), target: Vec3::ZERO, up: Vec3::Y, projection: Projection::Orthographic { height: 3.0 } };
    let img = render_color(&renderer(), &s);
    let basis = s.camera.basis(1.0);
    let lit = 0.2 + theta.cos();
    // The shadow is the sphere's projection along the light onto z = 0: the ellipse around
    // c + (tan theta * c.z, 0) with semi-axes r / cos theta (x) and r (y).
    let centre = Vec3::new(c.x + theta.tan() * c.z, c.y, 0.0);
    let (ax, ay) = (r / theta.cos(), r);
    let (mut shadowed, mut lit_count) = (0, 0);
    for y in 0..n {
        for x in 0..n {
            let (o, _) = basis.ray(x as f32, y as f32, n, n);
            if Vec3::new(o.x - c.x, o.y - c.y, 0.0).length() < r + 0.02 || o.x.abs() > 1.45 || o.y.abs() > 1.45 {
                continue; // the sphere itself, or off the ground
            }
            let e = ((o.x - centre.x) / ax).powi(2) + ((o.y - centre.y) / ay).powi(2);
            if (e - 1.0).abs() < 0.06 {
                continue; // on the shadow's edge
            }
            let v = img[(y * n + x) as usize][0];
            if e < 1.0 {
                shadowed += 1;
                assert!((v - 0.2).abs() < 1e-3, "pixel {x},{y} lies in the shadow: {v}");
            } else {
                lit_count += 1;
                assert!((v - lit).abs() < 1e-3, "pixel {x},{y} is lit: {v} vs {lit}");
            }
        }
    }
    assert!(shadowed > 80, "{shadowed} shadow pixels");
    assert!(lit_count > 1000);
}

#[test]
fn translucent_sphere_shows_both_of_its_surfaces_and_what_lies_behind() {
    // Opacity a, ambient 1, white over a red quad: the pixel through the sphere's centre is
    // a (front) + (1 - a) a (back) white over (1 - a)^2 red.
    let n = 32u32;
    let mut s = analytic_scene(n);
    s.settings.transparency = true;
    let a = 0.4f32;
    let mut rep = white(Style::Licorice, 0.5);
    rep.material.opacity = a;
    s.add_molecule(molecule(&[Vec3::ZERO], vec![]), Mat4::IDENTITY, vec![rep]);
    s.add_mesh(quad(flat([1.0, 0.0, 0.0], 1.0)), Mat4::from_translation(Vec3::new(0.0, 0.0, -1.0)));
    let img = render_color(&renderer(), &s);
    let c = img[(n / 2 * n + n / 2) as usize];
    let white_part = a + (1.0 - a) * a;
    let red = (1.0 - a) * (1.0 - a);
    assert!((c[0] - (white_part + red)).abs() < 1e-3 && (c[1] - white_part).abs() < 1e-3, "{c:?}");
    assert!((c[3] - 1.0).abs() < 1e-4);
}
