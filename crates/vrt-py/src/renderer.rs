//! `vrt.Renderer`: one GPU device, reused across renders, with the last prepared scene cached.

use std::sync::Mutex;
use std::time::Instant;

use numpy::ndarray::Array3;
use numpy::prelude::*;
use numpy::PyArray3;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};
use vrt_core::{RenderSettings, Scene};
use vrt_gpu::stream::Streamer;
use vrt_gpu::{GpuContext, PreparedScene, RenderTarget, Renderer, StorageOptions};

use crate::errors::*;
use crate::scene::PyScene;
use crate::storage::{self, StreamReport};

/// The prepared (uploaded) scene of the last render, reused while the scene is unchanged.
struct Cached {
    scene_id: u64,
    prepared: PreparedScene,
    target: Option<RenderTarget>,
    /// The storage it was uploaded with (`storage::for_scene`).
    storage: StorageOptions,
    /// One per streamed volume of the upload, kept between renders (bricks stay resident);
    /// `None`: to be made (after a full prepare, or a figure or movie that may have made one).
    streamers: Option<Vec<Streamer>>,
}

struct State {
    renderer: Renderer,
    cache: Option<Cached>,
    last: Timing,
    /// `Renderer(bricks=..., gpu_memory=..., ...)`.
    storage: StorageOptions,
    /// What the last render's streaming did (`None`: nothing streamed).
    stream: Option<StreamReport>,
}

/// How far a render refines streamed volumes: frames at most, and whether a frame is rendered
/// after the refinement when its last update changed what the GPU holds.
#[derive(Clone, Copy)]
struct Refine {
    max_frames: usize,
    finish: bool,
}

/// Milliseconds spent by the last `render` call, by stage.
#[derive(Clone, Copy, Default)]
struct Timing {
    prepare_ms: f64,
    render_ms: f64,
    readback_ms: f64,
    gpu_ms: Option<f64>,
}

/// A scene with its derived molecule geometry (cartoons, surfaces) attached for a render,
/// detached again when dropped (also on an error), so the Python scene never shows it.
struct Attached<'a, 'py> {
    s: &'a mut PyRefMut<'py, PyScene>,
}

impl<'a, 'py> Attached<'a, 'py> {
    fn new(s: &'a mut PyRefMut<'py, PyScene>) -> PyResult<Self> {
        let PyScene { scene, derived, .. } = &mut **s;
        if let Err(e) = derived.attach(scene) {
            derived.detach(scene);
            return Err(SceneError::new_err(e));
        }
        Ok(Attached { s })
    }
}

impl Drop for Attached<'_, '_> {
    fn drop(&mut self) {
        let PyScene { scene, derived, .. } = &mut **self.s;
        derived.detach(scene);
    }
}

/// Pixels read back from a target.
enum Pixels {
    Rgba8(Vec<u8>),
    Float(Vec<f32>),
}

#[pyclass(name = "Renderer", module = "vrt", frozen)]
pub struct PyRenderer {
    ctx: GpuContext,
    state: Mutex<State>,
}

impl PyRenderer {
    fn lock(&self) -> std::sync::MutexGuard<'_, State> {
        // A panic caught by `guard` may have poisoned the lock: drop the cache, keep going.
        self.state.lock().unwrap_or_else(|p| {
            let mut s = p.into_inner();
            s.cache = None;
            s
        })
    }

    /// Brings the cached upload in line with `scene` (the scene `key` names): the same scene
    /// object with the same storage is updated (only what changed is rewritten, see
    /// `Renderer::update`), anything else prepared anew. Returns the milliseconds of a full
    /// prepare (0 when the upload was reused).
    fn sync(st: &mut State, key: (u64, u64), scene: &Scene) -> PyResult<f64> {
        let storage = storage::for_scene(st.storage, scene);
        st.renderer.storage = storage;
        let t0 = Instant::now();
        match &mut st.cache {
            Some(c) if c.scene_id == key.0 && c.storage == storage => {
                if !st.renderer.update(&mut c.prepared, scene).map_err(|e| gpu_err(storage::with_python_names(e)))?.is_full() {
                    return Ok(0.0);
                }
                c.streamers = None; // a new upload: new brick pools
            }
            _ => {
                st.cache = None; // free the old upload before making the new one
                let prepared = st.renderer.prepare(scene).map_err(|e| gpu_err(storage::with_python_names(e)))?;
                st.cache = Some(Cached { scene_id: key.0, prepared, target: None, storage, streamers: None });
            }
        }
        Ok(t0.elapsed().as_secs_f64() * 1e3)
    }

    /// Prepares (or reuses) `scene` and a `width x height` target, refines its streamed volumes
    /// (`refine`), renders one frame and, when `read` is set, reads it back. Runs without the GIL.
    fn render_frame(
        &self,
        st: &mut State,
        key: (u64, u64),
        scene: &Scene,
        settings: &RenderSettings,
        read: Option<bool>,
        refine: Refine,
    ) -> PyResult<Option<Pixels>> {
        let (w, h) = (settings.width, settings.height);
        let mut timing = Timing { prepare_ms: Self::sync(st, key, scene)?, ..Default::default() };
        let State { renderer, cache, stream, .. } = st;
        let c = cache.as_mut().expect("just prepared");
        if !matches!(&c.target, Some(t) if t.width == w && t.height == h) {
            c.target = None;
            c.target = Some(renderer.create_target(w, h).map_err(gpu_err)?);
        }
        let target = c.target.as_mut().expect("just made");
        target.reset_accumulation();
        let t0 = Instant::now();
        if c.streamers.is_none() {
            c.streamers = Some(vrt_gpu::stream::streamers_for(renderer, &c.prepared, scene).map_err(gpu_err)?);
        }
        let streamers = c.streamers.as_mut().expect("just made");
        // Streamed volumes: frames until nothing the view wants is missing (or the limit), as
        // `vrt render` does; the direct integrator's last frame is the picture unless the last
        // update changed what the GPU holds.
        let mut final_frame = true;
        *stream = None;
        if !streamers.is_empty() {
            let mut warnings = Vec::new();
            let note = |p: vrt_gpu::stream::Progress<'_>| {
                if let vrt_gpu::stream::Progress::Warning(w) = p {
                    warnings.push(w);
                }
            };
            let r =
                vrt_gpu::stream::refine(renderer, &c.prepared, scene, &scene.camera, settings, streamers, target, refine.max_frames, note).map_err(gpu_err)?;
            final_frame = settings.integrator == vrt_core::Integrator::Path || (refine.finish && r.changed_after_last_frame());
            *stream = Some(StreamReport { refinement: r, volumes: streamers.len(), options: c.storage, warnings });
            target.reset_accumulation();
        }
        if final_frame {
            // The path integrator renders all of its spp (under the scene's environment light).
            let fi = if settings.integrator == vrt_core::Integrator::Path {
                renderer.set_environment(scene.environment.as_ref()).map_err(gpu_err)?;
                renderer.render_still(&c.prepared, target, &scene.camera, settings).map_err(gpu_err)?
            } else {
                renderer.render(&c.prepared, target, &scene.camera, settings).map_err(gpu_err)?
            };
            renderer.wait().map_err(gpu_err)?;
            timing.gpu_ms = fi.gpu_ms;
        }
        timing.render_ms = t0.elapsed().as_secs_f64() * 1e3;
        let t1 = Instant::now();
        let px = match read {
            None => None,
            Some(false) => Some(Pixels::Rgba8(target.read_rgba8(&self.ctx.device, &self.ctx.queue).map_err(gpu_err)?)),
            Some(true) => {
                let c = target.read_color(&self.ctx.device, &self.ctx.queue).map_err(gpu_err)?;
                Some(Pixels::Float(bytemuck::cast_slice::<[f32; 4], f32>(&c).to_vec()))
            }
        };
        timing.readback_ms = t1.elapsed().as_secs_f64() * 1e3;
        st.last = timing;
        Ok(px)
    }

    /// Runs `f` with the renderer and `scene` uploaded: this renderer's cached upload of the
    /// scene `key` names, brought in line with it, or a new one (then cached). For the figure
    /// and movie functions (`crate::figure`); call without the GIL.
    pub(crate) fn with_prepared<R>(
        &self,
        key: (u64, u64),
        scene: &mut Scene,
        f: impl FnOnce(&Renderer, &mut PreparedScene, &mut Scene) -> PyResult<R>,
    ) -> PyResult<R> {
        let mut guard = self.lock();
        Self::sync(&mut guard, key, scene)?;
        let State { renderer, cache, .. } = &mut *guard;
        let c = cache.as_mut().expect("just prepared");
        // `f` may prepare again (a movie's edits): the streamers are made anew for the next
        // render. Figures and movies draw streamed volumes from what is resident.
        c.streamers = None;
        f(renderer, &mut c.prepared, scene)
    }
}

/// One frame and, for streamed volumes, one update after it (`time_frames`: what an interactive
/// frame costs while bricks stream).
const ONE_FRAME: Refine = Refine { max_frames: 1, finish: false };

fn frame_settings(scene: &Scene, width: Option<u32>, height: Option<u32>) -> PyResult<RenderSettings> {
    let mut s = scene.settings;
    s.width = width.unwrap_or(s.width);
    s.height = height.unwrap_or(s.height);
    s.validate().map_err(|e| arg_err(format!("render: {e}")))?;
    Ok(s)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    if v.is_empty() {
        return f64::NAN;
    }
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

#[pymethods]
impl PyRenderer {
    /// Opens a GPU device once; reuse the renderer for every render. `adapter` picks one by a
    /// case-insensitive substring of its name or a backend (`"vulkan"`, `"gl"`); default
    /// `$VRT_ADAPTER`, else the best (a discrete GPU on Vulkan first). `vrt.adapters()` lists them.
    /// Volume storage as `vrt render --bricks --brick-size --gpu-memory --host-cache`: `bricks`
    /// is "auto" (dense where a volume fits, bricked where not), "always", "never" or "streamed"
    /// (a resolution pyramid in a brick cache); `gpu_memory` and `host_cache` are each streamed
    /// volume's GPU brick cache and host cache of decoded bricks (an int of bytes or a string
    /// such as "2GiB"; default 2 GiB and 1 GiB). A scene with a volume loaded with
    /// `storage="streamed"` is always streamed.
    #[new]
    #[pyo3(signature = (adapter=None, *, bricks="auto", brick_size=None, gpu_memory=None, host_cache=None))]
    fn new(
        py: Python<'_>,
        adapter: Option<String>,
        bricks: &str,
        brick_size: Option<u32>,
        gpu_memory: Option<&Bound<'_, PyAny>>,
        host_cache: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let storage = storage::storage_options(bricks, brick_size, gpu_memory, host_cache)?;
        py.detach(|| {
            guard(|| {
                let ctx = GpuContext::new(adapter.as_deref()).map_err(gpu_err)?;
                let renderer = Renderer::new(&ctx.device, &ctx.queue).map_err(gpu_err)?;
                Ok(Self { ctx, state: Mutex::new(State { renderer, cache: None, last: Timing::default(), storage, stream: None }) })
            })
        })
    }

    /// The volume storage options (`bricks`, `brick_size`, `gpu_memory`, `host_cache` in bytes).
    #[getter]
    fn storage<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let o = self.lock().storage;
        storage::options_dict(py, &o)
    }

    /// What the last `render` did to stream its streamed volumes, or None when none streamed:
    /// `frames` rendered, `end` ("converged", "cache_full": the view needs more bricks than the
    /// cache holds, "frame_limit"), `converged`; over the render's updates `requested` (bricks
    /// asked of the loader threads: read from the file or cut from the pyramid), `uploaded`,
    /// `evicted`, `failed` (bricks that failed to read, drawn from a coarser level) and
    /// `tightened` (macrocells made exact); after the last update `missing` and `resident`;
    /// `volumes`, `pool_bytes` (their GPU brick pools) and `gpu_memory` (the budget per volume),
    /// `host_peak` and `host_cache` (bytes), `first_frame_ms`, `refine_ms` and `warnings` (chunks
    /// refilled from coarser levels, bricks that failed).
    #[getter]
    fn last_stream_stats<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let r = self.lock().stream.clone();
        r.map(|r| r.to_dict(py)).transpose()
    }

    /// The adapter in use: name, type, backend, driver.
    #[getter]
    fn adapter(&self) -> String {
        vrt_gpu::describe_adapter(&self.ctx.info())
    }

    /// Whether the adapter has GPU timestamps (then `last_timing["gpu_ms"]` is measured when
    /// `timing=True` is passed to `render`).
    #[getter]
    fn has_timestamps(&self) -> bool {
        self.lock().renderer.has_timestamps()
    }

    /// Renders `scene` at `width x height` (default: its `width`/`height` settings) and returns
    /// an (H, W, 4) `vrt.Image` (a numpy array), rows top to bottom: uint8 RGBA (what `save_png` writes), or with
    /// `dtype="float32"` the linear, premultiplied colour buffer. The GIL is released while
    /// the scene is uploaded (only when it changed since this renderer's last render), while
    /// the frame renders and while it is read back.
    ///
    /// Streamed volumes refine as `vrt render` does: frames until no brick the view wants is
    /// missing (or `max_frames`, default 256), the loader threads reading bricks between them;
    /// the picture is then rendered with every brick resident. With `refine=False` one frame is
    /// rendered from what is resident now (at first the coarsest level) and its bricks are asked
    /// for, so the next render shows more (for interactive use). The bricks stay resident
    /// between renders of the same scene; `last_stream_stats` says what streaming did.
    #[pyo3(signature = (scene, width=None, height=None, *, dtype="uint8", timing=false, refine=true, max_frames=None))]
    #[allow(clippy::too_many_arguments)]
    fn render<'py>(
        &self,
        py: Python<'py>,
        scene: &Bound<'py, PyScene>,
        width: Option<u32>,
        height: Option<u32>,
        dtype: &str,
        timing: bool,
        refine: bool,
        max_frames: Option<usize>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let float = match dtype {
            "uint8" => false,
            "float32" => true,
            other => return Err(arg_err(format!("render: dtype={other:?} must be \"uint8\" or \"float32\""))),
        };
        let refine = match (refine, max_frames) {
            (_, Some(0)) => return Err(arg_err("render: max_frames must be >= 1")),
            (false, Some(n)) if n > 1 => return Err(arg_err(format!("render: refine=False renders one frame; max_frames={n} asks for more"))),
            (false, _) => Refine { max_frames: 1, finish: false },
            (true, n) => Refine { max_frames: n.unwrap_or(vrt_gpu::stream::refine::MAX_FRAMES), finish: true },
        };
        let mut s = scene.try_borrow_mut()?;
        let settings = frame_settings(&s.scene, width, height)?;
        let key = (s.id, s.generation);
        // Molecular surface densities on this renderer's device.
        if s.derived.density.is_none() {
            s.derived.density = vrt_gpu::density_provider_for(&self.ctx.info(), &self.ctx.device, &self.ctx.queue).map_err(|e| arg_err(e.to_string()))?;
        }
        let _attached = Attached::new(&mut s)?;
        let sc: &Scene = &_attached.s.scene;
        let px = py.detach(|| {
            guard(|| {
                let mut st = self.lock();
                st.renderer.timing = timing && st.renderer.has_timestamps();
                self.render_frame(&mut st, key, sc, &settings, Some(float), refine)
            })
        })?;
        let (h, w) = (settings.height as usize, settings.width as usize);
        let arr = match px.expect("read") {
            Pixels::Rgba8(v) => Array3::from_shape_vec((h, w, 4), v).map_err(|e| GpuError::new_err(e.to_string()))?.into_pyarray(py).into_any(),
            Pixels::Float(v) => Array3::from_shape_vec((h, w, 4), v).map_err(|e| GpuError::new_err(e.to_string()))?.into_pyarray(py).into_any(),
        };
        // As a `vrt.Image` view (shows inline in Jupyter, `save_png`), when the package is there.
        match py.import("vrt").and_then(|m| m.getattr("Image")) {
            Ok(cls) => arr.call_method1("view", (cls,)),
            Err(_) => Ok(arr),
        }
    }

    /// Milliseconds of the last `render` by stage: `prepare_ms` (upload; 0 when the cached
    /// upload was reused), `render_ms` (submit to GPU idle), `readback_ms` (copy-out into the
    /// array's memory), `gpu_ms` (timestamps, when requested and available, else None).
    #[getter]
    fn last_timing<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let t = self.lock().last;
        let d = PyDict::new(py);
        d.set_item("prepare_ms", t.prepare_ms)?;
        d.set_item("render_ms", t.render_ms)?;
        d.set_item("readback_ms", t.readback_ms)?;
        d.set_item("gpu_ms", t.gpu_ms)?;
        Ok(d)
    }

    /// Times `frames` renders of `scene` entirely in Rust (after `warmup` frames): the same
    /// work as `render` minus Python. Returns medians in milliseconds: `render_ms` (submit to
    /// GPU idle), `readback_ms` (uint8 copy-out), `total_ms` (their per-frame sum), and
    /// `gpu_ms` (timestamps of `frames` more renders, None without timestamps or with
    /// `gpu_timestamps=False`). A frame of streamed volumes is one frame and one update after
    /// it (as `render(refine=False)`).
    #[pyo3(signature = (scene, width=None, height=None, *, frames=10, warmup=2, gpu_timestamps=true))]
    #[allow(clippy::too_many_arguments)]
    fn time_frames<'py>(
        &self,
        py: Python<'py>,
        scene: &Bound<'py, PyScene>,
        width: Option<u32>,
        height: Option<u32>,
        frames: u32,
        warmup: u32,
        gpu_timestamps: bool,
    ) -> PyResult<Bound<'py, PyDict>> {
        if frames == 0 {
            return Err(arg_err("time_frames: frames must be >= 1"));
        }
        let mut s = scene.try_borrow_mut()?;
        let settings = frame_settings(&s.scene, width, height)?;
        let key = (s.id, s.generation);
        // Molecular surface densities on this renderer's device.
        if s.derived.density.is_none() {
            s.derived.density = vrt_gpu::density_provider_for(&self.ctx.info(), &self.ctx.device, &self.ctx.queue).map_err(|e| arg_err(e.to_string()))?;
        }
        let _attached = Attached::new(&mut s)?;
        let sc: &Scene = &_attached.s.scene;
        let (render, read, total, gpu) = py.detach(|| {
            guard(|| {
                let mut st = self.lock();
                let ts = gpu_timestamps && st.renderer.has_timestamps();
                let (mut render, mut read, mut total, mut gpu) = (vec![], vec![], vec![], vec![]);
                for i in 0..warmup + frames {
                    st.renderer.timing = false;
                    self.render_frame(&mut st, key, sc, &settings, Some(false), ONE_FRAME)?;
                    if i >= warmup {
                        render.push(st.last.render_ms);
                        read.push(st.last.readback_ms);
                        total.push(st.last.render_ms + st.last.readback_ms);
                    }
                }
                if ts {
                    st.renderer.timing = true;
                    for _ in 0..frames {
                        self.render_frame(&mut st, key, sc, &settings, None, ONE_FRAME)?;
                        gpu.extend(st.last.gpu_ms);
                    }
                    st.renderer.timing = false;
                }
                Ok((median(render), median(read), median(total), (!gpu.is_empty()).then(|| median(gpu))))
            })
        })?;
        let d = PyDict::new(py);
        d.set_item("render_ms", render)?;
        d.set_item("readback_ms", read)?;
        d.set_item("total_ms", total)?;
        d.set_item("gpu_ms", gpu)?;
        d.set_item("frames", frames)?;
        Ok(d)
    }

    /// Drops the cached upload (GPU memory of the last rendered scene).
    fn clear_cache(&self) {
        self.lock().cache = None;
    }

    fn __repr__(&self) -> String {
        format!("vrt.Renderer({:?})", self.adapter())
    }
}

/// PNG bytes of an (H, W, 4) uint8 RGBA array (rows top to bottom).
#[pyfunction]
pub fn encode_png<'py>(py: Python<'py>, rgba: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyBytes>> {
    let a = rgba.cast::<PyArray3<u8>>().map_err(|_| arg_err("encode_png: expected an (H, W, 4) uint8 array"))?;
    let ro = a.try_readonly().map_err(|e| arg_err(format!("encode_png: {e}")))?;
    let v = ro.as_array();
    let (h, w, c) = v.dim();
    if c != 4 || h == 0 || w == 0 {
        return Err(arg_err(format!("encode_png: expected an (H, W, 4) uint8 array, got shape {:?}", v.shape())));
    }
    let pixels: Vec<u8> = match v.as_slice() {
        Some(s) => s.to_vec(),
        None => v.iter().copied().collect(),
    };
    let bytes = py.detach(|| {
        guard(|| {
            let img = image::RgbaImage::from_raw(w as u32, h as u32, pixels).ok_or_else(|| arg_err("encode_png: pixel buffer has the wrong size"))?;
            let mut out = std::io::Cursor::new(Vec::new());
            img.write_to(&mut out, image::ImageFormat::Png).map_err(|e| VrtError::new_err(format!("encode_png: {e}")))?;
            Ok(out.into_inner())
        })
    })?;
    Ok(PyBytes::new(py, &bytes))
}

/// The constant-box scene of `tests/render_analytic.rs` built and rendered entirely in Rust
/// (float32 premultiplied colour, (H, W, 4)): an n^3 box of value 1 filling [-0.5, 0.5]^3,
/// opacity `alpha` per voxel, placed by `translate`/`rotate_deg`/`scale`, seen in perspective.
/// The Python tests build the same scene through the Python API and compare bit for bit.
#[pyfunction]
#[pyo3(signature = (renderer, n, alpha, size, translate, rotate_deg, scale, step_size))]
#[allow(clippy::too_many_arguments)]
pub fn rust_constant_box<'py>(
    py: Python<'py>,
    renderer: &Bound<'py, PyRenderer>,
    n: u32,
    alpha: f32,
    size: u32,
    translate: [f32; 3],
    rotate_deg: [f32; 3],
    scale: [f32; 3],
    step_size: f32,
) -> PyResult<Bound<'py, PyArray3<f32>>> {
    use glam::{Mat3, Vec3};
    let r = renderer.get();
    let px = py.detach(|| {
        guard(|| {
            let voxel = 1.0 / n as f32;
            let vol = vrt_core::Volume::new(
                "const",
                [n, n, n],
                vrt_core::VoxelData::F32(vec![1.0; (n * n * n) as usize]),
                Vec3::splat(-0.5 + 0.5 * voxel),
                Mat3::from_diagonal(Vec3::splat(voxel)),
                "test",
            );
            let spec = vrt_core::scene_file::TransformSpec {
                translate: Some(translate),
                rotate_deg: Some(rotate_deg),
                scale: Some(vrt_core::scene_file::Scale::PerAxis(scale)),
                matrix: None,
            };
            let t = spec.to_mat4().map_err(arg_err)?;
            let mut s = Scene::default();
            s.settings.width = size;
            s.settings.height = size;
            s.settings.ambient = 1.0;
            s.settings.background = [0.0; 4];
            s.settings.shadows = false;
            s.settings.early_termination = 1.0;
            s.settings.step_size = step_size;
            s.add_volume(vol, t, vrt_core::TransferFunction::constant(0.0, 2.0, [1.0, 1.0, 1.0, alpha]));
            s.camera = vrt_core::Camera::look_at(Vec3::new(0.3, 0.4, 4.0), Vec3::ZERO, Vec3::Y, 45.0);
            let mut st = r.lock();
            st.cache = None;
            let out = r.render_frame(&mut st, (0, 0), &s, &s.settings, Some(true), ONE_FRAME);
            st.cache = None;
            out
        })
    })?;
    match px {
        Some(Pixels::Float(v)) => {
            Ok(Array3::from_shape_vec((size as usize, size as usize, 4), v).map_err(|e| GpuError::new_err(e.to_string()))?.into_pyarray(py))
        }
        _ => Err(VrtError::new_err("rust_constant_box: no float read-back")),
    }
}
