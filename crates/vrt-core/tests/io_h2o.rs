//! The same ELF grid of water in three encodings (PyMOL's test files):
//! `h2o-elf.cube` (z fastest, bohr, origin 0), `h2o-elf-nstart-origin.mrc` (axes 2,1,3,
//! NSTART 3,4,5 and ORIGIN 1.2,3.4,5.6, invalid machine stamp) and
//! `h2o-elf-nstart-skwtrn.ccp4` (axes 2,1,3, NSTART 3,4,5, skew translation 1.2,3.4,5.6).
//!
//! The values agree voxel by voxel once the axes are unpermuted. The placement follows
//! PyMOL's own test of these files (testing/tests/jira/PYMOL-3260.py): ORIGIN replaces NSTART,
//! the skew translation adds to NSTART, and the cube sits at 0. The two maps were written with
//! deliberate offsets, so no convention puts all three at the same place: the test checks that
//! each file lands where PyMOL puts it and that the grids then coincide up to that offset.

use std::path::PathBuf;

use glam::Vec3;
use vrt_core::io::load_volume;
use vrt_core::Volume;

fn data(name: &str) -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/data/")).join(name)
}

fn assert_vec(a: Vec3, b: Vec3, tol: f32) {
    assert!((a - b).abs().max_element() <= tol, "{a} != {b}");
}

fn assert_same_values(a: &Volume, b: &Volume) {
    assert_eq!(a.dims, b.dims);
    let mut worst = 0f32;
    for i in 0..a.data.len() {
        let (x, y) = (a.data.get(i), b.data.get(i));
        let rel = (x - y).abs() / x.abs().max(y.abs()).max(1e-6);
        worst = worst.max(rel);
    }
    assert!(worst <= 1e-4, "values differ by {worst} relative");
}

#[test]
fn three_encodings_agree() {
    let cube = load_volume(&data("h2o-elf.cube")).unwrap();
    let orig = load_volume(&data("h2o-elf-nstart-origin.mrc")).unwrap();
    let skw = load_volume(&data("h2o-elf-nstart-skwtrn.ccp4")).unwrap();
    for v in [&cube, &orig, &skw] {
        assert_eq!(v.dims, [40, 40, 40]);
        assert_vec(v.voxel_size(), Vec3::splat(0.15), 1e-5);
        assert!(v.is_orthogonal());
    }
    assert!(orig.format.contains("detected"), "the MAE stamp is not trusted: {}", orig.format);
    assert_same_values(&cube, &orig);
    assert_same_values(&cube, &skw);

    // PyMOL's extents: [origin, origin + 39 * 0.15].
    let off_orig = Vec3::new(1.2, 3.4, 5.6);
    let off_skw = Vec3::new(1.8, 3.85, 6.35); // skew translation + nstart (4, 3, 5) * 0.15 after the 2,1,3 permutation
    assert_vec(cube.origin, Vec3::ZERO, 1e-6);
    assert_vec(orig.origin, off_orig, 1e-5);
    assert_vec(skw.origin, off_skw, 1e-5);
    let far = Vec3::splat(39.0);
    assert_vec(orig.index_to_world(far), off_orig + Vec3::splat(5.85), 1e-4);

    // Voxel centres coincide after removing the offsets, and the values there agree.
    for &(i, j, k) in &[(0u32, 0u32, 0u32), (39, 0, 0), (0, 39, 0), (0, 0, 39), (17, 23, 5), (20, 20, 20)] {
        let ijk = Vec3::new(i as f32, j as f32, k as f32);
        let p = cube.index_to_world(ijk);
        assert_vec(orig.index_to_world(ijk) - off_orig, p, 1e-4);
        assert_vec(skw.index_to_world(ijk) - off_skw, p, 1e-4);
        let c = cube.value(i, j, k);
        assert!((orig.value(i, j, k) - c).abs() <= 1e-4 * c.abs().max(1e-6));
    }
    // The ELF peaks near the oxygen atom (5.4887, 5.6692, 5.5307 bohr = 2.905, 3.0, 2.927 A).
    let (mut best, mut at) = (f32::MIN, 0usize);
    for i in 0..cube.data.len() {
        if cube.data.get(i) > best {
            best = cube.data.get(i);
            at = i;
        }
    }
    let ijk = Vec3::new((at % 40) as f32, ((at / 40) % 40) as f32, (at / 1600) as f32);
    let o = Vec3::new(5.488739, 5.669178, 5.530722) * 0.529177;
    assert!(cube.index_to_world(ijk).distance(o) < 1.5, "ELF maximum at {} far from O", cube.index_to_world(ijk));
}
