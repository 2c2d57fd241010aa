#![no_main]
//! Any text as a scene file, with paths resolved against tests/data/scenes (so the seeds load
//! their real volumes, meshes and molecules: `../3pqr.pdb`); a scene that loads is valid and its
//! warnings are one line each, an error names the file.
use std::path::Path;

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let base = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/data/scenes"));
    match vrt_core::scene_file::load_scene_str(text, base, Path::new("fuzz.toml")) {
        Ok(scene) => {
            scene.validate().expect("a scene that loads is valid");
            for w in vrt_core::scene_warnings::scene_warnings(&scene) {
                assert!(!w.contains('\n'), "{w}");
            }
        }
        Err(e) => assert!(e.to_string().contains("fuzz.toml"), "{e}"),
    }
});
