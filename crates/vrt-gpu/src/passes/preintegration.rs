//! Pre-integrated transfer functions (`shaders/preint_table.wgsl`, read by
//! `shaders/lib/preintegration.wgsl`): per transfer-function LUT of the scene a
//! [`TABLE_SIZE`]^2 table of the emission and opacity of a march segment of the base step length
//! by its (front, back) LUT coordinate, built on the GPU whenever a LUT or the step changes, and
//! the LUT's prefix integrals ([`prefix_sums`], from the CPU), from which the march takes the
//! exact optical depth of a segment of any length. `@group(0)` is the scene; the pass group is the
//! row-padded output and the job uniform of [`super::GridPass`], copied into one layer of
//! `PreintTables::texture` (Rgba16Float, one layer per LUT).

use crate::jobs::LUT_SIZE;
pub use crate::jobs::{PreintJob, MAX_TABLES, SUBSTEPS, TABLE_SIZE};
pub use crate::plan::luts::prefix_sums;
use crate::GpuError;

pub struct PreintPass {
    grid: super::GridPass,
}

impl PreintPass {
    pub fn new(device: &wgpu::Device, scene_layout: &wgpu::BindGroupLayout) -> Result<Self, GpuError> {
        Ok(Self { grid: super::GridPass::new(device, scene_layout, "preint_table.wgsl", "pre-integration table", &[])? })
    }

    /// Encodes the build of the first `layers` tables into the layers of `tables` for segments
    /// of `base_length` reference lengths (`scene_group` binds the LUTs).
    #[allow(clippy::too_many_arguments)]
    pub fn encode(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        enc: &mut wgpu::CommandEncoder,
        scene_group: &wgpu::BindGroup,
        tables: &wgpu::Texture,
        layers: u32,
        base_length: f32,
    ) {
        let pitch_bytes = TABLE_SIZE * 8;
        for layer in 0..layers {
            let job = PreintJob {
                size: TABLE_SIZE,
                lut_first: layer * LUT_SIZE as u32,
                lut_size: LUT_SIZE as u32,
                substeps: SUBSTEPS,
                base_length,
                pitch_words: pitch_bytes / 4,
                ..Default::default()
            };
            let copy = super::GridCopy { texture: tables, dims: [TABLE_SIZE, TABLE_SIZE, 1], z_offset: layer, pitch_bytes };
            self.grid.encode_job(device, queue, enc, scene_group, bytemuck::bytes_of(&job), TABLE_SIZE * TABLE_SIZE, copy);
        }
    }
}
