//! Movies from the viewer (issue 27 item 2): recording what the view shows, and a camera path
//! of keyframes written into the scene file's `[movie]` table for `vrt movie` to replay.
//!
//! **Recording.** Every full-resolution picture the view shows while recording is written as
//! `frame_NNNNNN.png` (the numbering `vrt movie` uses, `vrt_gpu::movie::frame_path`) into a new
//! folder, by a writer thread so the UI never waits for PNG encoding. A picture identical to the
//! one before it (the same frame shown again: a repaint, a re-render of an unchanged view) is not
//! written again, so the sequence holds each picture once. While recording, the view is not
//! rendered at reduced resolution while the camera moves (every picture is a full-resolution
//! one). When recording stops, the frames are encoded into `FOLDER.mp4` (H.264) by an `ffmpeg` on
//! `PATH` (or `$VRT_FFMPEG`), as `vrt movie` does; without one the PNG sequence stays and the
//! viewer says how to get the MP4.
//!
//! **Camera path.** "Add keyframe" stores the current camera (eye, target, up, field of view)
//! and, where volume instance 0 shows an isosurface, its level, as a [`Keyframe`] at frame
//! `k * spacing`; "Export camera path" saves the scene file with `[movie] path = "keyframes"`
//! and those keyframes (`vrt_core::movie::MovieSpec`, the table `vrt movie` reads).

use std::path::{Path, PathBuf};
use std::sync::mpsc::{channel, Sender};
use std::thread::JoinHandle;

use vrt_core::movie::{CameraPath, Ease, Keyframe, MovieSpec};
use vrt_core::{Camera, Projection, Scene};

/// Frames between two keyframes of an exported camera path (2 s at 30 frames per second).
pub const DEFAULT_KEYFRAME_SPACING: u32 = 60;

/// One picture for the writer: its frame number, width, height and premultiplied RGBA8 pixels.
type Picture = (u32, u32, u32, Vec<u8>);

/// A recording in progress: the folder and the writer thread's channel.
pub struct Recorder {
    pub dir: PathBuf,
    /// Frames handed to the writer so far.
    pub frames: u32,
    tx: Option<Sender<Picture>>,
    thread: Option<JoinHandle<Result<String, String>>>,
    /// The last picture handed over (premultiplied RGBA8), to skip an identical one.
    last: Option<(u32, u32, Vec<u8>)>,
}

/// The first of `base`, `base-2`, `base-3`, ... that does not exist or is an empty folder.
pub fn fresh_folder(base: &Path) -> PathBuf {
    let empty = |p: &Path| !p.exists() || std::fs::read_dir(p).is_ok_and(|mut d| d.next().is_none());
    if empty(base) {
        return base.to_path_buf();
    }
    let name = base.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| "vrt-recording".into());
    (2..).map(|k| base.with_file_name(format!("{name}-{k}"))).find(|p| empty(p)).expect("some number is free")
}

/// Premultiplied RGBA8 (what the view shows) to straight alpha (what PNG stores), as
/// `vrt_gpu::target::straight_rgba8` does for the float buffer. Opaque pixels are unchanged.
fn straight(px: &mut [u8]) {
    for p in px.chunks_exact_mut(4) {
        let a = p[3] as u32;
        if a == 0 {
            p.copy_from_slice(&[0, 0, 0, 0]);
        } else if a < 255 {
            for c in &mut p[..3] {
                *c = ((*c as u32 * 255 + a / 2) / a).min(255) as u8;
            }
        }
    }
}

/// A PNG with fast compression: the writer keeps up with the view at larger sizes (the pixels
/// are the same as with the default compression).
fn write_png(path: &Path, px: &[u8], w: u32, h: u32) -> Result<(), String> {
    use image::ImageEncoder;
    let f = std::fs::File::create(path).map_err(|e| e.to_string())?;
    let enc = image::codecs::png::PngEncoder::new_with_quality(
        std::io::BufWriter::new(f),
        image::codecs::png::CompressionType::Fast,
        image::codecs::png::FilterType::Adaptive,
    );
    enc.write_image(px, w, h, image::ExtendedColorType::Rgba8).map_err(|e| e.to_string())
}

impl Recorder {
    /// Starts a recording into `dir` (made here; it should be new or empty, see [`fresh_folder`]).
    pub fn start(dir: PathBuf, fps: f32) -> Result<Self, String> {
        std::fs::create_dir_all(&dir).map_err(|e| format!("{}: cannot make the recording folder: {e}", dir.display()))?;
        let (tx, rx) = channel::<Picture>();
        let out = dir.clone();
        let thread = std::thread::Builder::new()
            .name("vrt-recorder".into())
            .spawn(move || {
                let mut n = 0u32;
                for (i, w, h, mut px) in rx {
                    straight(&mut px);
                    let p = vrt_gpu::movie::frame_path(&out, i);
                    write_png(&p, &px, w, h).map_err(|e| format!("{}: {e}", p.display()))?;
                    n += 1;
                }
                let mp4 = out.with_extension("mp4");
                let frames = format!("{n} frames in {}", out.display());
                if n == 0 {
                    return Ok(format!("recording stopped: no frame was shown ({})", out.display()));
                }
                match vrt_gpu::movie::find_ffmpeg() {
                    Some(ff) => match vrt_gpu::movie::encode(&ff, &out, fps, "libx264", &mp4) {
                        Ok(()) => Ok(format!("recorded {frames}, encoded {}", mp4.display())),
                        Err(e) => Err(format!("recorded {frames}, but encoding failed: {e}")),
                    },
                    None => Ok(format!(
                        "recorded {frames} (PNG sequence; no ffmpeg on PATH for an MP4: install it, e.g. `apt-get install ffmpeg`, or set VRT_FFMPEG, then `ffmpeg -framerate {fps} -i {}/{} -pix_fmt yuv420p {}`)",
                        out.display(),
                        vrt_gpu::movie::FRAME_PATTERN,
                        mp4.display()
                    )),
                }
            })
            .map_err(|e| format!("cannot start the recording thread: {e}"))?;
        Ok(Self { dir, frames: 0, tx: Some(tx), thread: Some(thread), last: None })
    }

    /// A picture the view shows (premultiplied RGBA8, `w x h`, rows top to bottom). Returns
    /// whether it was recorded (false: identical to the one before).
    pub fn push(&mut self, w: u32, h: u32, px: &[u8]) -> bool {
        if self.last.as_ref().is_some_and(|(lw, lh, l)| *lw == w && *lh == h && l == px) {
            return false;
        }
        if let Some(tx) = &self.tx {
            if tx.send((self.frames, w, h, px.to_vec())).is_ok() {
                self.frames += 1;
            }
        }
        self.last = Some((w, h, px.to_vec()));
        true
    }

    /// Stops taking frames; the writer finishes (and encodes) on its own thread.
    pub fn stop(mut self) -> Finishing {
        self.tx = None;
        Finishing { thread: self.thread.take() }
    }
}

/// A stopped recording whose writer may still be writing or encoding.
pub struct Finishing {
    thread: Option<JoinHandle<Result<String, String>>>,
}

impl Finishing {
    /// The writer's summary once it has ended (`None` while it runs; `block`: wait for it).
    pub fn poll(&mut self, block: bool) -> Option<Result<String, String>> {
        if !block && self.thread.as_ref().is_some_and(|t| !t.is_finished()) {
            return None;
        }
        let t = self.thread.take()?;
        Some(t.join().unwrap_or_else(|_| Err("the recording thread panicked".into())))
    }
}

/// The keyframe of `camera` at `frame`, with the level of volume instance 0's first isosurface
/// where it has one (`[movie] volume = 0, isosurface = 0`).
pub fn keyframe(camera: &Camera, scene: &Scene, frame: u32) -> Keyframe {
    let fov = match camera.projection {
        Projection::Perspective { fov_y_deg } => Some(fov_y_deg),
        _ => None,
    };
    let iso_level = scene.volume_instances.first().and_then(|vi| vi.display.isosurfaces.first()).map(|s| s.level);
    Keyframe {
        frame,
        eye: Some(camera.eye.into()),
        target: Some(camera.target.into()),
        up: Some(camera.up.into()),
        fov,
        iso_level,
        ease: Ease::InOut,
        ..Default::default()
    }
}

/// The `[movie]` table of a keyframed camera path.
pub fn camera_path(keyframes: &[Keyframe], fps: f32) -> MovieSpec {
    MovieSpec { path: CameraPath::Keyframes, keyframes: keyframes.to_vec(), fps, ..Default::default() }
}

/// Saves `scene` (its camera `camera`) to `path` with `spec` as its `[movie]` table, checked as
/// `vrt movie` checks it.
pub fn save_scene_with_movie(scene: &Scene, camera: &Camera, spec: &MovieSpec, path: &Path) -> Result<(), String> {
    spec.validate().map_err(|e| format!("[movie]: {e}"))?;
    vrt_core::movie::MoviePlan::new(spec, scene).map_err(|e| format!("[movie]: {e}"))?;
    let mut scene = scene.clone();
    scene.camera = *camera;
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let mut file = vrt_core::scene_file::to_scene_file(&scene, &dir, path).map_err(|e| e.to_string())?;
    file.movie = Some(spec.clone());
    let body = toml::to_string(&file).map_err(|e| format!("{}: cannot serialise: {e}", path.display()))?;
    std::fs::write(path, format!("# vrt scene file (paths are relative to this file)\n{body}")).map_err(|e| format!("{}: cannot write: {e}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn premultiplied_to_straight() {
        let mut px = [64, 32, 0, 128, 10, 20, 30, 255, 5, 5, 5, 0];
        straight(&mut px);
        assert_eq!(px, [128, 64, 0, 128, 10, 20, 30, 255, 0, 0, 0, 0]);
    }

    #[test]
    fn a_fresh_folder_skips_used_ones() {
        let base = std::env::temp_dir().join(format!("vrt-rec-test-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&base);
        assert_eq!(fresh_folder(&base), base);
        std::fs::create_dir_all(&base).unwrap();
        assert_eq!(fresh_folder(&base), base, "an empty folder is fresh");
        std::fs::write(base.join("frame_000000.png"), b"x").unwrap();
        let next = fresh_folder(&base);
        assert_eq!(next.file_name().unwrap().to_string_lossy(), format!("vrt-rec-test-{}-2", std::process::id()));
        let _ = std::fs::remove_dir_all(&base);
    }

    #[test]
    fn keyframes_replay_as_the_cameras() {
        // Two cameras as keyframes 0 and 60: the plan's frames 0 and 60 are those cameras.
        let scene = Scene::default();
        let a = Camera::look_at(glam::Vec3::new(0.0, 0.0, 5.0), glam::Vec3::ZERO, glam::Vec3::Y, 35.0);
        let b = Camera::look_at(glam::Vec3::new(4.0, 1.0, 2.0), glam::Vec3::new(0.1, 0.0, 0.0), glam::Vec3::Y, 30.0);
        let spec = camera_path(&[keyframe(&a, &scene, 0), keyframe(&b, &scene, 60)], 30.0);
        let plan = vrt_core::movie::MoviePlan::new(&spec, &scene).unwrap();
        assert_eq!(plan.frames, 61);
        for (i, c) in [(0, a), (60, b)] {
            let p = plan.camera(i);
            assert!((p.eye - c.eye).length() < 1e-5 && (p.target - c.target).length() < 1e-5, "frame {i}: {p:?} vs {c:?}");
            assert_eq!(p.projection, c.projection);
        }
    }
}
