//! TOML scene files: the example scenes, errors, and save/load round trips.

use std::path::{Path, PathBuf};

use glam::{Mat4, Quat, Vec3};
use vrt_core::io::{load_volume_with, LoadOptions, RawSpec};
use vrt_core::scene_file::{load_scene, load_scene_str, save_scene, scene_to_string};
use vrt_core::{default_scene, Camera, Light, Material, Projection, Scene, SceneError, TransferFunction, VoxelType};

fn data(name: &str) -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/data/")).join(name)
}

fn tmp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("vrt-scene-{}-{}", name, std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn close_mat(a: &Mat4, b: &Mat4) -> bool {
    a.to_cols_array().iter().zip(b.to_cols_array().iter()).all(|(x, y)| (x - y).abs() <= 1e-4 * x.abs().max(1.0))
}

fn same_tf(a: &TransferFunction, b: &TransferFunction) -> bool {
    a.points.len() == b.points.len()
        && (a.opacity_scale - b.opacity_scale).abs() < 1e-6
        && a.points
            .iter()
            .zip(&b.points)
            .all(|(p, q)| (p.value - q.value).abs() <= 1e-6 * p.value.abs().max(1.0) && p.rgba.iter().zip(q.rgba).all(|(x, y)| (x - y).abs() < 1e-6))
}

/// Asserts that two scenes have the same content.
fn assert_same(a: &Scene, b: &Scene) {
    assert_eq!(a.volumes.len(), b.volumes.len());
    assert_eq!(a.meshes.len(), b.meshes.len());
    assert_eq!(a.volume_instances.len(), b.volume_instances.len());
    assert_eq!(a.mesh_instances.len(), b.mesh_instances.len());
    for (va, vb) in a.volumes.iter().zip(&b.volumes) {
        assert_eq!(va.name, vb.name);
        assert_eq!(va.dims, vb.dims);
        assert_eq!(va.data, vb.data);
        assert_eq!(va.origin, vb.origin);
        assert_eq!(va.axes, vb.axes);
    }
    for (ma, mb) in a.meshes.iter().zip(&b.meshes) {
        assert_eq!(ma.name, mb.name);
        assert_eq!(ma.triangle_count(), mb.triangle_count());
        assert_eq!(ma.materials, mb.materials);
    }
    // Instances are grouped by volume on save; compare per volume.
    for v in 0..a.volumes.len() {
        let ia: Vec<_> = a.volume_instances.iter().filter(|i| i.volume == v).collect();
        let ib: Vec<_> = b.volume_instances.iter().filter(|i| i.volume == v).collect();
        assert_eq!(ia.len(), ib.len());
        for (x, y) in ia.iter().zip(&ib) {
            assert!(close_mat(&x.transform, &y.transform), "{} vs {}", x.transform, y.transform);
            assert!(same_tf(&x.transfer, &y.transfer), "{:?} vs {:?}", x.transfer, y.transfer);
            assert_eq!(x.display, y.display);
            assert_eq!(x.visible, y.visible);
        }
    }
    for m in 0..a.meshes.len() {
        let ia: Vec<_> = a.mesh_instances.iter().filter(|i| i.mesh == m).collect();
        let ib: Vec<_> = b.mesh_instances.iter().filter(|i| i.mesh == m).collect();
        assert_eq!(ia.len(), ib.len());
        for (x, y) in ia.iter().zip(&ib) {
            assert!(close_mat(&x.transform, &y.transform), "{} vs {}", x.transform, y.transform);
            assert_eq!(x.material_override, y.material_override);
            assert_eq!(x.visible, y.visible);
        }
    }
    assert_eq!(a.lights, b.lights);
    assert_eq!(a.camera, b.camera);
    assert_eq!(a.settings, b.settings);
}

#[test]
fn example_bucky_cow_uses_builtins() {
    let s = load_scene(&data("scenes/bucky_cow.toml")).unwrap();
    assert_eq!(s.volumes.len(), 1);
    assert_eq!(s.volumes[0].name, "bucky64");
    assert_eq!(s.volumes[0].dims, [64, 64, 64]);
    assert_eq!(s.meshes[0].name, "spot");
    assert_eq!(s.meshes[0].triangle_count(), 5856);
    assert_eq!(s.volume_instances[0].transfer, vrt_core::default_scene::bucky_transfer());
    let want = Mat4::from_translation(Vec3::new(-0.9, 0.0, 0.0)) * Mat4::from_scale(Vec3::splat(2.0));
    assert!(close_mat(&s.volume_instances[0].transform, &want));
    let cow = Mat4::from_scale_rotation_translation(Vec3::splat(1.1), Quat::from_rotation_y((-34.38f32).to_radians()), Vec3::new(0.2, -0.1, 0.1));
    assert!(close_mat(&s.mesh_instances[0].transform, &cow));
    assert_eq!(s.camera, Camera::look_at(Vec3::new(0.3, 0.8, 4.6), Vec3::new(-0.2, 0.0, 0.0), Vec3::Y, 40.0));
    assert_eq!(s.lights.len(), 1);
    s.validate().unwrap();
}

#[test]
fn example_with_files() {
    let s = load_scene(&data("scenes/files.toml")).unwrap();
    assert_eq!(s.volumes.len(), 3);
    assert_eq!(s.volume_instances.len(), 4);
    assert_eq!(s.meshes.len(), 2);
    assert_eq!(s.volumes[0].name, "EMD-3197");
    assert_eq!(s.volumes[1].dims, [32, 32, 32]);
    assert_eq!(s.volumes[2].name, "benzene HOMO");
    assert_eq!(s.meshes[1].triangle_count(), 11808);
    // Preset keyed to the statistics, with the opacity scale on top.
    let tf0 = &s.volume_instances[0].transfer;
    let mut want = TransferFunction::preset(vrt_core::Preset::Density, &s.volumes[0].stats);
    want.opacity_scale = 0.8;
    assert_eq!(tf0, &want);
    // Two instances of the raw ball; the second hidden.
    let raw: Vec<_> = s.volume_instances.iter().filter(|i| i.volume == 1).collect();
    assert_eq!(raw.len(), 2);
    assert!(raw[0].visible && !raw[1].visible);
    assert_eq!(raw[0].transfer.points.len(), 3);
    assert_eq!(s.mesh_instances[0].material_override.unwrap().opacity, 0.6);
    assert_eq!(s.mesh_instances[1].transform.w_axis.x, -2.0);
    assert_eq!(s.mesh_instances[1].transform.x_axis.x, 0.05);
    assert!(s.settings.ao.enabled && s.settings.width == 800);
    assert!(matches!(s.lights[1], Light::Point { .. }));
    // No [camera]: fitted, looking at the scene centre.
    let (lo, hi) = s.bounds().unwrap();
    assert!((s.camera.target - (lo + hi) * 0.5).length() < 1e-4);
}

fn err(text: &str) -> String {
    match load_scene_str(text, &data("scenes"), Path::new("bad.toml")) {
        Ok(_) => panic!("scene loaded:\n{text}"),
        Err(e) => {
            let s = e.to_string();
            assert!(s.contains("bad.toml"), "{s}");
            s
        }
    }
}

#[test]
fn scene_errors_name_the_files() {
    let e = err("[[volumes]]\nfile = \"../nope.mrc\"\n");
    assert!(e.contains("nope.mrc") && e.contains("volume 0"), "{e}");
    let e = err("[[volumes]]\nfile = \"../Bucky.raw\"\n");
    assert!(e.contains("Bucky.raw") && e.contains("dims"), "{e}");
    let e = err("[[meshes]]\nfile = \"../meshes/none.obj\"\n");
    assert!(e.contains("none.obj") && e.contains("mesh 0"), "{e}");
    let e = err("[[volumes]]\nbuiltin = \"teapot\"\n");
    assert!(e.contains("teapot"), "{e}");
    let e = err("[[volumes]]\nbuiltin = \"bucky\"\nfile = \"x.mrc\"\n");
    assert!(e.contains("either"), "{e}");
    let e = err("[[volumes]]\n");
    assert!(e.contains("builtin"), "{e}");
    let e = err("[[volumes]]\nbuiltin = \"bucky\"\nsize = 8\ntransfer = { preset = \"grey\", points = [] }\n");
    assert!(e.contains("preset"), "{e}");
    let e = err("[[volumes]]\nbuiltin = \"bucky\"\nsize = 8\ntransfer = { preset = \"rainbow\" }\n");
    assert!(e.contains("rainbow"), "{e}");
    let e = err("[[volumes]]\nbuiltin = \"bucky\"\nsize = 8\ntransform = { matrix = [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]], scale = 2 }\n");
    assert!(e.contains("matrix"), "{e}");
    let e = err("[[volumes]]\nbuiltin = \"bucky\"\nsize = 8\ntransform = { scale = 0 }\n");
    assert!(e.contains("scale"), "{e}");
    let e = err("[[volumes]]\nbuiltin = \"bucky\"\nsize = 8\ntransfom = { scale = 2 }\n");
    assert!(e.contains("transfom"), "unknown keys are reported: {e}");
    let e = err("[settings]\nwidht = 640\n");
    assert!(e.contains("settings.widht"), "{e}");
    let e = err("[settings.ao]\nenable = true\n");
    assert!(e.contains("settings.ao.enable"), "{e}");
    let e = err("[settings]\nwidth = 0\n");
    assert!(e.contains("resolution"), "{e}");
    let e = err("[camera]\neye = [0, 0, 1]\ntarget = [0, 0, 1]\nup = [0, 1, 0]\nprojection = { type = \"perspective\", fov_y_deg = 40 }\n");
    assert!(e.contains("coincide"), "{e}");
    let e = err("this is = not toml [");
    assert!(e.contains("bad.toml"), "{e}");
    let e = err("[[meshes]]\nbuiltin = \"spot\"\nmaterial = { diffuse = [1, 1, 1], opacity = 2 }\n");
    assert!(e.contains("opacity"), "{e}");
    // The path tracer's per-volume medium keys.
    let e = err("[[volumes]]\nbuiltin = \"bucky\"\nsize = 8\nalbedo = 1.5\n");
    assert!(e.contains("albedo = 1.5") && e.contains("[0, 1]") && e.contains("volume 0"), "{e}");
    let e = err("[[volumes]]\nbuiltin = \"bucky\"\nsize = 8\ninstances = [{ anisotropy = -1.0 }]\n");
    assert!(e.contains("anisotropy = -1") && e.contains("|g| < 1"), "{e}");
    let e = err("version = 99\n");
    assert!(e.contains("version"), "{e}");
    // A missing scene file.
    let e = load_scene(&data("scenes/nope.toml")).unwrap_err();
    assert!(matches!(e, SceneError::SceneFile { .. }) && e.to_string().contains("nope.toml"));
}

#[test]
fn defaults_when_sections_are_missing() {
    let s = load_scene_str("[[volumes]]\nbuiltin = \"bucky\"\nsize = 8\n", Path::new("."), Path::new("x.toml")).unwrap();
    assert_eq!(s.lights.len(), 1, "a default light");
    assert_eq!(s.settings, vrt_core::RenderSettings::default());
    let s = load_scene_str("lights = []\n", Path::new("."), Path::new("x.toml")).unwrap();
    assert!(s.lights.is_empty() && s.volumes.is_empty());
}

#[test]
fn round_trip_default_scene() {
    let mut s = default_scene();
    // More instances, hidden ones, material overrides, a sheared transform, other settings.
    s.volume_instances.push(vrt_core::VolumeInstance {
        volume: 0,
        transform: Mat4::from_rotation_x(0.3) * Mat4::from_scale(Vec3::new(1.0, 2.0, 3.0)),
        transfer: TransferFunction::grey(0.0, 200.0, 0.4),
        visible: false,
        display: vrt_core::VolumeDisplay {
            dvr: false,
            isosurfaces: vec![vrt_core::Isosurface { opacity: 0.5, color: [0.2, 0.4, 0.6], ..vrt_core::Isosurface::new(100.0) }],
            lit: true,
            shadows: true,
            clip_planes: vec![vrt_core::ClipPlane { point: [1.0, 2.0, 3.0], normal: [0.0, 0.0, -1.0] }],
            clip_box: Some(vrt_core::ClipBox { min: [0.0, 1.0, 2.0], max: [10.0, 11.0, 12.0] }),
            color_by: Some(vrt_core::ColorByVolume { volume: 0, map: vrt_core::ColorMap::Viridis, range: Some([10.0, 90.0]) }),
            albedo: Some(0.6),
            anisotropy: Some(-0.3),
        },
    });
    s.mesh_instances[0].material_override =
        Some(Material { diffuse: [0.9, 0.2, 0.1], specular: [0.5; 3], shininess: 10.0, opacity: 0.5, ..Default::default() });
    let mut shear = Mat4::from_translation(Vec3::new(1.0, 2.0, 3.0));
    shear.y_axis.x = 0.4;
    s.mesh_instances.push(vrt_core::MeshInstance { mesh: 0, transform: shear, material_override: None, visible: true });
    s.lights.push(Light::Point { position: Vec3::new(1.0, 2.0, 3.0), color: [0.5, 0.6, 0.7], intensity: 2.0 });
    s.camera.projection = Projection::Orthographic { height: 3.5 };
    s.settings.width = 640;
    s.settings.ao.enabled = true;
    s.settings.background = [0.0, 0.0, 0.0, 0.0];
    let dir = tmp_dir("default");
    let p = dir.join("scene.toml");
    save_scene(&s, &p).unwrap();
    let text = std::fs::read_to_string(&p).unwrap();
    assert!(text.contains("builtin = \"bucky\"") && text.contains("builtin = \"spot\""), "{text}");
    assert!(text.contains("matrix"), "the sheared transform is written as a matrix:\n{text}");
    let back = load_scene(&p).unwrap();
    assert_same(&s, &back);
    // Saving again gives the same scene (the text may differ: Euler angles of +-180 degrees
    // are the same rotation).
    let p2 = dir.join("scene2.toml");
    save_scene(&back, &p2).unwrap();
    assert_same(&s, &load_scene(&p2).unwrap());
}

#[test]
fn round_trip_with_files_relative_paths() {
    let s = load_scene(&data("scenes/files.toml")).unwrap();
    // Saved next to the original: the paths stay as written.
    let text = scene_to_string(&s, &data("scenes"), Path::new("files.toml")).unwrap();
    assert!(text.contains("file = \"../EMD-3197.map\""), "{text}");
    assert!(text.contains("file = \"../meshes/1crn.obj\""), "{text}");
    assert!(text.contains("type = \"u8\""), "raw layout kept:\n{text}");
    assert!(text.contains("name = \"benzene HOMO\""), "{text}");
    // Saved elsewhere: relative to the new place, and loads back the same.
    let dir = tmp_dir("files").join("sub");
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("copy.toml");
    save_scene(&s, &p).unwrap();
    let back = load_scene(&p).unwrap();
    assert_same(&s, &back);
}

#[test]
fn raw_layout_survives_a_round_trip() {
    let mut s = Scene::default();
    let spec = RawSpec { dims: [16, 16, 16], voxel_type: VoxelType::U16, big_endian: true, header_bytes: 3, spacing: [0.5, 1.0, 2.0] };
    let dir = tmp_dir("raw");
    let rp = dir.join("vol.raw");
    let mut bytes = vec![1u8, 2, 3];
    bytes.extend((0..4096u16).flat_map(|x| x.to_be_bytes()));
    std::fs::write(&rp, &bytes).unwrap();
    let v = load_volume_with(&rp, &LoadOptions { raw: Some(spec), ..Default::default() }).unwrap();
    let tf = TransferFunction::grey(0.0, 4095.0, 1.0);
    s.add_volume(v, Mat4::IDENTITY, tf);
    let p = dir.join("s.toml");
    save_scene(&s, &p).unwrap();
    let text = std::fs::read_to_string(&p).unwrap();
    assert!(text.contains("file = \"vol.raw\""), "{text}");
    let back = load_scene(&p).unwrap();
    assert_same(&s, &back);
}

#[test]
fn unsaveable_scenes_say_why() {
    let mut s = default_scene();
    s.volumes[0].name = "my volume".into();
    let e = save_scene(&s, &tmp_dir("bad").join("x.toml")).unwrap_err();
    assert!(e.to_string().contains("my volume") && e.to_string().contains("no source"), "{e}");
    let mut s = default_scene();
    s.meshes[0].name = "cow".into();
    let e = save_scene(&s, &tmp_dir("bad").join("y.toml")).unwrap_err();
    assert!(e.to_string().contains("cow") && e.to_string().contains("no source"), "{e}");
}

/// A volume's `precision` key: parsed, saved again, and a bad value named.
#[test]
fn volume_precision_key_round_trips() {
    use vrt_core::precision::Precision;
    let text = "[[volumes]]\nbuiltin = \"bucky\"\nsize = 8\nprecision = \"f32\"\n";
    let s = load_scene_str(text, Path::new("."), Path::new("p.toml")).unwrap();
    assert_eq!(s.volumes[0].precision, Precision::F32);
    let saved = scene_to_string(&s, Path::new("."), Path::new("p.toml")).unwrap();
    assert!(saved.contains("precision = \"f32\""), "{saved}");
    let back = load_scene_str(&saved, Path::new("."), Path::new("p.toml")).unwrap();
    assert_eq!(back.volumes[0].precision, Precision::F32);
    let plain = load_scene_str("[[volumes]]\nbuiltin = \"bucky\"\nsize = 8\n", Path::new("."), Path::new("p.toml")).unwrap();
    assert_eq!(plain.volumes[0].precision, Precision::Auto);
    assert!(!scene_to_string(&plain, Path::new("."), Path::new("p.toml")).unwrap().contains("precision"));
    let e = err("[[volumes]]\nbuiltin = \"bucky\"\nsize = 8\nprecision = \"f64\"\n");
    assert!(e.contains("precision") && e.contains("f64") && e.contains("auto, u8 or f32"), "{e}");
}
