//! Side panels that fit their controls (issue 29 item 5) under Xvfb: with a cryo-EM map
//! (betaGal) and a CT-like volume open, the left panel opens at least as wide as its content's
//! natural width (its widest unwrapped row; no control runs past its edge) in a 1280x800 window;
//! in a window too narrow for that (the panel capped at 40% of it) rows wrap, no control is
//! clipped and the panel scrolls only vertically. Measured (lavapipe, Xvfb): at 1280x800 the left
//! panel opens at 340 points, its content's natural width is 367 (the CT volume's rows), and it
//! grows to 384 (content 367 plus margins); at 700x600 it is capped at 280, rows wrap (a volume's
//! title under its buttons, "world units" under the filter), nothing is clipped. Before the panel
//! fitted itself, the 1280x800 check failed (340 points for 367 of content). The right panel grows
//! 270 -> 320 (303 of content); at the cap its sliders narrow (90 -> 48 points) so each slider
//! row still fits.
//!
//! Needs an X display (`xvfb-run -a`); without `DISPLAY` the test is skipped.

mod common;

use common::*;

/// A 24^3 CT-like volume in Hounsfield units (NRRD, int16): air (-1000) around a ball of soft
/// tissue (40) with a bone core (1000), so the viewer offers its CT windows.
fn write_ct(path: &std::path::Path) {
    let n = 24i32;
    let mut data = Vec::with_capacity((n * n * n * 2) as usize);
    for z in 0..n {
        for y in 0..n {
            for x in 0..n {
                let r = (((x - n / 2).pow(2) + (y - n / 2).pow(2) + (z - n / 2).pow(2)) as f32).sqrt();
                let v: i16 = if r < 4.0 {
                    1000
                } else if r < 9.0 {
                    40
                } else {
                    -1000
                };
                data.extend_from_slice(&v.to_le_bytes());
            }
        }
    }
    let header = format!("NRRD0004\ntype: short\ndimension: 3\nsizes: {n} {n} {n}\nspacings: 1 1 1\nencoding: raw\nendian: little\n\n");
    let mut bytes = header.into_bytes();
    bytes.extend_from_slice(&data);
    std::fs::write(path, bytes).unwrap();
}

/// Nothing is rendered (`set debug-no-render on`): the panels need no picture, and this scene's
/// pipeline variant (DVR with an isosurface) would cost minutes of cold compile on lavapipe.
#[test]
fn the_left_panel_fits_its_widest_row_and_wraps_at_the_cap() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    if !have_display("the_left_panel_fits_its_widest_row_and_wraps_at_the_cap") {
        return;
    }
    let dir = out_dir("panels");
    let ct = dir.join("ct.nrrd");
    write_ct(&ct);
    let (wide, narrow) = (dir.join("panels-1280.png"), dir.join("panels-700.png"));
    let script = format!(
        "at-launch; set debug-no-render on; wait-loaded; sleep 600; expect left-panel-fits on; expect left-panel-clipped off; expect right-panel-fits on; expect right-panel-clipped off; window-screenshot {}; \
         set window-size 700x600; sleep 800; expect left-panel-clipped off; expect left-panel-fits off; expect right-panel-clipped off; window-screenshot {}; exit",
        wide.display(),
        narrow.display()
    );
    let log = run_viewer(&dir, "panels", &["--size", "1280x800", ct.to_str().unwrap(), &data("betaGal.mrc"), "--test-script", &script]);
    for l in log.lines().filter(|l| l.contains("left-panel-")) {
        eprintln!("{l}");
    }
    assert_eq!(Image::load(&wide).w, 1280, "the window screenshot is not of the 1280-point window");
    assert_eq!(Image::load(&narrow).w, 700, "the window was not resized to 700 points");
}
