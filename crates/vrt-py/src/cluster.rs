//! What `vrt.ray_movie` (a movie rendered as Ray tasks) needs from Rust: the scene as a
//! self-contained bundle (a scene file whose every data file is named by a bundle name, with the
//! movie and figure tables in it), one frame of a movie rendered to PNG bytes, and the encoder.
//!
//! A frame rendered alone equals the same frame of `Scene.movie` bit for bit: each frame's
//! camera, keyed values and time step are set from the plan alone (`MoviePlan::apply`,
//! `apply_time`), and the scene's camera and values are put back after each frame, so the next
//! plan starts from them again (not from the frame before).

use std::path::{Path, PathBuf};

use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};
use vrt_core::figure::FigureSettings;
use vrt_core::movie::{MoviePlan, MovieSpec, SeriesSpec};
use vrt_core::scene_file::{SceneFile, SceneTables};

use crate::convert;
use crate::errors::*;
use crate::renderer::PyRenderer;
use crate::scene::PyScene;

fn spec_of(spec: &Bound<'_, PyDict>) -> PyResult<MovieSpec> {
    let s: MovieSpec = convert::from_json(convert::to_json(spec.as_any(), "movie")?, "movie options")?;
    s.validate().map_err(|e| arg_err(format!("movie: {e}")))?;
    Ok(s)
}

fn figure_of(figure: Option<&Bound<'_, PyDict>>) -> PyResult<FigureSettings> {
    Ok(crate::convert::figure_from_py(figure.map(|f| f.as_any()))?.unwrap_or_default())
}

/// Lexically normalised `dir/p` (p as the scene file names it).
fn resolve(dir: &Path, p: &str) -> PathBuf {
    let mut out = PathBuf::new();
    for c in dir.join(p).components() {
        match c {
            std::path::Component::ParentDir => {
                out.pop();
            }
            std::path::Component::CurDir => {}
            c => out.push(c),
        }
    }
    out
}

/// A bundle: the scene-file text, (bundle name, file on this machine) pairs, the frame count.
type Bundle = (String, Vec<(String, String)>, u32);

/// The scene, `spec` and `figure` as one bundle: (scene-file text, [(bundle name, file on this
/// machine)], frame count). Data made from arrays is written into `dir` first. The text names
/// every file by its bundle name, so a worker that writes each file under its name beside the
/// text loads the same scene anywhere.
#[pyfunction]
#[pyo3(signature = (scene, dir, spec, figure=None, width=None, height=None))]
pub fn _movie_bundle(
    py: Python<'_>,
    scene: &Bound<'_, PyScene>,
    dir: PathBuf,
    spec: &Bound<'_, PyDict>,
    figure: Option<&Bound<'_, PyDict>>,
    width: Option<u32>,
    height: Option<u32>,
) -> PyResult<Bundle> {
    let mut spec = spec_of(spec)?;
    let fig = figure_of(figure)?;
    let s = scene.try_borrow()?;
    let mut sc = s.scene.clone();
    sc.settings.width = width.unwrap_or(sc.settings.width);
    sc.settings.height = height.unwrap_or(sc.settings.height);
    sc.settings.validate().map_err(|e| arg_err(format!("movie: {e}")))?;
    let frames = MoviePlan::new(&spec, &sc).map_err(|e| arg_err(format!("movie: {e}")))?.frames;
    let (vols, meshes) = (&s.in_memory_volumes, &s.in_memory_meshes);
    py.detach(|| {
        guard(|| {
            let path = dir.join("scene.toml");
            let with_files = crate::sidecar::with_sidecars(&sc, &path, vols, meshes).map_err(scene_err)?;
            let mut file: SceneFile = vrt_core::scene_file::to_scene_file(&with_files, &dir, &path).map_err(scene_err)?;
            let mut files: Vec<(String, String)> = Vec::new();
            let mut name = |p: &str| -> String {
                let abs = resolve(&dir, p);
                let base = abs.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
                let n = format!("f{}_{base}", files.len());
                files.push((n.clone(), abs.to_string_lossy().into_owned()));
                n
            };
            for v in &mut file.volumes {
                v.file = v.file.as_deref().map(&mut name);
            }
            for m in &mut file.meshes {
                m.file = m.file.as_deref().map(&mut name);
            }
            for m in &mut file.molecules {
                m.file = name(&m.file);
                m.trajectory = m.trajectory.as_deref().map(&mut name);
            }
            if let Some(series) = &spec.series {
                let list = series.files().map_err(|e| arg_err(format!("movie: {e}")))?;
                spec.series = Some(SeriesSpec::Files(list.iter().map(|p| name(&p.to_string_lossy())).collect()));
            }
            let tables = SceneTables { figure: Some(fig), movie: Some(spec) };
            file.figure = tables.figure;
            file.movie = tables.movie;
            let text = vrt_core::scene_file::scene_file_text(&file, &path).map_err(scene_err)?;
            Ok((text, files, frames))
        })
    })
}

/// Renders frame `i` of the movie in the scene's `[movie]` and `[figure]` tables (a scene loaded
/// from a bundle) and returns it as PNG bytes (written through `tmp`, a file path).
#[pyfunction]
pub fn _movie_frame<'py>(
    py: Python<'py>,
    renderer: &Bound<'py, PyRenderer>,
    scene: &Bound<'py, PyScene>,
    i: u32,
    tmp: PathBuf,
) -> PyResult<Bound<'py, PyBytes>> {
    let mut s = scene.try_borrow_mut()?;
    let spec = s.tables.movie.clone().ok_or_else(|| arg_err("movie frame: the scene has no [movie] table"))?;
    let fig = s.tables.figure.clone().unwrap_or_default();
    let plan = MoviePlan::new(&spec, &s.scene).map_err(|e| arg_err(format!("movie: {e}")))?;
    if i >= plan.frames {
        return Err(arg_err(format!("movie frame {i}: the movie has {} frames", plan.frames)));
    }
    let key = (s.id, s.generation);
    let sc = &mut s.scene;
    // The plan starts from the scene's own camera and values: put back what the frame changes.
    let saved = (sc.camera, sc.volume_instances.clone(), sc.clip_planes.clone());
    let r = renderer.get();
    let bytes = py.detach(|| {
        guard(|| {
            plan.apply_time(i, sc).map_err(|e| arg_err(format!("movie frame {i}: {e}")))?;
            plan.apply(i, sc);
            r.with_prepared(key, sc, |rd, prepared, sc| {
                let fr = vrt_gpu::figure::FigureRenderer::new(rd).map_err(gpu_err)?;
                let req = vrt_gpu::figure::FigureRequest { camera: &sc.camera, settings: &sc.settings, figure: &fig, bounds: sc.bounds() };
                fr.save_png(rd, prepared, &req, &tmp).map_err(gpu_err)?;
                std::fs::read(&tmp).map_err(|e| arg_err(format!("reading {}: {e}", tmp.display())))
            })
        })
    });
    (sc.camera, sc.volume_instances, sc.clip_planes) = saved;
    Ok(PyBytes::new(py, &bytes?))
}

/// Encodes the PNG frames in `dir` into `out` (.mp4: H.264, .webm: VP9, or `codec`) with the
/// ffmpeg on PATH, as `vrt movie` does.
#[pyfunction]
#[pyo3(signature = (dir, out, fps, codec=None))]
pub fn _encode_movie(py: Python<'_>, dir: PathBuf, out: PathBuf, fps: f32, codec: Option<String>) -> PyResult<()> {
    let ext = out.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).unwrap_or_default();
    let codec = codec.unwrap_or_else(|| if ext == "webm" { "vp9".into() } else { "h264".into() });
    let (cext, encoder) = vrt_core::movie::codec(&codec).map_err(|e| arg_err(format!("movie: {e}")))?;
    if cext != ext {
        return Err(arg_err(format!("movie: {}: codec {codec} goes into .{cext}; give a folder for PNG frames", out.display())));
    }
    let ffmpeg = vrt_gpu::movie::find_ffmpeg().ok_or_else(|| gpu_err(vrt_gpu::movie::ffmpeg_missing(&out)))?;
    py.detach(|| guard(|| vrt_gpu::movie::encode(&ffmpeg, &dir, fps, encoder, &out).map_err(gpu_err)))
}
