//! Typed errors of vrt-gpu.

#[derive(Debug, thiserror::Error)]
pub enum GpuError {
    #[error("no GPU adapter found{0}. vrt needs a Vulkan, Metal, DX12 or GL driver; on a machine without a GPU install the lavapipe software Vulkan driver (Debian/Ubuntu: `apt-get install mesa-vulkan-drivers libvulkan1`)")]
    NoAdapter(String),
    #[error("no adapter matches {wanted:?}; available adapters: {available}")]
    AdapterNotFound { wanted: String, available: String },
    #[error("could not open the GPU device on {adapter}: {msg}")]
    RequestDevice { adapter: String, msg: String },
    #[error("shader {file}:{line}:{column}: {msg}")]
    Shader { file: String, line: usize, column: usize, msg: String },
    #[error("shader composition: {0}")]
    ShaderImport(String),
    #[error("the scene does not fit this GPU: {0}")]
    Limits(String),
    #[error(transparent)]
    Scene(#[from] vrt_core::SceneError),
    #[error(transparent)]
    Accel(#[from] vrt_core::accel::AccelError),
    #[error("GPU read-back failed: {0}")]
    Readback(String),
    #[error("{0}")]
    Other(String),
}
