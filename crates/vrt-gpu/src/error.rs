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
    /// A pipeline binds more resources of one kind in its shader stage than the device allows
    /// (`scene_gpu::budget`; WebGPU's default is 8 storage buffers).
    #[error("the {pipeline} pipeline binds {need} {what} in one shader stage, above this GPU's limit of {limit}: use an adapter that allows more")]
    BindingBudget { pipeline: String, what: &'static str, need: u32, limit: u32 },
    #[error(transparent)]
    Scene(#[from] vrt_core::SceneError),
    #[error(transparent)]
    Accel(#[from] vrt_core::accel::AccelError),
    #[error("out of GPU memory while creating {what}: {detail}. Use smaller or fewer volumes (downsample, crop), a smaller image, or a GPU with more memory")]
    OutOfMemory { what: String, detail: String },
    #[error("GPU validation error while creating {what}: {msg}")]
    Validation { what: String, msg: String },
    #[error("internal GPU error while creating {what}: {msg}")]
    Internal { what: String, msg: String },
    /// The device is gone (driver reset, GPU removed, out of memory at submit). Nothing made on
    /// it can be used again: drop the renderer and its prepared scenes, open a new device, and
    /// prepare the scene again (see [`crate::gpu_error`]).
    #[error("the GPU device was lost ({reason}); a new device must be opened and the scene prepared again")]
    DeviceLost { reason: String },
    #[error("GPU read-back failed: {0}")]
    Readback(String),
    #[error(transparent)]
    Figure(#[from] vrt_core::figure::FigureError),
    #[error(transparent)]
    Environment(#[from] vrt_core::EnvironmentError),
    #[error("writing {path}: {msg}")]
    Write { path: std::path::PathBuf, msg: String },
    #[error("{0}")]
    Other(String),
}
