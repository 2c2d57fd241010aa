//! Volume storage on the GPU from Python (`Renderer(bricks=..., brick_size=..., gpu_memory=...,
//! host_cache=...)`, as `vrt render --bricks --brick-size --gpu-memory --host-cache`), and the
//! counters of a streamed render (`Renderer.last_stream_stats`).

use pyo3::prelude::*;
use pyo3::types::PyDict;
use vrt_gpu::stream::{RefineEnd, Refinement};
use vrt_gpu::{BrickMode, StorageOptions};

use crate::errors::*;

/// A byte size from Python: a positive int, or a string such as `"2GiB"`, `"512MiB"`, `"1.5G"`,
/// `"64K"`, `"4096"` (K, M, G, T are powers of 1024; `B`, `iB` optional). `arg` names the
/// argument in the error.
pub fn parse_size(arg: &str, v: &Bound<'_, PyAny>) -> PyResult<u64> {
    if let Ok(n) = v.extract::<i128>() {
        if n <= 0 || n > u64::MAX as i128 {
            return Err(arg_err(format!("{arg}={n}: give a positive number of bytes (an int, or a string such as \"2GiB\")")));
        }
        return Ok(n as u64);
    }
    let s: String = v.extract().map_err(|_| arg_err(format!("{arg}: give a number of bytes (an int, or a string such as \"2GiB\")")))?;
    vrt_core::io::parse_bytes(&s).map_err(|why| arg_err(format!("{arg}={why}")))
}

/// A GPU error as Python sees it: a budget message names the renderer's keyword arguments
/// instead of the CLI's flags (`(--gpu-memory)` becomes `(Renderer(gpu_memory=...))`).
pub fn with_python_names(e: vrt_gpu::GpuError) -> vrt_gpu::GpuError {
    match e {
        vrt_gpu::GpuError::Limits(m) => {
            let mut m = m;
            for (flag, arg) in [("--gpu-memory", "gpu_memory"), ("--host-cache", "host_cache"), ("--brick-size", "brick_size"), ("--bricks", "bricks")] {
                m = m.replace(&format!("({flag})"), &format!("(Renderer({arg}=...))"));
            }
            vrt_gpu::GpuError::Limits(m)
        }
        other => other,
    }
}

/// The mode named by `bricks=`.
pub fn brick_mode(s: &str) -> PyResult<BrickMode> {
    BrickMode::parse(s).ok_or_else(|| arg_err(format!("bricks={s:?}: expected {}", BrickMode::NAMES)))
}

/// The renderer's storage options from its keyword arguments (`None`: the library's default).
pub fn storage_options(
    bricks: &str,
    brick_size: Option<u32>,
    gpu_memory: Option<&Bound<'_, PyAny>>,
    host_cache: Option<&Bound<'_, PyAny>>,
) -> PyResult<StorageOptions> {
    let mut o = StorageOptions { mode: brick_mode(bricks)?, ..Default::default() };
    if let Some(b) = brick_size {
        o.brick_size = b;
    }
    if let Some(g) = gpu_memory.filter(|g| !g.is_none()) {
        o.stream.gpu_bytes = parse_size("gpu_memory", g)?;
    }
    if let Some(h) = host_cache.filter(|h| !h.is_none()) {
        o.stream.host_bytes = parse_size("host_cache", h)?;
    }
    o.validate().map_err(|e| arg_err(format!("brick_size={}: {e}", o.brick_size)))?;
    Ok(o)
}

/// The storage a scene is uploaded with: the renderer's, streamed when a volume streams from its
/// file's levels (`scene.load(..., storage="streamed")`, a scene file's `storage = "streamed"`),
/// as `vrt render` does.
pub fn for_scene(base: StorageOptions, scene: &vrt_core::Scene) -> StorageOptions {
    let mut o = base;
    if scene.volumes.iter().any(|v| v.levels.is_some()) {
        o.mode = BrickMode::Streamed;
    }
    o
}

/// `Renderer.storage`: the options as a dict.
pub fn options_dict<'py>(py: Python<'py>, o: &StorageOptions) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let mode = match o.mode {
        BrickMode::Auto => "auto",
        BrickMode::Always => "always",
        BrickMode::Never => "never",
        BrickMode::Streamed => "streamed",
    };
    d.set_item("bricks", mode)?;
    d.set_item("brick_size", o.brick_size)?;
    d.set_item("gpu_memory", o.stream.gpu_bytes)?;
    d.set_item("host_cache", o.stream.host_bytes)?;
    Ok(d)
}

/// What the last render's streaming did (`Renderer.last_stream_stats`).
#[derive(Clone, Debug)]
pub struct StreamReport {
    pub refinement: Refinement,
    pub volumes: usize,
    pub options: StorageOptions,
    pub warnings: Vec<String>,
}

impl StreamReport {
    pub fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let r = &self.refinement;
        let d = PyDict::new(py);
        d.set_item("frames", r.frames)?;
        let end = match r.end {
            RefineEnd::Converged => "converged",
            RefineEnd::CacheFull => "cache_full",
            RefineEnd::FrameLimit => "frame_limit",
        };
        d.set_item("end", end)?;
        d.set_item("converged", r.end == RefineEnd::Converged)?;
        // Over every update of the render.
        d.set_item("requested", r.totals.requested)?;
        d.set_item("uploaded", r.totals.uploaded)?;
        d.set_item("evicted", r.totals.evicted)?;
        d.set_item("failed", r.totals.failed)?;
        d.set_item("tightened", r.totals.tightened)?;
        // After the last update.
        d.set_item("missing", r.last.missing)?;
        d.set_item("resident", r.last.resident)?;
        d.set_item("volumes", self.volumes)?;
        d.set_item("pool_bytes", r.pool_bytes)?;
        d.set_item("gpu_memory", self.options.stream.gpu_bytes)?;
        d.set_item("host_peak", r.host_peak)?;
        d.set_item("host_cache", self.options.stream.host_bytes)?;
        d.set_item("first_frame_ms", r.first_frame.as_secs_f64() * 1e3)?;
        d.set_item("refine_ms", r.elapsed.as_secs_f64() * 1e3)?;
        d.set_item("warnings", self.warnings.clone())?;
        Ok(d)
    }
}
