//! Headerless raw volumes.

use std::io::Write;
use std::path::PathBuf;

use glam::{Mat3, Vec3};
use vrt_core::io::{load_volume, load_volume_with, LoadOptions, RawSpec};
use vrt_core::{LoadErrorKind, VoxelData, VoxelType};

fn data(name: &str) -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/data/")).join(name)
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("vrt-io-raw-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

fn with(spec: RawSpec) -> LoadOptions {
    LoadOptions { raw: Some(spec), ..Default::default() }
}

#[test]
fn bucky_raw_with_spec() {
    let p = data("Bucky.raw");
    let v = load_volume_with(&p, &with(RawSpec::new([32, 32, 32], VoxelType::U8))).unwrap();
    assert_eq!(v.dims, [32, 32, 32]);
    assert_eq!((v.stats.min, v.stats.max), (0.0, 255.0));
    assert_eq!(v.name, "Bucky");
    let bytes = std::fs::read(&p).unwrap();
    assert_eq!(v.data, VoxelData::U8(bytes.clone()));
    // x fastest: voxel (x, y, z) is byte x + 32 (y + 32 z).
    assert_eq!(v.value(3, 17, 29), bytes[3 + 32 * (17 + 32 * 29)] as f32);
    // A hollow shell: empty centre, dense at radius ~12 voxels.
    let radial = |r0: f32| {
        let (mut sum, mut n) = (0f64, 0u32);
        for (i, &b) in bytes.iter().enumerate() {
            let (x, y, z) = ((i % 32) as f32, ((i / 32) % 32) as f32, (i / 1024) as f32);
            let r = ((x - 15.5).powi(2) + (y - 15.5).powi(2) + (z - 15.5).powi(2)).sqrt();
            if (r - r0).abs() < 0.5 {
                sum += b as f64;
                n += 1;
            }
        }
        sum / n as f64
    };
    assert!(radial(3.0) < 5.0 && radial(12.0) > 100.0, "{} {}", radial(3.0), radial(12.0));
    // Spacing.
    let mut s = RawSpec::new([32, 32, 32], VoxelType::U8);
    s.spacing = [0.5, 1.0, 2.0];
    let v = load_volume_with(&p, &with(s)).unwrap();
    assert_eq!(v.axes, Mat3::from_diagonal(Vec3::new(0.5, 1.0, 2.0)));
}

#[test]
fn raw_without_spec_says_what_to_pass() {
    let e = load_volume(&data("Bucky.raw")).unwrap_err();
    assert!(matches!(e.kind, LoadErrorKind::Unsupported(_)), "{e}");
    let msg = e.to_string();
    assert!(msg.contains("Bucky.raw") && msg.contains("dims") && msg.contains("type"), "{msg}");
}

#[test]
fn raw_layouts_and_errors() {
    // Big-endian u16 after a 7-byte header.
    let vals: Vec<u16> = (0..60).map(|k| k * 1000 + 3).collect();
    let mut b = vec![0xAAu8; 7];
    b.extend(vals.iter().flat_map(|x| x.to_be_bytes()));
    let p = tmp("be.raw");
    std::fs::write(&p, &b).unwrap();
    let spec = RawSpec { dims: [3, 4, 5], voxel_type: VoxelType::U16, big_endian: true, header_bytes: 7, spacing: [1.0; 3] };
    let v = load_volume_with(&p, &with(spec)).unwrap();
    assert_eq!(v.data, VoxelData::U16(vals.clone()));
    assert!(v.format.contains("big-endian") && v.format.contains("7-byte header"), "{}", v.format);
    // Gzip-compressed raw.
    let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
    gz.write_all(&b).unwrap();
    let pz = tmp("be.raw.gz");
    std::fs::write(&pz, gz.finish().unwrap()).unwrap();
    let v = load_volume_with(&pz, &with(spec)).unwrap();
    assert_eq!(v.data, VoxelData::U16(vals));
    assert_eq!(v.name, "be");
    // Wrong dims: too few bytes, too many bytes.
    let mut big = spec;
    big.dims = [3, 4, 6];
    let e = load_volume_with(&p, &with(big)).unwrap_err();
    assert!(matches!(e.kind, LoadErrorKind::Truncated(_)), "{e}");
    let e = load_volume_with(&pz, &with(big)).unwrap_err();
    assert!(matches!(e.kind, LoadErrorKind::Truncated(_)), "{e}");
    let mut small = spec;
    small.dims = [3, 4, 4];
    let e = load_volume_with(&p, &with(small)).unwrap_err();
    assert!(matches!(e.kind, LoadErrorKind::BadData(_)), "{e}");
    let e = load_volume_with(&pz, &with(small)).unwrap_err();
    assert!(matches!(e.kind, LoadErrorKind::BadData(_)), "{e}");
    // Overflowing and over-the-cap dims, before any allocation.
    let mut huge = spec;
    huge.dims = [u32::MAX, u32::MAX, u32::MAX];
    let e = load_volume_with(&p, &with(huge)).unwrap_err();
    assert!(matches!(e.kind, LoadErrorKind::TooLarge(_)), "{e}");
    huge.dims = [4096, 4096, 4096];
    let e = load_volume_with(&p, &with(huge)).unwrap_err();
    assert!(matches!(e.kind, LoadErrorKind::TooLarge(_)), "{e}");
    let e = load_volume_with(&p, &LoadOptions { max_bytes: 100, raw: Some(spec), ..Default::default() }).unwrap_err();
    assert!(matches!(e.kind, LoadErrorKind::TooLarge(_)), "{e}");
    // Zero dims, bad spacing, empty file.
    let mut z = spec;
    z.dims = [0, 4, 5];
    assert!(matches!(load_volume_with(&p, &with(z)).unwrap_err().kind, LoadErrorKind::BadHeader(_)));
    let mut sp = spec;
    sp.spacing = [1.0, 0.0, 1.0];
    assert!(matches!(load_volume_with(&p, &with(sp)).unwrap_err().kind, LoadErrorKind::BadHeader(_)));
    let pe = tmp("empty.raw");
    std::fs::write(&pe, b"").unwrap();
    assert!(matches!(load_volume_with(&pe, &with(spec)).unwrap_err().kind, LoadErrorKind::Truncated(_)));
    // f32 with NaNs: counted; all NaN: an error.
    let f: Vec<u8> = (0..8).flat_map(|k| if k % 3 == 0 { f32::NAN } else { k as f32 }.to_le_bytes()).collect();
    let pf = tmp("nan.raw");
    std::fs::write(&pf, &f).unwrap();
    let v = load_volume_with(&pf, &with(RawSpec::new([2, 2, 2], VoxelType::F32))).unwrap();
    assert_eq!(v.stats.nan_count, 3);
    let f: Vec<u8> = (0..8).flat_map(|_| f32::NAN.to_le_bytes()).collect();
    std::fs::write(&pf, &f).unwrap();
    let e = load_volume_with(&pf, &with(RawSpec::new([2, 2, 2], VoxelType::F32))).unwrap_err();
    assert!(matches!(e.kind, LoadErrorKind::BadData(_)) && e.to_string().contains("NaN"), "{e}");
}
