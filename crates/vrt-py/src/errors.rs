//! vrt's errors as Python exceptions, and the panic guard.

use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;

create_exception!(vrt, VrtError, PyException, "Base class of every error vrt raises.");
create_exception!(vrt, ArgumentError, VrtError, "A bad argument from Python: wrong array shape or dtype, a non-finite number, an unknown keyword.");
create_exception!(vrt, LoadError, VrtError, "A file could not be read; the message names the file and what was wrong with it.");
create_exception!(vrt, SceneError, VrtError, "The scene or a setting is invalid, or a scene file could not be read or written.");
create_exception!(vrt, GpuError, VrtError, "No adapter, no device, the scene does not fit the GPU, or a GPU read-back failed.");

pub fn arg_err(msg: impl Into<String>) -> PyErr {
    ArgumentError::new_err(msg.into())
}

pub fn scene_err(e: vrt_core::SceneError) -> PyErr {
    match e {
        vrt_core::SceneError::Load(l) => LoadError::new_err(l.to_string()),
        other => SceneError::new_err(other.to_string()),
    }
}

pub fn load_err(e: vrt_core::LoadError) -> PyErr {
    LoadError::new_err(e.to_string())
}

pub fn trajectory_err(e: vrt_core::molecule::trajectory::TrajectoryError) -> PyErr {
    LoadError::new_err(e.to_string())
}

pub fn gpu_err(e: vrt_gpu::GpuError) -> PyErr {
    match e {
        vrt_gpu::GpuError::Scene(s) => scene_err(s),
        vrt_gpu::GpuError::Accel(a) => SceneError::new_err(a.to_string()),
        other => GpuError::new_err(other.to_string()),
    }
}

/// Runs `f`, turning a panic into a `VrtError` so that no unwind crosses into Python.
pub fn guard<T>(f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(payload) => {
            let msg = payload
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| payload.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_else(|| "unknown panic".into());
            Err(VrtError::new_err(format!("internal error in vrt (a Rust panic, caught at the Python boundary): {msg}")))
        }
    }
}
