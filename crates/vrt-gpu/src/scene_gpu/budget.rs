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
//! panic; the unit tests below hold every pipeline to the web's numbers.

use super::bindings::{layout_entries as scene, FrameBlock};
use crate::error::GpuError;
use crate::passes;

/// The bind-group layouts of a pipeline, in group order, for a frame-block choice.
pub type Groups = fn(FrameBlock) -> Vec<Vec<wgpu::BindGroupLayoutEntry>>;

/// One pipeline (or family of specialisations sharing a layout): its name (as [`check`] is
/// asked for it), its entry file, its groups.
pub struct PipelineBindings {
    pub name: &'static str,
    pub file: &'static str,
    pub groups: Groups,
}

const fn p(name: &'static str, file: &'static str, groups: Groups) -> PipelineBindings {
    PipelineBindings { name, file, groups }
}

/// Every pipeline vrt builds (each entry file of [`crate::shader::ENTRY_FILES`] at least once).
pub const PIPELINES: &[PipelineBindings] = &[
    p("primary", "primary.wgsl", |b| vec![scene(b), passes::primary::layout_entries()]),
    p("path trace", "path_trace.wgsl", |b| vec![scene(b), passes::path_trace::layout_entries(), passes::environment::EnvironmentGpu::layout_entries()]),
    p("path resolve", "path_trace.wgsl", |b| {
        vec![scene(b), passes::path_trace::resolve_layout_entries(), passes::environment::EnvironmentGpu::layout_entries()]
    }),
    p("ao volume", "ao_volume.wgsl", |b| vec![scene(b), passes::grid_entries()]),
    p("light volume", "light_volume.wgsl", |b| vec![scene(b), passes::grid_entries()]),
    p("pre-integration table", "preint_table.wgsl", |b| vec![scene(b), passes::grid_entries()]),
    p("macrocells", "macrocells.wgsl", |_| vec![passes::macrocells::layout_entries()]),
    p("macrocell distance", "macrocell_distance.wgsl", |_| vec![passes::macrocells::distance_layout_entries()]),
    p("denoise", "denoise.wgsl", |_| vec![passes::denoise::layout_entries()]),
    p("figure", "post_figure.wgsl", |_| vec![passes::figure::layout_entries()]),
    p("gaussian density", "gaussian_density.wgsl", |_| vec![passes::gaussian_density::layout_entries()]),
    p("ceiling", "ceiling.wgsl", |_| vec![passes::ceiling::layout_entries()]),
    p("trivial", "trivial.wgsl", |_| vec![passes::trivial::layout_entries()]),
    // The sampling tests' harness (crates/vrt-gpu/tests/support/pt_harness.rs): inputs,
    // outputs, parameters; the environment at @group(2).
    p("pt sampling test", "pt_sampling_test.wgsl", |_| {
        use crate::util::entry_storage;
        vec![vec![entry_storage(0, true), entry_storage(1, false), entry_storage(2, true)], vec![], passes::environment::EnvironmentGpu::layout_entries()]
    }),
];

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

/// The pipeline named `name` in [`PIPELINES`].
pub fn pipeline(name: &str) -> Option<&'static PipelineBindings> {
    PIPELINES.iter().find(|p| p.name == name)
}

/// Whether pipeline `name` fits `limits` with frame blocks as `block` says.
pub fn check_limits(name: &str, block: FrameBlock, limits: &wgpu::Limits) -> Result<(), GpuError> {
    let p = pipeline(name).ok_or_else(|| GpuError::Other(format!("no pipeline named {name} in the binding budget (scene_gpu/budget.rs)")))?;
    match StageCounts::of(&(p.groups)(block)).over(limits) {
        None => Ok(()),
        Some((what, need, limit)) => Err(GpuError::BindingBudget { pipeline: name.to_string(), what, need, limit }),
    }
}

/// Refuses pipeline `name` on `device` when its bindings exceed the device's per-stage limits.
pub fn check(device: &wgpu::Device, name: &str) -> Result<(), GpuError> {
    check_limits(name, FrameBlock::for_device(device), &device.limits())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// WebGPU's default limits (what a browser grants without asking).
    fn web() -> wgpu::Limits {
        wgpu::Limits::default()
    }

    /// Every pipeline fits the web's defaults with uniform frame blocks, and 10 storage buffers
    /// (SwiftShader's, and what CPU adapters get natively) with storage frame blocks; a binding
    /// added past the budget fails here, naming the pipeline.
    #[test]
    fn every_pipeline_fits_the_web_budget() {
        assert_eq!(web().max_storage_buffers_per_shader_stage, 8, "WebGPU's default");
        let mut failures = Vec::new();
        for p in PIPELINES {
            let uniform = StageCounts::of(&(p.groups)(FrameBlock::UniformBuffer));
            let storage = StageCounts::of(&(p.groups)(FrameBlock::StorageBuffer));
            if let Some(o) = uniform.over(&web()) {
                failures.push(format!("{} (uniform frame blocks): {o:?}", p.name));
            }
            let cpu = wgpu::Limits { max_storage_buffers_per_shader_stage: 10, ..web() };
            if let Some(o) = storage.over(&cpu) {
                failures.push(format!("{} (storage frame blocks): {o:?}", p.name));
            }
        }
        assert!(failures.is_empty(), "pipelines over the binding budget: {failures:#?}");
        let path = StageCounts::of(&(pipeline("path trace").unwrap().groups)(FrameBlock::UniformBuffer));
        assert_eq!(path.storage_buffers, 8, "the path pass uses the whole budget: a new storage binding anywhere in it must be packed");
    }

    #[test]
    fn every_entry_file_is_budgeted() {
        for f in crate::shader::ENTRY_FILES {
            assert!(PIPELINES.iter().any(|p| p.file == *f), "{f} has no row in PIPELINES");
        }
    }

    #[test]
    fn a_pipeline_over_the_limit_is_refused_by_name() {
        let small = wgpu::Limits { max_storage_buffers_per_shader_stage: 8, ..web() };
        assert!(check_limits("path trace", FrameBlock::UniformBuffer, &small).is_ok());
        let e = check_limits("path trace", FrameBlock::StorageBuffer, &small).unwrap_err().to_string();
        assert!(e.contains("path trace") && e.contains("10 storage buffers") && e.contains("limit of 8"), "{e}");
        assert!(check_limits("primary", FrameBlock::StorageBuffer, &small).is_ok(), "primary: 5 + 3");
    }
}
