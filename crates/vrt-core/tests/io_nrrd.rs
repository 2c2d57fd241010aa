//! NRRD volumes: real files and synthetic headers.

use std::io::Write;
use std::path::PathBuf;

use glam::{Mat3, Vec3};
use vrt_core::io::load_volume;
use vrt_core::{LoadErrorKind, VoxelData, VoxelType};

fn data(name: &str) -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/data/")).join(name)
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("vrt-io-nrrd-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

fn assert_vec(a: Vec3, b: Vec3, tol: f32) {
    assert!((a - b).abs().max_element() <= tol, "{a} != {b}");
}

#[test]
fn brain_gzip_flipped_y() {
    let v = load_volume(&data("brain1_image.nrrd")).unwrap();
    assert_eq!(v.dims, [256, 256, 25]);
    assert_eq!(v.data.voxel_type(), VoxelType::I16);
    assert!(v.format.contains("gzip") && v.format.contains("left-posterior-superior"), "{}", v.format);
    assert_eq!((v.stats.min, v.stats.max), (0.0, 3057.0));
    // Directions (0.78125,0,0) (0,-0.78125,0) (0,0,6.5): y runs backwards.
    assert_vec(v.axes.x_axis, Vec3::new(0.78125, 0.0, 0.0), 1e-6);
    assert_vec(v.axes.y_axis, Vec3::new(0.0, -0.78125, 0.0), 1e-6);
    assert_vec(v.axes.z_axis, Vec3::new(0.0, 0.0, 6.5), 1e-6);
    assert!(v.axes.determinant() < 0.0 && v.is_orthogonal());
    assert_vec(v.origin, Vec3::new(-99.609375, 99.609375, -78.0), 1e-4);
    // The box: x and y from -100 to 100 mm, z -81.25..81.25.
    let (lo, hi) = v.world_bounds();
    assert_vec(lo, Vec3::new(-100.0, -100.0, -81.25), 1e-3);
    assert_vec(hi, Vec3::new(100.0, 100.0, 81.25), 1e-3);
    // Voxel (0, 255, 0) is at the minimum y.
    assert_vec(v.index_to_world(Vec3::new(0.0, 255.0, 0.0)), Vec3::new(-99.609375, -99.609375, -78.0), 1e-3);
}

#[test]
fn ball_attached_and_detached_agree() {
    let a = load_volume(&data("BallBinary30x30x30.nrrd")).unwrap();
    let b = load_volume(&data("BallBinary30x30x30.nhdr")).unwrap();
    assert!(b.format.contains("detached"), "{}", b.format);
    assert_eq!(a.dims, [30, 30, 30]);
    assert_eq!(a.data, b.data);
    assert_eq!(a.axes, Mat3::IDENTITY);
    assert_eq!(a.origin, Vec3::ZERO);
    // Only 0 and 257; a ball: the centre is set, the corner is not.
    let mut seen = std::collections::BTreeSet::new();
    a.data.for_each(|x| {
        seen.insert(x as i32);
    });
    assert_eq!(seen.into_iter().collect::<Vec<_>>(), vec![0, 257]);
    assert_eq!(a.value(15, 15, 15), 257.0);
    assert_eq!(a.value(0, 0, 0), 0.0);
    // The detached raw bytes are the voxels, x fastest.
    let raw = std::fs::read(data("BallBinary30x30x30.raw")).unwrap();
    let VoxelData::I16(v) = &b.data else { panic!() };
    assert!(v.iter().enumerate().all(|(i, &x)| x == i16::from_le_bytes([raw[2 * i], raw[2 * i + 1]])));
}

fn write(name: &str, header: &str, body: &[u8]) -> PathBuf {
    let p = tmp(name);
    let mut f = std::fs::File::create(&p).unwrap();
    f.write_all(header.as_bytes()).unwrap();
    f.write_all(body).unwrap();
    p
}

#[test]
fn synthetic_types_encodings_and_skips() {
    let vals: Vec<f32> = (0..24).map(|k| k as f32 * 1.5 - 7.0).collect();
    // Big-endian float with spacings.
    let be: Vec<u8> = vals.iter().flat_map(|x| x.to_be_bytes()).collect();
    let p = write("be.nrrd", "NRRD0004\ntype: float\ndimension: 3\nsizes: 2 3 4\nendian: big\nencoding: raw\nspacings: 0.5 2 3\n\n", &be);
    let v = load_volume(&p).unwrap();
    assert_eq!(v.data, VoxelData::F32(vals.clone()));
    assert_eq!(v.axes, Mat3::from_diagonal(Vec3::new(0.5, 2.0, 3.0)));
    // Double -> f32, noted.
    let d: Vec<u8> = vals.iter().flat_map(|&x| (x as f64).to_le_bytes()).collect();
    let p = write("d.nrrd", "NRRD0005\ntype: double\ndimension: 3\nsizes: 2 3 4\nendian: little\nencoding: raw\n\n", &d);
    let v = load_volume(&p).unwrap();
    assert_eq!(v.data, VoxelData::F32(vals.clone()));
    assert!(v.format.contains("converted from f64"), "{}", v.format);
    // int32 -> f32.
    let i: Vec<u8> = (0..24i32).flat_map(|x| (x * 1000 - 5).to_le_bytes()).collect();
    let p = write("i.nrrd", "NRRD0004\ntype: int\ndimension: 3\nsizes: 2 3 4\nendian: little\nencoding: raw\n\n", &i);
    assert_eq!(load_volume(&p).unwrap().data.get(23), 22995.0);
    // Text encoding, uchar, 2-D.
    let p = write("t.nrrd", "NRRD0004\n# c\ntype: uchar\ndimension: 2\nsizes: 3 2\nencoding: text\n\n1 2 3\n4 5 6\n", b"");
    let v = load_volume(&p).unwrap();
    assert_eq!(v.dims, [3, 2, 1]);
    assert_eq!(v.data, VoxelData::U8(vec![1, 2, 3, 4, 5, 6]));
    // Gzip with byte skip after decompression.
    let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::default());
    gz.write_all(&[9, 9, 9]).unwrap();
    gz.write_all(&(0..24u16).flat_map(|x| x.to_le_bytes()).collect::<Vec<u8>>()).unwrap();
    let gz = gz.finish().unwrap();
    let p = write("g.nrrd", "NRRD0004\ntype: ushort\ndimension: 3\nsizes: 2 3 4\nendian: little\nencoding: gz\nbyte skip: 3\n\n", &gz);
    assert_eq!(load_volume(&p).unwrap().data, VoxelData::U16((0..24).collect()));
    // Detached with line skip and byte skip -1.
    let dpath = tmp("det.dat");
    let mut dat = b"junk line\nmore junk\n".to_vec();
    dat.extend((0..24u8).collect::<Vec<_>>());
    std::fs::write(&dpath, &dat).unwrap();
    let p = write("det.nhdr", "NRRD0004\ntype: signed char\ndimension: 3\nsizes: 2 3 4\nencoding: raw\nline skip: 2\ndata file: det.dat\n", b"");
    assert_eq!(load_volume(&p).unwrap().data, VoxelData::I8((0..24).collect()));
    let p = write("det2.nhdr", "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 3 4\nencoding: raw\nbyte skip: -1\ndatafile: det.dat\n", b"");
    assert_eq!(load_volume(&p).unwrap().data, VoxelData::U8((0..24).collect()));
    // Oblique directions and `none`-free space origin, plus key/value pairs.
    let p = write(
        "dirs.nrrd",
        "NRRD0004\ntype: uint8\ndimension: 3\nspace: right-anterior-superior\nsizes: 2 3 4\nspace directions: (0,1,0) (-1,0,0) (0,0,2)\nspace origin: (5,6,7)\nmy key:=a: b\nencoding: raw\n\n",
        &[1u8; 24],
    );
    let v = load_volume(&p).unwrap();
    assert_eq!(v.axes, Mat3::from_cols(Vec3::Y, -Vec3::X, Vec3::new(0.0, 0.0, 2.0)));
    assert_eq!(v.origin, Vec3::new(5.0, 6.0, 7.0));
}

#[test]
fn nrrd_errors() {
    let ok_head = "NRRD0004\ntype: short\ndimension: 3\nsizes: 2 3 4\nendian: little\nencoding: raw\n\n";
    let body = vec![0u8; 48];
    let e = load_volume(&write("trunc.nrrd", ok_head, &body[..40])).unwrap_err();
    assert!(matches!(e.kind, LoadErrorKind::Truncated(_)), "{e}");
    let e = load_volume(&write("long.nrrd", ok_head, &[body.clone(), vec![1, 2]].concat())).unwrap_err();
    assert!(matches!(e.kind, LoadErrorKind::BadData(_)), "{e}");
    let e = load_volume(&write("noend.nrrd", &ok_head.replace("endian: little\n", ""), &body)).unwrap_err();
    assert!(matches!(e.kind, LoadErrorKind::BadHeader(_)), "{e}");
    let e = load_volume(&write("type.nrrd", &ok_head.replace("short", "block"), &body)).unwrap_err();
    assert!(matches!(e.kind, LoadErrorKind::Unsupported(_)), "{e}");
    let e = load_volume(&write("bz.nrrd", &ok_head.replace("raw", "bzip2"), &body)).unwrap_err();
    assert!(matches!(e.kind, LoadErrorKind::Unsupported(_)), "{e}");
    let e = load_volume(&write("dim4.nrrd", &ok_head.replace("dimension: 3", "dimension: 4").replace("2 3 4", "3 2 3 4"), &body)).unwrap_err();
    assert!(matches!(e.kind, LoadErrorKind::Unsupported(_)), "{e}");
    let e = load_volume(&write("sizes.nrrd", &ok_head.replace("2 3 4", "2 3"), &body)).unwrap_err();
    assert!(matches!(e.kind, LoadErrorKind::BadHeader(_)), "{e}");
    let e = load_volume(&write("huge.nrrd", &ok_head.replace("2 3 4", "100000 100000 100000"), &body)).unwrap_err();
    assert!(matches!(e.kind, LoadErrorKind::TooLarge(_)), "{e}");
    let e = load_volume(&write("magic.nrrd", "hello\n", b"")).unwrap_err();
    assert!(matches!(e.kind, LoadErrorKind::BadHeader(_)), "{e}");
    let e = load_volume(&write("empty.nrrd", "", b"")).unwrap_err();
    assert!(matches!(e.kind, LoadErrorKind::BadHeader(_)), "{e}");
    // A detached header whose data file is missing names the data file.
    let e = load_volume(&write("missing.nhdr", "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 3 4\nencoding: raw\ndata file: nowhere.raw\n", b"")).unwrap_err();
    assert!(matches!(e.kind, LoadErrorKind::Io(_)), "{e}");
    assert!(e.path.ends_with("nowhere.raw") && e.to_string().contains("missing.nhdr"), "{e}");
    // A corrupt gzip stream.
    let e = load_volume(&write("badgz.nrrd", &ok_head.replace("raw", "gzip"), &[0x1f, 0x8b, 8, 0, 0, 0, 0, 0, 0, 3, 0xff, 0xff, 0xff])).unwrap_err();
    assert!(matches!(e.kind, LoadErrorKind::BadData(_) | LoadErrorKind::Truncated(_)), "{e}");
}
