//! A trivial compute pass (`shaders/trivial.wgsl`): `out[i] = in[i]^2 + i`. Used by the tests and
//! `vrt info --gpu` to prove the GPU path works end to end.

use crate::shader::Shader;
use crate::util::*;
use crate::GpuError;

/// Input, output.
/// This pass's bindings (the binding budget: `scene_gpu::budget`).
pub const BINDINGS: crate::scene_gpu::budget::PipelineBindings = crate::scene_gpu::budget::p("trivial", "trivial.wgsl", |_| vec![layout_entries()]);

pub fn layout_entries() -> Vec<wgpu::BindGroupLayoutEntry> {
    vec![entry_storage(0, true), entry_storage(1, false)]
}

pub fn run_trivial(device: &wgpu::Device, queue: &wgpu::Queue, input: &[u32]) -> Result<Vec<u32>, GpuError> {
    let shader = Shader::load(device, "trivial.wgsl")?;
    crate::scene_gpu::budget::check(device, &BINDINGS)?;
    let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor { label: Some("trivial"), entries: &layout_entries() });
    let pl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor { label: Some("trivial"), bind_group_layouts: &[Some(&layout)], immediate_size: 0 });
    let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some("trivial"),
        layout: Some(&pl),
        module: &shader.module,
        entry_point: Some("main"),
        compilation_options: Default::default(),
        cache: None,
    });
    let inb = storage_buffer(device, "in", input);
    let outb = storage_buffer(device, "out", &vec![0u32; input.len().max(1)]);
    let bg = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("trivial"),
        layout: &layout,
        entries: &[
            wgpu::BindGroupEntry { binding: 0, resource: inb.as_entire_binding() },
            wgpu::BindGroupEntry { binding: 1, resource: outb.as_entire_binding() },
        ],
    });
    let wg = shader.workgroup_size("main")[0];
    let mut enc = device.create_command_encoder(&Default::default());
    {
        let mut pass = enc.begin_compute_pass(&Default::default());
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &bg, &[]);
        pass.dispatch_workgroups((input.len() as u32).div_ceil(wg), 1, 1);
    }
    queue.submit([enc.finish()]);
    let bytes = read_buffer(device, queue, &outb, (input.len() * 4) as u64)?;
    Ok(bytemuck::cast_slice(&bytes).to_vec())
}
