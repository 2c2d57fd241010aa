//! A map and the atomic model built into it line up without a transform: atoms of `3pqr.pdb`
//! lie in the high density of `3pqr.ccp4.gz`, and atoms of `3ek3.cif` in `3ek3-2fofc.cub`.
//! "High" is the map's 1%-enclosing level (the value exceeded by 1% of the grid points, the
//! level ChimeraX opens a map at: a random point of the box is above it 1% of the time) and,
//! for the usual 2Fo-Fc contour, mean + 1 standard deviation. Only atoms inside the map's box
//! count (trilinear samples).
//!
//! Measured (this test prints them):
//! - 3pqr: all 2,881 atoms inside the box; 13.0% above the 1% level (0.539), 90.6% above
//!   mean + 1 sd (0.140). The 1% level is a high contour for an X-ray map that covers little
//!   more than the model: only the best-ordered atoms reach it.
//! - 3ek3: 546 of 1,705 atoms inside the box (the cube covers about a third of the model);
//!   17.6% above the 1% level (2.13), 20.5% above mean + 1 sd (0.43). The grid is read in bohr
//!   (positive counts); read as Å (what the data provenance notes suggest) only 1.3% of the atoms
//!   in the box are above the 1% level, i.e. chance, so bohr is right; but the fit is weaker
//!   than 3pqr's, and no other scale or axis order does better (scanned 0.3..3x, both orders).
//!
//! The asserts keep a margin under these numbers and stay far above chance.

use std::path::PathBuf;

use glam::Vec3;
use vrt_core::molecule::load_molecule;
use vrt_core::Volume;

fn data(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/data").join(name)
}

/// The value exceeded by `fraction` of the finite grid points.
fn enclosing_level(v: &Volume, fraction: f64) -> f32 {
    let mut vals: Vec<f32> = (0..v.data.len()).map(|i| v.data.get(i)).filter(|x| x.is_finite()).collect();
    vals.sort_by(f32::total_cmp);
    vals[((vals.len() as f64) * (1.0 - fraction)).floor() as usize]
}

/// Trilinear value at a world point; `None` outside the grid.
fn sample(v: &Volume, p: Vec3) -> Option<f32> {
    let ijk = v.axes.inverse() * (p - v.origin);
    let [nx, ny, nz] = v.dims;
    if ijk.min_element() < 0.0 || ijk.x > (nx - 1) as f32 || ijk.y > (ny - 1) as f32 || ijk.z > (nz - 1) as f32 {
        return None;
    }
    let i0 = ijk.floor().as_uvec3();
    let f = ijk - ijk.floor();
    let mut acc = 0.0;
    for c in 0..8u32 {
        let (dx, dy, dz) = (c & 1, (c >> 1) & 1, (c >> 2) & 1);
        let (x, y, z) = ((i0.x + dx).min(nx - 1), (i0.y + dy).min(ny - 1), (i0.z + dz).min(nz - 1));
        let w = if dx == 1 { f.x } else { 1.0 - f.x } * if dy == 1 { f.y } else { 1.0 - f.y } * if dz == 1 { f.z } else { 1.0 - f.z };
        acc += w * v.value(x, y, z);
    }
    Some(acc)
}

/// (atoms inside the map's box, fraction of those above the 1%-enclosing level).
fn fit(map: &str, model: &str) -> (usize, f64, f64) {
    fit_with(map, model, &Default::default())
}

fn fit_with(map: &str, model: &str, opts: &vrt_core::io::LoadOptions) -> (usize, f64, f64) {
    let v = vrt_core::io::load_volume_with(&data(map), opts).unwrap();
    let m = load_molecule(&data(model)).unwrap();
    let level = enclosing_level(&v, 0.01);
    let vals: Vec<f32> = m.atoms.iter().filter_map(|a| sample(&v, a.position)).collect();
    let above = vals.iter().filter(|&&x| x >= level).count();
    let sigma1 = (v.stats.mean + v.stats.std) as f32;
    let above1 = vals.iter().filter(|&&x| x >= sigma1).count();
    eprintln!(
        "{model} in {map}: {} of {} atoms inside the map box, {above} above the 1% level {level}, {above1} above mean + 1 sd {sigma1}",
        vals.len(),
        m.atoms.len()
    );
    let n = vals.len().max(1) as f64;
    (vals.len(), above as f64 / n, above1 as f64 / n)
}

#[test]
fn model_3pqr_lies_in_the_density_of_its_map() {
    let (inside, frac, frac_sd) = fit("3pqr.ccp4.gz", "3pqr.pdb");
    assert_eq!(inside, 2881, "every atom lies inside the map's box");
    assert!(frac > 0.10, "only {:.1}% of the atoms lie above the 1% level (chance: 1%)", frac * 100.0);
    assert!(frac_sd > 0.85, "only {:.1}% of the atoms lie above mean + 1 sd", frac_sd * 100.0);
}

#[test]
fn model_3ek3_lies_in_the_density_of_its_cube() {
    let (inside, frac, _) = fit("3ek3-2fofc.cub", "3ek3.cif");
    assert!(inside > 400, "only {inside} atoms inside the map box");
    assert!(frac > 0.12, "only {:.1}% of the atoms lie above the 1% level (chance: 1%)", frac * 100.0);
    // Read as Å the same atoms are at chance level: the grid is in bohr.
    let o = vrt_core::io::LoadOptions { cube_units: Some(vrt_core::io::Units::Angstrom), ..Default::default() };
    let (_, frac_a, _) = fit_with("3ek3-2fofc.cub", "3ek3.cif", &o);
    assert!(frac_a < 0.05 && frac > 5.0 * frac_a, "bohr {frac} vs angstrom {frac_a}");
}
