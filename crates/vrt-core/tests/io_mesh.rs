//! Every mesh of the shared data set loads.

use std::path::{Path, PathBuf};

use vrt_core::io::{is_mesh_path, is_volume_path, load_mesh};
use vrt_core::LoadErrorKind;

fn data(name: &str) -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/data/meshes/")).join(name)
}

#[test]
fn spot() {
    let m = load_mesh(&data("spot_triangulated.obj")).unwrap();
    assert_eq!(m.triangle_count(), 5856);
    m.validate().unwrap();
    let (lo, hi) = m.bounds().unwrap();
    assert!((lo.x + 0.47).abs() < 0.01 && (hi.x - 0.47).abs() < 0.01);
    assert!((lo.y + 0.74).abs() < 0.01 && (hi.y - 0.95).abs() < 0.01);
    assert!((lo.z + 0.67).abs() < 0.01 && (hi.z - 1.05).abs() < 0.01);
    assert!(!m.uvs.is_empty());
    assert_eq!(m.name, "spot_triangulated");
    assert_eq!(m.source.as_deref(), Some(data("spot_triangulated.obj").as_path()));
}

#[test]
fn bunny() {
    let m = load_mesh(&data("bunny_npm.obj")).unwrap();
    assert_eq!(m.triangle_count(), 3674);
    assert_eq!(m.positions.len(), 1839);
    m.validate().unwrap();
    let (lo, hi) = m.bounds().unwrap();
    assert!(lo.y > -0.01 && (hi.y - 9.66).abs() < 0.01);
}

#[test]
fn crambin_surface_with_orange_material() {
    let m = load_mesh(&data("1crn.obj")).unwrap();
    assert_eq!(m.triangle_count(), 11808);
    m.validate().unwrap();
    // Every triangle uses the material of 1crn.mtl: Kd 1 .648 0, opaque (Tr 1 is not transparency).
    let kd: Vec<[f32; 3]> = m.material_ids.iter().map(|&i| m.materials[i as usize].diffuse).collect();
    assert!(kd.iter().all(|&d| d == [1.0, 0.648, 0.0]));
    assert!(m.material_ids.iter().all(|&i| m.materials[i as usize].opacity == 1.0));
    let (lo, hi) = m.bounds().unwrap();
    assert!(lo.min_element() > -10.0 && hi.max_element() < 27.0);
}

#[test]
fn path_classification() {
    assert!(is_mesh_path(Path::new("x/1CRN.OBJ")));
    assert!(!is_mesh_path(Path::new("x.mrc")));
    assert!(is_volume_path(Path::new("x/3pqr.ccp4.gz")));
    assert!(is_volume_path(Path::new("a.NHDR")));
    assert!(!is_volume_path(Path::new("a.obj")));
    let e = load_mesh(Path::new("not-a-mesh.mrc")).unwrap_err();
    assert!(matches!(e.kind, LoadErrorKind::UnknownFormat(_)));
    let e = load_mesh(&data("does-not-exist.obj")).unwrap_err();
    assert!(matches!(e.kind, LoadErrorKind::Io(_)) && e.to_string().contains("does-not-exist.obj"));
}
