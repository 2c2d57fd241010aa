//! `Scene.save_image` and `Scene.movie` (through `_save_image` and `_movie`): figures
//! (supersampling, transparent background, outlines, depth cue, 16-bit PNG, any size by tiles)
//! and movies (turntable, rock, keyframes; PNG frames or MP4 / WebM through ffmpeg) with
//! `vrt_gpu::figure` and `vrt_gpu::movie`, the GIL released while they render.

use std::path::PathBuf;

use pyo3::prelude::*;
use pyo3::types::PyDict;
use vrt_core::figure::FigureSettings;
use vrt_core::movie::{MoviePlan, MovieSpec};

use crate::convert;
use crate::errors::*;
use crate::renderer::PyRenderer;
use crate::scene::PyScene;

fn figure_settings(figure: Option<&Bound<'_, PyDict>>) -> PyResult<FigureSettings> {
    let f: FigureSettings = match figure {
        Some(d) => convert::from_json(convert::to_json(d.as_any(), "figure")?, "figure options")?,
        None => FigureSettings::default(),
    };
    f.validate().map_err(|e| arg_err(format!("figure options: {e}")))?;
    Ok(f)
}

/// Renders `scene` as a figure into the PNG at `path` (size: `width x height`, default the
/// scene's settings); `figure` holds the scene file's `[figure]` keys. Returns the number of
/// tiles rendered.
#[pyfunction]
#[pyo3(signature = (renderer, scene, path, width=None, height=None, figure=None))]
pub fn _save_image(
    py: Python<'_>,
    renderer: &Bound<'_, PyRenderer>,
    scene: &Bound<'_, PyScene>,
    path: PathBuf,
    width: Option<u32>,
    height: Option<u32>,
    figure: Option<&Bound<'_, PyDict>>,
) -> PyResult<usize> {
    let fig = figure_settings(figure)?;
    let mut s = scene.try_borrow_mut()?;
    let mut settings = s.scene.settings;
    settings.width = width.unwrap_or(settings.width);
    settings.height = height.unwrap_or(settings.height);
    settings.validate().map_err(|e| arg_err(format!("save_image: {e}")))?;
    let key = (s.id, s.generation);
    let sc = &mut s.scene;
    let r = renderer.get();
    py.detach(|| {
        guard(|| {
            r.with_prepared(key, sc, |rd, prepared, sc| {
                let fr = vrt_gpu::figure::FigureRenderer::new(rd).map_err(gpu_err)?;
                let req = vrt_gpu::figure::FigureRequest { camera: &sc.camera, settings: &settings, figure: &fig, bounds: sc.bounds() };
                Ok(fr.save_png(rd, prepared, &req, &path).map_err(gpu_err)?.tiles)
            })
        })
    })
}

/// Renders a movie of `scene`: `spec` holds the scene file's `[movie]` keys, `figure` its
/// `[figure]` keys. `out` is a folder (PNG frames) or a .mp4 / .webm file (encoded by ffmpeg,
/// its frames in `out + ".frames"`, removed afterwards unless `keep_frames`). With `resume`,
/// frames already there are kept. The scene's camera and keyed values are restored afterwards.
/// Returns (frames rendered, frames skipped).
#[pyfunction]
#[pyo3(signature = (renderer, scene, out, spec, figure=None, resume=false, keep_frames=false, width=None, height=None))]
#[allow(clippy::too_many_arguments)]
pub fn _movie(
    py: Python<'_>,
    renderer: &Bound<'_, PyRenderer>,
    scene: &Bound<'_, PyScene>,
    out: PathBuf,
    spec: &Bound<'_, PyDict>,
    figure: Option<&Bound<'_, PyDict>>,
    resume: bool,
    keep_frames: bool,
    width: Option<u32>,
    height: Option<u32>,
) -> PyResult<(u32, u32)> {
    let fig = figure_settings(figure)?;
    let spec: MovieSpec = convert::from_json(convert::to_json(spec.as_any(), "movie")?, "movie options")?;
    let mut s = scene.try_borrow_mut()?;
    let plan = MoviePlan::new(&spec, &s.scene).map_err(|e| arg_err(format!("movie: {e}")))?;
    let ext = out.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    let encode = match ext.as_deref() {
        None => None,
        Some(e) => {
            let codec = spec.codec.clone().unwrap_or_else(|| if e == "webm" { "vp9".into() } else { "h264".into() });
            let (cext, encoder) = vrt_core::movie::codec(&codec).map_err(|e| arg_err(format!("movie: {e}")))?;
            if cext != e {
                return Err(arg_err(format!("movie: {}: codec {codec} goes into .{cext}; give a folder for PNG frames", out.display())));
            }
            let ffmpeg = vrt_gpu::movie::find_ffmpeg().ok_or_else(|| gpu_err(vrt_gpu::movie::ffmpeg_missing(&out)))?;
            Some((ffmpeg, encoder))
        }
    };
    let dir = if encode.is_some() {
        let mut d = out.clone().into_os_string();
        d.push(".frames");
        PathBuf::from(d)
    } else {
        out.clone()
    };
    let key = (s.id, s.generation);
    let s = &mut *s;
    let scene_ref = &mut s.scene;
    scene_ref.settings.width = width.unwrap_or(scene_ref.settings.width);
    scene_ref.settings.height = height.unwrap_or(scene_ref.settings.height);
    scene_ref.settings.validate().map_err(|e| arg_err(format!("movie: {e}")))?;
    // What the frames change, put back afterwards.
    let saved = (scene_ref.camera, scene_ref.volume_instances.clone(), scene_ref.clip_planes.clone());
    // Time moves molecules and may swap a series' volume: put back too.
    let saved_time = plan.time.as_ref().map(|_| (scene_ref.volumes.clone(), scene_ref.molecules.iter().map(|m| m.frame).collect::<Vec<_>>()));
    let r = renderer.get();
    let result = py.detach(|| {
        guard(|| {
            r.with_prepared(key, scene_ref, |rd, prepared, scene_ref| {
                let fr = vrt_gpu::figure::FigureRenderer::new(rd).map_err(gpu_err)?;
                let stats = vrt_gpu::movie::render_frames(rd, &fr, prepared, scene_ref, &plan, &fig, &dir, resume, &mut |_| {}).map_err(gpu_err)?;
                if let Some((ffmpeg, encoder)) = &encode {
                    vrt_gpu::movie::encode(ffmpeg, &dir, spec.fps, encoder, &out).map_err(gpu_err)?;
                    if !keep_frames {
                        std::fs::remove_dir_all(&dir).map_err(|e| arg_err(format!("removing {}: {e}", dir.display())))?;
                    }
                }
                Ok((stats.rendered, stats.skipped))
            })
        })
    });
    (scene_ref.camera, scene_ref.volume_instances, scene_ref.clip_planes) = saved;
    if let Some((volumes, frames)) = saved_time {
        scene_ref.volumes = volumes;
        for (m, f) in scene_ref.molecules.iter_mut().zip(frames) {
            if m.frame != f {
                m.set_frame(f).map_err(trajectory_err)?;
            }
        }
    }
    result
}
