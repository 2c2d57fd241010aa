//! The typed `Volume::file_format`: every reader sets it, and the code that used to parse the
//! human-readable `format` string (reload hints for scene files, the first picture's choice of
//! representation, builtin detection when saving) reads it instead.

use std::path::PathBuf;

use glam::{Mat3, Vec3};
use vrt_core::io::{self, load_volume, load_volume_with, LoadOptions, RawSpec, Units};
use vrt_core::{Volume, VolumeFileFormat, VoxelData, VoxelType};

fn data(name: &str) -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/data/")).join(name)
}

#[test]
fn every_reader_sets_the_file_format() {
    for (file, want) in [
        ("EMD-3197.map", VolumeFileFormat::Mrc),
        ("3pqr.ccp4.gz", VolumeFileFormat::Mrc),
        ("test.dx", VolumeFileFormat::Dx),
        ("test.dx.gz", VolumeFileFormat::Dx),
        ("h2o-elf.cube", VolumeFileFormat::Cube { forced_units: None }),
        ("BallBinary30x30x30.nrrd", VolumeFileFormat::Nrrd),
        ("BallBinary30x30x30.nhdr", VolumeFileFormat::Nrrd),
    ] {
        let v = load_volume(&data(file)).unwrap_or_else(|e| panic!("{file}: {e}"));
        assert_eq!(v.file_format, want, "{file} ({})", v.format);
        assert_eq!(v.file_format.reader(), io::volume_format(&data(file)), "{file}");
    }
    let opts = LoadOptions { cube_units: Some(Units::Bohr), ..Default::default() };
    assert_eq!(load_volume_with(&data("h2o-elf.cube"), &opts).unwrap().file_format, VolumeFileFormat::Cube { forced_units: Some(Units::Bohr) });
    let spec = RawSpec { dims: [30, 30, 30], voxel_type: VoxelType::U16, big_endian: false, header_bytes: 0, spacing: [0.5, 1.0, 2.0] };
    let opts = LoadOptions { raw: Some(spec), ..Default::default() };
    let v = load_volume_with(&data("BallBinary30x30x30.raw"), &opts).unwrap();
    assert_eq!(v.file_format, VolumeFileFormat::Raw(spec));
    assert_eq!(vrt_core::bucky::bucky_ball(16).file_format, VolumeFileFormat::Synthetic);
    assert_eq!(vrt_core::synthetic::gaussian_atoms(8, 3, 1).file_format, VolumeFileFormat::Synthetic);
    let v = Volume::new("a", [1, 1, 1], VoxelData::F32(vec![1.0]), Vec3::ZERO, Mat3::IDENTITY, "numpy float32");
    assert_eq!(v.file_format, VolumeFileFormat::InMemory);
    assert_eq!(v.file_format.reader(), None);
}

#[test]
fn reload_hints_come_from_the_typed_format_not_the_description() {
    // A big-endian i16 raw file behind a 7-byte header.
    let dir = std::env::temp_dir().join(format!("vrt-volume-format-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("be.raw");
    let mut bytes = vec![9u8; 7];
    for k in 0..8i16 {
        bytes.extend_from_slice(&(k * 100 - 300).to_be_bytes());
    }
    std::fs::write(&p, &bytes).unwrap();
    let spec = RawSpec { dims: [2, 2, 2], voxel_type: VoxelType::I16, big_endian: true, header_bytes: 7, spacing: [0.5, 0.5, 2.0] };
    let mut v = load_volume_with(&p, &LoadOptions { raw: Some(spec), ..Default::default() }).unwrap();
    // The description is for people; editing it must not change what a scene file saves.
    v.format = "edited by hand".into();
    assert_eq!(io::reload_hints(&v), (Some(spec), None));
    let mut c = load_volume_with(&data("h2o-elf.cube"), &LoadOptions { cube_units: Some(Units::Angstrom), ..Default::default() }).unwrap();
    c.format.clear();
    assert_eq!(io::reload_hints(&c), (None, Some(Units::Angstrom)));
    let d = load_volume(&data("test.dx")).unwrap();
    assert_eq!(io::reload_hints(&d), (None, None));
}

#[test]
fn the_first_picture_reads_the_typed_format() {
    // A signed smooth field: as a DX file (or in memory) it is a signed field, as an MRC map a
    // density map, whatever the description says.
    let n = 10u32;
    let d: Vec<f32> = (0..n * n * n).map(|i| (i as f32 * 0.37).sin()).collect();
    let vol =
        |format: &str, ff: VolumeFileFormat| Volume::new("t", [n, n, n], VoxelData::F32(d.clone()), Vec3::ZERO, Mat3::IDENTITY, format).with_file_format(ff);
    use vrt_core::first_picture::VolumeKind;
    assert_eq!(vrt_core::auto_representation(&vol("MRC mode 2 (f32)", VolumeFileFormat::Dx)).kind, VolumeKind::Signed);
    assert_eq!(vrt_core::auto_representation(&vol("NRRD float", VolumeFileFormat::InMemory)).kind, VolumeKind::Signed);
    assert_eq!(vrt_core::auto_representation(&vol("", VolumeFileFormat::Mrc)).kind, VolumeKind::DensityMap);
    assert_eq!(vrt_core::auto_representation(&vol("", VolumeFileFormat::Nrrd)).kind, VolumeKind::Scan);
}

#[test]
fn only_a_synthetic_volume_is_saved_as_a_builtin() {
    let mut s = vrt_core::Scene::default();
    let here = std::path::Path::new(".");
    s.add_volume(vrt_core::bucky::bucky_ball(16), glam::Mat4::IDENTITY, vrt_core::TransferFunction::grey(0.0, 255.0, 0.3));
    let text = vrt_core::scene_file::scene_to_string(&s, here, here).unwrap();
    assert!(text.contains("builtin = \"bucky\""), "{text}");
    // An array that happens to be called bucky16 has no file to point at.
    let mut s = vrt_core::Scene::default();
    let v = Volume::new("bucky16", [1, 1, 1], VoxelData::F32(vec![1.0]), Vec3::ZERO, Mat3::IDENTITY, "numpy float32");
    s.add_volume(v, glam::Mat4::IDENTITY, vrt_core::TransferFunction::grey(0.0, 1.0, 0.3));
    assert!(vrt_core::scene_file::scene_to_string(&s, here, here).is_err());
}
