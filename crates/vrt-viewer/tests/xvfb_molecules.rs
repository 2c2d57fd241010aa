//! A protein opens in the viewer by the molecule first picture (`vrt_core::first_picture_molecule`):
//! a cartoon (the derived-geometry log line names its triangles), framed and covering part of
//! the view; switching the first representation to the surface style re-derives it into a
//! Gaussian surface volume (the log names one surface) and changes the picture.
//!
//! Needs an X display (CI: `xvfb-run -a` with lavapipe); without `DISPLAY` it is skipped.

mod common;

use common::*;

/// The number after `key` in the last line of `log` that has `marker` (e.g. "cartoons 1 meshes,
/// 5000 triangles": key "meshes, " gives 5000).
fn number_after(log: &str, marker: &str, key: &str) -> Option<u64> {
    let line = log.lines().rev().find(|l| l.contains(marker))?;
    let rest = &line[line.find(key)? + key.len()..];
    rest.split(|c: char| !c.is_ascii_digit()).next()?.parse().ok()
}

#[test]
fn a_protein_opens_as_a_cartoon_and_its_surface_is_derived_on_a_style_change() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    if !have_display("a_protein_opens_as_a_cartoon_and_its_surface_is_derived_on_a_style_change") {
        return;
    }
    let dir = out_dir("molecule-cartoon");
    let cartoon = dir.join("cartoon.png");
    let surface = dir.join("surface.png");
    let script =
        format!("wait-loaded; frames 1; screenshot {}; set molecule-style surface; frames 1; screenshot {}; exit", cartoon.display(), surface.display());
    let log = run_viewer(&dir, "molecule-cartoon", &["--size", "320x240", "--hide-panels", &data("3pqr.pdb"), "--test-script", &script]);
    // The first picture's reason and the cartoon built for it.
    assert!(log.contains("cartoon by chain"), "the first picture is not a cartoon; log:\n{log}");
    let first = log.lines().find(|l| l.contains("molecule geometry:")).unwrap_or_else(|| panic!("no molecule geometry line; log:\n{log}"));
    let tris = number_after(first, "molecule geometry:", "meshes, ").expect("a triangle count");
    assert!(tris > 10_000, "the cartoon has {tris} triangles: {first}");
    // The style change re-derives: the last line names a surface volume per chain (the first
    // picture colours by chain; 3pqr has two) and no cartoon.
    let surfaces = number_after(&log, "molecule geometry:", "surfaces ").expect("a surface count");
    let last_cartoons = number_after(&log, "molecule geometry:", "cartoons ").expect("a mesh count");
    assert_eq!((surfaces, last_cartoons), (2, 0), "after the style change; log:\n{log}");
    let bg = background();
    let (a, b) = (Image::load(&cartoon), Image::load(&surface));
    let (sa, sb) = (foreground_share(&a, bg), foreground_share(&b, bg));
    eprintln!("cartoon covers {sa:.3} of the view ({tris} triangles), the surface {sb:.3}");
    assert!((0.03..0.8).contains(&sa), "the cartoon covers {sa:.4} of the view");
    assert!(sb > sa, "a surface covers more than the cartoon: {sb:.4} vs {sa:.4}");
    let diff = mean_abs_diff(&a, &b);
    assert!(diff > 2.0, "the surface changed the picture by only {diff:.2}");
}
