//! Precomputed volume AO (`shaders/ao_volume.wgsl`): per volume instance, the Hernell occlusion
//! on a grid of the volume's resolution (halved on each axis above 2^24 voxels: AO is smooth),
//! written as 8-bit into a row-padded buffer and copied into the AO atlas. `@group(0)` is the scene.

pub use crate::jobs::AoJob;
use crate::plan::VolumeInstanceState;
use crate::GpuError;

pub struct AoVolumePass {
    grid: super::GridPass,
}

impl AoVolumePass {
    pub fn new(device: &wgpu::Device, scene_layout: &wgpu::BindGroupLayout) -> Result<Self, GpuError> {
        Ok(Self { grid: super::GridPass::new(device, scene_layout, "ao_volume.wgsl", "ao volume", &[])? })
    }

    /// Encodes the AO build of every instance of `states` that has an AO slot into `enc`, into
    /// `atlas` (`scene_group`'s scene block must already hold the AO parameters; the AO pass
    /// reads no camera).
    pub fn encode(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        enc: &mut wgpu::CommandEncoder,
        scene_group: &wgpu::BindGroup,
        atlas: &wgpu::Texture,
        states: &[VolumeInstanceState],
    ) {
        for (k, st) in states.iter().enumerate() {
            let Some(slot) = st.ao_slot else { continue };
            let [nx, ny, nz] = slot.dims;
            // One byte a texel, four texels a thread.
            let pitch_bytes = nx.div_ceil(256) * 256;
            let job = AoJob { dims: slot.dims, instance: k as u32, pitch_words: pitch_bytes / 4, ..Default::default() };
            let copy = super::GridCopy { texture: atlas, dims: slot.dims, z_offset: slot.z_offset, pitch_bytes };
            self.grid.encode_job(device, queue, enc, scene_group, bytemuck::bytes_of(&job), nx.div_ceil(4) * ny * nz, copy);
        }
    }
}
