//! The volume instances on the GPU: their records (`volumes`), LUTs (`luts`: the
//! transfer-function LUTs, then the colour-map LUTs), isosurface levels (`isos`) and clipping
//! half-spaces (`clips`), each written from the plan and rewritten by the changes that touch it.

use super::GpuWrite;
use crate::jobs::LUT_SIZE;
use crate::layout::GpuVolumeInfo;
use crate::plan::luts::{color_lut, instance_lut};
use crate::plan::{Change, ScenePlan};
use crate::util::storage_buffer;

pub struct VolumeInstances {
    pub info_buffer: wgpu::Buffer,
    pub lut_buffer: wgpu::Buffer,
    pub iso_buffer: wgpu::Buffer,
    pub clip_buffer: wgpu::Buffer,
}

impl VolumeInstances {
    /// The buffers of `plan`, the LUT buffer holding `luts` ([`ScenePlan::lut_contents`]).
    pub fn new(device: &wgpu::Device, plan: &ScenePlan, luts: &[[f32; 4]]) -> Self {
        Self {
            info_buffer: storage_buffer(device, "volume info", &plan.infos),
            lut_buffer: storage_buffer(device, "luts", luts),
            iso_buffer: storage_buffer(device, "isosurfaces", &plan.isos),
            clip_buffer: storage_buffer(device, "clipping half-spaces", &plan.clips.half_spaces),
        }
    }

    /// Writes what `change` changed in `plan` (already applied to it); returns the writes.
    pub fn apply(&self, queue: &wgpu::Queue, plan: &ScenePlan, change: &Change) -> Vec<GpuWrite> {
        let uploaded = |k: usize| plan.states[k].slot.is_some();
        match *change {
            Change::Transfer(k) if uploaded(k) => {
                let st = &plan.states[k];
                let lut = instance_lut(&st.transfer, &st.display);
                debug_assert_eq!(lut.len(), LUT_SIZE);
                queue.write_buffer(&self.lut_buffer, st.lut_first as u64 * 16, bytemuck::cast_slice(&lut));
                self.write_info(queue, plan, k);
                vec![GpuWrite::Lut(k), GpuWrite::VolumeInfo(k)]
            }
            Change::Display(k) if uploaded(k) => {
                self.write_info(queue, plan, k);
                vec![GpuWrite::VolumeInfo(k)]
            }
            Change::ColorMap(k) => {
                let st = &plan.states[k];
                let (Some(c), Some(cb)) = (st.color, &st.display.color_by) else { return Vec::new() };
                queue.write_buffer(&self.lut_buffer, c.lut_first as u64 * 16, bytemuck::cast_slice(&color_lut(cb)));
                vec![GpuWrite::ColorByVolume(k)]
            }
            Change::Isosurfaces { .. } => {
                queue.write_buffer(&self.iso_buffer, 0, bytemuck::cast_slice(&plan.isos));
                vec![GpuWrite::Isosurfaces]
            }
            Change::Clips { ref records } => {
                // Fixed layout (room for every plane): the half-spaces, and the records of the
                // instances whose count changed.
                queue.write_buffer(&self.clip_buffer, 0, bytemuck::cast_slice(&plan.clips.half_spaces));
                let mut writes = vec![GpuWrite::Clips];
                for &k in records {
                    self.write_info(queue, plan, k);
                    writes.push(GpuWrite::VolumeInfo(k));
                }
                writes
            }
            _ => Vec::new(),
        }
    }

    /// Rewrites instance `k`'s record from the plan.
    fn write_info(&self, queue: &wgpu::Queue, plan: &ScenePlan, k: usize) {
        queue.write_buffer(&self.info_buffer, (k * std::mem::size_of::<GpuVolumeInfo>()) as u64, bytemuck::bytes_of(&plan.infos[k]));
    }

    pub fn buffers(&self) -> [&wgpu::Buffer; 4] {
        [&self.info_buffer, &self.lut_buffer, &self.iso_buffer, &self.clip_buffer]
    }
}
