//! The primary-ray megakernel pass (`shaders/primary.wgsl`): `@group(1)` = colour buffer, image,
//! statistics counter.

use crate::scene_gpu::PreparedScene;
use crate::shader::Shader;
use crate::target::RenderTarget;
use crate::util::*;
use crate::GpuError;

pub struct PrimaryPass {
    pub layout: wgpu::BindGroupLayout,
    pub pipeline: wgpu::ComputePipeline,
    pub workgroup: [u32; 3],
}

impl PrimaryPass {
    pub fn new(device: &wgpu::Device, scene_layout: &wgpu::BindGroupLayout) -> Result<Self, GpuError> {
        let shader = Shader::load(device, "primary.wgsl")?;
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("primary outputs"),
            entries: &[entry_storage(0, false), entry_storage_texture(1, wgpu::TextureFormat::Rgba8Unorm, wgpu::TextureViewDimension::D2), entry_storage(2, false)],
        });
        let pl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor { label: Some("primary"), bind_group_layouts: &[Some(scene_layout), Some(&layout)], immediate_size: 0 });
        let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("primary"),
            layout: Some(&pl),
            module: &shader.module,
            entry_point: Some("main"),
            compilation_options: Default::default(),
            cache: None,
        });
        Ok(Self { layout, pipeline, workgroup: shader.workgroup_size("main") })
    }

    pub fn bind_group(&self, device: &wgpu::Device, target: &RenderTarget) -> wgpu::BindGroup {
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("primary outputs"),
            layout: &self.layout,
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: target.color.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::TextureView(&target.image_view) },
                wgpu::BindGroupEntry { binding: 2, resource: target.stats.as_entire_binding() },
            ],
        })
    }

    pub fn dispatch(&self, pass: &mut wgpu::ComputePass<'_>, scene: &PreparedScene, outputs: &wgpu::BindGroup, width: u32, height: u32) {
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, &scene.bind_group, &[]);
        pass.set_bind_group(1, outputs, &[]);
        pass.dispatch_workgroups(width.div_ceil(self.workgroup[0]), height.div_ceil(self.workgroup[1]), 1);
    }
}
