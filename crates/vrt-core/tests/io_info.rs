//! `describe_file`: what `vrt info FILE` prints.

use std::path::PathBuf;

use vrt_core::info::{describe_file, describe_file_with};
use vrt_core::io::{LoadOptions, RawSpec};
use vrt_core::{LoadErrorKind, VoxelType};

fn data(name: &str) -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/data/")).join(name)
}

fn line<'a>(text: &'a str, key: &str) -> &'a str {
    text.lines().find(|l| l.starts_with(key)).unwrap_or_else(|| panic!("no {key} line in\n{text}"))
}

#[test]
fn describes_every_volume() {
    for f in [
        "EMD-3197.map",
        "EMD-3001.map",
        "3pqr.ccp4.gz",
        "h2o-elf-nstart-origin.mrc",
        "h2o-elf-nstart-skwtrn.ccp4",
        "h2o-elf.cube",
        "benzene-homo.cube",
        "3ek3-2fofc.cub",
        "esp.dx",
        "test.dx",
        "test.dx.gz",
        "mapskewed.dx",
        "brain1_image.nrrd",
        "BallBinary30x30x30.nrrd",
        "BallBinary30x30x30.nhdr",
    ] {
        let s = describe_file(&data(f)).unwrap();
        for key in ["file:", "format:", "dims:", "type:", "voxel size:", "origin:", "axes:", "world box:", "values:", "non-finite:"] {
            line(&s, key);
        }
    }
}

#[test]
fn volume_details() {
    let s = describe_file(&data("EMD-3001.map")).unwrap();
    assert!(line(&s, "format:").contains("MRC mode 2 (f32), axes 3,1,2"), "{s}");
    assert!(line(&s, "dims:").contains("43 x 25 x 73 (78475 voxels)"), "{s}");
    assert!(line(&s, "type:").contains("f32"), "{s}");
    assert!(line(&s, "axes:").contains("NOT orthogonal") && line(&s, "axes:").contains("94.33"), "{s}");
    assert!(line(&s, "values:").contains("min -0.368143") && line(&s, "values:").contains("max 0.72161"), "{s}");
    assert!(line(&s, "non-finite:").contains("0 NaN, 0 Inf"), "{s}");

    let s = describe_file(&data("brain1_image.nrrd")).unwrap();
    assert!(line(&s, "axes:").contains("orthogonal") && line(&s, "axes:").contains("flipped along y"), "{s}");
    assert!(line(&s, "world box:").contains("min (-100, -100, -81.25) max (100, 100, 81.25)"), "{s}");
    assert!(line(&s, "type:").contains("i16"), "{s}");

    let s = describe_file(&data("h2o-elf-nstart-origin.mrc")).unwrap();
    assert!(line(&s, "origin:").contains("(1.2, 3.4, 5.6)"), "{s}");
    assert!(line(&s, "voxel size:").contains("(0.15, 0.15, 0.15)"), "{s}");
}

#[test]
fn raw_needs_options() {
    let e = describe_file(&data("Bucky.raw")).unwrap_err();
    assert!(matches!(e.kind, LoadErrorKind::Unsupported(_)));
    let o = LoadOptions { raw: Some(RawSpec::new([32, 32, 32], VoxelType::U8)), ..Default::default() };
    let s = describe_file_with(&data("Bucky.raw"), &o).unwrap();
    assert!(line(&s, "values:").contains("min 0, max 255"), "{s}");
    assert!(line(&s, "type:").contains("u8 (32.0 KiB in memory)"), "{s}");
}

#[test]
fn mesh_details() {
    let s = describe_file(&data("meshes/1crn.obj")).unwrap();
    assert!(line(&s, "format:").contains("OBJ"));
    assert!(line(&s, "triangles:").contains("11808"), "{s}");
    assert!(line(&s, "vertices:").contains("5904"), "{s}");
    assert!(s.contains("diffuse (1, 0.648, 0)") && s.contains("(11808 triangles)"), "{s}");
    line(&s, "bounds:");
    let s = describe_file(&data("meshes/spot_triangulated.obj")).unwrap();
    assert!(line(&s, "triangles:").contains("5856"), "{s}");
    assert!(line(&s, "vertices:").contains("texture coordinates"), "{s}");
    let s = describe_file(&data("meshes/bunny_npm.obj")).unwrap();
    assert!(line(&s, "triangles:").contains("3674"), "{s}");
}

/// `vrt info` states how each real map in tests/data is held on the GPU: the 8-bit types exactly,
/// the others as f16 of the range-normalised value with their largest error, which is at most a
/// 4096th of the range (half an f16 step in [0.5, 1)).
#[test]
fn info_states_the_gpu_quantisation_error_of_every_test_map() {
    let dir = std::path::PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/data"));
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| vrt_core::io::volume_format(std::path::Path::new(n)).is_some() && !n.ends_with(".raw"))
        .collect();
    names.sort();
    assert!(names.len() >= 14, "{names:?}");
    for n in &names {
        let v = vrt_core::io::load_volume(&dir.join(n)).unwrap_or_else(|e| panic!("{n}: {e}"));
        let text = vrt_core::info::describe_volume(&v);
        match vrt_core::precision::gpu_quantisation_error(&v) {
            None => assert!(matches!(v.data, vrt_core::VoxelData::U8(_) | vrt_core::VoxelData::I8(_)) && text.contains("8-bit atlas, exact"), "{n}: {text}"),
            Some(e) => {
                let (_, range) = vrt_core::precision::atlas_value_range(&v);
                // (plus the f32 rounding of normalising and back)
                assert!(e <= range / 4096.0 * 1.01, "{n}: f16 error {e} over a 4096th of the range {range}");
                assert!(text.contains("16-bit atlas") && text.contains("largest error"), "{n}: {text}");
            }
        }
    }
}
