//! Gaussian molecular surfaces against their closed forms: one atom gives a sphere of radius
//! sigma sqrt(2 ln(1/(level + t))); two equal atoms 2a apart meet in a neck of radius
//! sqrt(2 sigma^2 ln(2/(level + 2t)) - a^2) (t: each Gaussian's value at its cutoff, subtracted). The surface is the level crossing of the grid's trilinear
//! interpolation (what the renderer's exact isosurface intersects), found by bisection.

use glam::Vec3;
use vrt_core::molecule::surface::{cutoff_tail, gaussian_density, SurfaceParams};
use vrt_core::molecule::{Atom, Element, Molecule, Selection};

#[path = "support/level_crossing.rs"]
mod level_crossing;
use level_crossing::crossing;

fn carbon(p: Vec3) -> Atom {
    Atom::new(p, Element::C)
}

fn directions() -> Vec<Vec3> {
    let mut d = Vec::new();
    for i in -1..=1 {
        for j in -1..=1 {
            for k in -1..=1 {
                if (i, j, k) != (0, 0, 0) {
                    d.push(Vec3::new(i as f32, j as f32, k as f32).normalize());
                }
            }
        }
    }
    d.push(Vec3::new(0.3, 0.5, 0.81).normalize());
    d
}

#[test]
fn one_atom_is_a_sphere_of_the_predicted_radius() {
    let c = Vec3::new(0.31, -0.17, 0.09);
    let m = Molecule::from_atoms("one", vec![carbon(c)], vec![]);
    for (spacing, tol) in [(0.25f32, 0.01f32), (0.5, 0.03)] {
        let p = SurfaceParams { spacing, ..Default::default() };
        let v = gaussian_density(&m, &Selection::default(), |_| true, &p).unwrap().unwrap();
        let sigma = p.radius_scale * Element::C.vdw_radius();
        let want = sigma * (2.0 * (1.0 / (p.level + cutoff_tail())).ln()).sqrt();
        assert!((want - p.sphere_radius(sigma)).abs() < 1e-6);
        let mut worst = 0.0f32;
        for d in directions() {
            let r = crossing(&v, c, d, p.level, 3.0 * want);
            worst = worst.max((r - want).abs() / want);
        }
        eprintln!("one atom at {spacing} Å spacing: radius {want:.4} Å, worst relative error {worst:.5}");
        assert!(worst < tol, "spacing {spacing}: crossing off by {:.2}% of {want}", 100.0 * worst);
    }
}

#[test]
fn two_atoms_meet_in_the_closed_form_neck() {
    let (centre, a) = (Vec3::new(0.13, 0.4, -0.22), 1.1f32);
    let m = Molecule::from_atoms("two", vec![carbon(centre - Vec3::X * a), carbon(centre + Vec3::X * a)], vec![]);
    let p = SurfaceParams { spacing: 0.25, ..Default::default() };
    let v = gaussian_density(&m, &Selection::default(), |_| true, &p).unwrap().unwrap();
    let sigma = p.radius_scale * Element::C.vdw_radius();
    let want = (2.0 * sigma * sigma * (2.0 / (p.level + 2.0 * cutoff_tail())).ln() - a * a).sqrt();
    for k in 0..12 {
        let t = std::f32::consts::TAU * k as f32 / 12.0;
        let d = Vec3::new(0.0, t.cos(), t.sin());
        let r = crossing(&v, centre, d, p.level, 3.0 * want);
        assert!((r - want).abs() < 0.01 * want, "neck radius {r} along {d}, closed form {want}");
    }
    // The grid's border is below the level: the surface is closed inside the box.
    let [nx, ny, nz] = v.dims;
    let border = (0..ny).flat_map(|y| (0..nz).map(move |z| (y, z))).map(|(y, z)| v.value(0, y, z).max(v.value(nx - 1, y, z))).fold(0.0f32, f32::max);
    assert!(border < 1e-3, "border density {border}");
}

#[test]
fn bad_settings_and_empty_selections() {
    let m = Molecule::from_atoms("one", vec![carbon(Vec3::ZERO)], vec![]);
    let bad = SurfaceParams { spacing: 0.0, ..Default::default() };
    assert!(gaussian_density(&m, &Selection::default(), |_| true, &bad).unwrap_err().contains("spacing"));
    let water = Selection::parse("water").unwrap();
    assert!(gaussian_density(&m, &water, |_| true, &SurfaceParams::default()).unwrap().is_none());
    // A grid too large for the spacing is refused with a message, not allocated.
    let far = Molecule::from_atoms("far", vec![carbon(Vec3::ZERO), carbon(Vec3::splat(2000.0))], vec![]);
    let e = gaussian_density(&far, &Selection::default(), |_| true, &SurfaceParams { spacing: 0.5, ..Default::default() }).unwrap_err();
    assert!(e.contains("coarser spacing"), "{e}");
}

/// Surface compute time of a real 12k-atom model (4UPY) at the default 0.5 Å spacing and at
/// 1 Å: printed for the report (the bound is loose; the test machine's cores are shared).
#[test]
fn surface_time_of_a_real_model() {
    let m = vrt_core::molecule::load_molecule(&std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/4UPY.pdb")).unwrap();
    let sel = Selection::parse("not water").unwrap();
    for spacing in [0.5f32, 1.0] {
        let p = SurfaceParams { spacing, ..Default::default() };
        let t = std::time::Instant::now();
        let v = gaussian_density(&m, &sel, |_| true, &p).unwrap().unwrap();
        let ms = t.elapsed().as_secs_f64() * 1e3;
        eprintln!("4UPY ({} atoms) surface at {spacing} Å: {:?} grid in {ms:.0} ms", m.atoms.len(), v.dims);
        assert!(ms < 20_000.0);
    }
}
