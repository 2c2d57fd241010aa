//! `LoadOptions::progress` hears of every volume format's voxel data, compressed or not: the
//! calls go forward and end at the whole data (binary formats: its bytes; text formats: 4 bytes a
//! value).

use std::sync::{Arc, Mutex};

fn data(name: &str) -> std::path::PathBuf {
    std::path::PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/data")).join(name)
}

#[test]
fn every_volume_format_reports_its_progress_to_the_end() {
    // (file, bytes a voxel as read: the file type's size, or 4 for text)
    let cases = [
        ("betaGal.mrc", 4u64),          // MRC, f32
        ("3pqr.ccp4.gz", 4),            // gzip CCP4
        ("BallBinary30x30x30.nrrd", 2), // NRRD, 16-bit
        ("brain1_image.nrrd", 2),       // NRRD, 16-bit
        ("esp.dx", 4),                  // DX text
        ("test.dx.gz", 4),              // gzip DX text
        ("h2o-elf.cube", 4),            // cube text
    ];
    for (name, bytes_per_value) in cases {
        let seen = Arc::new(Mutex::new((0u64, 0u64, 0usize)));
        let s2 = seen.clone();
        let opts = vrt_core::io::LoadOptions {
            progress: vrt_core::io::Progress::new(move |done, total| {
                let mut g = s2.lock().unwrap();
                assert!(done >= g.0 && done <= total, "progress goes forward: {done} of {total}");
                *g = (done, total, g.2 + 1);
            }),
            ..Default::default()
        };
        let v = vrt_core::io::load_volume_with(&data(name), &opts).unwrap_or_else(|e| panic!("{name}: {e}"));
        let (done, total, calls) = *seen.lock().unwrap();
        eprintln!("{name}: {calls} progress calls, {done} of {total} bytes");
        assert!(calls >= 1, "{name}: no progress reported");
        let whole = v.voxel_count() * bytes_per_value;
        assert_eq!((done, total), (whole, whole), "{name}: progress ends at the whole data");
    }
}
