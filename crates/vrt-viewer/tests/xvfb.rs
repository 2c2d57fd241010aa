//! End-to-end tests of the viewer window: run `vrt-viewer` in scripted mode (`--screenshot-after`,
//! `--synthetic-drag`, `--test-script`, `--exit`) and check its own screenshots of the render
//! texture: the default scene and camera input; betaGal's first picture (an isosurface) and
//! its level slider; Fit in tall and wide windows; framing one of two objects 12,000x apart; a
//! click across a forced 2.5 s frame; recovery from a lost device; a scene clipping plane.
//!
//! Needs an X display: CI runs the workspace tests under `xvfb-run -a` with the lavapipe
//! software Vulkan driver. Without `DISPLAY` the test is skipped (it says so on stderr).

mod common;

use std::path::PathBuf;

use common::*;
use glam::Vec3;

/// betaGal (a cryo-EM map) opens by the one first-picture rule (`vrt_core::auto_representation`):
/// an isosurface, no DVR, the reason logged, the camera framed on the structure (not on the
/// whole box, in which the protein covers about a fifth). The level slider then drives the
/// isosurface's level: at 2, 3 and 5 sigma the share of non-background pixels falls step by step.
/// In the same run, a click on the toolbar's Panels button whose press and release straddle a
/// 2.5 s frame still toggles the panels (and, with the frame-time tolerance switched off, the same
/// click is lost: the test can fail).
#[test]
fn map_opens_as_an_isosurface_the_level_slider_moves_it_and_clicks_survive_slow_frames() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    if !have_display("map_opens_as_an_isosurface_the_level_slider_moves_it_and_clicks_survive_slow_frames") {
        return;
    }
    let dir = out_dir("level");
    let shots: Vec<PathBuf> = ["auto", "2s", "3s", "5s"].iter().map(|s| dir.join(format!("level-{s}.png"))).collect();
    let script = format!(
        "wait-loaded; expect iso on; expect dvr off; frames 1; screenshot {}; set level-sigma 2; frames 1; screenshot {}; set level-sigma 3; frames 1; screenshot {}; \
         set level-sigma 5; frames 1; screenshot {}; \
         set tolerant-clicks off; click-on panels 2500; frames 1; expect panels off; \
         set tolerant-clicks on; click-on panels 2500; frames 1; expect panels on; exit",
        shots[0].display(),
        shots[1].display(),
        shots[2].display(),
        shots[3].display()
    );
    let log = run_viewer(&dir, "level", &["--size", "420x320", "--hide-panels", &data("betaGal.mrc"), "--test-script", &script]);
    assert!(log.contains("isosurface at") && log.contains("enclosing 1% of the grid points"), "the first picture's reason was not shown");
    let bg = background();
    let ims: Vec<Image> = shots.iter().map(|p| Image::load(p)).collect();
    let shares: Vec<f64> = ims.iter().map(|im| foreground_share(im, bg)).collect();
    eprintln!("non-background share at the automatic level and at 2, 3, 5 sigma: {shares:?}");
    // Framed on the structure: it spans about half of the view and covers 13% of its pixels
    // (lavapipe, 420x224); framed on the whole 354 A box, as before the first-picture rule, the
    // protein covered about 2.5% of the pixels.
    let (x0, y0, x1, y1) = foreground_box(&ims[0], bg).expect("the map is visible at its automatic level");
    let fill = ((x1 - x0) as f32 / ims[0].w as f32).max((y1 - y0) as f32 / ims[0].h as f32);
    eprintln!("automatic level: the structure spans x {x0}..{x1}, y {y0}..{y1} of {}x{} (fill {fill:.2})", ims[0].w, ims[0].h);
    assert!(fill > 0.4, "the first view is not framed on the structure: it spans only {fill:.2} of the view");
    assert!(shares[0] > 0.05, "at the automatic level only {:.4} of the view shows the map", shares[0]);
    assert!(
        shares[2] < shares[1] && shares[3] < shares[2] && shares[3] < shares[1] * 0.95,
        "the share of non-background pixels must fall as the isosurface level rises: {shares:?}"
    );
    // The picture changes: pixels that differ by more than 8 (of 255) between 2 and 3 sigma, as
    // a share of the map's pixels at 2 sigma.
    let changed =
        ims[1].px.iter().zip(&ims[2].px).filter(|(p, q)| dist([p[0] as f32, p[1] as f32, p[2] as f32], [q[0] as f32, q[1] as f32, q[2] as f32]) > 8.0).count();
    let rel = changed as f64 / (shares[1] * ims[1].px.len() as f64);
    eprintln!("2 sigma -> 3 sigma: {changed} pixels changed, {rel:.3} of the map's pixels");
    assert!(rel > 0.05, "moving the level to 3 sigma changed only {changed} pixels ({rel:.3} of the map's)");
}

/// Issue 14: a lost device is replaced and the scene the viewer holds is uploaded again. With
/// the renderer on its own device, the device is destroyed (every wgpu call on it fails from
/// then on); with the renderer on eframe's device, a loss is recorded (destroying eframe's
/// device would end the window, which eframe 0.37 cannot recreate) and the renderer moves to a
/// device of its own. Either way the picture after the restart equals the one before.
#[test]
fn a_lost_device_is_replaced_and_the_scene_uploaded_again() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    if !have_display("a_lost_device_is_replaced_and_the_scene_uploaded_again") {
        return;
    }
    let dir = out_dir("device-loss");
    let bg = background();
    for (mode, how) in [("own", "destroy"), ("shared", "mark")] {
        let (before, after) = (dir.join(format!("{mode}-before.png")), dir.join(format!("{mode}-after.png")));
        let script = format!(
            "wait-loaded; set progressive off; frames 1; screenshot {}; expect device-restarts 0; set debug-lose-device {how}; frames 2; expect device-restarts 1; screenshot {}; exit",
            before.display(),
            after.display()
        );
        let log = run_viewer(&dir, mode, &["--size", "320x240", "--hide-panels", "--render-device", mode, &data("betaGal.mrc"), "--test-script", &script]);
        assert!(log.contains("device was lost"), "{mode}: the loss was not reported");
        assert!(log.contains("renderer restarted"), "{mode}: the renderer was not restarted");
        let (a, b) = (Image::load(&before), Image::load(&after));
        let share = foreground_share(&b, bg);
        let mad = mean_abs_diff(&a, &b);
        eprintln!("{mode}: after the restart {share:.3} of the view shows the map; difference to before {mad:.3}");
        assert!(share > 0.05, "{mode}: after the restart the map is not shown ({share:.4} of the view)");
        assert!(mad < 1.0, "{mode}: the picture after the restart differs from the one before by {mad:.2}");
    }
}

/// A molecule file opens in its first picture (a cartoon by chain, the ligands as
/// ball-and-stick) framed in the view; switching the first representation to space-filling
/// covers more of the view, and colouring by element changes the picture (the representation
/// choosers drive the same fields).
#[test]
fn molecule_opens_and_its_representation_changes() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    if !have_display("molecule_opens_and_its_representation_changes") {
        return;
    }
    let dir = out_dir("molecule");
    let shots: Vec<PathBuf> = ["cartoon", "vdw", "element"].iter().map(|s| dir.join(format!("molecule-{s}.png"))).collect();
    let script = format!(
        "wait-loaded; frames 1; screenshot {}; set molecule-style space-filling; frames 1; screenshot {}; set molecule-color element; frames 1; screenshot {}; exit",
        shots[0].display(),
        shots[1].display(),
        shots[2].display()
    );
    run_viewer(&dir, "molecule", &["--size", "360x280", "--hide-panels", &data("3pqr.pdb"), "--test-script", &script]);
    let bg = background();
    let ims: Vec<Image> = shots.iter().map(|p| Image::load(p)).collect();
    let shares: Vec<f64> = ims.iter().map(|im| foreground_share(im, bg)).collect();
    eprintln!("molecule foreground share: cartoon {:.3}, space-filling {:.3}, by element {:.3}", shares[0], shares[1], shares[2]);
    assert!(shares[0] > 0.02, "the molecule covers only {:.4} of the view", shares[0]);
    assert!(shares[1] > 1.3 * shares[0], "space-filling must cover more than the cartoon: {shares:?}");
    let diff = mean_abs_diff(&ims[1], &ims[2]);
    assert!(diff > 2.0, "colouring by element changed the picture by only {diff:.2}");
}

/// A scene clipping plane through betaGal's centre (normal +x, the view's right) removes the
/// map's left half; moved halfway to the edge it removes more, moved to the far side nothing.
/// Every step rewrites the clipping data in place: the scene is uploaded once.
#[test]
fn a_scene_clipping_plane_cuts_the_map_and_moves_without_a_new_upload() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    if !have_display("a_scene_clipping_plane_cuts_the_map_and_moves_without_a_new_upload") {
        return;
    }
    let dir = out_dir("clip");
    let shots: Vec<PathBuf> = ["full", "half", "quarter", "all"].iter().map(|s| dir.join(format!("clip-{s}.png"))).collect();
    let script = format!(
        "wait-loaded; frames 1; screenshot {}; set scene-clip 1,0,0,surfaces; frames 1; screenshot {}; set scene-clip-offset 0.5; frames 1; screenshot {}; \
         set scene-clip-offset -1; frames 1; screenshot {}; expect scene-clip-planes 1; expect prepares 1; set scene-clip off; frames 1; \
         expect scene-clip-planes 0; expect prepares 1; exit",
        shots[0].display(),
        shots[1].display(),
        shots[2].display(),
        shots[3].display()
    );
    run_viewer(&dir, "clip", &["--size", "320x240", "--hide-panels", &data("betaGal.mrc"), "--test-script", &script]);
    let bg = background();
    let ims: Vec<Image> = shots.iter().map(|p| Image::load(p)).collect();
    let shares: Vec<f64> = ims.iter().map(|im| foreground_share(im, bg)).collect();
    eprintln!("clipped foreground shares (whole, centre, halfway, far side): {shares:?}");
    assert!(shares[0] > 0.05, "the map covers only {:.4} of the view", shares[0]);
    assert!(shares[1] > 0.25 * shares[0] && shares[1] < 0.75 * shares[0], "a plane through the centre must remove about half: {shares:?}");
    assert!(shares[2] < 0.8 * shares[1], "the plane moved halfway to the edge must remove more: {shares:?}");
    assert!((shares[3] - shares[0]).abs() < 0.05 * shares[0], "the plane on the far side must keep everything: {shares:?}");
    let (x0, _, x1, _) = foreground_box(&ims[0], bg).expect("map visible");
    let (h0, _, _, _) = foreground_box(&ims[1], bg).expect("half the map visible");
    assert!(h0 as f32 > x0 as f32 + 0.3 * (x1 - x0) as f32, "the left part is not cut away: whole x {x0}..{x1}, clipped from {h0}");
}

/// Fit frames the scene in tall and wide windows: nothing touches the image border and the
/// scene fills a good part of the limiting axis.
#[test]
fn fit_frames_the_scene_in_tall_and_wide_windows() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    if !have_display("fit_frames_the_scene_in_tall_and_wide_windows") {
        return;
    }
    let dir = out_dir("fit");
    let bg = background();
    // Window sizes whose views (less the toolbar and status bar) have aspects near 0.4 and 2.5.
    for (name, size, tall) in [("tall", "220x700", true), ("wide", "640x300", false)] {
        let shot = dir.join(format!("fit-{name}.png"));
        let script = format!("wait-loaded; fit; frames 1; screenshot {}; exit", shot.display());
        run_viewer(&dir, name, &["--size", size, "--hide-panels", "--test-script", &script]);
        let im = Image::load(&shot);
        let aspect = im.w as f32 / im.h as f32;
        let (x0, y0, x1, y1) = foreground_box(&im, bg).expect("the fitted scene is visible");
        eprintln!("{name}: {}x{} view (aspect {aspect:.2}), scene spans x {x0}..{x1}, y {y0}..{y1}", im.w, im.h);
        assert!(if tall { aspect < 0.5 } else { aspect > 2.0 }, "{name}: the view's aspect is {aspect:.2}");
        assert!(
            x0 >= 1 && y0 >= 1 && x1 + 2 <= im.w && y1 + 2 <= im.h,
            "{name}: the scene touches the border of the {}x{} view: x {x0}..{x1}, y {y0}..{y1}",
            im.w,
            im.h
        );
        let fill = ((x1 - x0) as f32 / im.w as f32).max((y1 - y0) as f32 / im.h as f32);
        assert!(fill > 0.35, "{name}: the fitted scene spans only {fill:.2} of the view");
    }
}

/// A map in Angstrom and a mesh 10,000x smaller: the size warning is on, and "frame this
/// object" makes each one fill the view.
#[test]
fn objects_of_very_different_sizes_can_each_be_framed() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    if !have_display("objects_of_very_different_sizes_can_each_be_framed") {
        return;
    }
    let dir = out_dir("scales");
    let (vol, mesh) = (dir.join("frame-volume.png"), dir.join("frame-mesh.png"));
    let script = format!(
        "wait-loaded; set iso off; set mesh-scale 0.02; frames 1; expect size-warning on; frame volume 0; frames 1; screenshot {}; frame mesh 0; frames 1; screenshot {}; exit",
        vol.display(),
        mesh.display()
    );
    // The cow (about 2.6 units) scaled by 0.02 next to betaGal's 354 A box: about 12,000x.
    // betaGal as DVR with the density preset (`set iso off`): with its first picture, the 1%
    // isosurface, the frame with the camera on the tiny cow took 150 s on lavapipe (the
    // renderer's iso march in that view; reported, not the viewer's concern here: framing).
    let log = run_viewer(&dir, "scales", &["--size", "420x300", &data("betaGal.mrc"), &data("meshes/spot_triangulated.obj"), "--test-script", &script]);
    assert!(log.contains("size warning"), "the object list did not warn about the sizes");
    let bg = background();
    // Framing the volume frames its whole box, in which the protein covers the middle fifth; the
    // mesh fills its own box.
    for (name, p, want) in [("volume", &vol, 0.15), ("mesh", &mesh, 0.35)] {
        let im = Image::load(p);
        let (x0, y0, x1, y1) = foreground_box(&im, bg).unwrap_or_else(|| panic!("framing the {name} shows nothing"));
        let fill = ((x1 - x0) as f32 / im.w as f32).max((y1 - y0) as f32 / im.h as f32);
        let share = foreground_share(&im, bg);
        eprintln!("framed {name}: {}x{} view, spans x {x0}..{x1}, y {y0}..{y1} (fill {fill:.2}), {share:.3} of the pixels", im.w, im.h);
        assert!(fill > want, "framing the {name} fills only {fill:.2} of the view");
    }
}

#[test]
fn viewer_renders_the_default_scene_and_orbits() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    if std::env::var_os("DISPLAY").is_none_or(|d| d.is_empty()) {
        // Written to the stderr handle directly so that it shows even though libtest captures
        // the output of passing tests.
        let _ = std::io::Write::write_all(
            &mut std::io::stderr(),
            b"SKIPPED viewer_renders_the_default_scene_and_orbits: DISPLAY is unset (run it under `xvfb-run -a cargo test -p vrt-viewer`)\n",
        );
        return;
    }
    let dir = out_dir("default");
    let shot = dir.join("shot.png");
    let after = dir.join("shot-after-drag.png");
    let after_error = dir.join("after-error.png");
    let bad = dir.join("broken.mrc");
    std::fs::write(&bad, b"this is not an MRC file").unwrap();
    // After the two screenshots: real pointer events through egui, a left drag on the view
    // (orbit) and a wheel scroll (zoom out), each followed by a screenshot. Then a broken file is
    // dropped on the window: the viewer must report an error, keep running and keep the scene
    // (the last screenshot equals the one before).
    // Last, the light is switched off (only the lights change: the viewer rewrites the light
    // buffer instead of uploading the scene) and the cow must turn darker.
    let mouse = dir.join("mouse-drag.png");
    let wheel = dir.join("wheel.png");
    let dark = dir.join("light-off.png");
    let script = format!(
        "mouse-drag 160 120 100 100; frames 2; screenshot {}; scroll 160 120 -250; frames 2; screenshot {}; drop {}; wait-loaded; expect-error; frames 2; screenshot {}; set light-intensity 0; frames 2; screenshot {}",
        mouse.display(),
        wheel.display(),
        bad.display(),
        after_error.display(),
        dark.display(),
    );
    let shot_arg = shot.display().to_string();
    let log_text = run_viewer(
        &dir,
        "viewer",
        &[
            "--size",
            "320x240",
            "--hide-panels",
            "--screenshot-after",
            "3",
            "--screenshot",
            &shot_arg,
            "--synthetic-drag",
            "80,0",
            "--test-script",
            &script,
            "--exit",
        ],
    );
    assert!(log_text.contains("broken.mrc"), "the broken file's error was not reported");

    let a = Image::load(&shot);
    let b = Image::load(&after);
    let c = Image::load(&after_error);
    assert!(a.w >= 100 && a.h >= 100, "render texture only {}x{}", a.w, a.h);

    // (a) The scene is visible: the central region differs from the background colour.
    let scene = vrt_core::default_scene();
    let bg = scene.settings.background.map(|x| x * 255.0);
    let bg = [bg[0], bg[1], bg[2]];
    let (mut differ, mut total) = (0, 0);
    for y in a.h / 4..a.h * 3 / 4 {
        for x in a.w / 4..a.w * 3 / 4 {
            let p = a.at(x, y);
            total += 1;
            if dist([p[0] as f32, p[1] as f32, p[2] as f32], bg) > 8.0 {
                differ += 1;
            }
        }
    }
    let frac = differ as f64 / total as f64;
    eprintln!("central region: {:.1}% of pixels differ from the background", frac * 100.0);
    assert!(frac > 0.3, "only {:.1}% of the central region differs from the background", frac * 100.0);

    // The cow: projected centre of the mesh instance's world bounds.
    let cam = scene.camera;
    let mi = &scene.mesh_instances[0];
    let (mlo, mhi) = scene.meshes[mi.mesh].bounds().unwrap();
    let cow_centre = mi.transform.transform_point3((mlo + mhi) * 0.5);
    let (cx, cy) = project(&cam, cow_centre, a.w, a.h);
    let cow_box = {
        let pts: Vec<Vec3> = (0..8)
            .map(|i| {
                mi.transform.transform_point3(Vec3::new(
                    if i & 1 == 0 { mlo.x } else { mhi.x },
                    if i & 2 == 0 { mlo.y } else { mhi.y },
                    if i & 4 == 0 { mlo.z } else { mhi.z },
                ))
            })
            .collect();
        let lo = pts.iter().fold(Vec3::splat(f32::MAX), |m, p| m.min(*p));
        let hi = pts.iter().fold(Vec3::splat(f32::MIN), |m, p| m.max(*p));
        project_box(&cam, lo, hi, a.w, a.h)
    };
    // Where only the volume is: inside the volume's projected box, outside the cow's.
    let vi = &scene.volume_instances[0];
    let corners = scene.volumes[vi.volume].world_corners().map(|p| vi.transform.transform_point3(p));
    let vlo = corners.iter().fold(Vec3::splat(f32::MAX), |m, p| m.min(*p));
    let vhi = corners.iter().fold(Vec3::splat(f32::MIN), |m, p| m.max(*p));
    let vol_box = project_box(&cam, vlo, vhi, a.w, a.h);
    // Search the volume box left of the cow box for the pixel farthest from the background.
    let (mut best, mut best_d) = ((0.0, 0.0), -1.0);
    let mut y = vol_box.1.max(2.0);
    while y < vol_box.3.min(a.h as f32 - 3.0) {
        let mut x = vol_box.0.max(2.0);
        while x < vol_box.2.min(cow_box.0 - 4.0).min(a.w as f32 - 3.0) {
            let d = dist(a.mean(x, y, 1), bg);
            if d > best_d {
                best = (x, y);
                best_d = d;
            }
            x += 2.0;
        }
        y += 2.0;
    }
    let cow = a.mean(cx, cy, 2);
    let vol = a.mean(best.0, best.1, 1);
    eprintln!(
        "{}x{} image; cow centre at ({cx:.1}, {cy:.1}) colour {cow:?}; cow box {cow_box:?}; volume box {vol_box:?}; volume-only pixel ({:.0}, {:.0}) colour {vol:?}; background {bg:?}",
        a.w, a.h, best.0, best.1
    );
    assert!(cx > 0.0 && cy > 0.0 && cx < a.w as f32 && cy < a.h as f32, "the cow projects off screen");
    assert!(dist(cow, bg) > 20.0, "the cow pixel {cow:?} looks like the background {bg:?}");
    assert!(best_d > 20.0, "no volume-only pixel differs from the background (best {vol:?})");
    // The cow is grey, the bucky ball's transfer function is coloured (orange / blue).
    let chroma = |c: [f32; 3]| c.iter().cloned().fold(f32::MIN, f32::max) - c.iter().cloned().fold(f32::MAX, f32::min);
    eprintln!("colour distance cow - volume {:.1}; chroma cow {:.1}, volume {:.1}", dist(cow, vol), chroma(cow), chroma(vol));
    assert!(dist(cow, vol) > 12.0, "cow colour {cow:?} and volume-only colour {vol:?} are alike");
    assert!(chroma(vol) > chroma(cow) + 25.0, "the volume-only pixel {vol:?} should be more saturated than the grey cow {cow:?}");

    // (b) The synthetic orbit drag changes the picture.
    let mad = mean_abs_diff(&a, &b);
    eprintln!("mean absolute difference after the drag: {mad:.2} (of 255)");
    assert!(mad > 3.0, "the after-drag screenshot differs by only {mad:.2} (mean absolute difference, 0..255)");
    // Real mouse input reaches the camera controller.
    let m = Image::load(&mouse);
    let w = Image::load(&wheel);
    let mad_mouse = mean_abs_diff(&b, &m);
    let mad_wheel = mean_abs_diff(&m, &w);
    eprintln!("mean absolute difference after the mouse drag: {mad_mouse:.2}; after the wheel: {mad_wheel:.2}");
    assert!(mad_mouse > 3.0, "a left drag on the view changed the picture by only {mad_mouse:.2}");
    assert!(mad_wheel > 3.0, "the mouse wheel changed the picture by only {mad_wheel:.2}");
    // The broken file changed nothing.
    let mad_err = mean_abs_diff(&w, &c);
    eprintln!("mean absolute difference after the failed load: {mad_err:.3}");
    // Progressive AO noise differs between the two (2 and about 4 accumulated frames); a changed
    // scene or camera differs by far more (the drag and the wheel above: over 3).
    assert!(mad_err < 1.5, "the scene changed after a failed load (difference {mad_err:.2})");
    // Light off: the lit cow loses its diffuse and specular terms, the volume is unchanged.
    let d = Image::load(&dark);
    let luma = |im: &Image| {
        let mut s = 0.0;
        for y in 0..im.h {
            for x in 0..im.w {
                let p = im.at(x, y);
                s += (p[0] as f64 + p[1] as f64 + p[2] as f64) / 3.0;
            }
        }
        s / (im.w * im.h) as f64
    };
    let (lit, unlit) = (luma(&c), luma(&d));
    eprintln!("mean brightness with the light {lit:.2}, without {unlit:.2}");
    assert!(unlit < lit - 1.0, "switching the light off left the picture as bright ({unlit:.2} vs {lit:.2})");
    let _ = std::fs::remove_dir_all(&dir);
}
