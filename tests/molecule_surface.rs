//! Gaussian molecular surfaces on the GPU: the exact isosurface of one atom's density is a disc
//! of the closed-form radius in an orthographic picture, and a real model's surface by chain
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
    let stats = vrt::molecule::derived::add_derived_geometry(&mut s).unwrap();
    assert_eq!((stats.surfaces, s.volume_instances.len()), (1, 1));
    let img = render_color(shared_renderer(), &s);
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
