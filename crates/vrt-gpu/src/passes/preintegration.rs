//! Pre-integrated transfer functions (`shaders/preint_table.wgsl`, read by
//! `shaders/lib/preintegration.wgsl`): per transfer-function LUT of the scene a
//! [`TABLE_SIZE`]^2 table of the emission and opacity of a march segment of the base step length
//! by its (front, back) LUT coordinate, built on the GPU whenever a LUT or the step changes, and
//! the LUT's prefix integrals ([`prefix_sums`], from the CPU), from which the march takes the
//! exact optical depth of a segment of any length. `@group(0)` is the scene; the pass group is the
//! row-padded output and the job uniform of [`super::GridPass`], copied into one layer of
//! `PreintTables::texture` (Rgba16Float, one layer per LUT).

use crate::scene_gpu::{PreparedScene, LUT_SIZE};
use crate::GpuError;

/// Texels per side of a table (`PREINT_TABLE_SIZE` in the shaders): one
/// texel per 4 of the 1024 LUT entries. It bounds only the colour's resolution (the opacity
/// comes from the prefix sums at the LUT's own resolution); 512 KiB a table.
pub const TABLE_SIZE: u32 = 256;
/// Pieces each table entry's segment is integrated in (exact optical depth per piece).
pub const SUBSTEPS: u32 = 64;
/// Most tables (LUTs) a scene holds (64 MiB); above it, or above the adapter's array-layer
/// limit, pre-integration is unavailable and the march keeps the midpoint rule.
pub const MAX_TABLES: u32 = 128;

vrt_core::gpu_struct! {
    /// One table build: the LUT at `lut_first`.
    pub struct PreintJob as "PreintJob" {
        /// Table texels per side.
        pub size: u32,
        /// First entry of the LUT in `luts` (and `preint_sums`).
        pub lut_first: u32,
        /// Entries per LUT.
        pub lut_size: u32,
        /// Pieces per segment.
        pub substeps: u32,
        /// The segment length in reference lengths (the frame's step size).
        pub base_length: f32,
        /// Row pitch of `table_out` in u32 words.
        pub pitch_words: u32,
        pub pad0: u32,
        pub pad1: u32,
    }
}

/// The prefix integrals of a LUT of (rgb, sigma_ref), one per entry, in f64 then rounded:
/// entry i holds (integral of rgb * sigma_ref, integral of sigma_ref) over LUT coordinates
/// [0, i] (in entries), exact for the piecewise-linear colour and extinction the march
/// interpolates (`preint_prefix` and `emission_prefix` in WGSL complete them inside an entry).
pub fn prefix_sums(lut: &[[f32; 4]]) -> Vec<[f32; 4]> {
    let mut out = Vec::with_capacity(lut.len());
    let (mut p, mut s) = ([0f64; 3], 0f64);
    for i in 0..lut.len() {
        out.push([p[0] as f32, p[1] as f32, p[2] as f32, s as f32]);
        let Some(e1) = lut.get(i + 1) else { break };
        let e0 = lut[i];
        let (s0, ds) = (e0[3] as f64, e1[3] as f64 - e0[3] as f64);
        s += s0 + 0.5 * ds;
        for k in 0..3 {
            let (c0, dc) = (e0[k] as f64, e1[k] as f64 - e0[k] as f64);
            p[k] += c0 * s0 + 0.5 * (c0 * ds + dc * s0) + dc * ds / 3.0;
        }
    }
    out
}

pub struct PreintPass {
    grid: super::GridPass,
}

impl PreintPass {
    pub fn new(device: &wgpu::Device, scene_layout: &wgpu::BindGroupLayout) -> Result<Self, GpuError> {
        Ok(Self { grid: super::GridPass::new(device, scene_layout, "preint_table.wgsl", "pre-integration table")? })
    }

    /// Encodes the build of every table of the scene for segments of `base_length` reference
    /// lengths (the scene must hold its tables: [`PreparedScene::preint_ready`]).
    pub fn encode(&self, device: &wgpu::Device, queue: &wgpu::Queue, enc: &mut wgpu::CommandEncoder, scene: &PreparedScene, base_length: f32) {
        let pitch_bytes = TABLE_SIZE * 8;
        for layer in 0..scene.preint.layers {
            let job = PreintJob {
                size: TABLE_SIZE,
                lut_first: layer * LUT_SIZE as u32,
                lut_size: LUT_SIZE as u32,
                substeps: SUBSTEPS,
                base_length,
                pitch_words: pitch_bytes / 4,
                ..Default::default()
            };
            let copy = super::GridCopy { texture: &scene.preint.texture, dims: [TABLE_SIZE, TABLE_SIZE, 1], z_offset: layer, pitch_bytes };
            self.grid.encode_job(device, queue, enc, &scene.bind_group, bytemuck::bytes_of(&job), TABLE_SIZE * TABLE_SIZE, copy);
        }
    }
}
