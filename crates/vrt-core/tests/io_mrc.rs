//! MRC / CCP4 maps: real files from tests/data and synthetic headers.

use std::io::Read;
use std::path::{Path, PathBuf};

use glam::Vec3;
use vrt_core::io::{load_volume, load_volume_with, mrc, LoadOptions};
use vrt_core::{LoadErrorKind, Volume, VoxelData, VoxelType};

fn data(name: &str) -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/data/")).join(name)
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("vrt-io-mrc-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

fn close(a: f32, b: f32, tol: f32) -> bool {
    (a - b).abs() <= tol * a.abs().max(b.abs()).max(1e-30)
}

fn assert_vec(a: Vec3, b: Vec3, tol: f32) {
    assert!((a - b).abs().max_element() <= tol, "{a} != {b}");
}

fn read_bytes(p: &Path) -> Vec<u8> {
    let raw = std::fs::read(p).unwrap();
    if raw.starts_with(&[0x1f, 0x8b]) {
        let mut out = Vec::new();
        flate2::read::MultiGzDecoder::new(&raw[..]).read_to_end(&mut out).unwrap();
        out
    } else {
        raw
    }
}

/// Checks every voxel against the file read directly: file index `c + nc*(r + nr*s)` holds
/// crystal coordinates with x[mapc-1] = c, x[mapr-1] = r, x[maps-1] = s.
fn check_permutation(v: &Volume, bytes: &[u8], data_offset: usize, n: [usize; 3], axes: [usize; 3]) {
    let f = |i: usize| f32::from_le_bytes(bytes[data_offset + 4 * i..data_offset + 4 * i + 4].try_into().unwrap());
    for s in 0..n[2] {
        for r in 0..n[1] {
            for c in 0..n[0] {
                let mut x = [0u32; 3];
                x[axes[0] - 1] = c as u32;
                x[axes[1] - 1] = r as u32;
                x[axes[2] - 1] = s as u32;
                assert_eq!(v.value(x[0], x[1], x[2]), f(c + n[0] * (r + n[1] * s)), "voxel c{c} r{r} s{s}");
            }
        }
    }
}

#[test]
fn emd_3197_small_em_map() {
    let v = load_volume(&data("EMD-3197.map")).unwrap();
    assert_eq!(v.dims, [20, 20, 20]);
    assert_eq!(v.data.voxel_type(), VoxelType::F32);
    assert_eq!(v.name, "EMD-3197");
    assert!(v.format.starts_with("MRC mode 2 (f32), axes 1,2,3"), "{}", v.format);
    assert_vec(v.voxel_size(), Vec3::splat(11.4), 1e-5);
    assert!(v.is_orthogonal());
    // No ORIGIN: placed by nstart = (-2, 0, 0) voxels.
    assert_vec(v.origin, Vec3::new(-22.8, 0.0, 0.0), 1e-4);
    // Header dmin / dmax / dmean.
    assert!(close(v.stats.min, -4.1337457, 1e-6) && close(v.stats.max, 5.576737, 1e-6));
    assert!((v.stats.mean - 0.7836120).abs() < 1e-5);
    assert_eq!(v.source.as_deref(), Some(data("EMD-3197.map").as_path()));
    let bytes = read_bytes(&data("EMD-3197.map"));
    check_permutation(&v, &bytes, 1024, [20, 20, 20], [1, 2, 3]);
}

#[test]
fn emd_3001_permuted_monoclinic_with_extended_header() {
    let p = data("EMD-3001.map");
    let v = load_volume(&p).unwrap();
    // n = 73 x 43 x 25 with axes 3,1,2: columns run along Z, rows along X, sections along Y.
    assert_eq!(v.dims, [43, 25, 73]);
    assert!(v.format.contains("axes 3,1,2") && v.format.contains("160-byte extended header"), "{}", v.format);
    // Voxel size = cell / m = (17.93/40, 4.71/12, 33.03/72).
    assert_vec(v.voxel_size(), Vec3::new(17.93 / 40.0, 4.71 / 12.0, 33.03 / 72.0), 1e-5);
    // beta = 94.326 degrees between a and c; the others 90.
    assert!(!v.is_orthogonal());
    let ang = |a: Vec3, b: Vec3| a.angle_between(b).to_degrees();
    assert!((ang(v.axes.x_axis, v.axes.z_axis) - 94.326).abs() < 1e-3);
    assert!((ang(v.axes.x_axis, v.axes.y_axis) - 90.0).abs() < 1e-4);
    assert!((ang(v.axes.y_axis, v.axes.z_axis) - 90.0).abs() < 1e-4);
    // a along x, b along y.
    assert_vec(v.axes.x_axis, Vec3::new(17.93 / 40.0, 0.0, 0.0), 1e-6);
    assert_vec(v.axes.y_axis, Vec3::new(0.0, 4.71 / 12.0, 0.0), 1e-6);
    // nstart (0,-21,-12) in file order -> (-21, -12, 0) in X, Y, Z.
    assert_vec(v.origin, v.axes * Vec3::new(-21.0, -12.0, 0.0), 1e-5);
    assert!(close(v.stats.min, -0.36814296, 1e-6) && close(v.stats.max, 0.72161025, 1e-6));
    let bytes = read_bytes(&p);
    check_permutation(&v, &bytes, 1024 + 160, [73, 43, 25], [3, 1, 2]);
    let h = mrc::read_header(&p).unwrap();
    assert_eq!(h.nsymbt, 160);
    assert_eq!(h.ispg, 4);
}

#[test]
fn pqr_gzip_hexagonal_permuted() {
    let p = data("3pqr.ccp4.gz");
    let v = load_volume(&p).unwrap();
    assert_eq!(v.name, "3pqr");
    assert!(v.format.contains("gzip") && v.format.contains("axes 2,1,3"), "{}", v.format);
    // n = 69 x 100 x 59, axes 2,1,3: columns along Y, rows along X.
    assert_eq!(v.dims, [100, 69, 59]);
    assert!(!v.is_orthogonal());
    let ang = |a: Vec3, b: Vec3| a.angle_between(b).to_degrees();
    assert!((ang(v.axes.x_axis, v.axes.y_axis) - 120.0).abs() < 1e-3);
    assert_vec(v.voxel_size(), Vec3::new(241.55 / 252.0, 241.55 / 252.0, 109.8625 / 120.0), 1e-5);
    // nstart (-43, -98, 13) in file order -> (-98, -43, 13) in X, Y, Z.
    assert_vec(v.origin, v.axes * Vec3::new(-98.0, -43.0, 13.0), 1e-4);
    assert!(close(v.stats.min, -0.5163028, 1e-6) && close(v.stats.max, 0.9091419, 1e-6));
    let bytes = read_bytes(&p);
    assert_eq!(bytes.len(), 1_629_424);
    check_permutation(&v, &bytes, 1024, [69, 100, 59], [2, 1, 3]);
}

/// Value at the voxel nearest to a world point, if inside the grid.
fn sample(v: &Volume, p: Vec3) -> Option<f32> {
    let ijk = v.axes.inverse() * (p - v.origin);
    let r = ijk.round();
    if r.min_element() < 0.0 || r.x >= v.dims[0] as f32 || r.y >= v.dims[1] as f32 || r.z >= v.dims[2] as f32 {
        return None;
    }
    Some(v.value(r.x as u32, r.y as u32, r.z as u32))
}

#[test]
fn pqr_map_fits_its_atomic_model() {
    // The 2Fo-Fc map must be high at the atoms of 3pqr.pdb: this checks the hexagonal
    // orthogonalisation, the axis permutation and nstart together.
    let v = load_volume(&data("3pqr.ccp4.gz")).unwrap();
    let pdb = std::fs::read_to_string(data("3pqr.pdb")).unwrap();
    let atoms: Vec<Vec3> = pdb
        .lines()
        .filter(|l| (l.starts_with("ATOM  ") || l.starts_with("HETATM")) && l.len() >= 54)
        .map(|l| Vec3::new(l[30..38].trim().parse().unwrap(), l[38..46].trim().parse().unwrap(), l[46..54].trim().parse().unwrap()))
        .collect();
    assert!(atoms.len() > 2000);
    let inside: Vec<f32> = atoms.iter().filter_map(|&a| sample(&v, a)).collect();
    let frac = inside.len() as f32 / atoms.len() as f32;
    let mean = inside.iter().sum::<f32>() / inside.len() as f32;
    let sigma = (mean as f64 - v.stats.mean) / v.stats.std;
    assert!(frac > 0.95, "only {frac} of the atoms inside the map");
    assert!(sigma > 2.0, "mean density at atoms only {sigma} sigma");
    // A wrong permutation (swap X and Y) does not fit (about 0.1 sigma).
    let mut w = v.clone();
    w.axes = glam::Mat3::from_cols(v.axes.y_axis, v.axes.x_axis, v.axes.z_axis);
    let wrong: Vec<f32> = atoms.iter().filter_map(|&a| sample(&w, a)).collect();
    let wmean = if wrong.is_empty() { 0.0 } else { wrong.iter().sum::<f32>() / wrong.len() as f32 };
    assert!(((wmean as f64 - v.stats.mean) / v.stats.std) < 0.5);
}

// ---------------------------------------------------------------------------------------------
// Synthetic files.

struct Hdr {
    n: [i32; 3],
    mode: i32,
    nstart: [i32; 3],
    m: [i32; 3],
    cell: [f32; 6],
    axes: [i32; 3],
    origin: [f32; 3],
    nsymbt: i32,
    big: bool,
    stamp: [u8; 4],
    imod: Option<i32>,
}

impl Default for Hdr {
    fn default() -> Self {
        Hdr {
            n: [3, 4, 5],
            mode: 2,
            nstart: [0; 3],
            m: [3, 4, 5],
            cell: [3.0, 8.0, 15.0, 90.0, 90.0, 90.0],
            axes: [1, 2, 3],
            origin: [0.0; 3],
            nsymbt: 0,
            big: false,
            stamp: [0x44, 0x41, 0, 0],
            imod: None,
        }
    }
}

fn header(h: &Hdr) -> Vec<u8> {
    let mut b = vec![0u8; 1024];
    let mut put = |w: usize, bytes: [u8; 4]| b[4 * (w - 1)..4 * w].copy_from_slice(&bytes);
    let i = |x: i32| if h.big { x.to_be_bytes() } else { x.to_le_bytes() };
    let f = |x: f32| if h.big { x.to_be_bytes() } else { x.to_le_bytes() };
    for k in 0..3 {
        put(1 + k, i(h.n[k]));
        put(5 + k, i(h.nstart[k]));
        put(8 + k, i(h.m[k]));
        put(17 + k, i(h.axes[k]));
        put(50 + k, f(h.origin[k]));
    }
    put(4, i(h.mode));
    for k in 0..6 {
        put(11 + k, f(h.cell[k]));
    }
    put(24, i(h.nsymbt));
    if let Some(flags) = h.imod {
        put(39, i(1146047817));
        put(40, i(flags));
    }
    b[208..212].copy_from_slice(b"MAP ");
    b[212..216].copy_from_slice(&h.stamp);
    b
}

fn write(name: &str, h: &Hdr, body: &[u8]) -> PathBuf {
    let p = tmp(name);
    let mut b = header(h);
    b.extend(std::iter::repeat_n(0u8, h.nsymbt.max(0) as usize));
    b.extend_from_slice(body);
    std::fs::write(&p, b).unwrap();
    p
}

#[test]
fn integer_modes_and_half_floats() {
    let n = 60usize;
    // mode 0: signed bytes.
    let body: Vec<u8> = (0..n).map(|k| (k as i8 - 30) as u8).collect();
    let v = load_volume(&write("mode0.mrc", &Hdr { mode: 0, ..Default::default() }, &body)).unwrap();
    assert_eq!(v.data, VoxelData::I8((0..n).map(|k| k as i8 - 30).collect()));
    // mode 0 with an IMOD stamp and flags bit 0 clear: unsigned bytes.
    let body: Vec<u8> = (0..n).map(|k| 200 + k as u8 / 2).collect();
    let v = load_volume(&write("mode0u.mrc", &Hdr { mode: 0, imod: Some(0), ..Default::default() }, &body)).unwrap();
    assert_eq!(v.data, VoxelData::U8(body.clone()));
    // With the flag set, signed again.
    let v = load_volume(&write("mode0s.mrc", &Hdr { mode: 0, imod: Some(1), ..Default::default() }, &body)).unwrap();
    assert_eq!(v.data.voxel_type(), VoxelType::I8);
    // mode 1: int16; mode 6: uint16.
    let vals: Vec<i16> = (0..n as i16).map(|k| k * 500 - 9000).collect();
    let body: Vec<u8> = vals.iter().flat_map(|x| x.to_le_bytes()).collect();
    let v = load_volume(&write("mode1.mrc", &Hdr { mode: 1, ..Default::default() }, &body)).unwrap();
    assert_eq!(v.data, VoxelData::I16(vals.clone()));
    let v = load_volume(&write("mode6.mrc", &Hdr { mode: 6, ..Default::default() }, &body)).unwrap();
    assert_eq!(v.data, VoxelData::U16(vals.iter().map(|&x| x as u16).collect()));
    // mode 12: float16 -> f32 (1.0, -2.0, 0.5, ...).
    let halves = [0x3c00u16, 0xc000, 0x3800, 0x0000];
    let body: Vec<u8> = (0..n).flat_map(|k| halves[k % 4].to_le_bytes()).collect();
    let v = load_volume(&write("mode12.mrc", &Hdr { mode: 12, ..Default::default() }, &body)).unwrap();
    assert_eq!(v.data.voxel_type(), VoxelType::F32);
    assert_eq!((0..4).map(|k| v.data.get(k)).collect::<Vec<_>>(), vec![1.0, -2.0, 0.5, 0.0]);
    assert!(v.format.contains("mode 12"));
}

fn f32_body(n: usize, big: bool) -> (Vec<f32>, Vec<u8>) {
    let vals: Vec<f32> = (0..n).map(|k| (k as f32 * 0.37).sin() * 10.0).collect();
    let body = vals.iter().flat_map(|x| if big { x.to_be_bytes() } else { x.to_le_bytes() }).collect();
    (vals, body)
}

#[test]
fn byte_order_from_stamp_and_by_detection() {
    let (vals, le) = f32_body(60, false);
    let (_, be) = f32_body(60, true);
    let a = load_volume(&write("le.mrc", &Hdr::default(), &le)).unwrap();
    assert_eq!(a.data, VoxelData::F32(vals.clone()));
    assert!(!a.format.contains("detected"));
    let b = load_volume(&write("be.mrc", &Hdr { big: true, stamp: [0x11, 0x11, 0, 0], ..Default::default() }, &be)).unwrap();
    assert_eq!(b.data, a.data);
    assert!(b.format.contains("big-endian") && !b.format.contains("detected"), "{}", b.format);
    // Invalid stamp (as in the h2o-elf maps) on a big-endian file: detected.
    let c = load_volume(&write("be-nostamp.mrc", &Hdr { big: true, stamp: *b"MAE ", ..Default::default() }, &be)).unwrap();
    assert_eq!(c.data, a.data);
    assert!(c.format.contains("detected"), "{}", c.format);
    // A stamp that lies (says big, data little): the plausible order wins.
    let d = load_volume(&write("le-bigstamp.mrc", &Hdr { stamp: [0x11, 0x11, 0, 0], ..Default::default() }, &le)).unwrap();
    assert_eq!(d.data, a.data);
    assert_eq!(a.dims, [3, 4, 5]);
    assert_vec(a.voxel_size(), Vec3::new(1.0, 2.0, 3.0), 1e-6);
}

#[test]
fn origin_word_beats_nstart_and_zero_sampling_falls_back() {
    let (_, le) = f32_body(60, false);
    let v = load_volume(&write("orig.mrc", &Hdr { nstart: [1, 2, 3], origin: [10.0, 20.0, 30.0], ..Default::default() }, &le)).unwrap();
    assert_vec(v.origin, Vec3::new(10.0, 20.0, 30.0), 1e-6);
    let v = load_volume(&write("nstart.mrc", &Hdr { nstart: [1, 2, 3], ..Default::default() }, &le)).unwrap();
    assert_vec(v.origin, Vec3::new(1.0, 4.0, 9.0), 1e-6);
    // MX = 0: sampling taken from the grid size.
    let v = load_volume(&write("m0.mrc", &Hdr { m: [0, 0, 0], ..Default::default() }, &le)).unwrap();
    assert_vec(v.voxel_size(), Vec3::new(1.0, 2.0, 3.0), 1e-6);
    // Cell 0: 1 A voxels.
    let v = load_volume(&write("cell0.mrc", &Hdr { cell: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0], ..Default::default() }, &le)).unwrap();
    assert_vec(v.voxel_size(), Vec3::ONE, 1e-6);
    assert!(v.is_orthogonal());
}

#[test]
fn declared_but_missing_extended_header_is_tolerated() {
    let (vals, le) = f32_body(60, false);
    let p = tmp("nsym-missing.mrc");
    let mut b = header(&Hdr { nsymbt: 80, ..Default::default() });
    b.extend_from_slice(&le);
    std::fs::write(&p, b).unwrap();
    let v = load_volume(&p).unwrap();
    assert_eq!(v.data, VoxelData::F32(vals));
    assert!(v.format.contains("NSYMBT 80 ignored"), "{}", v.format);
}

#[test]
fn max_bytes_is_checked_from_the_header() {
    let opts = LoadOptions { max_bytes: 1000, ..Default::default() };
    let e = load_volume_with(&data("EMD-3197.map"), &opts).unwrap_err();
    assert!(matches!(e.kind, LoadErrorKind::TooLarge(_)), "{e}");
    assert!(e.to_string().contains("EMD-3197.map"));
    let opts = LoadOptions { max_bytes: 32000, ..Default::default() };
    assert!(load_volume_with(&data("EMD-3197.map"), &opts).is_ok());
}
