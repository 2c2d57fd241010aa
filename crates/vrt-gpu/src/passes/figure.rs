//! The figure post pass (`shaders/post_figure.wgsl`): depth cue and silhouette outlines over a
//! target's colour and normal-and-depth buffers, into a colour buffer of its own. Its one group
//! is (job uniform, colour, normal and depth, output); it reads no scene binding.

use crate::jobs::FigureJob;
use crate::shader::Shader;
use crate::target::RenderTarget;
use crate::util::*;
use crate::GpuError;

pub struct FigurePass {
    layout: wgpu::BindGroupLayout,
    pipeline: wgpu::ComputePipeline,
    workgroup: [u32; 3],
}

/// The job, the colour buffer, the G-buffer, the output.
/// This pass's bindings (the binding budget: `scene_gpu::budget`).
pub const BINDINGS: crate::scene_gpu::budget::PipelineBindings = crate::scene_gpu::budget::p("figure", "post_figure.wgsl", |_| vec![layout_entries()]);

pub fn layout_entries() -> Vec<wgpu::BindGroupLayoutEntry> {
    vec![entry_uniform(0), entry_storage(1, true), entry_storage(2, true), entry_storage(3, false)]
}

impl FigurePass {
    pub fn new(device: &wgpu::Device) -> Result<Self, GpuError> {
        let shader = Shader::load(device, "post_figure.wgsl")?;
        crate::scene_gpu::budget::check(device, &BINDINGS)?;
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor { label: Some("figure"), entries: &layout_entries() });
        let pl =
            device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor { label: Some("figure"), bind_group_layouts: &[Some(&layout)], immediate_size: 0 });
        let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("figure"),
            layout: Some(&pl),
            module: &shader.module,
            entry_point: Some("main"),
            compilation_options: Default::default(),
            cache: None,
        });
        Ok(Self { layout, pipeline, workgroup: shader.workgroup_size("main") })
    }

    /// Runs the pass over `target` (after its frame was submitted) and reads back the finished
    /// premultiplied colour, rows top to bottom.
    pub fn run(&self, device: &wgpu::Device, queue: &wgpu::Queue, target: &RenderTarget, job: &FigureJob) -> Result<Vec<[f32; 4]>, GpuError> {
        let jobb = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("figure job"),
            size: std::mem::size_of::<FigureJob>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        queue.write_buffer(&jobb, 0, bytemuck::bytes_of(job));
        let out = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("figure colour"),
            size: target.color.size(),
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let bg = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("figure"),
            layout: &self.layout,
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: jobb.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 1, resource: target.color.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 2, resource: target.gbuf.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 3, resource: out.as_entire_binding() },
            ],
        });
        let mut enc = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("figure") });
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("figure"), timestamp_writes: None });
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, &bg, &[]);
            pass.dispatch_workgroups(job.size[0].div_ceil(self.workgroup[0]), job.size[1].div_ceil(self.workgroup[1]), 1);
        }
        queue.submit([enc.finish()]);
        let b = read_buffer(device, queue, &out, out.size())?;
        Ok(bytemuck::cast_slice(&b).to_vec())
    }
}
