//! Bad input: every case is a typed `LoadError` naming the file, never a panic.

use std::io::Write;
use std::path::{Path, PathBuf};

use rand::{Rng, SeedableRng};
use vrt_core::io::{load_volume, load_volume_with, LoadOptions, RawSpec};
use vrt_core::{LoadError, LoadErrorKind, VoxelType};

fn data(name: &str) -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/data/")).join(name)
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("vrt-io-errors-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

fn write(name: &str, bytes: &[u8]) -> PathBuf {
    let p = tmp(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

/// The error of a load that must fail (without dumping a whole volume when it does not).
fn err(r: Result<vrt_core::Volume, LoadError>) -> LoadError {
    match r {
        Ok(v) => panic!("loaded {} ({}) but expected an error", v.name, v.format),
        Err(e) => e,
    }
}

fn names_file(e: &LoadError, p: &Path) {
    assert_eq!(e.path, p);
    assert!(e.to_string().contains(&*p.to_string_lossy()), "{e}");
}

fn set_i32(b: &mut [u8], word: usize, v: i32) {
    b[4 * (word - 1)..4 * word].copy_from_slice(&v.to_le_bytes());
}

fn mrc_bytes() -> Vec<u8> {
    std::fs::read(data("EMD-3197.map")).unwrap()
}

#[test]
fn missing_and_unknown() {
    let p = tmp("nope.mrc");
    let e = err(load_volume(&p));
    assert!(matches!(e.kind, LoadErrorKind::Io(_)));
    names_file(&e, &p);
    let p = write("x.xyz", b"1 2 3");
    let e = err(load_volume(&p));
    assert!(matches!(e.kind, LoadErrorKind::UnknownFormat(ref x) if x == "xyz"), "{e}");
    // A directory.
    let e = err(load_volume(&std::env::temp_dir().join("vrt-a-dir.mrc").tap_dir()));
    assert!(matches!(e.kind, LoadErrorKind::Io(_)), "{e}");
}

trait TapDir {
    fn tap_dir(self) -> Self;
}
impl TapDir for PathBuf {
    fn tap_dir(self) -> Self {
        std::fs::create_dir_all(&self).unwrap();
        self
    }
}

#[test]
fn empty_files() {
    let opts = LoadOptions { raw: Some(RawSpec::new([2, 2, 2], VoxelType::U8)), ..Default::default() };
    for name in ["empty.mrc", "empty.map.gz", "empty.dx", "empty.cube", "empty.nrrd", "empty.nhdr", "empty.raw"] {
        let p = write(name, b"");
        let e = err(load_volume_with(&p, &opts));
        assert!(matches!(e.kind, LoadErrorKind::BadHeader(_) | LoadErrorKind::Truncated(_)), "{name}: {e}");
        assert!(e.to_string().contains("empty"), "{name}: {e}");
        names_file(&e, &p);
    }
}

#[test]
fn garbage_text() {
    let text = b"Lorem ipsum dolor sit amet, consectetur adipiscing elit, sed do eiusmod tempor incididunt ut labore et dolore magna aliqua.\n".repeat(20);
    for name in ["garbage.mrc", "garbage.ccp4", "garbage.dx", "garbage.cube", "garbage.nrrd"] {
        let p = write(name, &text);
        let e = err(load_volume(&p));
        assert!(matches!(e.kind, LoadErrorKind::BadHeader(_)), "{name}: {e}");
        names_file(&e, &p);
    }
    // Binary garbage.
    let mut rng = rand::rngs::StdRng::seed_from_u64(7);
    let junk: Vec<u8> = (0..5000).map(|_| rng.random()).collect();
    for name in ["junk.mrc", "junk.dx", "junk.cube", "junk.nrrd"] {
        let p = write(name, &junk);
        let e = err(load_volume(&p));
        names_file(&e, &p);
    }
}

#[test]
fn mrc_truncated() {
    let b = mrc_bytes();
    let p = write("short-header.mrc", &b[..500]);
    let e = err(load_volume(&p));
    assert!(matches!(e.kind, LoadErrorKind::Truncated(_)), "{e}");
    let p = write("short-data.mrc", &b[..1024 + 100]);
    let e = err(load_volume(&p));
    assert!(matches!(e.kind, LoadErrorKind::Truncated(_)), "{e}");
    assert!(e.to_string().contains("1124"), "{e}");
    // Truncated gzip stream.
    let gz = std::fs::read(data("3pqr.ccp4.gz")).unwrap();
    let p = write("cut.ccp4.gz", &gz[..gz.len() / 2]);
    let e = err(load_volume(&p));
    assert!(matches!(e.kind, LoadErrorKind::Truncated(_) | LoadErrorKind::BadData(_)), "{e}");
    names_file(&e, &p);
    // Corrupt gzip stream (bytes flipped in the middle).
    let mut bad = gz.clone();
    for x in &mut bad[1000..1100] {
        *x ^= 0x5a;
    }
    let p = write("corrupt.ccp4.gz", &bad);
    let e = err(load_volume(&p));
    assert!(matches!(e.kind, LoadErrorKind::BadData(_) | LoadErrorKind::Truncated(_)), "{e}");
}

#[test]
fn mrc_dims_disagree_with_data() {
    let mut b = mrc_bytes();
    b.extend_from_slice(&[0u8; 40]);
    let p = write("long.mrc", &b);
    let e = err(load_volume(&p));
    assert!(matches!(e.kind, LoadErrorKind::BadData(_)), "{e}");
    assert!(e.to_string().contains("disagree"), "{e}");
    // Header says 21 sections.
    let mut b = mrc_bytes();
    set_i32(&mut b, 3, 21);
    let e = err(load_volume(&write("21.mrc", &b)));
    assert!(matches!(e.kind, LoadErrorKind::Truncated(_)), "{e}");
    // The same inside gzip: too short and too long.
    let gz = |bytes: &[u8]| {
        let mut g = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
        g.write_all(bytes).unwrap();
        g.finish().unwrap()
    };
    let e = err(load_volume(&write("21.mrc.gz", &gz(&b))));
    assert!(matches!(e.kind, LoadErrorKind::Truncated(_)), "{e}");
    let mut b = mrc_bytes();
    set_i32(&mut b, 3, 19);
    let e = err(load_volume(&write("19.mrc.gz", &gz(&b))));
    assert!(matches!(e.kind, LoadErrorKind::BadData(_)), "{e}");
    // NSYMBT with no room for it: read without it (as ChimeraX does) when the data fit
    // exactly without it; otherwise truncated.
    let mut b = mrc_bytes();
    set_i32(&mut b, 24, 1 << 20);
    let v = load_volume(&write("nsym.mrc", &b)).unwrap();
    assert!(v.format.contains("NSYMBT 1048576 ignored"), "{}", v.format);
    b.truncate(b.len() - 8);
    assert!(matches!(err(load_volume(&write("nsym.mrc", &b))).kind, LoadErrorKind::Truncated(_)));
    set_i32(&mut b, 24, -4);
    assert!(matches!(err(load_volume(&write("nsym-neg.mrc", &b))).kind, LoadErrorKind::BadHeader(_)));
}

#[test]
fn mrc_huge_dims_rejected_before_allocating() {
    // 16M^3 voxels: the count overflows u64.
    let mut b = mrc_bytes();
    for w in 1..=3 {
        set_i32(&mut b, w, 1 << 24);
    }
    let e = err(load_volume(&write("overflow.mrc", &b)));
    assert!(matches!(e.kind, LoadErrorKind::TooLarge(_)), "{e}");
    // 4096^3 floats = 256 GiB: over the default 8 GiB cap.
    for w in 1..=3 {
        set_i32(&mut b, w, 4096);
    }
    let e = err(load_volume(&write("huge.mrc", &b)));
    assert!(matches!(e.kind, LoadErrorKind::TooLarge(_)), "{e}");
    // Without a cap, the file size check still refuses (no 256 GiB allocation).
    let e = err(load_volume_with(&write("huge2.mrc", &b), &LoadOptions { max_bytes: u64::MAX, ..Default::default() }));
    assert!(matches!(e.kind, LoadErrorKind::Truncated(_)), "{e}");
    // Inside gzip the data are read in chunks, so a lying header costs no memory either.
    let mut g = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
    g.write_all(&b).unwrap();
    let e = err(load_volume_with(&write("huge.mrc.gz", &g.finish().unwrap()), &LoadOptions { max_bytes: u64::MAX, ..Default::default() }));
    assert!(matches!(e.kind, LoadErrorKind::Truncated(_)), "{e}");
    // Zero and negative dims.
    let mut b = mrc_bytes();
    set_i32(&mut b, 2, 0);
    assert!(matches!(err(load_volume(&write("zero.mrc", &b))).kind, LoadErrorKind::BadHeader(_)));
    set_i32(&mut b, 2, -20);
    assert!(matches!(err(load_volume(&write("neg.mrc", &b))).kind, LoadErrorKind::BadHeader(_)));
}

#[test]
fn mrc_unknown_modes_and_axes() {
    for (mode, want_unsupported) in [(3, true), (4, true), (5, true), (101, true), (9, true)] {
        let mut b = mrc_bytes();
        set_i32(&mut b, 4, mode);
        let e = err(load_volume(&write(&format!("mode{mode}.mrc"), &b)));
        assert_eq!(matches!(e.kind, LoadErrorKind::Unsupported(_)), want_unsupported, "{e}");
        assert!(e.to_string().contains(&format!("mode {mode}")), "{e}");
    }
    let mut b = mrc_bytes();
    set_i32(&mut b, 17, 1);
    set_i32(&mut b, 18, 1);
    let e = err(load_volume(&write("axes.mrc", &b)));
    assert!(matches!(e.kind, LoadErrorKind::BadHeader(_)), "{e}");
}

#[test]
fn mrc_nan_and_inf_values() {
    let mut b = mrc_bytes();
    b[1024..1028].copy_from_slice(&f32::NAN.to_le_bytes());
    b[1028..1032].copy_from_slice(&f32::INFINITY.to_le_bytes());
    b[1032..1036].copy_from_slice(&f32::NAN.to_le_bytes());
    let v = load_volume(&write("nan.mrc", &b)).unwrap();
    assert_eq!((v.stats.nan_count, v.stats.inf_count), (2, 1));
    assert!(v.stats.min.is_finite() && v.stats.max.is_finite() && v.stats.mean.is_finite());
    for k in 0..8000 {
        b[1024 + 4 * k..1028 + 4 * k].copy_from_slice(&f32::NAN.to_le_bytes());
    }
    let p = write("allnan.mrc", &b);
    let e = err(load_volume(&p));
    assert!(matches!(e.kind, LoadErrorKind::BadData(_)), "{e}");
    assert!(e.to_string().contains("NaN"));
    names_file(&e, &p);
}

/// Random truncations and byte corruptions of every real file: never a panic, and either a
/// volume or an error naming the file.
#[test]
fn fuzz_real_files() {
    let mut rng = rand::rngs::StdRng::seed_from_u64(2024);
    let opts = LoadOptions { max_bytes: 64 << 20, raw: Some(RawSpec::new([32, 32, 32], VoxelType::U8)), cube_units: None, ..Default::default() };
    let files = ["EMD-3197.map", "EMD-3001.map", "h2o-elf-nstart-origin.mrc", "test.dx", "test.dx.gz", "mapskewed.dx", "BallBinary30x30x30.nrrd", "Bucky.raw"];
    for f in files {
        let src = std::fs::read(data(f)).unwrap();
        let name = f.replace('.', "_fuzz.");
        for it in 0..60 {
            let mut b = src.clone();
            match it % 3 {
                0 => b.truncate(rng.random_range(0..b.len())),
                1 => {
                    // Corrupt bytes, mostly in the header.
                    for _ in 0..rng.random_range(1..8) {
                        let i = if rng.random_bool(0.7) { rng.random_range(0..b.len().min(1024)) } else { rng.random_range(0..b.len()) };
                        b[i] = rng.random();
                    }
                }
                _ => {
                    let i = rng.random_range(0..b.len());
                    let extra: Vec<u8> = (0..rng.random_range(1..64)).map(|_| rng.random()).collect();
                    b.splice(i..i, extra);
                }
            }
            let p = write(&name, &b);
            match load_volume_with(&p, &opts) {
                Ok(v) => assert_eq!(v.data.len() as u64, v.voxel_count()),
                Err(e) => names_file(&e, &p),
            }
        }
    }
}
