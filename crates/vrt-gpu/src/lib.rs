//! vrt-gpu: uploads a vrt scene and renders it with WGSL compute megakernels on any device wgpu
//! reaches. It takes a `wgpu::Device` and `Queue` from the caller; [`GpuContext`] opens one for
//! binaries that have none.

pub mod bricks;
pub mod context;
pub mod error;
pub mod figure;
pub mod gpu_error;
pub mod jobs;
pub mod layout;
pub mod movie;
pub mod passes;
pub mod plan;
pub mod renderer;
pub mod scene_gpu;
pub mod shader;
pub mod specialise;
pub mod stream;
pub mod target;
pub mod timing;
pub mod util;

pub use bricks::{BrickMode, StorageOptions};
pub use context::{describe_adapter, GpuContext};
pub use error::GpuError;
pub use gpu_error::{DeviceHealth, ErrorScope};
pub use passes::ceiling;
pub use passes::gaussian_density::{density_provider_for, gaussian_density, GpuDensity, SURFACE_ON_ENV};
pub use passes::trivial::run_trivial;
pub use plan::SceneSnapshot;
pub use plan::{clip, iso, Change, Limits, ScenePlan};
pub use renderer::{AoMode, FrameInfo, Renderer, ShadowMode};
pub use scene_gpu::bindings::FrameBlock;
pub use scene_gpu::{GpuWrite, PreparedScene, SceneUpdate};
pub use target::{RenderTarget, WorkCounters};
