//! Text grid readers (DX, cube, NRRD text data) stream their input through a capped line
//! reader: hostile files (one endless line, a header promising 10^12 voxels, NUL bytes) fail
//! with a clear error naming the file before memory is spent, truncated files say how far the
//! data got, and text files larger than `LoadOptions::max_bytes` whose voxels fit still load.

use std::io::Write;
use std::path::{Path, PathBuf};

use vrt_core::io::{load_volume_with, LoadOptions};
use vrt_core::{LoadError, LoadErrorKind};

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("vrt-io-text-limits-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

fn write(name: &str, bytes: &[u8]) -> PathBuf {
    let p = tmp(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

fn gzip(bytes: &[u8]) -> Vec<u8> {
    let mut e = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
    e.write_all(bytes).unwrap();
    e.finish().unwrap()
}

fn err(p: &Path, opts: &LoadOptions) -> LoadError {
    match load_volume_with(p, opts) {
        Ok(v) => panic!("{}: loaded {} ({}) but expected an error", p.display(), v.name, v.format),
        Err(e) => {
            assert_eq!(e.path, p);
            assert!(e.to_string().contains(&*p.to_string_lossy()), "the message names the file: {e}");
            e
        }
    }
}

fn dx_header(counts: [u64; 3]) -> String {
    let n = counts[0] * counts[1] * counts[2];
    format!(
        "# test\nobject 1 class gridpositions counts {} {} {}\norigin 0 0 0\ndelta 1 0 0\ndelta 0 1 0\ndelta 0 0 1\n\
         object 2 class gridconnections counts {} {} {}\nobject 3 class array type double rank 0 items {n} data follows\n",
        counts[0], counts[1], counts[2], counts[0], counts[1], counts[2]
    )
}

fn cube_header(counts: [i64; 3]) -> String {
    format!("title\ncomment\n1 0 0 0\n{} 1 0 0\n{} 0 1 0\n{} 0 0 1\n6 0 0 0 0\n", counts[0], counts[1], counts[2])
}

fn nrrd_header(sizes: [u64; 3]) -> String {
    format!("NRRD0004\ntype: float\ndimension: 3\nsizes: {} {} {}\nencoding: ascii\n\n", sizes[0], sizes[1], sizes[2])
}

/// "1.5 " repeated to at least `bytes` bytes, without a line end.
fn one_line(bytes: usize) -> String {
    "1.5 ".repeat(bytes / 4 + 1)
}

#[test]
fn one_endless_line_is_refused_at_the_line_cap() {
    let opts = LoadOptions::default();
    let line = one_line(3 << 20);
    for (name, text) in [
        ("long-header.dx", format!("# test\n{line}")),
        ("long-data.dx", format!("{}{line}", dx_header([100, 100, 100]))),
        ("long-comment.cube", format!("{line}\ncomment\n")),
        ("long-data.cube", format!("{}{line}", cube_header([100, 100, 100]))),
    ] {
        for gz in [false, true] {
            let (name, bytes) = if gz { (format!("{name}.gz"), gzip(text.as_bytes())) } else { (name.to_string(), text.clone().into_bytes()) };
            let p = write(&name, &bytes);
            let e = err(&p, &opts);
            assert!(matches!(e.kind, LoadErrorKind::TooLarge(_)), "{name}: {e}");
            assert!(e.to_string().contains("is longer than 1.0 MiB"), "{name}: {e}");
        }
    }
}

#[test]
fn a_header_promising_too_many_voxels_is_refused_before_the_data_are_read() {
    // 10^12 voxels, followed by more text than the memory limit: the voxel count is what the
    // error is about (the text is never read).
    let opts = LoadOptions { max_bytes: 1 << 20, ..Default::default() };
    let data = "1.0 2.0 3.0\n".repeat(200_000);
    for (name, text) in [
        ("huge.dx", format!("{}{data}", dx_header([10_000, 10_000, 10_000]))),
        ("huge.cube", format!("{}{data}", cube_header([10_000, 10_000, 10_000]))),
        ("huge.nrrd", format!("{}{data}", nrrd_header([10_000, 10_000, 10_000]))),
    ] {
        let p = write(name, text.as_bytes());
        let e = err(&p, &opts);
        assert!(matches!(e.kind, LoadErrorKind::TooLarge(_)), "{name}: {e}");
        assert!(e.to_string().contains("grid size 10000x10000x10000"), "{name}: {e}");
    }
}

#[test]
fn text_larger_than_the_memory_limit_loads_when_its_voxels_fit() {
    // 16^3 voxels = 16 KiB as f32, written as ~70 KiB of text, under a 32 KiB limit.
    let opts = LoadOptions { max_bytes: 32 << 10, ..Default::default() };
    let n = 16 * 16 * 16;
    let values: String = (0..n).map(|i| format!("{:.12e}\n", i as f64 * 0.25)).collect();
    assert!(values.len() > 64 << 10);
    for (name, text) in [("big-text.dx", format!("{}{values}", dx_header([16, 16, 16]))), ("big-text.cube", format!("{}{values}", cube_header([16, 16, 16])))] {
        let p = write(name, text.as_bytes());
        let v = load_volume_with(&p, &opts).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(v.dims, [16, 16, 16]);
        // z fastest in the file: voxel (x, y, z) = value x*256 + y*16 + z.
        let at = |x: usize, y: usize, z: usize| v.data.get(x + 16 * (y + 16 * z));
        assert_eq!(at(0, 0, 1), 0.25, "{name}");
        assert_eq!(at(1, 0, 0), 256.0 * 0.25, "{name}");
        assert_eq!(at(15, 15, 15), (n - 1) as f32 * 0.25, "{name}");
    }
}

#[test]
fn truncated_text_says_how_far_the_data_got() {
    let opts = LoadOptions::default();
    for (name, text) in [
        ("short.dx", format!("{}1 2 3\n4 5\n", dx_header([2, 2, 2]))),
        ("short.cube", format!("{}1 2 3\n4 5\n", cube_header([2, 2, 2]))),
        ("short.nrrd", format!("{}1 2 3\n4 5\n", nrrd_header([2, 2, 2]))),
    ] {
        // (NRRD has its own gzip encoding; a gzipped .nrrd file is not NRRD.)
        for gz in [false, !name.ends_with(".nrrd")] {
            let (name, bytes) = if gz { (format!("{name}.gz"), gzip(text.as_bytes())) } else { (name.to_string(), text.clone().into_bytes()) };
            let p = write(&name, &bytes);
            let e = err(&p, &opts);
            assert!(matches!(e.kind, LoadErrorKind::Truncated(_)), "{name}: {e}");
            assert!(e.to_string().contains("expected 8 values, the file ends after 5"), "{name}: {e}");
        }
    }
    // Cut inside the header.
    let p = write("cut-header.cube", b"title\ncomment\n1 0 0 0\n2 1 0 0\n");
    let e = err(&p, &opts);
    assert!(matches!(e.kind, LoadErrorKind::Truncated(_)), "{e}");
}

#[test]
fn nul_bytes_are_binary_not_text() {
    let opts = LoadOptions::default();
    let zeros = vec![0u8; 4 << 20];
    let mut after_header = dx_header([2, 2, 2]).into_bytes();
    after_header.extend_from_slice(&zeros[..1000]);
    for (name, bytes) in [
        ("zeros.dx", zeros.clone()),
        ("zeros.cube", zeros.clone()),
        ("zeros.dx.gz", gzip(&zeros)),
        ("zeros.cube.gz", gzip(&zeros)),
        ("zeros-after-header.dx", after_header),
    ] {
        let p = write(name, &bytes);
        let e = err(&p, &opts);
        assert!(matches!(e.kind, LoadErrorKind::BadData(_)), "{name}: {e}");
        assert!(e.to_string().contains("NUL bytes"), "{name}: {e}");
    }
}

#[test]
fn only_regular_files_are_read() {
    let opts = LoadOptions::default();
    // A character device (never /dev/zero here: a reader that ignored the check would not end).
    let e = vrt_core::io::dx::load_dx(Path::new("/dev/null"), &opts).unwrap_err();
    assert!(matches!(e.kind, LoadErrorKind::Unsupported(_)), "{e}");
    let e = vrt_core::io::cube::load_cube(Path::new("/dev/null"), &opts).unwrap_err();
    assert!(matches!(e.kind, LoadErrorKind::Unsupported(_)), "{e}");
    let d = tmp("a-directory.cube");
    std::fs::create_dir_all(&d).unwrap();
    let e = err(&d, &opts);
    assert!(matches!(e.kind, LoadErrorKind::Io(_)), "{e}");
}
