//! Undo and redo under Xvfb (issue 29 item 5): Ctrl+Z and Ctrl+Shift+Z, listed in the help
//! window, restore the level and the camera step by step (`crates/vrt-viewer/src/undo.rs`).
//!
//! Needs an X display (`xvfb-run -a`); without `DISPLAY` the test is skipped.

mod common;

use common::*;

/// Two level changes and an orbit, each left to settle (undo steps form after 0.4 s still):
/// Ctrl+Z goes back one level, Ctrl+Shift+Z forward again, Ctrl+Z after the orbit brings back the
/// opening camera and then the level before.
#[test]
fn undo_restores_the_level_and_the_camera() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    if !have_display("undo_restores_the_level_and_the_camera") {
        return;
    }
    let dir = out_dir("undo");
    let script = "wait-loaded; set ao off; frames 1; \
                  set level-sigma 2; sleep 800; set level-sigma 3; sleep 800; expect level-sigma 3.00; \
                  key ctrl+Z; expect level-sigma 2.00; key ctrl+shift+Z; expect level-sigma 3.00; \
                  orbit 80 30; sleep 800; expect camera-home off; \
                  key ctrl+Z; expect camera-home on; expect level-sigma 3.00; \
                  key ctrl+Z; expect level-sigma 2.00; exit";
    run_viewer(&dir, "undo", &["--size", "640x400", &data("betaGal.mrc"), "--test-script", script]);
}
