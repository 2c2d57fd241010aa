//! The viewer's movies (issue 27 item 2) under Xvfb, in one launch: Record writes each picture
//! the view shows (starting with the one on screen) as a numbered PNG of the view's size, equal to the screenshot of the same
//! frame; two keyframes at different cameras, exported into the scene file, read back through
//! vrt-core's `[movie]` loader as those cameras, and `vrt movie`'s plan of that file passes
//! through them.
//!
//! Needs an X display (`xvfb-run -a`); without `DISPLAY` the test is skipped.

mod common;

use common::*;

/// Screenshot (the float colour buffer, straight alpha) against the recorded PNG (the 8-bit
/// picture the view shows): at most this many levels apart in any channel.
const MAX_LEVELS: i32 = 1;

#[test]
fn record_three_frames_and_export_a_camera_path() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    if !have_display("record_three_frames_and_export_a_camera_path") {
        return;
    }
    let dir = out_dir("movie");
    let rec = dir.join("rec");
    let shot = |i: usize| dir.join(format!("shot-{i}.png"));
    let (cam0, cam1, path) = (dir.join("cam0.toml"), dir.join("cam1.toml"), dir.join("path.toml"));
    let script = format!(
        "wait-loaded; set ao off; frames 1; screenshot {}; set record {}; \
         orbit 40 0; frames 1; screenshot {}; orbit 40 0; frames 1; screenshot {}; orbit 40 10; frames 1; screenshot {}; set record off; \
         set keyframe add; save-scene {}; orbit 70 25; zoom 3; set keyframe add; save-scene {}; set export-camera-path {}; exit",
        dir.join("before.png").display(),
        rec.display(),
        shot(0).display(),
        shot(1).display(),
        shot(2).display(),
        cam0.display(),
        cam1.display(),
        path.display()
    );
    let log = run_viewer(&dir, "movie", &["--size", "320x240", "--hide-panels", &data("betaGal.mrc"), "--test-script", &script]);

    // Recording: the picture on screen when it started, then the three pictures the orbits
    // showed (re-renders of an unchanged view are not written again), each equal to its
    // screenshot.
    let mut frames: Vec<_> = std::fs::read_dir(&rec).unwrap().map(|e| e.unwrap().path()).filter(|p| p.extension().is_some_and(|x| x == "png")).collect();
    frames.sort();
    let names: Vec<String> = frames.iter().map(|p| p.file_name().unwrap().to_string_lossy().into_owned()).collect();
    assert_eq!(names, ["frame_000000.png", "frame_000001.png", "frame_000002.png", "frame_000003.png"], "recorded frames");
    let shots = [dir.join("before.png"), shot(0), shot(1), shot(2)];
    for (i, f) in frames.iter().enumerate() {
        let (a, b) = (Image::load(f), Image::load(&shots[i]));
        assert_eq!((a.w, a.h), (b.w, b.h), "frame {i} is not the view's size");
        let max = a.px.iter().zip(&b.px).flat_map(|(p, q)| (0..4).map(move |k| (p[k] as i32 - q[k] as i32).abs())).max().unwrap();
        let mad = mean_abs_diff(&a, &b);
        eprintln!("frame {i}: {}x{}, against its screenshot: max {max} levels, mean {mad:.4}", a.w, a.h);
        assert!(max <= MAX_LEVELS, "frame {i} differs from its screenshot by {max} levels (mean {mad:.4})");
    }
    for i in 1..frames.len() {
        let d = mean_abs_diff(&Image::load(&frames[i - 1]), &Image::load(&frames[i]));
        assert!(d > 0.5, "recorded frames {} and {i} are alike ({d:.3}): they do not follow the orbit", i - 1);
    }
    assert!(log.contains("encoded") || log.contains("no ffmpeg on PATH"), "the recording's outcome was not reported");

    // Camera path: the exported [movie] table has the two cameras as keyframes 0 and 60.
    let (_, movie) = vrt_core::figure_tables::load_figure_tables(&path).unwrap();
    let movie = movie.expect("the exported scene file has a [movie] table");
    assert_eq!(movie.path, vrt_core::movie::CameraPath::Keyframes);
    assert_eq!(movie.keyframes.len(), 2);
    let scene = vrt_core::scene_file::load_scene(&path).unwrap();
    let plan = vrt_core::movie::MoviePlan::new(&movie, &scene).unwrap();
    let close = |a: glam::Vec3, b: [f32; 3]| (a - glam::Vec3::from(b)).length() <= 1e-5 * a.length().max(1.0);
    for (k, cam_file) in [cam0, cam1].iter().enumerate() {
        let cam = vrt_core::scene_file::load_scene(cam_file).unwrap().camera;
        let key = &movie.keyframes[k];
        assert_eq!(key.frame, 60 * k as u32);
        assert!(
            close(cam.eye, key.eye.unwrap()) && close(cam.target, key.target.unwrap()) && close(cam.up, key.up.unwrap()),
            "keyframe {k}: {key:?} is not the camera {cam:?}"
        );
        if let vrt_core::Projection::Perspective { fov_y_deg } = cam.projection {
            assert_eq!(key.fov, Some(fov_y_deg));
        }
        let level = scene.volume_instances[0].display.isosurfaces[0].level;
        assert_eq!(key.iso_level, Some(level), "keyframe {k} carries the isosurface level");
        let replay = plan.camera(key.frame);
        assert!(close(replay.eye, cam.eye.into()) && close(replay.target, cam.target.into()), "vrt movie's frame {} is not keyframe {k}'s camera", key.frame);
    }
    assert_eq!(plan.frames, 61);
    let (a, b) = (movie.keyframes[0].eye.unwrap(), movie.keyframes[1].eye.unwrap());
    assert!(glam::Vec3::from(a).distance(glam::Vec3::from(b)) > 1e-3, "the two keyframes have the same camera");
}
