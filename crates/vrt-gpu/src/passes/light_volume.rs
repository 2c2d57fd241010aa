//! Volume self-shadowing, precomputed (`shaders/light_volume.wgsl`): per volume instance with
//! `VolumeDisplay::shadows`, the transmittance from each texel of a light grid towards each of the
//! first four lights, through every volume (this one included) and, with shadows on, the
//! surfaces. The grid has the volume's resolution up to 2^21 texels (128^3) and is halved per
//! axis until it fits (light is smooth at that scale); its shadow rays march at
//! [`light_step`] voxels. Written as four 8-bit channels into a row-padded buffer and copied into
//! the light atlas (`Rgba8Unorm`). `@group(0)` is the scene group, as in every pass; the pipeline
//! sets the `LIGHT_GRID` override, so its walk reads the scene block's `light_step` and leaves
//! empty macrocells one at a time. It reads no camera.

pub use crate::jobs::{ShadowJob, LIGHT_GRID_TEXELS, SHADOW_LIGHTS};
pub use crate::plan::slots::light_dims;
use crate::plan::VolumeInstanceState;
use crate::GpuError;

/// March step of the light grid's shadow rays, in voxels: the frame's step, or half a light-grid
/// texel where that is coarser (finer steps would resolve what the grid cannot hold).
pub fn light_step(step_size: f32, factor: u32) -> f32 {
    step_size.max(0.5 * factor as f32)
}

pub struct LightVolumePass {
    grid: super::GridPass,
}

impl LightVolumePass {
    pub fn new(device: &wgpu::Device, scene_layout: &wgpu::BindGroupLayout) -> Result<Self, GpuError> {
        Ok(Self { grid: super::GridPass::new(device, scene_layout, "light_volume.wgsl", "light volume", &[("LIGHT_GRID", 1.0)])? })
    }

    /// Encodes the light-grid build of every instance of `states` that has a light slot into
    /// `enc`, into `atlas` (`scene_group`'s scene block must already hold this frame's values,
    /// its `light_step` included; `tlas` the volume instance table).
    #[allow(clippy::too_many_arguments)]
    pub fn encode(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        enc: &mut wgpu::CommandEncoder,
        scene_group: &wgpu::BindGroup,
        atlas: &wgpu::Texture,
        states: &[VolumeInstanceState],
        tlas: &[vrt_core::accel::GpuInstance],
    ) {
        for (k, st) in states.iter().enumerate() {
            let Some(slot) = st.shadow_slot else { continue };
            let Some(tlas_slot) = tlas.iter().position(|g| g.index as usize == k) else { continue };
            let [nx, ny, nz] = slot.dims;
            // Four bytes a texel, one texel a thread.
            let pitch_bytes = (nx * 4).div_ceil(256) * 256;
            let job = ShadowJob { dims: slot.dims, instance: k as u32, slot: tlas_slot as u32, pitch_words: pitch_bytes / 4, ..Default::default() };
            let copy = super::GridCopy { texture: atlas, dims: slot.dims, z_offset: slot.z_offset, pitch_bytes };
            self.grid.encode_job(device, queue, enc, scene_group, bytemuck::bytes_of(&job), nx * ny * nz, copy);
        }
    }
}
