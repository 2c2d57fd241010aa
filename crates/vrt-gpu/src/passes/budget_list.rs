//! Every pipeline vrt builds with its bindings ([`PIPELINES`]), for the budget's tests: each
//! pass keeps its own [`PipelineBindings`] beside its layouts (and checks it before making its
//! pipeline, `scene_gpu::budget::check`); this list only gathers them, so no pass imports it.

use crate::passes;
use crate::scene_gpu::budget::{p, PipelineBindings};
#[cfg(test)]
use crate::scene_gpu::{
    bindings::FrameBlock,
    budget::{check_limits, StageCounts},
};

/// Every pipeline vrt builds (each entry file of [`crate::shader::ENTRY_FILES`] at least once).
pub const PIPELINES: &[&PipelineBindings] = &[
    &passes::primary::BINDINGS,
    &passes::path_trace::BINDINGS,
    &passes::path_trace::RESOLVE_BINDINGS,
    &passes::GRID_PIPELINES[0],
    &passes::GRID_PIPELINES[1],
    &passes::GRID_PIPELINES[2],
    &passes::macrocells::BINDINGS,
    &passes::macrocells::DISTANCE_BINDINGS,
    &passes::denoise::BINDINGS,
    &passes::figure::BINDINGS,
    &passes::gaussian_density::BINDINGS,
    &passes::ceiling::BINDINGS,
    &passes::trivial::BINDINGS,
    &PT_SAMPLING_TEST,
];

/// The sampling tests' harness (crates/vrt-gpu/tests/support/pt_harness.rs): inputs, outputs,
/// parameters; the environment at @group(2).
const PT_SAMPLING_TEST: PipelineBindings = p("pt sampling test", "pt_sampling_test.wgsl", |_| {
    use crate::util::entry_storage;
    vec![vec![entry_storage(0, true), entry_storage(1, false), entry_storage(2, true)], vec![], passes::environment::EnvironmentGpu::layout_entries()]
});

/// The pipeline named `name` in [`PIPELINES`].
pub fn pipeline(name: &str) -> Option<&'static PipelineBindings> {
    PIPELINES.iter().copied().find(|p| p.name == name)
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
        assert!(check_limits(pipeline("path trace").unwrap(), FrameBlock::UniformBuffer, &small).is_ok());
        let e = check_limits(pipeline("path trace").unwrap(), FrameBlock::StorageBuffer, &small).unwrap_err().to_string();
        assert!(e.contains("path trace") && e.contains("10 storage buffers") && e.contains("limit of 8"), "{e}");
        assert!(check_limits(pipeline("primary").unwrap(), FrameBlock::StorageBuffer, &small).is_ok(), "primary: 5 + 3");
    }
}
