//! Regression tests of issue 14: hostile inputs fail cleanly and early, valid degenerate scenes
//! build, and placements that f32 cannot resolve are named errors. Each test failed on the code
//! before the fix (noted per test).

use std::path::{Path, PathBuf};

use glam::{Mat3, Mat4, Vec3};
use vrt_core::accel::reference::{brute_force_closest_hit, brute_force_volume_intervals};
use vrt_core::accel::{SceneAccel, TRAVERSAL_STACK_SIZE};
use vrt_core::io::{load_mesh, load_volume, load_volume_with, LoadOptions};
use vrt_core::{LoadErrorKind, Material, Mesh, MeshInstance, Scene, TransferFunction, Volume, VolumeInstance, VoxelData};

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("vrt-robustness-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

fn write(name: &str, bytes: &[u8]) -> PathBuf {
    let p = tmp(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

// ---------------------------------------------------------------------------------------------
// Readers: non-regular files, caps before allocation.

/// `/dev/zero` under every extension is refused from its metadata, before a byte is read.
/// Before: `.obj`, `.dx`, `.cube` and `.toml` read until memory ran out.
#[cfg(unix)]
#[test]
fn device_files_are_refused_under_every_extension() {
    if !Path::new("/dev/zero").exists() {
        return;
    }
    for ext in ["obj", "dx", "cube", "mrc", "nrrd", "toml"] {
        let link = tmp(&format!("zero.{ext}"));
        let _ = std::fs::remove_file(&link);
        std::os::unix::fs::symlink("/dev/zero", &link).unwrap();
        let t = std::time::Instant::now();
        let msg = match ext {
            "obj" => load_mesh(&link).expect_err("obj").to_string(),
            "toml" => vrt_core::scene_file::load_scene(&link).expect_err("toml").to_string(),
            _ => load_volume(&link).expect_err(ext).to_string(),
        };
        assert!(msg.contains("not a regular file"), "{ext}: {msg}");
        assert!(msg.contains(&*link.to_string_lossy()), "{ext}: the message names the file: {msg}");
        assert!(t.elapsed().as_secs_f64() < 1.0, "{ext}: refused at once");
    }
}

/// A detached NRRD data file shorter than its header implies is refused from its size.
/// Before: the data were read (in 64 MiB chunks, all of them) before the size was compared.
#[test]
fn nrrd_detached_data_size_checked_before_reading() {
    write("short.raw", &[0u8; 10]);
    let p = write("short.nhdr", b"NRRD0004\ntype: float\ndimension: 3\nsizes: 512 512 512\nendian: little\nencoding: raw\ndata file: short.raw\n\n");
    let e = load_volume(&p).expect_err("short data");
    let msg = e.to_string();
    assert!(matches!(e.kind, LoadErrorKind::Truncated(_)), "{msg}");
    assert!(msg.contains("need 536870912 data bytes") && msg.contains("has only 10"), "{msg}");
    assert!(e.path.ends_with("short.raw"), "names the data file: {msg}");
}

/// One very long face line is refused before tobj sees it. Before: tobj parsed it (and with
/// longer lines tried to allocate gigabytes).
#[test]
fn obj_with_one_very_long_line_is_refused() {
    let mut text = String::from("v 0 0 0\nv 1 0 0\nv 0 1 0\nf");
    while text.len() < (1 << 20) + 64 {
        text.push_str(" 1 2 3");
    }
    text.push('\n');
    let p = write("long_line.obj", text.as_bytes());
    let e = load_mesh(&p).expect_err("long line");
    assert!(matches!(e.kind, LoadErrorKind::TooLarge(_)) && e.to_string().contains("line 4"), "{e}");
}

// ---------------------------------------------------------------------------------------------
// Numeric sanity.

fn nrrd_with_spacings(name: &str, spacings: &str) -> PathBuf {
    let mut b = format!("NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 2\nspacings: {spacings}\nencoding: raw\n\n").into_bytes();
    b.extend_from_slice(&[1, 2, 3, 4, 5, 6, 7, 8]);
    write(name, &b)
}

/// Before: `spacings: -1 nan 0` loaded with spacing 1 on the bad axes, without a word.
#[test]
fn nrrd_bad_spacings_are_named() {
    let e = load_volume(&nrrd_with_spacings("sp_bad.nrrd", "-1 nan 0")).expect_err("zero spacing").to_string();
    assert!(e.contains("spacings") && e.contains("axis 2"), "{e}");
    let e = load_volume(&nrrd_with_spacings("sp_inf.nrrd", "1 inf 1")).expect_err("infinite spacing").to_string();
    assert!(e.contains("axis 1"), "{e}");
    // NaN is NRRD's "unknown": unit spacing, said in the format string.
    let v = load_volume(&nrrd_with_spacings("sp_nan.nrrd", "2 nan 3")).unwrap();
    assert_eq!(v.voxel_size(), Vec3::new(2.0, 1.0, 3.0));
    assert!(v.format.contains("spacing of axis 1 unknown"), "{}", v.format);
    // A negative spacing mirrors its axis, and is said.
    let v = load_volume(&nrrd_with_spacings("sp_neg.nrrd", "-1 1 1")).unwrap();
    assert_eq!(v.axes.x_axis, Vec3::new(-1.0, 0.0, 0.0));
    assert!(v.format.contains("mirrored"), "{}", v.format);
}

fn set_i32(b: &mut [u8], word: usize, v: i32) {
    b[4 * (word - 1)..4 * word].copy_from_slice(&v.to_le_bytes());
}

fn set_f32(b: &mut [u8], word: usize, v: f32) {
    b[4 * (word - 1)..4 * word].copy_from_slice(&v.to_le_bytes());
}

/// A 2x2x2 mode-0 MRC with 1 Å voxels.
fn small_mrc() -> Vec<u8> {
    let mut b = vec![0u8; 1024 + 8];
    for (w, v) in [(1, 2), (2, 2), (3, 2), (4, 0), (8, 2), (9, 2), (10, 2), (17, 1), (18, 2), (19, 3)] {
        set_i32(&mut b, w, v);
    }
    for w in 11..=13 {
        set_f32(&mut b, w, 2.0);
    }
    for w in 14..=16 {
        set_f32(&mut b, w, 90.0);
    }
    b[208..212].copy_from_slice(b"MAP ");
    b[212..216].copy_from_slice(&[0x44, 0x44, 0, 0]);
    for (i, x) in b[1024..].iter_mut().enumerate() {
        *x = i as u8 + 1;
    }
    b
}

/// Before: NSTART = 2^31 (or an ORIGIN of 1e38) loaded, and rendered blank with exit 0.
#[test]
fn far_placements_are_named_errors() {
    let ok = write("near.mrc", &small_mrc());
    assert!(load_volume(&ok).is_ok());
    let mut b = small_mrc();
    set_i32(&mut b, 5, i32::MIN);
    let e = load_volume(&write("nstart.mrc", &b)).expect_err("NSTART 2^31").to_string();
    assert!(e.contains("NSTART") && e.contains("voxels from the origin"), "{e}");
    let mut b = small_mrc();
    set_f32(&mut b, 50, 1e38);
    let e = load_volume(&write("origin.mrc", &b)).expect_err("ORIGIN 1e38").to_string();
    assert!(e.contains("ORIGIN"), "{e}");
    // The same through the text formats.
    let dx = "object 1 class gridpositions counts 2 2 2\norigin 1e38 0 0\ndelta 1 0 0\ndelta 0 1 0\ndelta 0 0 1\n\
              object 2 class gridconnections counts 2 2 2\nobject 3 class array type double rank 0 items 8 data follows\n1 2 3 4 5 6 7 8\n";
    let e = load_volume(&write("far.dx", dx.as_bytes())).expect_err("DX origin 1e38").to_string();
    assert!(e.contains("origin"), "{e}");
    // A large but resolvable offset still loads: 1000 voxels out.
    let mut b = small_mrc();
    set_i32(&mut b, 5, 1000);
    let v = load_volume(&write("nstart_1000.mrc", &b)).unwrap();
    assert_eq!(v.origin.x, 1000.0);
}

/// Limits still apply through `load_volume_with` (the cap is checked before the data).
#[test]
fn memory_cap_applies_before_reading() {
    let p = write("cap.mrc", &small_mrc());
    let e = load_volume_with(&p, &LoadOptions { max_bytes: 4, ..Default::default() }).expect_err("over the cap");
    assert!(matches!(e.kind, LoadErrorKind::TooLarge(_)), "{e}");
}

// ---------------------------------------------------------------------------------------------
// BVH depth: coincident and degenerate primitives build and trace like brute force.

fn check_scene(s: &Scene) {
    let acc = SceneAccel::build(s).unwrap_or_else(|e| panic!("must build: {e}"));
    acc.check_layout().unwrap();
    let st = &acc.stats;
    assert!(st.mesh_stack_needed as usize <= TRAVERSAL_STACK_SIZE && st.volume_stack_needed as usize <= TRAVERSAL_STACK_SIZE, "{st:?}");
    // Rays through the cluster from many directions: the traversal agrees with brute force.
    let mut k = 0u32;
    for i in 0..200 {
        let a = i as f32 * 0.7;
        let b = (i as f32 * 0.37).sin();
        let o = Vec3::new(a.cos() * 3.0, b * 2.0, a.sin() * 3.0);
        let d = (Vec3::new(0.3 * (i as f32 * 1.3).sin(), 0.25 * (i as f32 * 0.9).cos(), 0.1) - o).normalize();
        let cpu = acc.closest_hit(o, d, 0.0, f32::INFINITY);
        let bf = brute_force_closest_hit(s, o, d, 0.0, f32::INFINITY);
        match (cpu, bf) {
            (None, None) => {}
            (Some(c), Some(r)) => {
                k += 1;
                assert!((c.t - r.t).abs() <= 1e-5 * r.t.max(1.0), "ray {i}: t {} vs {}", c.t, r.t);
            }
            (c, r) => panic!("ray {i}: traversal {c:?} vs brute force {r:?}"),
        }
        let vi = acc.volume_intervals(o, d, 0.0, f32::INFINITY);
        let vb = brute_force_volume_intervals(s, o, d, 0.0, f32::INFINITY);
        let tol = |t: f32| 1e-4 * (1.0 + t.abs());
        for (p, q) in [(&vi, &vb), (&vb, &vi)] {
            for x in p.iter() {
                match q.iter().find(|y| y.instance == x.instance) {
                    Some(y) => assert!((x.t_enter - y.t_enter).abs() <= tol(x.t_enter), "ray {i}: instance {}", x.instance),
                    None => assert!(x.t_exit - x.t_enter <= tol(x.t_exit), "ray {i}: instance {} missing on one side", x.instance),
                }
            }
        }
        if !s.volume_instances.is_empty() && !vb.is_empty() {
            k += 1;
        }
    }
    assert!(k > 20, "the rays should hit the cluster ({k} hits)");
}

fn mesh_scene(m: Mesh) -> Scene {
    let mut s = Scene::default();
    s.meshes.push(m);
    s.mesh_instances.push(MeshInstance { mesh: 0, transform: Mat4::IDENTITY, material_override: None, visible: true });
    s
}

/// Before: "BLAS (depth 34) is too deep ... the stack holds 32".
#[test]
fn coincident_triangles_build() {
    let p = vec![Vec3::new(-0.5, -0.5, 0.0), Vec3::new(0.5, -0.5, 0.0), Vec3::new(0.0, 0.5, 0.0)];
    let m = Mesh::from_triangles("dups", p, vec![[0, 1, 2]; 300], Material::default());
    check_scene(&mesh_scene(m));
}

/// An 800-vertex convex polygon triangulated as a fan (what tobj makes of one `f` line).
#[test]
fn fan_polygon_builds() {
    let n = 800;
    let p: Vec<Vec3> = (0..n)
        .map(|i| {
            let a = i as f32 / n as f32 * std::f32::consts::TAU;
            Vec3::new(a.cos(), a.sin(), 0.0)
        })
        .collect();
    let idx: Vec<[u32; 3]> = (1..n as u32 - 1).map(|i| [0, i, i + 1]).collect();
    check_scene(&mesh_scene(Mesh::from_triangles("fan", p, idx, Material::default())));
    // The same fan as an OBJ face line through the loader.
    let mut text = String::new();
    for i in 0..n {
        let a = i as f32 / n as f32 * std::f32::consts::TAU;
        text.push_str(&format!("v {} {} 0\n", a.cos(), a.sin()));
    }
    text.push('f');
    for i in 1..=n {
        text.push_str(&format!(" {i}"));
    }
    text.push('\n');
    let m = vrt_core::io::parse_obj_str("fan", &text).unwrap();
    assert_eq!(m.indices.len(), n - 2);
    check_scene(&mesh_scene(m));
}

/// Zero-area triangles (all three vertices in one point, or on a line) among normal ones.
#[test]
fn degenerate_triangles_build() {
    let mut p = vec![Vec3::ZERO, Vec3::X, Vec3::Y];
    let mut idx = vec![[0u32, 1, 2]];
    for i in 0..200 {
        let b = p.len() as u32;
        let q = Vec3::new(0.25, 0.25, 0.0);
        p.extend([q, q, q + Vec3::X * (i % 2) as f32 * 0.1]);
        idx.push([b, b + 1, b + 2]);
    }
    check_scene(&mesh_scene(Mesh::from_triangles("degenerate", p, idx, Material::default())));
}

/// Before: 1,000 volume instances at one place failed as too deep.
#[test]
fn coincident_instances_build() {
    let mut s = Scene::default();
    let v = Volume::new("v", [2, 2, 2], VoxelData::U8(vec![1; 8]), Vec3::splat(-0.25), Mat3::from_diagonal(Vec3::splat(0.5)), "test");
    s.volumes.push(v);
    for _ in 0..1000 {
        s.volume_instances.push(VolumeInstance {
            volume: 0,
            transform: Mat4::IDENTITY,
            transfer: TransferFunction::grey(0.0, 255.0, 1.0),
            visible: true,
            display: Default::default(),
        });
    }
    check_scene(&s);
    // And 1,000 mesh instances at one place.
    let p = vec![Vec3::new(-0.5, -0.5, 0.0), Vec3::new(0.5, -0.5, 0.0), Vec3::new(0.0, 0.5, 0.0)];
    let mut s = mesh_scene(Mesh::from_triangles("t", p, vec![[0, 1, 2]], Material::default()));
    for _ in 0..999 {
        s.mesh_instances.push(MeshInstance { mesh: 0, transform: Mat4::IDENTITY, material_override: None, visible: true });
    }
    check_scene(&s);
}

/// A volume instance moved where f32 loses its voxels is named (instance, volume, file) by
/// `Scene::validate`, before the camera that `fit_camera` made non-finite from it. Before: the
/// message was "camera eye, target and up must be finite", naming neither file nor cause.
#[test]
fn far_instance_is_named_before_the_camera() {
    let mut s = Scene::default();
    let mut v = Volume::new("far", [2, 2, 2], VoxelData::U8(vec![1; 8]), Vec3::ZERO, Mat3::IDENTITY, "test");
    v.source = Some(PathBuf::from("maps/far.mrc"));
    s.add_volume(v, Mat4::from_translation(Vec3::splat(1e37)), TransferFunction::grey(0.0, 255.0, 1.0));
    s.fit_camera();
    let e = s.validate().expect_err("far instance").to_string();
    assert!(e.contains("volume instance 0") && e.contains("far") && e.contains("maps/far.mrc") && e.contains("voxels from the world origin"), "{e}");
    // Moved back within reach, it validates; recenter() leaves such a scene alone.
    s.volume_instances[0].transform = Mat4::from_translation(Vec3::splat(100.0));
    s.fit_camera();
    s.validate().unwrap();
    assert!(vrt_core::placement::recenter(&mut s).is_none());
}

/// `vrt info --header`: an MRC map's header without its voxels (a gzip-compressed one too), and a
/// clear error for formats whose headers are not read alone.
#[test]
fn mrc_headers_are_described_without_reading_the_voxels() {
    let data = |n: &str| std::path::PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/data")).join(n);
    let full = vrt_core::io::load_volume(&data("betaGal.mrc")).unwrap();
    let h = vrt_core::info::describe_mrc_header(&data("betaGal.mrc")).unwrap();
    let [x, y, z] = full.dims;
    assert!(h.contains(&format!("{x}x{y}x{z} (x, y, z)")), "{h}");
    assert!(h.contains("mode 2") && h.contains("on the GPU"), "{h}");
    let gz = vrt_core::info::describe_mrc_header(&data("3pqr.ccp4.gz")).unwrap();
    let p = vrt_core::io::load_volume(&data("3pqr.ccp4.gz")).unwrap();
    assert!(gz.contains(&format!("{}x{}x{} (x, y, z)", p.dims[0], p.dims[1], p.dims[2])) && gz.contains("axes 2,1,3"), "{gz}");
    let e = vrt_core::info::describe_mrc_header(&data("esp.dx")).unwrap_err().to_string();
    assert!(e.contains("esp.dx") && e.contains("only MRC"), "{e}");
}
