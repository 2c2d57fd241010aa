//! The binding budget: every pipeline vrt builds, with the bind-group layouts it is made with
//! (each pass's own `layout_entries`, the scene group's [`super::bindings::layout_entries`]),
//! counted per shader stage against the device's limits before the pipeline is made.
//!
//! wgpu validates every entry of every bind-group layout of a pipeline layout (not only those a
//! shader uses), and WebGPU's defaults are small: 8 storage buffers per stage (Chromium's
//! SwiftShader adapter reports 10), 4 storage textures, 16 sampled textures, 16 samplers, 12
//! uniform buffers. The scene group holds 3 storage buffers with uniform frame blocks, 5 where
//! they are storage buffers (CPU adapters, [`FrameBlock`]); the path pass is the largest at
//! 8 / 10. A pipeline over the device's limit is refused by [`check`] with a
//! [`GpuError::BindingBudget`] naming it, its need and the limit, instead of a wgpu validation
//! panic; `passes::budget_list` lists every pipeline and holds each to the web's numbers (its unit tests).
//! Each pass keeps its own [`PipelineBindings`] beside its layouts and checks it before it makes
//! its pipeline.

use super::bindings::FrameBlock;
use crate::error::GpuError;

/// The bind-group layouts of a pipeline, in group order, for a frame-block choice.
pub type Groups = fn(FrameBlock) -> Vec<Vec<wgpu::BindGroupLayoutEntry>>;

/// One pipeline (or family of specialisations sharing a layout): its name (as [`check`] is
/// asked for it), its entry file, its groups.
pub struct PipelineBindings {
    pub name: &'static str,
    pub file: &'static str,
    pub groups: Groups,
}

pub const fn p(name: &'static str, file: &'static str, groups: Groups) -> PipelineBindings {
    PipelineBindings { name, file, groups }
}

/// What a pipeline binds in its (compute) stage.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct StageCounts {
    pub storage_buffers: u32,
    pub uniform_buffers: u32,
    pub storage_textures: u32,
    pub sampled_textures: u32,
    pub samplers: u32,
}

impl StageCounts {
    pub fn of(groups: &[Vec<wgpu::BindGroupLayoutEntry>]) -> Self {
        let mut c = Self::default();
        for e in groups.iter().flatten().filter(|e| e.visibility.contains(wgpu::ShaderStages::COMPUTE)) {
            let n = e.count.map_or(1, |n| n.get());
            match e.ty {
                wgpu::BindingType::Buffer { ty: wgpu::BufferBindingType::Storage { .. }, .. } => c.storage_buffers += n,
                wgpu::BindingType::Buffer { ty: wgpu::BufferBindingType::Uniform, .. } => c.uniform_buffers += n,
                wgpu::BindingType::StorageTexture { .. } => c.storage_textures += n,
                wgpu::BindingType::Texture { .. } => c.sampled_textures += n,
                wgpu::BindingType::Sampler(_) => c.samplers += n,
                _ => {}
            }
        }
        c
    }

    /// The first count above `limits`: (what, need, limit).
    pub fn over(&self, limits: &wgpu::Limits) -> Option<(&'static str, u32, u32)> {
        [
            ("storage buffers", self.storage_buffers, limits.max_storage_buffers_per_shader_stage),
            ("uniform buffers", self.uniform_buffers, limits.max_uniform_buffers_per_shader_stage),
            ("storage textures", self.storage_textures, limits.max_storage_textures_per_shader_stage),
            ("sampled textures", self.sampled_textures, limits.max_sampled_textures_per_shader_stage),
            ("samplers", self.samplers, limits.max_samplers_per_shader_stage),
        ]
        .into_iter()
        .find(|&(_, need, limit)| need > limit)
    }
}

/// Whether pipeline `p` fits `limits` with frame blocks as `block` says.
pub fn check_limits(p: &PipelineBindings, block: FrameBlock, limits: &wgpu::Limits) -> Result<(), GpuError> {
    match StageCounts::of(&(p.groups)(block)).over(limits) {
        None => Ok(()),
        Some((what, need, limit)) => Err(GpuError::BindingBudget { pipeline: p.name.to_string(), what, need, limit }),
    }
}

/// Refuses pipeline `p` on `device` when its bindings exceed the device's per-stage limits.
pub fn check(device: &wgpu::Device, p: &PipelineBindings) -> Result<(), GpuError> {
    check_limits(p, FrameBlock::for_device(device), &device.limits())
}
