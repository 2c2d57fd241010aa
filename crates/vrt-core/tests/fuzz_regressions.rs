//! Replays the regression corpus on stable: every file under `tests/fuzz_regressions/<target>/`
//! (inputs that once failed a `cargo fuzz` target in `fuzz/`, and hostile inputs from issue 14)
//! goes through the same reader the target drives. Each must give an error naming the file or
//! a consistent result; a panic or an abort fails the test. The harness mirrors
//! `fuzz/src/lib.rs` and `fuzz/fuzz_targets/*.rs`.

use std::path::{Path, PathBuf};

use vrt_core::io::{LoadOptions, RawSpec};
use vrt_core::VoxelType;

const MAX_BYTES: u64 = 64 << 20;

fn corpus_dir() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fuzz_regressions"))
}

fn scratch(target: &str, ext: &str, data: &[u8]) -> PathBuf {
    let d = std::env::temp_dir().join(format!("vrt-fuzz-regressions-{}-{target}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    let p = d.join(format!("input.{ext}"));
    std::fs::write(&p, data).unwrap();
    p
}

fn volume(target: &str, ext: &str, data: &[u8], raw: Option<RawSpec>) {
    let p = scratch(target, ext, data);
    let opts = LoadOptions { max_bytes: MAX_BYTES, raw, cube_units: None, ..Default::default() };
    match vrt_core::io::load_volume_with(&p, &opts) {
        Ok(v) => {
            assert_eq!(v.data.len() as u64, v.voxel_count());
            assert!(v.origin.is_finite() && v.axes.is_finite());
        }
        Err(e) => assert!(e.to_string().contains(&*e.path.to_string_lossy()), "{e}"),
    }
}

fn replay(target: &str, data: &[u8]) {
    match target {
        "mrc" | "dx" | "cube" | "nrrd" => volume(target, target, data, None),
        "raw" => {
            if data.len() < 6 {
                return;
            }
            let dims = [data[0], data[1], data[2]].map(|d| (d % 16) as u32 + 1);
            let ty = [VoxelType::U8, VoxelType::I8, VoxelType::U16, VoxelType::I16, VoxelType::F32][(data[3] % 5) as usize];
            let mut spec = RawSpec::new(dims, ty);
            spec.big_endian = data[4] & 1 == 1;
            spec.header_bytes = (data[5] % 64) as u64;
            volume(target, "raw", &data[6..], Some(spec));
        }
        "obj" => {
            if let Ok(m) = vrt_core::io::parse_obj_bytes("fuzz", data) {
                m.validate().expect("a mesh that loads is valid");
            }
        }
        "scene_file" => {
            let Ok(text) = std::str::from_utf8(data) else { return };
            let base = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/data/scenes"));
            match vrt_core::scene_file::load_scene_str(text, base, Path::new("fuzz.toml")) {
                Ok(scene) => {
                    scene.validate().expect("a scene that loads is valid");
                    for w in vrt_core::scene_warnings::scene_warnings(&scene) {
                        assert!(!w.contains('\n'), "{w}");
                    }
                }
                Err(e) => assert!(e.to_string().contains("fuzz.toml"), "{e}"),
            }
        }
        "pdb" => {
            let _ = vrt_core::molecule::pdb::parse_pdb(data, "fuzz", &Default::default());
        }
        "mmcif" => {
            let _ = vrt_core::molecule::mmcif::parse_mmcif(data, "fuzz", &Default::default());
        }
        "selection" => {
            let Ok(text) = std::str::from_utf8(data) else { return };
            match vrt_core::molecule::Selection::parse(text) {
                Ok(sel) => {
                    let _ = sel.matches(&vrt_core::molecule::Atom::new(Default::default(), vrt_core::molecule::Element::C));
                }
                Err(e) => {
                    let m = e.to_string();
                    assert!(!m.contains('\n') && m.chars().count() <= 400, "{} characters: {m}", m.chars().count());
                }
            }
        }
        "assembly" => {
            let opts = vrt_core::molecule::MoleculeOptions { distance_bonds: false, ..Default::default() };
            let parsed = [vrt_core::molecule::mmcif::parse_mmcif(data, "fuzz", &opts), vrt_core::molecule::pdb::parse_pdb(data, "fuzz", &opts)];
            for m in parsed.into_iter().flatten() {
                let ids: Vec<String> = m.assemblies.iter().map(|a| a.id.clone()).chain(m.assembly_errors.iter().map(|(a, _)| a.clone())).collect();
                for id in ids {
                    match m.assembly_parts(Some(&id)) {
                        Ok(parts) => assert!(parts.iter().map(|p| p.1.len()).sum::<usize>() <= vrt_core::molecule::mmcif::MAX_ASSEMBLY_OPERATORS),
                        Err(e) => assert!(!e.contains('\n') && e.contains("fuzz") && e.chars().count() <= 400, "{e}"),
                    }
                }
            }
            if let Ok(text) = std::str::from_utf8(data) {
                let _ = vrt_core::molecule::mmcif::parse_oper_expression(text);
            }
        }
        other => panic!("unknown fuzz target folder {other:?}"),
    }
}

#[test]
fn regression_corpus_replays_cleanly() {
    let dir = corpus_dir();
    let mut targets: Vec<_> =
        std::fs::read_dir(&dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display())).map(|e| e.unwrap().path()).filter(|p| p.is_dir()).collect();
    targets.sort();
    let mut count = 0;
    for t in &targets {
        let name = t.file_name().unwrap().to_string_lossy().into_owned();
        let mut files: Vec<_> = std::fs::read_dir(t).unwrap().map(|e| e.unwrap().path()).filter(|p| p.is_file()).collect();
        files.sort();
        for f in files {
            let data = std::fs::read(&f).unwrap();
            eprintln!("{name}: {}", f.file_name().unwrap().to_string_lossy());
            replay(&name, &data);
            count += 1;
        }
    }
    // A missing or empty corpus must not pass silently.
    assert!(targets.len() >= 9 && count >= 30, "found {} target folders and {count} files under {}", targets.len(), dir.display());
}
