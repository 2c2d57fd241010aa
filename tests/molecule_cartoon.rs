//! Cartoons and the first picture of molecules on the GPU: every molecule in tests/data drawn by
//! the first-picture rule covers 5-80% of a small picture, and its cartoon shows the palette hue
//! of every chain.

mod common;

use std::path::PathBuf;

use common::*;
use vrt::molecule::{load_molecule, ColorBy, Representation, Style};
use vrt::{Light, Scene};

fn data(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data").join(name)
}

/// Hue in degrees of a linear RGB colour, `None` for greys (saturation below 0.25).
fn hue(c: [f32; 3]) -> Option<f32> {
    let (mx, mn) = (c[0].max(c[1]).max(c[2]), c[0].min(c[1]).min(c[2]));
    if mx <= 1e-4 || (mx - mn) / mx < 0.25 {
        return None;
    }
    let d = mx - mn;
    let h = if mx == c[0] {
        ((c[1] - c[2]) / d).rem_euclid(6.0)
    } else if mx == c[1] {
        (c[2] - c[0]) / d + 2.0
    } else {
        (c[0] - c[1]) / d + 4.0
    };
    Some(h * 60.0)
}

fn hue_distance(a: f32, b: f32) -> f32 {
    let d = (a - b).rem_euclid(360.0);
    d.min(360.0 - d)
}

/// The molecule with the given representations, lit by the default key light, AO on, framed.
fn scene_of(name: &str, reps: Option<Vec<Representation>>, size: u32) -> (Scene, usize) {
    let m = load_molecule(&data(name)).expect("loads");
    let chains = m.chains().len();
    let mut s = Scene::default();
    s.settings.width = size;
    s.settings.height = size;
    s.settings.background = [0.0; 4];
    let reps = reps.unwrap_or_else(|| {
        let auto = vrt::first_picture_molecule::auto_molecule_representation(&m, None);
        eprintln!("{name}: {}", auto.reason);
        vrt::first_picture_molecule::apply_molecule_settings(&mut s.settings);
        auto.representations
    });
    s.add_molecule(m, glam::Mat4::IDENTITY, reps);
    s.lights.push(Light::default_key());
    s.camera = vrt::Camera::look_at(glam::Vec3::new(0.0, 0.0, 1.0), glam::Vec3::ZERO, glam::Vec3::Y, 40.0);
    s.fit_camera();
    vrt::molecule::derived::add_derived_geometry(&mut s).expect("cartoons");
    (s, chains)
}

/// (covered fraction, hues of the covered pixels).
fn picture(s: &Scene) -> (f64, Vec<f32>) {
    let img = render_color(shared_renderer(), s);
    let covered: Vec<&[f32; 4]> = img.iter().filter(|p| p[3] > 0.5).collect();
    let hues = covered.iter().filter_map(|p| hue([p[0], p[1], p[2]])).collect();
    (covered.len() as f64 / img.len() as f64, hues)
}

/// Distinct hues: 15-degree bins holding at least 1% of the covered pixels.
fn distinct_hues(hues: &[f32], covered: usize) -> usize {
    let mut bins = [0usize; 24];
    for h in hues {
        bins[(h / 15.0) as usize % 24] += 1;
    }
    bins.iter().filter(|&&b| b * 100 >= covered.max(1)).count()
}

#[test]
fn every_test_molecule_first_picture_covers_the_frame_with_a_hue_per_chain() {
    let size = 96u32;
    for name in ["3pqr.pdb", "4UPY.pdb", "1U19.cif", "3ek3.cif"] {
        let (s, chains) = scene_of(name, None, size);
        assert!(!s.meshes.is_empty(), "{name}: the first picture has a cartoon");
        let (f, hues) = picture(&s);
        let covered = (f * (size * size) as f64) as usize;
        let distinct = distinct_hues(&hues, covered);
        eprintln!("{name}: {chains} chains, {:.1}% covered, {distinct} distinct hues", 100.0 * f);
        assert!((0.05..=0.80).contains(&f), "{name}: {:.1}% of the pixels covered", 100.0 * f);
        assert!(distinct >= chains.min(8), "{name}: {distinct} distinct hues for {chains} chains");
    }
}

#[test]
fn cartoon_by_chain_shows_each_chain_palette_hue() {
    let size = 96u32;
    let mut rep = Representation::new(Style::Cartoon);
    rep.color = ColorBy::Chain;
    let (s, chains) = scene_of("4UPY.pdb", Some(vec![rep]), size);
    let m = &s.molecules[0];
    let palette = vrt::molecule::repr::atom_colors(m, &ColorBy::Chain);
    let (f, hues) = picture(&s);
    assert!((0.05..=0.80).contains(&f), "{:.1}% covered", 100.0 * f);
    let names = m.chains();
    assert_eq!(names.len(), chains);
    for c in names {
        let i = m.atoms.iter().position(|a| a.chain == c).unwrap();
        let want = hue(palette[i]).expect("palette colours have a hue");
        let n = hues.iter().filter(|&&h| hue_distance(h, want) < 12.0).count();
        assert!(n * 50 >= hues.len() / chains, "chain {c}: {n} of {} coloured pixels have its hue {want}", hues.len());
    }
}
