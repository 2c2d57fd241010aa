//! Issue 29's viewer under Xvfb: it never blocks (a slow frame on the render thread leaves the
//! UI drawing at least 10 frames a second and a click still applies; typing a number into the
//! sigma field renders once, not once per key; the window draws within 2 s of launch with a
//! "compiling shaders" state), every keyboard shortcut of the help window does what it says,
//! and a filtered copy and the slice view work from the window.
//!
//! Needs an X display (`xvfb-run -a`); without `DISPLAY` each test is skipped.

mod common;

use common::*;

/// A frame made 4 s slower on the render thread (`set debug-slow-render`, a sleep before the
/// render, as a slow software-rasterised frame would take): meanwhile the UI draws at least 10
/// frames a second and a click on the toolbar's Panels button is applied before the frame lands.
#[test]
fn a_slow_frame_leaves_the_ui_drawing_and_a_click_applies() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    if !have_display("a_slow_frame_leaves_the_ui_drawing_and_a_click_applies") {
        return;
    }
    let dir = out_dir("slow");
    let script = "wait-loaded; frames 1; set debug-slow-render 4000; set step 0.6; sleep 300; expect frame-out on; mark; \
                  click-on panels; sleep 1500; expect frame-out on; expect panels off; expect-ui-rate 10; \
                  set debug-slow-render 0; frames 1; exit";
    let log = run_viewer(&dir, "slow", &["--size", "420x320", &data("betaGal.mrc"), "--test-script", script]);
    let line = log.lines().find(|l| l.contains("UI frames in")).expect("the UI rate was logged");
    eprintln!("{line}");
}

/// Typing "2.5" and Enter into the level's sigma field (a click selects its text) renders one
/// new picture, not one per key, and the level is 2.5 sigma afterwards.
#[test]
fn typing_a_sigma_renders_once() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    if !have_display("typing_a_sigma_renders_once") {
        return;
    }
    let dir = out_dir("sigma");
    let script = "wait-loaded; set ao off; frames 1; sleep 500; mark; click-on level-sigma; type 2.5; sleep 300; expect pictures-since-mark 0; \
                  key Enter; frames 1; sleep 600; expect pictures-since-mark 1; expect level-sigma 2.50; exit";
    run_viewer(&dir, "sigma", &["--size", "900x900", &data("betaGal.mrc"), "--test-script", script]);
}

/// The window is drawn (not black) within 2 s of launch, while the shaders still compile, and
/// says so.
#[test]
fn launch_draws_the_window_while_shaders_compile() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    if !have_display("launch_draws_the_window_while_shaders_compile") {
        return;
    }
    let dir = out_dir("launch");
    let shot = dir.join("launch.png");
    let script = format!("at-launch; expect compiling on; window-screenshot {}; wait-loaded; exit", shot.display());
    let log = run_viewer(&dir, "launch", &["--size", "640x400", &data("betaGal.mrc"), "--test-script", &script]);
    let line = log.lines().find(|l| l.contains("first frame drawn")).expect("the first frame was logged");
    let ms: f64 = line.split("drawn ").nth(1).and_then(|r| r.split(" ms").next()).and_then(|n| n.trim().parse().ok()).expect("a time in ms");
    eprintln!("{line}");
    assert!(line.contains("shaders compiling"), "the first frame came after the shaders compiled: {line}");
    assert!(ms < 2000.0, "the first frame came {ms:.0} ms after start");
    // Drawn: the toolbar, panels and the status bar make many distinct colours, not one.
    let im = Image::load(&shot);
    let mut colours: Vec<[u8; 4]> = im.px.clone();
    colours.sort();
    colours.dedup();
    let dark = im.px.iter().filter(|p| p[0] < 8 && p[1] < 8 && p[2] < 8).count() as f64 / im.px.len() as f64;
    eprintln!("launch window: {} distinct colours, {dark:.3} of the pixels black", colours.len());
    assert!(colours.len() > 20 && dark < 0.5, "the window is not drawn: {} colours, {dark:.3} black", colours.len());
}

/// Every shortcut the help window lists does what it says: H help, S slice view, F1 and
/// Ctrl+Tab the panels, R the view back to the opening camera, F fit.
#[test]
fn every_shortcut_does_what_the_help_says() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    if !have_display("every_shortcut_does_what_the_help_says") {
        return;
    }
    let dir = out_dir("keys");
    let script = "wait-loaded; frames 1; \
                  key H; expect help on; key H; expect help off; \
                  key S; expect slice on; key S; expect slice off; \
                  key F1; expect panels off; key F1; expect panels on; \
                  key ctrl+Tab; expect panels off; key ctrl+Tab; expect panels on; \
                  orbit 80 30; expect camera-home off; key R; expect camera-home on; \
                  zoom 6; expect camera-fit off; key F; expect camera-fit on; exit";
    run_viewer(&dir, "keys", &["--size", "640x400", &data("betaGal.mrc"), "--test-script", script]);
}

/// The "filtered copy" action makes a second volume (a Gaussian of betaGal) and hides the
/// first; the slice view opens over it. The window screenshot is kept for a look.
#[test]
fn a_filtered_copy_and_the_slice_view() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    if !have_display("a_filtered_copy_and_the_slice_view") {
        return;
    }
    let dir = out_dir("filter");
    let shot = dir.join("filter-window.png");
    let script = format!(
        "wait-loaded; frames 1; set filter gaussian:1.5; wait-loaded; expect volumes 2; set slices on; frames 1; sleep 500; window-screenshot {}; exit",
        shot.display()
    );
    let log = run_viewer(&dir, "filter", &["--size", "900x700", &data("betaGal.mrc"), "--test-script", &script]);
    assert!(log.contains("filtered (gaussian:1.5)"), "the filtered copy was not loaded");
    let im = Image::load(&shot);
    assert!(im.w > 0);
}
