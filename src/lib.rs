//! # vrt: real-time ray tracing of volumetric data
//!
//! Ray-marched volumes (cryo-EM maps, electrostatic potentials, CT/MRI) together with ray-traced
//! triangle meshes, with translucency in depth order, geometry inside volumes, shadows and ambient
//! occlusion, on wgpu compute. This crate re-exports [`vrt_core`] (scene model, loaders, BVH; no
//! GPU) and [`vrt_gpu`] (the renderer).
//!
//! ```no_run
//! use vrt::{GpuContext, Renderer};
//! # fn main() -> anyhow::Result<()> {
//! let ctx = GpuContext::new(None)?;
//! let renderer = Renderer::new(&ctx.device, &ctx.queue)?;
//! let scene = vrt::default_scene();
//! let prepared = renderer.prepare(&scene)?;
//! let mut target = renderer.create_target(512, 384)?;
//! renderer.render(&prepared, &mut target, &scene.camera, &scene.settings)?;
//! let pixels = target.read_rgba8(&ctx.device, &ctx.queue)?;
//! # Ok(()) }
//! ```

pub use vrt_core as core;
pub use vrt_core::*;
pub use vrt_gpu as gpu;
pub use vrt_gpu::{
    AoMode, BrickMode, FrameBlock, FrameInfo, GpuContext, GpuError, GpuWrite, PreparedScene, RenderTarget, Renderer, SceneUpdate, ShadowMode, StorageOptions,
};

/// The `vrt` command's implementation (feature `cli`, on by default; it brings clap).
#[cfg(feature = "cli")]
pub mod cli;

/// Writes 8-bit RGBA pixels (rows top to bottom) to a PNG.
pub fn save_png(path: &std::path::Path, width: u32, height: u32, rgba8: Vec<u8>) -> anyhow::Result<()> {
    use anyhow::Context;
    let img = image::RgbaImage::from_raw(width, height, rgba8).context("pixel buffer has the wrong size")?;
    img.save(path).with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}
