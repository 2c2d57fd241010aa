//! Volume self-shadowing, precomputed (`shaders/light_volume.wgsl`): per volume instance with
//! `VolumeDisplay::shadows`, the transmittance from each texel of a light grid towards each of the
//! first four lights, through every volume (this one included) and, with shadows on, the
//! surfaces. The grid has the volume's resolution up to 2^21 texels (128^3) and is halved per
//! axis until it fits (light is smooth at that scale); its shadow rays march at
//! [`light_step`] voxels. Written as four 8-bit channels into a row-padded buffer and copied into
//! the light atlas (`Rgba8Unorm`). `@group(0)` is the scene with the light pass's own frame
//! uniform (the step).

use crate::scene_gpu::PreparedScene;
use crate::shader::Shader;
use crate::util::*;
use crate::GpuError;

/// Most lights whose shadows the light atlas holds (one 8-bit channel each); further lights
/// light the volume samples unshadowed.
pub const SHADOW_LIGHTS: usize = 4;

/// Most texels of one instance's light grid (128^3).
pub const LIGHT_GRID_TEXELS: u64 = 1 << 21;

vrt_core::gpu_struct! {
    /// One volume instance's light grid.
    pub struct ShadowJob as "ShadowJob" {
        /// Light grid dims.
        pub dims: [u32; 3],
        /// The volume instance (index into `volumes`).
        pub instance: u32,
        /// Its box in `volume_instances` (TLAS order): the unit-to-world map.
        pub slot: u32,
        /// Row pitch of `shadow_out` in u32 words.
        pub pitch_words: u32,
        pub pad0: u32,
        pub pad1: u32,
    }
}

/// Light grid of a volume: its resolution, halved per axis until it has at most
/// [`LIGHT_GRID_TEXELS`] texels. Returns the dims and the factor.
pub fn light_dims(dims: [u32; 3]) -> ([u32; 3], u32) {
    let mut f = 1u32;
    loop {
        let d = dims.map(|n| n.div_ceil(f));
        if d.iter().map(|&x| x as u64).product::<u64>() <= LIGHT_GRID_TEXELS || f >= 1 << 16 {
            return (d, f);
        }
        f *= 2;
    }
}

/// March step of the light grid's shadow rays, in voxels: the frame's step, or half a light-grid
/// texel where that is coarser (finer steps would resolve what the grid cannot hold).
pub fn light_step(step_size: f32, factor: u32) -> f32 {
    step_size.max(0.5 * factor as f32)
}

pub struct LightVolumePass {
    layout: wgpu::BindGroupLayout,
    pipeline: wgpu::ComputePipeline,
    workgroup: u32,
}

impl LightVolumePass {
    pub fn new(device: &wgpu::Device, scene_layout: &wgpu::BindGroupLayout) -> Result<Self, GpuError> {
        let shader = Shader::load(device, "light_volume.wgsl")?;
        let layout = device
            .create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor { label: Some("light volume"), entries: &[entry_storage(0, false), entry_uniform(1)] });
        let pl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("light volume"),
            bind_group_layouts: &[Some(scene_layout), Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("light volume"),
            layout: Some(&pl),
            module: &shader.module,
            entry_point: Some("main"),
            compilation_options: Default::default(),
            cache: None,
        });
        Ok(Self { layout, pipeline, workgroup: shader.workgroup_size("main")[0] })
    }

    /// Encodes the light-grid build of every instance that has a light slot into `enc` (the light
    /// frame uniform, `scene.shadow.frame_buffer`, must already hold this frame's values with the
    /// light step).
    pub fn encode(&self, device: &wgpu::Device, queue: &wgpu::Queue, enc: &mut wgpu::CommandEncoder, scene: &PreparedScene) {
        for (k, st) in scene.volumes.states.iter().enumerate() {
            let Some(slot) = st.shadow_slot else { continue };
            let Some(tlas_slot) = scene.accel.volume_instances.iter().position(|g| g.index as usize == k) else { continue };
            let [nx, ny, nz] = slot.dims;
            // Four bytes per texel, rows padded to 256 bytes for the copy.
            let pitch_bytes = (nx * 4).div_ceil(256) * 256;
            let size = pitch_bytes as u64 * ny as u64 * nz as u64;
            let out = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("light volume out"),
                size,
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            });
            let job = ShadowJob { dims: slot.dims, instance: k as u32, slot: tlas_slot as u32, pitch_words: pitch_bytes / 4, ..Default::default() };
            let uniform = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("light volume job"),
                size: std::mem::size_of::<ShadowJob>() as u64,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            queue.write_buffer(&uniform, 0, bytemuck::bytes_of(&job));
            let bg = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("light volume"),
                layout: &self.layout,
                entries: &[
                    wgpu::BindGroupEntry { binding: 0, resource: out.as_entire_binding() },
                    wgpu::BindGroupEntry { binding: 1, resource: uniform.as_entire_binding() },
                ],
            });
            {
                let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("light volume"), timestamp_writes: None });
                pass.set_pipeline(&self.pipeline);
                pass.set_bind_group(0, &scene.shadow.bind_group, &[]);
                pass.set_bind_group(1, &bg, &[]);
                let groups = (nx * ny * nz).div_ceil(self.workgroup);
                pass.dispatch_workgroups(groups.min(65535), groups.div_ceil(65535), 1);
            }
            enc.copy_buffer_to_texture(
                wgpu::TexelCopyBufferInfo {
                    buffer: &out,
                    layout: wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(pitch_bytes), rows_per_image: Some(ny) },
                },
                wgpu::TexelCopyTextureInfo {
                    texture: &scene.shadow.texture,
                    mip_level: 0,
                    origin: wgpu::Origin3d { x: 0, y: 0, z: slot.z_offset },
                    aspect: wgpu::TextureAspect::All,
                },
                wgpu::Extent3d { width: nx, height: ny, depth_or_array_layers: nz },
            );
        }
    }
}
