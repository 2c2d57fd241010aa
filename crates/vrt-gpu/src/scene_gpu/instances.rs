//! The volume instances on the GPU: their records (`volumes`), LUTs (`luts`: the
//! transfer-function LUTs, then the colour-map LUTs, the planes' LUTs and the path tracer's
//! albedo LUTs), isosurface levels (`isos`) and clipping
//! half-spaces (`clips`), each written from the plan and rewritten by the changes that touch it.

use super::pack::{Part, ScenePack, Slot};
use super::GpuWrite;
use crate::jobs::LUT_SIZE;
use crate::layout::GpuVolumeInfo;
use crate::plan::luts::{albedo_lut_entries, color_lut, instance_lut};
use crate::plan::{Change, ScenePlan};

/// Each table's part of the packed scene buffers ([`super::pack`]).
pub struct VolumeInstances {
    pub info_buffer: Slot,
    pub lut_buffer: Slot,
    pub iso_buffer: Slot,
    pub clip_buffer: Slot,
}

/// The element counts of the volume-instance tables (for [`super::pack::PackLayout`]).
pub fn part_counts(plan: &ScenePlan, luts: &[[f32; 4]]) -> Vec<(Part, usize)> {
    vec![(Part::Volumes, plan.infos.len()), (Part::Luts, luts.len()), (Part::Isos, plan.isos.len()), (Part::Clips, plan.clips.half_spaces.len())]
}

impl VolumeInstances {
    /// The tables of `plan` written into `pack`, the LUTs holding `luts` ([`ScenePlan::lut_contents`]).
    pub fn new(queue: &wgpu::Queue, plan: &ScenePlan, luts: &[[f32; 4]], pack: &ScenePack) -> Self {
        let put = |part: Part, bytes: &[u8]| {
            let slot = pack.slot(part);
            slot.write(queue, 0, bytes);
            slot
        };
        use bytemuck::cast_slice as b;
        Self {
            info_buffer: put(Part::Volumes, b(&plan.infos)),
            lut_buffer: put(Part::Luts, b(luts)),
            iso_buffer: put(Part::Isos, b(&plan.isos)),
            clip_buffer: put(Part::Clips, b(&plan.clips.half_spaces)),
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
                self.lut_buffer.write(queue, st.lut_first as u64 * 16, bytemuck::cast_slice(&lut));
                // Its albedo LUT (there is one exactly when the function gives albedos: gaining
                // or losing them prepares the scene again, `SceneSnapshot`).
                if let Some(albedo) = albedo_lut_entries(&st.transfer) {
                    self.lut_buffer.write(queue, st.albedo_first as u64 * 16, bytemuck::cast_slice(&albedo));
                }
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
                self.lut_buffer.write(queue, c.lut_first as u64 * 16, bytemuck::cast_slice(&color_lut(cb)));
                vec![GpuWrite::ColorByVolume(k)]
            }
            Change::Isosurfaces { .. } => {
                self.iso_buffer.write(queue, 0, bytemuck::cast_slice(&plan.isos));
                vec![GpuWrite::Isosurfaces]
            }
            Change::Clips { ref records } => {
                // Fixed layout (room for every plane): the half-spaces, and the records of the
                // instances whose count changed.
                self.clip_buffer.write(queue, 0, bytemuck::cast_slice(&plan.clips.half_spaces));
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
        self.info_buffer.write(queue, (k * std::mem::size_of::<GpuVolumeInfo>()) as u64, bytemuck::bytes_of(&plan.infos[k]));
    }
}
