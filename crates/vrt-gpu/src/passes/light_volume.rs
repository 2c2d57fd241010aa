//! Volume self-shadowing, precomputed (`shaders/light_volume.wgsl`): per volume instance with
//! `VolumeDisplay::shadows`, the transmittance from each texel of a light grid towards each of the
//! first four lights, through every volume (this one included) and, with shadows on, the
//! surfaces. The grid has the volume's resolution up to 2^21 texels (128^3) and is halved per
//! axis until it fits (light is smooth at that scale); its shadow rays march at
//! [`light_step`] voxels. Written as four 8-bit channels into a row-padded buffer and copied into
//! the light atlas (`Rgba8Unorm`). `@group(0)` is the scene with the light pass's own frame
//! uniform (the step).

use crate::scene_gpu::PreparedScene;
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
    grid: super::GridPass,
}

impl LightVolumePass {
    pub fn new(device: &wgpu::Device, scene_layout: &wgpu::BindGroupLayout) -> Result<Self, GpuError> {
        Ok(Self { grid: super::GridPass::new(device, scene_layout, "light_volume.wgsl", "light volume")? })
    }

    /// Encodes the light-grid build of every instance that has a light slot into `enc` (the light
    /// frame uniform, `scene.shadow.frame_buffer`, must already hold this frame's values with the
    /// light step).
    pub fn encode(&self, device: &wgpu::Device, queue: &wgpu::Queue, enc: &mut wgpu::CommandEncoder, scene: &PreparedScene) {
        for (k, st) in scene.volumes.states.iter().enumerate() {
            let Some(slot) = st.shadow_slot else { continue };
            let Some(tlas_slot) = scene.accel.volume_instances.iter().position(|g| g.index as usize == k) else { continue };
            let [nx, ny, nz] = slot.dims;
            // Four bytes a texel, one texel a thread.
            let pitch_bytes = (nx * 4).div_ceil(256) * 256;
            let job = ShadowJob { dims: slot.dims, instance: k as u32, slot: tlas_slot as u32, pitch_words: pitch_bytes / 4, ..Default::default() };
            let copy = super::GridCopy { texture: &scene.shadow.texture, dims: slot.dims, z_offset: slot.z_offset, pitch_bytes };
            self.grid.encode_job(device, queue, enc, &scene.shadow.bind_group, bytemuck::bytes_of(&job), nx * ny * nz, copy);
        }
    }
}
