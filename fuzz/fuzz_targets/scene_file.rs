#![no_main]
//! Any text as a scene file, with paths resolved against tests/data/scenes (so the seeds load
//! their real volumes and meshes).
use std::path::Path;

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let base = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/data/scenes"));
    if let Ok(scene) = vrt_core::scene_file::load_scene_str(text, base, Path::new("fuzz.toml")) {
        scene.validate().expect("a scene that loads is valid");
    }
});
