//! Empty-space skipping on the GPU: per macrocell of every used volume its texel range (with a
//! one-voxel apron), and per cell of every uploaded volume instance the largest extinction its
//! transfer function gives that range (f32 bits, 0 = empty). The buffers are made here (the
//! ranges of bricked volumes written from the CPU); the renderer dispatches the range jobs of
//! the dense volumes ([`MacrocellGrid::range_jobs`]) and the classification
//! ([`crate::plan::ScenePlan::classify_jobs`]) with [`crate::passes::macrocells`].

use crate::jobs::{MacrocellJob, MACROCELL};
use crate::plan::{AtlasSlot, ScenePlan};
use crate::util::storage_buffer;

pub struct MacrocellGrid {
    pub minmax: wgpu::Buffer,
    /// The `macrocells` part of the packed scene tables ([`super::pack`]), written by the
    /// classification pass.
    pub cells: super::pack::Slot,
}

impl MacrocellGrid {
    /// The buffers of `plan`; `ranges`: per bricked volume its macrocell texel ranges (from
    /// [`crate::plan::AtlasPlan::mc_ranges`]), written here in place of the GPU range pass.
    /// `cells`: the zeroed `macrocells` part (`plan.macrocells.cell_count` words).
    pub fn new(device: &wgpu::Device, queue: &wgpu::Queue, plan: &ScenePlan, ranges: Vec<Option<Vec<[f32; 2]>>>, cells: super::pack::Slot) -> Self {
        let mc = &plan.macrocells;
        let grid = Self { minmax: storage_buffer(device, "macrocell ranges", &vec![[0f32; 2]; mc.minmax_len as usize]), cells };
        for (i, r) in ranges.into_iter().enumerate() {
            if let (Some(r), Some((_, base))) = (r, mc.per_volume[i]) {
                queue.write_buffer(&grid.minmax, base as u64 * 8, bytemuck::cast_slice(&r));
            }
        }
        grid
    }

    /// The range jobs of the dense volumes (the pass reads their atlas; bricked volumes' ranges
    /// came from the CPU), each with its slot.
    pub fn range_jobs(plan: &ScenePlan) -> Vec<(MacrocellJob, AtlasSlot)> {
        let mut jobs = Vec::new();
        for (i, c) in plan.macrocells.per_volume.iter().enumerate() {
            if let (Some((d, base)), Some(slot)) = (c, plan.atlas.slots[i]) {
                if slot.bricks.is_none() {
                    let job = MacrocellJob {
                        dims: slot.dims,
                        atlas_z: slot.z_offset,
                        mc_dims: *d,
                        macrocell_size: MACROCELL,
                        first_minmax: *base,
                        ..Default::default()
                    };
                    jobs.push((job, slot));
                }
            }
        }
        jobs
    }
}
