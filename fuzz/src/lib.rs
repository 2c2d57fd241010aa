//! Shared by the fuzz targets: the readers take paths, so each input is written to a file of
//! this process (in /dev/shm when there is one) with the extension that picks the reader.

use std::path::{Path, PathBuf};

/// Memory cap handed to the loaders while fuzzing: a header may ask for more, and must get a
/// `TooLarge` error instead of an allocation.
pub const FUZZ_MAX_BYTES: u64 = 64 << 20;

/// Writes `data` to this process's scratch file `input.EXT` and returns its path.
pub fn scratch_file(ext: &str, data: &[u8]) -> PathBuf {
    let base = if Path::new("/dev/shm").is_dir() { PathBuf::from("/dev/shm") } else { std::env::temp_dir() };
    let dir = base.join(format!("vrt-fuzz-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&dir);
    let p = dir.join(format!("input.{ext}"));
    std::fs::write(&p, data).expect("scratch file");
    p
}

/// Loads `data` as a volume file with extension `ext`; checks that a volume that loads is
/// consistent and that an error names the file.
pub fn volume(ext: &str, data: &[u8], raw: Option<vrt_core::io::RawSpec>) {
    let p = scratch_file(ext, data);
    let opts = vrt_core::io::LoadOptions { max_bytes: FUZZ_MAX_BYTES, raw, cube_units: None, ..Default::default() };
    match vrt_core::io::load_volume_with(&p, &opts) {
        Ok(v) => {
            assert_eq!(v.data.len() as u64, v.voxel_count());
            assert!(v.origin.is_finite() && v.axes.is_finite());
        }
        Err(e) => assert!(e.to_string().contains(&*e.path.to_string_lossy())),
    }
}
