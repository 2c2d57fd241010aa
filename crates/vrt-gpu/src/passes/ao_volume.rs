//! Precomputed volume AO (`shaders/ao_volume.wgsl`): per volume instance, the Hernell occlusion
//! on a grid of the volume's resolution (halved on each axis above 2^24 voxels: AO is smooth),
//! written as 8-bit into a row-padded buffer and copied into the AO atlas. `@group(0)` is the scene.

use crate::scene_gpu::PreparedScene;
use crate::shader::Shader;
use crate::util::*;
use crate::GpuError;

vrt_core::gpu_struct! {
    /// One volume instance's AO grid.
    pub struct AoJob as "AoJob" {
        /// AO grid dims.
        pub dims: [u32; 3],
        /// The volume instance.
        pub instance: u32,
        /// Row pitch of `ao_out` in u32 words.
        pub pitch_words: u32,
        pub pad0: u32,
        pub pad1: u32,
        pub pad2: u32,
    }
}

pub struct AoVolumePass {
    layout: wgpu::BindGroupLayout,
    pipeline: wgpu::ComputePipeline,
    workgroup: u32,
}

impl AoVolumePass {
    pub fn new(device: &wgpu::Device, scene_layout: &wgpu::BindGroupLayout) -> Result<Self, GpuError> {
        let shader = Shader::load(device, "ao_volume.wgsl")?;
        let layout = device
            .create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor { label: Some("ao volume"), entries: &[entry_storage(0, false), entry_uniform(1)] });
        let pl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("ao volume"),
            bind_group_layouts: &[Some(scene_layout), Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("ao volume"),
            layout: Some(&pl),
            module: &shader.module,
            entry_point: Some("main"),
            compilation_options: Default::default(),
            cache: None,
        });
        Ok(Self { layout, pipeline, workgroup: shader.workgroup_size("main")[0] })
    }

    /// Encodes the AO build of every instance that has an AO slot into `enc` (the frame uniform
    /// must already hold the AO parameters).
    pub fn encode(&self, device: &wgpu::Device, queue: &wgpu::Queue, enc: &mut wgpu::CommandEncoder, scene: &PreparedScene) {
        for (k, st) in scene.volumes.states.iter().enumerate() {
            let Some(slot) = st.ao_slot else { continue };
            let [nx, ny, nz] = slot.dims;
            let pitch_bytes = nx.div_ceil(256) * 256;
            let words_x = nx.div_ceil(4);
            let size = pitch_bytes as u64 * ny as u64 * nz as u64;
            let out = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("ao out"),
                size,
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            });
            let uniform = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("ao job"),
                size: 32,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            queue.write_buffer(
                &uniform,
                0,
                bytemuck::bytes_of(&AoJob { dims: [nx, ny, nz], instance: k as u32, pitch_words: pitch_bytes / 4, ..Default::default() }),
            );
            let bg = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("ao volume"),
                layout: &self.layout,
                entries: &[
                    wgpu::BindGroupEntry { binding: 0, resource: out.as_entire_binding() },
                    wgpu::BindGroupEntry { binding: 1, resource: uniform.as_entire_binding() },
                ],
            });
            {
                let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("ao volume"), timestamp_writes: None });
                pass.set_pipeline(&self.pipeline);
                pass.set_bind_group(0, &scene.bind_group, &[]);
                pass.set_bind_group(1, &bg, &[]);
                let groups = (words_x * ny * nz).div_ceil(self.workgroup);
                pass.dispatch_workgroups(groups.min(65535), groups.div_ceil(65535), 1);
            }
            enc.copy_buffer_to_texture(
                wgpu::TexelCopyBufferInfo {
                    buffer: &out,
                    layout: wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(pitch_bytes), rows_per_image: Some(ny) },
                },
                wgpu::TexelCopyTextureInfo {
                    texture: &scene.ao.texture,
                    mip_level: 0,
                    origin: wgpu::Origin3d { x: 0, y: 0, z: slot.z_offset },
                    aspect: wgpu::TextureAspect::All,
                },
                wgpu::Extent3d { width: nx, height: ny, depth_or_array_layers: nz },
            );
        }
    }
}
