//! The Python extension module `vrt._vrt` (pyo3 + rust-numpy, abi3 for Python >= 3.9).
//!
//! The Python package `vrt` (in `python/vrt/`) wraps these classes and adds what is easier in
//! Python (the `Image` array type, matplotlib colormaps). Everything here is built only with the
//! `python` feature, which maturin turns on; without it this crate holds just [`sidecar`], the
//! pure-Rust part that `cargo test --workspace` tests.
//!
//! Rules at the boundary: every error becomes a `vrt.VrtError` subclass carrying vrt's message;
//! every call into vrt runs under [`guard`], which turns a Rust panic (wgpu reports validation
//! errors by panicking) into a `VrtError` instead of letting it unwind into Python; the GIL is
//! released while a scene is prepared or rendered and while voxel statistics are computed.

pub mod sidecar;

#[cfg(feature = "python")]
mod cluster;
#[cfg(feature = "python")]
mod convert;
#[cfg(feature = "python")]
mod errors;
#[cfg(feature = "python")]
mod figure;
#[cfg(feature = "python")]
mod renderer;
#[cfg(feature = "python")]
mod scene;
#[cfg(feature = "python")]
mod scene_load;
#[cfg(feature = "python")]
mod storage;

#[cfg(feature = "python")]
mod module {
    use pyo3::prelude::*;

    use crate::errors::*;

    /// Descriptions of the GPU adapters wgpu can reach (name, type, backend, driver). Pass any
    /// case-insensitive substring of a name, or a backend (`"vulkan"`, `"gl"`), to `Renderer`.
    #[pyfunction]
    fn adapters(py: Python<'_>) -> PyResult<Vec<String>> {
        py.detach(|| {
            guard(|| {
                let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle().with_env());
                let list = vrt_gpu::GpuContext::adapters(&instance);
                Ok(list.iter().map(|a| vrt_gpu::describe_adapter(&a.get_info())).collect())
            })
        })
    }

    /// Panics inside the boundary guard (tests that a Rust panic becomes a `VrtError`).
    #[pyfunction]
    fn _panic_for_test() -> PyResult<()> {
        guard(|| panic!("a deliberate test panic"))
    }

    #[pymodule]
    fn _vrt(m: &Bound<'_, PyModule>) -> PyResult<()> {
        let py = m.py();
        m.add("__version__", env!("CARGO_PKG_VERSION"))?;
        m.add("VrtError", py.get_type::<VrtError>())?;
        m.add("ArgumentError", py.get_type::<ArgumentError>())?;
        m.add("LoadError", py.get_type::<LoadError>())?;
        m.add("SceneError", py.get_type::<SceneError>())?;
        m.add("GpuError", py.get_type::<GpuError>())?;
        m.add_class::<crate::scene::PyScene>()?;
        m.add_class::<crate::renderer::PyRenderer>()?;
        m.add_function(wrap_pyfunction!(adapters, m)?)?;
        m.add_function(wrap_pyfunction!(_panic_for_test, m)?)?;
        m.add_function(wrap_pyfunction!(crate::scene::load_scene, m)?)?;
        m.add_function(wrap_pyfunction!(crate::renderer::encode_png, m)?)?;
        m.add_function(wrap_pyfunction!(crate::figure::_save_image, m)?)?;
        m.add_function(wrap_pyfunction!(crate::figure::_movie, m)?)?;
        m.add_function(wrap_pyfunction!(crate::cluster::_movie_bundle, m)?)?;
        m.add_function(wrap_pyfunction!(crate::cluster::_movie_frame, m)?)?;
        m.add_function(wrap_pyfunction!(crate::cluster::_encode_movie, m)?)?;
        m.add_function(wrap_pyfunction!(crate::renderer::rust_constant_box, m)?)?;
        Ok(())
    }
}
