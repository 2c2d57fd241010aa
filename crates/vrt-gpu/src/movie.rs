//! Movies: every frame of a [`MoviePlan`] rendered as a figure (outlines, supersampling, tiles
//! as [`FigureSettings`] say) into a numbered PNG in a folder, each written to a `.part` file
//! and renamed when complete, so that an interrupted movie (Ctrl-C) leaves only whole frames and
//! `resume` renders just the missing ones; then, optionally, encoded by an `ffmpeg` found on
//! `PATH`. Each frame's camera and keyed values go through [`Renderer::update`], which rewrites
//! only what changed (a level, a LUT, a clipping plane, a molecule's trajectory frame) without a
//! new upload; a series volume's new file is uploaded again.

use std::path::{Path, PathBuf};
use std::time::Instant;

use vrt_core::figure::FigureSettings;
use vrt_core::movie::MoviePlan;
use vrt_core::Scene;

use crate::figure::{FigureRenderer, FigureRequest};
use crate::{GpuError, PreparedScene, Renderer};

/// The file of frame `i` in a frame folder.
pub fn frame_path(dir: &Path, i: u32) -> PathBuf {
    dir.join(format!("frame_{i:06}.png"))
}

/// The ffmpeg input pattern of [`frame_path`].
pub const FRAME_PATTERN: &str = "frame_%06d.png";

/// Where a movie is after a frame.
#[derive(Clone, Copy, Debug)]
pub struct Progress {
    /// Frames on disk (rendered now or found by `resume`).
    pub done: u32,
    pub total: u32,
    /// Frames rendered by this run, and its wall time so far.
    pub rendered: u32,
    pub seconds: f64,
}

impl Progress {
    /// Frames per second of this run.
    pub fn fps(&self) -> f64 {
        if self.seconds > 0.0 {
            self.rendered as f64 / self.seconds
        } else {
            0.0
        }
    }
    /// Seconds left at this run's rate.
    pub fn eta(&self) -> f64 {
        let fps = self.fps();
        if fps > 0.0 {
            (self.total - self.done) as f64 / fps
        } else {
            0.0
        }
    }
}

/// What a movie render did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MovieStats {
    pub rendered: u32,
    /// Frames found complete and skipped (`resume`).
    pub skipped: u32,
}

/// Renders every frame of `plan` into `dir` (made if missing). `scene` is the scene `prepared`
/// was prepared from; it is left at the last frame rendered. With `resume`, frames already in
/// `dir` are kept and skipped; without, they are rendered again.
#[allow(clippy::too_many_arguments)]
pub fn render_frames(
    renderer: &Renderer,
    figures: &FigureRenderer,
    prepared: &mut PreparedScene,
    scene: &mut Scene,
    plan: &MoviePlan,
    figure: &FigureSettings,
    dir: &Path,
    resume: bool,
    progress: &mut dyn FnMut(Progress),
) -> Result<MovieStats, GpuError> {
    let write_err = |e: std::io::Error| GpuError::Write { path: dir.to_path_buf(), msg: e.to_string() };
    std::fs::create_dir_all(dir).map_err(write_err)?;
    let bounds = scene.bounds();
    let t0 = Instant::now();
    let mut stats = MovieStats { rendered: 0, skipped: 0 };
    for i in 0..plan.frames {
        let path = frame_path(dir, i);
        if resume && path.is_file() {
            stats.skipped += 1;
        } else {
            plan.apply_time(i, scene).map_err(|e| GpuError::Other(format!("movie frame {i}: {e}")))?;
            plan.apply(i, scene);
            renderer.update(prepared, scene)?;
            let req = FigureRequest { camera: &scene.camera, settings: &scene.settings, figure, bounds };
            let part = path.with_extension("png.part");
            figures.save_png(renderer, prepared, &req, &part)?;
            std::fs::rename(&part, &path).map_err(|e| GpuError::Write { path: path.clone(), msg: e.to_string() })?;
            stats.rendered += 1;
        }
        progress(Progress { done: i + 1, total: plan.frames, rendered: stats.rendered, seconds: t0.elapsed().as_secs_f64() });
    }
    Ok(stats)
}

/// The `ffmpeg` on `PATH` (or `$VRT_FFMPEG`), if any.
pub fn find_ffmpeg() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("VRT_FFMPEG") {
        return Some(PathBuf::from(p));
    }
    let exe = if cfg!(windows) { "ffmpeg.exe" } else { "ffmpeg" };
    std::env::split_paths(&std::env::var_os("PATH")?).map(|d| d.join(exe)).find(|p| p.is_file())
}

/// The error when no ffmpeg is there.
pub fn ffmpeg_missing(out: &Path) -> GpuError {
    GpuError::Other(format!(
        "{}: encoding MP4 or WebM needs ffmpeg, which is not on PATH: install it (Debian/Ubuntu: `apt-get install ffmpeg`; macOS: `brew install ffmpeg`; or set VRT_FFMPEG to its path), or write a PNG sequence instead (-o a folder)",
        out.display()
    ))
}

/// Encodes the frames in `dir` into `out` with ffmpeg's `encoder` (libx264: H.264 in MP4,
/// yuv420p so every player reads it; libvpx-vp9: WebM).
pub fn encode(ffmpeg: &Path, dir: &Path, fps: f32, encoder: &str, out: &Path) -> Result<(), GpuError> {
    let mut cmd = std::process::Command::new(ffmpeg);
    cmd.args(["-y", "-loglevel", "error", "-framerate"]).arg(format!("{fps}")).arg("-i").arg(dir.join(FRAME_PATTERN)).args(["-c:v", encoder]);
    // Even sizes for 4:2:0 chroma.
    cmd.args(["-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2", "-pix_fmt", "yuv420p"]);
    if encoder == "libvpx-vp9" {
        cmd.args(["-b:v", "0", "-crf", "30"]);
    } else {
        cmd.args(["-crf", "18"]);
    }
    let status = cmd.arg(out).status().map_err(|e| GpuError::Other(format!("running {}: {e}", ffmpeg.display())))?;
    if !status.success() {
        return Err(GpuError::Other(format!("{} failed ({status}) encoding {} from {}", ffmpeg.display(), out.display(), dir.display())));
    }
    Ok(())
}
