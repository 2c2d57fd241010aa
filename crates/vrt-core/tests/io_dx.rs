//! OpenDX grids.

use std::path::PathBuf;

use glam::{Mat3, Vec3};
use vrt_core::io::{dx, load_volume, LoadOptions};
use vrt_core::LoadErrorKind;

fn data(name: &str) -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/data/")).join(name)
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("vrt-io-dx-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

fn assert_vec(a: Vec3, b: Vec3, tol: f32) {
    assert!((a - b).abs().max_element() <= tol, "{a} != {b}");
}

#[test]
fn esp_without_data_keyword() {
    let p = data("esp.dx");
    let v = load_volume(&p).unwrap();
    assert_eq!(v.dims, [57, 52, 26]);
    assert_eq!(v.voxel_count(), 77064);
    assert_vec(v.origin, Vec3::new(-4.24704, -6.5751, -3.33478), 1e-6);
    assert_eq!(v.axes, Mat3::from_diagonal(Vec3::new(0.257037, 0.255102, 0.264782)));
    assert!((v.stats.min - -0.088757).abs() < 1e-6 && (v.stats.max - 19.5406).abs() < 1e-4, "{:?}", v.stats);
    // z fastest in the file.
    let text = std::fs::read_to_string(&p).unwrap();
    let body = &text[text.find("follows").unwrap() + 7..];
    let vals: Vec<f32> = body.split_whitespace().map(|t| t.parse().unwrap()).collect();
    assert_eq!(vals.len(), 77064);
    let (ny, nz) = (52usize, 26usize);
    for (x, y, z) in [(0usize, 0usize, 0usize), (56, 51, 25), (30, 20, 10), (10, 40, 3), (1, 0, 0), (0, 0, 1)] {
        assert_eq!(v.value(x as u32, y as u32, z as u32), vals[z + nz * (y + ny * x)]);
    }
    // The molecule of esp.mol lies inside the grid.
    let mol = std::fs::read_to_string(data("esp.mol")).unwrap();
    let (lo, hi) = v.world_bounds();
    let atoms: Vec<Vec3> = mol
        .lines()
        .skip(4)
        .take(18)
        .map(|l| {
            let t: Vec<f32> = l.split_whitespace().take(3).map(|x| x.parse().unwrap()).collect();
            Vec3::new(t[0], t[1], t[2])
        })
        .collect();
    assert!(atoms.iter().all(|a| a.cmpge(lo).all() && a.cmple(hi).all()));
}

#[test]
fn test_dx_number_syntax_and_short_last_line() {
    let v = load_volume(&data("test.dx")).unwrap();
    assert_eq!(v.dims, [2, 2, 2]);
    assert_vec(v.origin, Vec3::new(20.1, 3.0, -10.0), 1e-6);
    // File order (z fastest): 1 1 1 1 1e-6 -1e6 1 1.
    assert_eq!(v.value(1, 0, 0), 1e-6);
    assert_eq!(v.value(1, 0, 1), -1e6);
    assert_eq!(v.value(0, 1, 1), 1.0);
    assert_eq!(v.stats.min, -1e6);
}

#[test]
fn gzip_dx_with_quoted_type_tabs_and_trailer() {
    let a = load_volume(&data("test.dx")).unwrap();
    let b = load_volume(&data("test.dx.gz")).unwrap();
    assert_eq!(b.name, "test");
    assert!(b.format.contains("gzip"), "{}", b.format);
    assert_eq!(a.dims, b.dims);
    assert_eq!(a.data, b.data);
    assert_eq!(a.origin, b.origin);
    assert_eq!(a.axes, b.axes);
}

#[test]
fn skewed_deltas() {
    let v = load_volume(&data("mapskewed.dx")).unwrap();
    assert_eq!(v.dims, [2, 2, 2]);
    assert_eq!(v.origin, Vec3::new(1.0, 2.0, 3.0));
    assert_eq!(v.axes, Mat3::from_cols(Vec3::new(4.0, 0.0, 0.0), Vec3::new(0.0, 5.0, 0.0), Vec3::new(0.0, 2.0, 4.0)));
    assert!(!v.is_orthogonal());
    // Values 1 3.4 3.4 5.1 1 2.3 6 9.1, z fastest.
    assert_eq!(v.value(0, 0, 1), 3.4);
    assert_eq!(v.value(0, 1, 1), 5.1);
    assert_eq!(v.value(1, 1, 1), 9.1);
    // World position of the far corner voxel: origin + 4x + 5y + (2y + 4z).
    assert_vec(v.index_to_world(Vec3::ONE), Vec3::new(5.0, 9.0, 7.0), 1e-6);
}

#[test]
fn apbs_style_with_full_trailer_and_comments() {
    let s = "# APBS\n# comment\n\nobject 1 class gridpositions counts 2 1 3\norigin 0 0 0\ndelta 0.5 0 0\ndelta 0 0.5 0\n\
             delta 0 0 0.5\nobject 2 class gridconnections counts 2 1 3\nobject 3 class array type double rank 0 items 6 data follows\n\
             1.0e+00 2.0e+00 3.0e+00\n4 5 6\nattribute \"dep\" string \"positions\"\nobject \"regular positions regular connections\" class field\n\
             component \"positions\" value 1\ncomponent \"connections\" value 2\ncomponent \"data\" value 3\n";
    let v = dx::parse_dx(std::path::Path::new("mem.dx"), s.as_bytes(), &LoadOptions::default()).unwrap();
    assert_eq!(v.dims, [2, 1, 3]);
    assert_eq!((v.value(0, 0, 2), v.value(1, 0, 0)), (3.0, 4.0));
    assert_eq!(v.name, "mem");
}

#[test]
fn dx_errors() {
    let head = "object 1 class gridpositions counts 2 2 2\norigin 0 0 0\ndelta 1 0 0\ndelta 0 1 0\ndelta 0 0 1\n";
    let case = |name: &str, body: &str| {
        let p = tmp(name);
        std::fs::write(&p, body).unwrap();
        load_volume(&p).unwrap_err()
    };
    let arr = "object 3 class array type double rank 0 items 8 data follows\n";
    let e = case("short.dx", &format!("{head}{arr}1 2 3 4 5 6 7\n"));
    assert!(matches!(e.kind, LoadErrorKind::Truncated(_)), "{e}");
    let e = case("short-trailer.dx", &format!("{head}{arr}1 2 3 4 5 6 7\nattribute \"dep\" string \"positions\"\n"));
    assert!(matches!(e.kind, LoadErrorKind::BadData(_)), "{e}");
    let e = case("long.dx", &format!("{head}{arr}1 2 3 4 5 6 7 8 9\n"));
    assert!(matches!(e.kind, LoadErrorKind::BadData(_)), "{e}");
    let e = case("items.dx", &format!("{head}object 3 class array type double rank 0 items 9 data follows\n1 2 3 4 5 6 7 8 9\n"));
    assert!(matches!(e.kind, LoadErrorKind::BadHeader(_)), "{e}");
    let e = case("nodelta.dx", &format!("object 1 class gridpositions counts 2 2 2\norigin 0 0 0\n{arr}1 2 3 4 5 6 7 8\n"));
    assert!(matches!(e.kind, LoadErrorKind::BadHeader(_)), "{e}");
    let e = case("flat.dx", &format!("{}{arr}1 2 3 4 5 6 7 8\n", head.replace("delta 0 0 1", "delta 1 1 0")));
    assert!(matches!(e.kind, LoadErrorKind::BadHeader(_)), "{e}");
    let e = case("rank.dx", &format!("{head}object 3 class array type float rank 1 shape 3 items 8 data follows\n"));
    assert!(matches!(e.kind, LoadErrorKind::Unsupported(_)), "{e}");
    let e = case("binary.dx", &format!("{head}object 3 class array type float rank 0 items 8 binary data follows\n"));
    assert!(matches!(e.kind, LoadErrorKind::Unsupported(_)), "{e}");
    let e = case("garbage.dx", "hello world\nthis is not a grid\n");
    assert!(matches!(e.kind, LoadErrorKind::BadHeader(_)), "{e}");
    let e = case("badnum.dx", &format!("{head}{arr}1 2 3 4 x5 6 7 8\n"));
    assert!(matches!(e.kind, LoadErrorKind::BadData(_)), "{e}");
    assert!(e.to_string().contains("line 7"), "{e}");
    // NaN is allowed and counted; all NaN is an error.
    let p = tmp("nan.dx");
    std::fs::write(&p, format!("{head}{arr}1 nan 3 inf 5 6 -inf 8\n")).unwrap();
    let v = load_volume(&p).unwrap();
    assert_eq!((v.stats.nan_count, v.stats.inf_count), (1, 2));
    assert_eq!((v.stats.min, v.stats.max), (1.0, 8.0));
    let e = case("allnan.dx", &format!("{head}{arr}nan nan nan nan nan nan nan nan\n"));
    assert!(matches!(e.kind, LoadErrorKind::BadData(_)), "{e}");
}
