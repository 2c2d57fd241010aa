//! The derived-geometry cache front ends use (`molecule::derived::DerivedGeometry`): attach adds
//! the cartoon meshes and surface volumes, detach takes exactly those out again, an unchanged
//! scene rebuilds nothing, a moved molecule moves its meshes without a rebuild, and a style
//! change or `update_for_frame` rebuilds. Also the first picture as the library adds it.

use std::path::PathBuf;

use glam::{Mat4, Vec3};
use vrt_core::first_picture_molecule::add_molecule_first_picture;
use vrt_core::molecule::derived::{add_derived_geometry, DerivedGeometry};
use vrt_core::molecule::{load_molecule, Representation, Selection, Style};
use vrt_core::{Mesh, Scene};

fn data(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/data").join(name)
}

fn tiny_mesh() -> Mesh {
    Mesh { positions: vec![Vec3::ZERO, Vec3::X, Vec3::Y], normals: vec![Vec3::Z; 3], indices: vec![[0, 1, 2]], ..Default::default() }
}

#[test]
fn attach_and_detach_keep_the_scene_its_own() {
    let mut s = Scene::default();
    s.add_mesh(tiny_mesh(), Mat4::IDENTITY);
    let (i, reason) = add_molecule_first_picture(&mut s, load_molecule(&data("3pqr.pdb")).unwrap(), Mat4::IDENTITY, None);
    assert!(reason.contains("cartoon by chain"), "{reason}");
    assert_eq!(s.molecule_instances[i].representations[0].style, Style::Cartoon);
    assert!(s.settings.ao.enabled && s.settings.ambient >= 0.35);

    let mut d = DerivedGeometry::default();
    assert!(d.attach(&mut s).unwrap(), "the first attach builds");
    let st = d.stats();
    assert!(st.cartoon.meshes >= 1 && st.cartoon.triangles > 1000, "{st:?}");
    assert_eq!(s.meshes.len(), 1 + st.cartoon.meshes);
    assert_eq!(s.mesh_instances.len(), 1 + st.cartoon.mesh_instances);
    // The derived mesh instance points at the derived mesh.
    assert_eq!(s.mesh_instances[1].mesh, 1);
    let tris = s.meshes[1].indices.len();
    d.detach(&mut s);
    assert_eq!((s.meshes.len(), s.mesh_instances.len()), (1, 1), "detach leaves the scene's own mesh only");
    assert_eq!(s.meshes[0].indices.len(), 1);

    // Unchanged: nothing rebuilt, the same mesh back.
    assert!(!d.attach(&mut s).unwrap());
    assert_eq!(s.meshes[1].indices.len(), tris);
    d.detach(&mut s);

    // Moved: the mesh instance follows, no rebuild.
    let t = Mat4::from_translation(Vec3::new(10.0, 0.0, 0.0));
    s.molecule_instances[i].transform = t;
    assert!(!d.attach(&mut s).unwrap());
    assert_eq!(s.mesh_instances[1].transform, t);
    d.detach(&mut s);

    // A trajectory frame: rebuilt.
    d.update_for_frame(&s, s.molecule_instances[i].molecule);
    assert!(d.attach(&mut s).unwrap());
    d.detach(&mut s);

    // Style changed to space-filling: no derived geometry left.
    s.molecule_instances[i].representations[0] = Representation::new(Style::SpaceFilling);
    s.molecule_instances[i].representations.truncate(1);
    assert!(d.attach(&mut s).unwrap());
    assert!(d.stats().is_empty());
    assert_eq!(s.meshes.len(), 1);
    d.detach(&mut s);

    // A surface: one volume with an isosurface, taken out again by detach.
    let mut r = Representation::new(Style::Surface);
    r.selection = Selection::parse("resid 1-20").unwrap();
    r.surface.spacing = 1.0;
    s.molecule_instances[i].representations[0] = r;
    assert!(d.attach(&mut s).unwrap());
    assert_eq!((s.volumes.len(), s.volume_instances.len()), (1, 1));
    assert_eq!(s.volume_instances[0].display.isosurfaces.len(), 1);
    assert_eq!(s.volume_instances[0].transform, t);
    d.detach(&mut s);
    assert!(s.volumes.is_empty() && s.volume_instances.is_empty());

    // Hidden: nothing.
    s.molecule_instances[i].visible = false;
    d.attach(&mut s).unwrap();
    assert!(s.volumes.is_empty());
}

#[test]
fn the_one_shot_call_matches_the_cache() {
    let mut a = Scene::default();
    add_molecule_first_picture(&mut a, load_molecule(&data("1U19.cif")).unwrap(), Mat4::IDENTITY, None);
    let mut b = a.clone();
    let sa = add_derived_geometry(&mut a).unwrap();
    let mut d = DerivedGeometry::default();
    d.attach(&mut b).unwrap();
    assert_eq!(sa.cartoon.triangles, d.stats().cartoon.triangles);
    assert_eq!(a.meshes.len(), b.meshes.len());
    assert!(a.meshes.iter().zip(&b.meshes).all(|(x, y)| x.positions == y.positions));
}

#[test]
fn a_bad_assembly_is_an_error_naming_the_molecule_once() {
    let mut s = Scene::default();
    let (i, _) = add_molecule_first_picture(&mut s, load_molecule(&data("3pqr.pdb")).unwrap(), Mat4::IDENTITY, None);
    s.molecule_instances[i].assembly = Some("99".into());
    let mut d = DerivedGeometry::default();
    let e = d.attach(&mut s).unwrap_err();
    assert!(e.contains("99"), "{e}");
    d.detach(&mut s);
    // Not retried until the inputs change.
    assert!(!d.attach(&mut s).unwrap());
    assert!(s.meshes.is_empty());
}
