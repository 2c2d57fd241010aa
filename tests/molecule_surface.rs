//! Gaussian molecular surfaces on the GPU: the exact isosurface of one atom's density (computed
//! by the GPU density pass) is a disc of the closed-form radius in an orthographic picture, and a real model's surface by chain
//! shows each chain's palette hue.

mod common;

use std::path::PathBuf;

use common::*;
use glam::Vec3;
use vrt::molecule::surface::SurfaceParams;
use vrt::molecule::{Atom, ColorBy, Element, Representation, Selection, Style};
use vrt::Molecule;

fn surface_rep(color: ColorBy, spacing: f32) -> Representation {
    let mut r = Representation::new(Style::Surface);
    r.color = color;
    r.selection = Selection::parse("all").unwrap();
    r.surface = SurfaceParams { spacing, ..Default::default() };
    r
}

#[test]
fn one_atom_surface_is_a_disc_of_the_predicted_radius() {
    let n = 128u32;
    // Orthographic, 3 Å tall: the 1.40 Å sphere is a disc of 59.8 px radius.
    let mut s = analytic_scene(n);
    let c = Vec3::new(0.07, -0.05, 0.0);
    s.add_molecule(
        Molecule::from_atoms("one", vec![Atom::new(c, Element::C)], vec![]),
        glam::Mat4::IDENTITY,
        vec![surface_rep(ColorBy::Uniform([1.0; 3]), 0.25)],
    );
    // The density computed on the GPU (as `vrt render`, the viewer and Python do).
    let r = shared_renderer();
    let stats = vrt::molecule::derived::add_derived_geometry_with(&mut s, Some(vrt::gpu::GpuDensity::shared(r.device(), r.queue()))).unwrap();
    assert_eq!((stats.surfaces, s.volume_instances.len(), stats.surface_on), (1, 1, "GPU"));
    let img = render_color(r, &s);
    let covered = img.iter().filter(|p| p[3] > 0.5).count() as f32;
    let px = 3.0 / n as f32;
    let r = (covered / std::f32::consts::PI).sqrt() * px;
    let p = SurfaceParams::default();
    let want = p.sphere_radius(p.radius_scale * Element::C.vdw_radius());
    eprintln!("one-atom surface: disc radius {r:.4} Å from {covered} pixels, closed form {want:.4} Å");
    assert!((r - want).abs() < 0.01 * want, "disc radius {r}, closed form {want}");
}

#[test]
fn surface_by_chain_shows_each_chain() {
    let m = vrt::molecule::load_molecule(&PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/1U19.cif")).unwrap();
    let mut s = vrt::Scene::default();
    s.settings.width = 64;
    s.settings.height = 64;
    s.settings.background = [0.0; 4];
    let mut rep = surface_rep(ColorBy::Chain, 1.0);
    rep.selection = Selection::parse("protein").unwrap();
    let chains = m.chains().len();
    s.add_molecule(m, glam::Mat4::IDENTITY, vec![rep]);
    s.lights.push(vrt::Light::default_key());
    s.camera = vrt::Camera::look_at(Vec3::new(0.0, 0.0, 1.0), Vec3::ZERO, Vec3::Y, 40.0);
    s.fit_camera();
    let t = std::time::Instant::now();
    let stats = vrt::molecule::derived::add_derived_geometry(&mut s).unwrap();
    eprintln!("1U19 surface: {} volumes, {} voxels in {:.1} ms", stats.surfaces, stats.surface_voxels, t.elapsed().as_secs_f64() * 1e3);
    assert_eq!(stats.surfaces, chains);
    let img = render_color(shared_renderer(), &s);
    let f = img.iter().filter(|p| p[3] > 0.5).count() as f64 / img.len() as f64;
    assert!((0.05..=0.8).contains(&f), "{:.1}% covered", 100.0 * f);
}

/// A world-aligned f32 volume over [-3, 3]^3 Å (13^3 points, 0.5 Å apart) with values f(x, y, z).
fn potential(f: impl Fn(Vec3) -> f32) -> vrt::Volume {
    let n = 13u32;
    let mut d = Vec::new();
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                d.push(f(Vec3::new(i as f32, j as f32, k as f32) * 0.5 - 3.0));
            }
        }
    }
    vrt::Volume::new("potential", [n; 3], vrt::VoxelData::F32(d), Vec3::splat(-3.0), glam::Mat3::from_diagonal(Vec3::splat(0.5)), "test")
}

#[test]
fn surface_coloured_by_a_potential_map() {
    let n = 64u32;
    let r = shared_renderer();
    for linear in [false, true] {
        let mut s = analytic_scene(n);
        // The colouring volume, not drawn itself (an instance is not needed: it is uploaded).
        s.volumes.push(potential(|p| if linear { p.x } else { 0.3 }));
        let mut rep = surface_rep(ColorBy::Uniform([1.0; 3]), 0.25);
        rep.material.specular = [0.0; 3];
        rep.surface.color_by = Some(vrt::ColorByVolume { volume: 0, map: vrt::ColorMap::Viridis, range: Some([-1.5, 1.5]) });
        s.add_molecule(Molecule::from_atoms("one", vec![Atom::new(Vec3::ZERO, Element::C)], vec![]), glam::Mat4::IDENTITY, vec![rep]);
        vrt::molecule::derived::add_derived_geometry(&mut s).unwrap();
        let img = render_color(r, &s);
        let basis = s.camera.basis(1.0);
        let mut hits = 0;
        for y in 0..n {
            for x in 0..n {
                let p = img[(y * n + x) as usize];
                if p[3] < 0.999 {
                    continue;
                }
                hits += 1;
                let (o, _) = basis.ray(x as f32, y as f32, n, n);
                let value = if linear { o.x } else { 0.3 };
                let want = vrt::ColorMap::Viridis.eval((value + 1.5) / 3.0);
                let d = (0..3).map(|c| (p[c] - want[c]).abs()).fold(0.0f32, f32::max);
                // The pixel's world x is the surface point's x (orthographic view along -z).
                assert!(d < 0.03, "linear {linear}: pixel {x},{y} {p:?} vs the map's {want:?} at {value}");
            }
        }
        assert!(hits > 1000, "the surface covers {hits} pixels");
    }
}
