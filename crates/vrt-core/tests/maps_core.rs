//! CPU side of planes, zone and the isosurface mesh style: the zone mask against a brute-force
//! distance test, the planes' box sections against closed forms, and the scene-file keys.

use glam::{Mat3, Mat4, Vec3};
use vrt_core::planes::{cube_section, Planes};
use vrt_core::zone::{mask_volume, Zone};
use vrt_core::{IsoStyle, Scene, TransferFunction, Volume, VoxelData};

fn ramp(n: u32, voxel: f32) -> Volume {
    let d: Vec<u16> = (0..n * n * n).map(|i| (i % 1000) as u16 + 5).collect();
    Volume::new("ramp", [n, n, n], VoxelData::U16(d), Vec3::new(1.0, -2.0, 0.5), Mat3::from_diagonal(Vec3::splat(voxel)), "test")
}

#[test]
fn zone_mask_matches_a_brute_force_distance_test() {
    let v = ramp(20, 0.7);
    let to_world = Mat4::from_translation(Vec3::new(0.3, 0.0, -1.0)) * Mat4::from_rotation_z(0.4);
    let points = [Vec3::new(5.0, 2.0, 6.0), Vec3::new(8.0, 5.5, 4.0), Vec3::new(-50.0, 0.0, 0.0)];
    let d = 2.3;
    let out = mask_volume(&v, to_world, &points, d).unwrap();
    assert!(matches!(out.data, VoxelData::U16(_)), "the voxel type is kept");
    let (mut kept, mut masked) = (0, 0);
    for z in 0..20 {
        for y in 0..20 {
            for x in 0..20 {
                let w = to_world.transform_point3(v.index_to_world(Vec3::new(x as f32, y as f32, z as f32)));
                let near = points.iter().any(|p| p.distance(w) <= d);
                let got = out.value(x, y, z);
                if near {
                    assert_eq!(got, v.value(x, y, z), "voxel ({x}, {y}, {z}) within {d} changed");
                    kept += 1;
                } else {
                    assert_eq!(got, v.stats.min, "voxel ({x}, {y}, {z}) outside the zone kept");
                    masked += 1;
                }
            }
        }
    }
    eprintln!("zone mask: {kept} voxels kept, {masked} set to the minimum");
    assert!(kept > 100 && masked > 1000);
}

#[test]
fn zone_text_form() {
    assert_eq!(Zone::parse("3").unwrap(), Zone::new("all", 3.0));
    assert_eq!(Zone::parse("2.5:chain A").unwrap(), Zone::new("chain A", 2.5));
    assert!(Zone::parse("x").is_err());
    assert!(Zone::parse("0").is_err());
    assert!(Zone::parse("3:chain").is_err(), "a selection that does not parse is refused");
}

#[test]
fn cube_sections_are_the_closed_form_polygons() {
    // An axis plane: the square face at z = 0.3.
    let sq = cube_section(Vec3::new(0.5, 0.5, 0.3), Vec3::Z);
    assert_eq!(sq.len(), 4);
    assert!(sq.iter().all(|p| (p.z - 0.3).abs() < 1e-6));
    // Through the centre along (1, 1, 1): the regular hexagon of side sqrt(2)/2.
    let hex = cube_section(Vec3::splat(0.5), Vec3::ONE);
    assert_eq!(hex.len(), 6);
    for i in 0..6 {
        let side = hex[i].distance(hex[(i + 1) % 6]);
        assert!((side - 0.5f32.sqrt()).abs() < 1e-5, "hexagon side {side}");
    }
    // Near a corner: a triangle; outside: nothing; touching a face: that face.
    assert_eq!(cube_section(Vec3::splat(0.1), Vec3::ONE).len(), 3);
    assert!(cube_section(Vec3::splat(2.0), Vec3::ONE).is_empty());
    assert_eq!(cube_section(Vec3::new(0.5, 0.5, 1.0), Vec3::Z).len(), 4);
}

#[test]
fn planes_are_meshes_of_their_volume_and_can_be_removed() {
    let mut s = Scene::default();
    let v = ramp(10, 1.0);
    let tf = TransferFunction::grey(v.stats.min, v.stats.max, 0.5);
    let k = s.add_volume(v, Mat4::IDENTITY, tf);
    vrt_core::planes::add(&mut s, k, Planes::axes("xz")).unwrap();
    assert_eq!((s.meshes.len(), s.mesh_instances.len(), s.planes.len()), (2, 2, 1));
    // The x plane at the centre index 4.5 lies at world x = origin + 4.5.
    let m = &s.meshes[0];
    let w: Vec<Vec3> = m.positions.iter().map(|&p| s.mesh_instances[0].transform.transform_point3(p)).collect();
    assert!(w.iter().all(|p| (p.x - 5.5).abs() < 1e-4), "x plane at {w:?}");
    // Adding again replaces; removing leaves nothing.
    vrt_core::planes::add(&mut s, k, Planes::axes("y")).unwrap();
    assert_eq!((s.meshes.len(), s.planes.len()), (1, 1));
    vrt_core::planes::remove(&mut s, k);
    assert_eq!((s.meshes.len(), s.mesh_instances.len(), s.planes.len()), (0, 0, 0));
    assert!(vrt_core::planes::add(&mut s, k, Planes::axes("xx")).is_err());
    assert!(vrt_core::planes::add(&mut s, k, Planes { slab: 0, ..Planes::axes("x") }).is_err());
    assert!(vrt_core::planes::add(&mut s, 7, Planes::axes("x")).is_err());
}

fn pdb_atom(serial: u32, p: Vec3) -> String {
    format!("ATOM  {serial:>5}  CA  ALA A{serial:>4}    {:>8.3}{:>8.3}{:>8.3}  1.00  0.00           C  \n", p.x, p.y, p.z)
}

#[test]
fn scene_file_keys_round_trip() {
    let dir = std::env::temp_dir().join(format!("vrt_maps_core_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("atom.pdb"), pdb_atom(1, Vec3::new(0.0, 0.0, 0.0)) + "END\n").unwrap();
    let text = r#"
[[volumes]]
builtin = "bucky"
size = 24
isosurfaces = [{ level = 0.5, style = "mesh", line_width = 2.0 }]
zone = { molecule = 0, selection = "all", distance = 6.0 }
planes = { axes = "xy", colormap = "viridis", range = [0.0, 1.0], slab = 3, slab_mode = "mean", opacity = 0.5 }

[[molecules]]
file = "atom.pdb"
"#;
    let s = vrt_core::scene_file::load_scene_str(text, &dir, &dir.join("t.toml")).unwrap();
    let iso = &s.volume_instances[0].display.isosurfaces[0];
    assert_eq!((iso.style, iso.line_width), (IsoStyle::Mesh, 2.0));
    assert_eq!(s.volumes[0].zone, Some(Zone::new("all", 6.0)));
    assert_eq!(s.planes.len(), 1);
    assert_eq!(s.planes[0].mesh_instances.len(), 2);
    assert_eq!(s.planes[0].planes.slab, 3);
    // Saved: the planes are a key of their volume, not meshes.
    let saved = vrt_core::scene_file::scene_to_string(&s, &dir, &dir.join("t.toml")).unwrap();
    assert!(!saved.contains("[[meshes]]"), "{saved}");
    let again = vrt_core::scene_file::load_scene_str(&saved, &dir, &dir.join("t.toml")).unwrap();
    assert_eq!(again.planes[0].planes, s.planes[0].planes);
    assert_eq!(again.volumes[0].zone, s.volumes[0].zone);
    assert_eq!(again.volume_instances[0].display.isosurfaces, s.volume_instances[0].display.isosurfaces);
    // Bad keys name the problem.
    let bad = text.replace("distance = 6.0", "distance = -1.0");
    let e = vrt_core::scene_file::load_scene_str(&bad, &dir, &dir.join("t.toml")).unwrap_err().to_string();
    assert!(e.contains("volume 0") && e.contains("distance"), "{e}");
    let bad = text.replace("selection = \"all\"", "selection = \"element S\"");
    let e = vrt_core::scene_file::load_scene_str(&bad, &dir, &dir.join("t.toml")).unwrap_err().to_string();
    assert!(e.contains("matches no atom"), "{e}");
    let bad = text.replace("axes = \"xy\"", "axes = \"q\"");
    let e = vrt_core::scene_file::load_scene_str(&bad, &dir, &dir.join("t.toml")).unwrap_err().to_string();
    assert!(e.contains("axes"), "{e}");
    let bad = text.replace("line_width = 2.0", "line_width = 0.0");
    assert!(vrt_core::scene_file::load_scene_str(&bad, &dir, &dir.join("t.toml")).is_err());
    let _ = std::fs::remove_dir_all(&dir);
}
