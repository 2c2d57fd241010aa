//! Gaussian cube files.

use std::path::PathBuf;

use glam::Vec3;
use vrt_core::io::{cube, load_volume, load_volume_with, LoadOptions, Units};
use vrt_core::{LoadErrorKind, Volume};

fn data(name: &str) -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/data/")).join(name)
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("vrt-io-cube-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

fn assert_vec(a: Vec3, b: Vec3, tol: f32) {
    assert!((a - b).abs().max_element() <= tol, "{a} != {b}");
}

const BOHR: f32 = 0.529_177_2;

#[test]
fn h2o_elf_bohr() {
    let v = load_volume(&data("h2o-elf.cube")).unwrap();
    assert_eq!(v.dims, [40, 40, 40]);
    assert!(v.format.contains("units bohr"), "{}", v.format);
    assert_vec(v.voxel_size(), Vec3::splat(0.283459 * BOHR), 1e-6);
    assert_vec(v.origin, Vec3::ZERO, 0.0);
    assert!((v.stats.min - -0.015082).abs() < 1e-6 && (v.stats.max - 0.99631).abs() < 1e-6);
    // z fastest in the file: the second value in the file is voxel (0, 0, 1).
    assert_eq!(v.value(0, 0, 0), -0.10129e-3);
    assert_eq!(v.value(0, 0, 1), 0.19012e-3);
    assert_eq!(v.value(0, 0, 6), -0.26828e-3);
}

#[test]
fn benzene_orbital_cube_negative_natoms() {
    let v = load_volume(&data("benzene-homo.cube")).unwrap();
    assert_eq!(v.dims, [55, 55, 40]);
    assert!(v.format.contains("12 atoms") && v.format.contains("MO 21"), "{}", v.format);
    assert_vec(v.voxel_size(), Vec3::splat(0.333333 * BOHR), 1e-6);
    assert_vec(v.origin, Vec3::new(-9.021977, -9.069442, -6.512782) * BOHR, 1e-5);
    // Positive and negative lobes of the same size.
    assert!(v.stats.min < -0.2 && v.stats.max > 0.2);
    assert!((v.stats.min + v.stats.max).abs() < 1e-3);
    // The first value after the `1 21` line.
    assert_eq!(v.value(0, 0, 0), 1.35128e-12);
    assert_eq!(v.value(0, 0, 1), 2.61767e-12);
}

/// Reads 3ek3's data section the slow way: 13-character fields.
fn fixed_width_values(text: &str, skip_lines: usize) -> Vec<f32> {
    let mut out = Vec::new();
    for line in text.lines().skip(skip_lines) {
        let b = line.trim_end().as_bytes();
        for c in b.chunks(13) {
            out.push(std::str::from_utf8(c).unwrap().trim().parse::<f32>().unwrap());
        }
    }
    out
}

#[test]
fn ek3_touching_fixed_width_numbers() {
    let p = data("3ek3-2fofc.cub");
    let v = load_volume(&p).unwrap();
    assert_eq!(v.dims, [55, 64, 61]);
    // Positive counts: bohr. The atom lines are in A (they equal 3ek3.cif), which is noted,
    // but the grid is bohr (see ek3_density_fits_the_atoms_of_3ek3_cif).
    assert!(v.format.contains("units bohr") && v.format.contains("atom lines look like Å"), "{}", v.format);
    assert_vec(v.origin, Vec3::new(-36.5437, 27.07624, 7.03746) * BOHR, 1e-4);
    assert_vec(v.voxel_size(), Vec3::new(0.73087, 0.84613, 1.00535) * BOHR, 1e-6);
    // Every value equals a fixed-width parse of the file (z fastest).
    let text = std::fs::read_to_string(&p).unwrap();
    let want = fixed_width_values(&text, 6 + 1751);
    assert_eq!(want.len(), 55 * 64 * 61);
    let (nx, ny, nz) = (55usize, 64usize, 61usize);
    for x in 0..nx {
        for y in 0..ny {
            for z in 0..nz {
                assert_eq!(v.value(x as u32, y as u32, z as u32), want[z + nz * (y + ny * x)]);
            }
        }
    }
    assert_eq!(v.value(0, 0, 0), -5.19709e-18);
    assert!(v.stats.min < -2.0 && v.stats.max > 9.0);

    // Forcing A keeps the header numbers as they are.
    let a = load_volume_with(&p, &LoadOptions { cube_units: Some(Units::Angstrom), ..Default::default() }).unwrap();
    assert!(a.format.contains("units Å (forced)"));
    assert_vec(a.origin, Vec3::new(-36.5437, 27.07624, 7.03746), 1e-4);
    let b = load_volume_with(&data("h2o-elf.cube"), &LoadOptions { cube_units: Some(Units::Bohr), ..Default::default() }).unwrap();
    assert!(b.format.contains("units bohr (forced)"));
    assert_vec(b.voxel_size(), Vec3::splat(0.283459 * BOHR), 1e-6);
}

fn sample(v: &Volume, p: Vec3) -> Option<f32> {
    let r = (v.axes.inverse() * (p - v.origin)).round();
    if r.min_element() < 0.0 || r.x >= v.dims[0] as f32 || r.y >= v.dims[1] as f32 || r.z >= v.dims[2] as f32 {
        return None;
    }
    Some(v.value(r.x as u32, r.y as u32, r.z as u32))
}

#[test]
fn ek3_density_fits_the_atoms_of_3ek3_cif() {
    // Decides the unit of the grid independently of the file's atom lines: the atoms of the
    // mmCIF model (in A) must sit in high density. Read as bohr they do; read as A they do not.
    let v = load_volume(&data("3ek3-2fofc.cub")).unwrap();
    let cif = std::fs::read_to_string(data("3ek3.cif")).unwrap();
    let cols: Vec<&str> = cif.lines().filter(|l| l.starts_with("_atom_site.")).map(|l| l.trim()).collect();
    let col = |name: &str| cols.iter().position(|c| *c == name).unwrap();
    let (cx, cy, cz) = (col("_atom_site.Cartn_x"), col("_atom_site.Cartn_y"), col("_atom_site.Cartn_z"));
    let atoms: Vec<Vec3> = cif
        .lines()
        .filter(|l| l.starts_with("ATOM") || l.starts_with("HETATM"))
        .map(|l| {
            let t: Vec<&str> = l.split_whitespace().collect();
            Vec3::new(t[cx].parse().unwrap(), t[cy].parse().unwrap(), t[cz].parse().unwrap())
        })
        .collect();
    assert!(atoms.len() > 1500);
    let fit = |v: &Volume| {
        let vals: Vec<f32> = atoms.iter().filter_map(|&a| sample(v, a)).collect();
        let mean = vals.iter().sum::<f32>() as f64 / vals.len().max(1) as f64;
        (vals.len(), (mean - v.stats.mean) / v.stats.std)
    };
    // The map covers a part of the model only (about a third of the atoms).
    let (n, sigma) = fit(&v);
    assert!(n > 500, "{n} of {} atoms inside", atoms.len());
    assert!(sigma > 1.2, "density at the atoms is only {sigma} sigma");
    let a = load_volume_with(&data("3ek3-2fofc.cub"), &LoadOptions { cube_units: Some(Units::Angstrom), ..Default::default() }).unwrap();
    let (_, asigma) = fit(&a);
    assert!(asigma < 0.2, "the A reading fits too ({asigma} sigma)");
}

#[test]
fn unit_heuristic_cases() {
    // Water in bohr (O-H 1.81 bohr): stays bohr. In A (0.96): detected as A.
    let water_bohr = [(8, Vec3::ZERO), (1, Vec3::new(1.809, 0.0, 0.0)), (1, Vec3::new(-0.453, 1.751, 0.0))];
    let d = cube::heavy_atom_nn_median(&water_bohr).unwrap();
    assert!(d > 1.65);
    let water_a: Vec<(i32, Vec3)> = water_bohr.iter().map(|&(z, p)| (z, p * BOHR)).collect();
    let d = cube::heavy_atom_nn_median(&water_a).unwrap();
    assert!((0.85..=1.65).contains(&d));
    // Too few atoms or no heavy atom: no decision.
    assert!(cube::heavy_atom_nn_median(&water_bohr[..2]).is_none());
    assert!(cube::heavy_atom_nn_median(&[(1, Vec3::ZERO), (1, Vec3::X), (1, Vec3::Y)]).is_none());

    // End to end: a tiny cube with water in A but positive counts: read as bohr, with a note.
    let mut s = String::from("title\ncomment\n    3    0.0 0.0 0.0\n    2 0.5 0.0 0.0\n    2 0.0 0.5 0.0\n    2 0.0 0.0 0.5\n");
    for (z, p) in &water_a {
        s += &format!("{z} 0.0 {} {} {}\n", p.x, p.y, p.z);
    }
    s += "1 2 3 4 5 6 7 8\n";
    let p = tmp("water-a.cube");
    std::fs::write(&p, &s).unwrap();
    let v = load_volume(&p).unwrap();
    assert_vec(v.voxel_size(), Vec3::splat(0.5 * BOHR), 1e-6);
    assert!(v.format.contains("atom lines look like Å"), "{}", v.format);
    // Negative counts: A by convention.
    let p2 = tmp("neg.cube");
    std::fs::write(&p2, s.replace("    2 0.5", "   -2 0.5").replace("    2 0.0 0.5", "   -2 0.0 0.5").replace("    2 0.0 0.0", "   -2 0.0 0.0")).unwrap();
    let v = load_volume(&p2).unwrap();
    assert!(v.format.contains("negative counts"), "{}", v.format);
    assert_eq!(v.value(1, 0, 0), 5.0);
}

#[test]
fn several_values_per_voxel_keep_the_first() {
    let s = "t\nc\n   -1 0 0 0\n 2 1 0 0\n 1 0 1 0\n 1 0 0 1\n 6 0 0 0 0\n 2 5 6\n 1 -1 2 -2\n";
    let p = tmp("two-mos.cube");
    std::fs::write(&p, s).unwrap();
    let v = load_volume(&p).unwrap();
    assert_eq!(v.dims, [2, 1, 1]);
    assert_eq!((v.value(0, 0, 0), v.value(1, 0, 0)), (1.0, 2.0));
    assert!(v.format.contains("2 MOs"), "{}", v.format);
}

#[test]
fn truncated_and_overlong_cube() {
    let text = std::fs::read_to_string(data("h2o-elf.cube")).unwrap();
    let p = tmp("cut.cube");
    std::fs::write(&p, &text[..text.len() / 2]).unwrap();
    let e = load_volume(&p).unwrap_err();
    assert!(matches!(e.kind, LoadErrorKind::Truncated(_)), "{e}");
    assert!(e.to_string().contains("cut.cube"));
    let p = tmp("long.cube");
    std::fs::write(&p, format!("{text}\n 1.0 2.0\n")).unwrap();
    let e = load_volume(&p).unwrap_err();
    assert!(matches!(e.kind, LoadErrorKind::BadData(_)), "{e}");
    // Header cut inside the atom lines.
    let p = tmp("cut-atoms.cube");
    let head: String = text.lines().take(7).map(|l| format!("{l}\n")).collect();
    std::fs::write(&p, head).unwrap();
    assert!(matches!(load_volume(&p).unwrap_err().kind, LoadErrorKind::Truncated(_)));
}
