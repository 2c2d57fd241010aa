//! Movies (issue 27): a turntable of N frames has N frames whose first and last match renders
//! from the stated poses bit for bit; a keyframed isosurface level renders, at a frame between
//! keys, what the level interpolated by hand renders; resume skips the frames already there.

mod common;

use common::*;
use glam::{Quat, Vec3};
use vrt::figure::FigureSettings;
use vrt::gpu::figure::{FigureRenderer, FigureRequest};
use vrt::gpu::movie::{frame_path, render_frames};
use vrt::movie::{CameraPath, Ease, Keyframe, MoviePlan, MovieSpec};
use vrt::{Camera, Scene, TransferFunction, VolumeDisplay};

fn temp_dir(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("vrt-movie-{name}-{}", std::process::id()));
    std::fs::remove_dir_all(&d).ok();
    d
}

/// A sphere isosurface of the distance field 1 - |x| / 0.5 (level l: radius 0.5 (1 - l)),
/// seen in perspective from off-axis, so a turn shows.
fn iso_scene() -> Scene {
    let mut s = analytic_scene(32);
    s.settings.ambient = 0.3;
    s.lights.push(vrt::Light::default_key());
    let n = 24;
    let vol = field("ball", n, |x, y, z| {
        let p = (Vec3::new(x as f32, y as f32, z as f32) + 0.5) / n as f32 - 0.5 + Vec3::new(0.1, 0.0, 0.0);
        1.0 - p.length() / 0.5
    });
    let tf = TransferFunction::constant(vol.stats.min, vol.stats.max, [0.0; 4]);
    let k = s.add_volume(vol, glam::Mat4::IDENTITY, tf);
    s.volume_instances[k].display = VolumeDisplay::isosurfaces(&[0.4]);
    s.camera = Camera::look_at(Vec3::new(0.3, 0.4, 1.6), Vec3::ZERO, Vec3::Y, 40.0);
    s
}

/// One frame rendered directly (the same figure path as the movie's frames), as 8-bit RGBA.
fn still(s: &Scene, camera: &Camera) -> Vec<u8> {
    let r = shared_renderer();
    let p = r.prepare(s).unwrap();
    let fr = FigureRenderer::new(r).unwrap();
    let fig = FigureSettings::default();
    let req = FigureRequest { camera, settings: &s.settings, figure: &fig, bounds: s.bounds() };
    vrt::gpu::target::straight_rgba8(&fr.render_image(r, &p, &req).unwrap().0.pixels)
}

fn png(path: &std::path::Path) -> Vec<u8> {
    image::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display())).into_rgba8().into_raw()
}

fn movie(s: &Scene, spec: &MovieSpec, dir: &std::path::Path, resume: bool) -> vrt::gpu::movie::MovieStats {
    let r = shared_renderer();
    let mut scene = s.clone();
    let mut p = r.prepare(&scene).unwrap();
    let fr = FigureRenderer::new(r).unwrap();
    let plan = MoviePlan::new(spec, &scene).unwrap();
    render_frames(r, &fr, &mut p, &mut scene, &plan, &FigureSettings::default(), dir, resume, &mut |_| {}).unwrap()
}

#[test]
fn a_turntable_of_n_frames_has_n_frames_from_the_stated_first_to_the_stated_last_pose() {
    let s = iso_scene();
    let n = 6;
    let spec = MovieSpec { frames: Some(n), axis: Some([0.0, 1.0, 0.0]), degrees: 360.0, ..Default::default() };
    let dir = temp_dir("turntable");
    let stats = movie(&s, &spec, &dir, false);
    assert_eq!(stats.rendered, n);
    let files = std::fs::read_dir(&dir).unwrap().filter(|e| e.as_ref().unwrap().path().extension().is_some_and(|x| x == "png")).count();
    assert_eq!(files, n as usize);
    // Frame 0: the scene's camera. Frame 5: 300 degrees about +y through the target.
    assert_eq!(png(&frame_path(&dir, 0)), still(&s, &s.camera));
    let q = Quat::from_rotation_y(300f32.to_radians());
    let last = Camera { eye: q * s.camera.eye, up: q * s.camera.up, ..s.camera };
    let got = png(&frame_path(&dir, n - 1));
    assert_eq!(got, still(&s, &last), "the last frame is not the 300-degree pose");
    assert_ne!(got, png(&frame_path(&dir, 0)));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_keyframed_level_is_interpolated_and_resume_skips_existing_frames() {
    let s = iso_scene();
    let key = |frame, level, ease| Keyframe { frame, iso_level: Some(level), ease, ..Default::default() };
    let spec = MovieSpec { path: CameraPath::Still, keyframes: vec![key(0, 0.2, Ease::Linear), key(4, 0.6, Ease::Linear)], ..Default::default() };
    let dir = temp_dir("level");
    assert_eq!(movie(&s, &spec, &dir, false).rendered, 5);
    // Frame 1 of a linear segment 0.2 -> 0.6 over 4 frames: level 0.3.
    let mut at = s.clone();
    at.volume_instances[0].display.isosurfaces[0].level = 0.3;
    assert_eq!(png(&frame_path(&dir, 1)), still(&at, &s.camera));
    let mut other = s.clone();
    other.volume_instances[0].display.isosurfaces[0].level = 0.4;
    assert_ne!(png(&frame_path(&dir, 1)), still(&other, &s.camera), "the level makes no difference to the picture");
    // An interrupted movie: frames 3 and 4 missing, a partial file left behind.
    let kept = std::fs::metadata(frame_path(&dir, 0)).unwrap().modified().unwrap();
    let want3 = png(&frame_path(&dir, 3));
    std::fs::remove_file(frame_path(&dir, 3)).unwrap();
    std::fs::remove_file(frame_path(&dir, 4)).unwrap();
    std::fs::write(frame_path(&dir, 3).with_extension("png.part"), b"partial").unwrap();
    let stats = movie(&s, &spec, &dir, true);
    assert_eq!((stats.rendered, stats.skipped), (2, 3));
    assert_eq!(std::fs::metadata(frame_path(&dir, 0)).unwrap().modified().unwrap(), kept, "frame 0 was rendered again");
    assert_eq!(png(&frame_path(&dir, 3)), want3);
    assert!(frame_path(&dir, 4).is_file());
    std::fs::remove_dir_all(&dir).ok();
}
