//! The first picture (`vrt_core::auto_representation`, as `vrt render FILE` uses it): every volume
//! in tests/data renders to a picture in which between 2% and 70% of the pixels differ from the
//! background (neither an empty picture nor a fog over the whole frame).

mod common;

use std::path::PathBuf;

use common::*;
use vrt::cli::RawArgs;

fn data(name: &str) -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data")).join(name)
}

/// Fraction of pixels that differ from the background by more than 2/255 in some channel.
fn covered(name: &str, raw: &RawArgs) -> f64 {
    // As `vrt render FILE --width 48 --height 48`: the camera is framed for the final image.
    let size = 48;
    let effects = vrt::cli::render::EffectArgs { width: Some(size), height: Some(size), ..Default::default() };
    let s = vrt::cli::render::scene_from_inputs_with(&[data(name)], raw, &Default::default(), Some(&effects)).unwrap_or_else(|e| panic!("{name}: {e:#}"));
    let r = shared_renderer();
    let img = render_color(r, &s);
    let bg = s.settings.background;
    let differ = img.iter().filter(|c| (0..4).any(|k| (c[k].clamp(0.0, 1.0) - bg[k]).abs() > 2.0 / 255.0)).count();
    differ as f64 / img.len() as f64
}

#[test]
fn every_test_volume_shows_its_structure() {
    let plain = RawArgs { raw_dims: None, raw_type: "u8".into(), raw_big_endian: false, ..Default::default() };
    let bucky = RawArgs { raw_dims: Some("32x32x32".into()), raw_type: "u8".into(), raw_big_endian: false, ..Default::default() };
    // Every volume file in tests/data (BallBinary30x30x30.raw is the data file of the .nhdr).
    let mut files: Vec<String> = std::fs::read_dir(data(""))
        .expect("tests/data")
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| vrt::io::volume_format(std::path::Path::new(n)).is_some() && n != "BallBinary30x30x30.raw")
        .collect();
    files.sort();
    assert!(files.len() >= 14, "found only {files:?}");
    let mut bad = Vec::new();
    for f in &files {
        let raw = if f == "Bucky.raw" { &bucky } else { &plain };
        let c = covered(f, raw);
        eprintln!("{f}: {:.1}% of the pixels differ from the background", 100.0 * c);
        if !(0.02..=0.70).contains(&c) {
            bad.push(format!("{f}: {:.1}%", 100.0 * c));
        }
    }
    assert!(bad.is_empty(), "pictures outside 2%..70% coverage: {bad:?}");
}
