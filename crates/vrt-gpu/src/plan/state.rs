//! One volume instance as planned: the CPU state from which its GPU record
//! ([`GpuVolumeInfo`]) and its classification job are derived, and the scene features that
//! select the primary pipeline.

use glam::{Mat4, Vec3};
use vrt_core::precision::Texels;
use vrt_core::{ColorByVolume, TransferFunction, Volume, VolumeDisplay};

use super::atlas::AtlasPlan;
use super::luts::lut_mapping;
use super::slots::{dense_index, pool_index, AoSlot, AtlasSlot, ShadowSlot};
use crate::jobs::{MacrocellJob, LUT_SIZE, MACROCELL};
use crate::layout::{GpuIsoLevel, GpuVolumeInfo, ATLAS_BRICKED, ATLAS_F32, ATLAS_SLOT_EXACT, ATLAS_WIDE, NONE};

/// What one volume instance is on the GPU: the CPU values its [`GpuVolumeInfo`] is derived from.
#[derive(Clone, Debug)]
pub struct VolumeInstanceState {
    /// Index into `Scene::volumes`.
    pub volume: usize,
    /// The volume's atlas slot; `None` when the volume is not uploaded (no visible instance).
    pub slot: Option<AtlasSlot>,
    pub transfer: TransferFunction,
    pub display: VolumeDisplay,
    /// First entry of its LUT in the LUT buffer.
    pub lut_first: u32,
    /// First entry of its albedo LUT (after every other LUT), `NONE` when no point of its
    /// transfer function gives an albedo. Shared with the instances that share `lut_first`.
    pub albedo_first: u32,
    /// First cell of its classification in the macrocell buffer, and the grid's dims.
    pub first_macrocell: u32,
    pub mc_dims: [u32; 3],
    /// World length of the shortest voxel edge (the unit of `RenderSettings::step_size`).
    pub reference_length: f32,
    /// Its precomputed AO, when the scene was prepared with AO on.
    pub ao_slot: Option<AoSlot>,
    /// Its light grid, when it was prepared with self-shadowing on (`VolumeDisplay::shadows`).
    pub shadow_slot: Option<ShadowSlot>,
    pub iso_first: u32,
    pub iso_count: u32,
    pub clip_first: u32,
    pub clip_count: u32,
    /// Colour by a second volume: set when the display has `color_by` and both volumes are
    /// uploaded (the map and range come from `display.color_by`).
    pub color: Option<ColorState>,
    /// Its LUT and macrocell classification are shared with other instances of the same volume,
    /// transfer function and levels (only when one LUT each would not fit the adapter's
    /// storage-buffer binding: thousands of instances). Editing them then prepares the scene again.
    pub shared: bool,
}

/// Where the colouring volume of an instance is (see [`vrt_core::ColorByVolume`]).
#[derive(Clone, Copy, Debug)]
pub struct ColorState {
    /// The colouring volume's atlas slot.
    pub slot: AtlasSlot,
    /// This instance's unit space to the colouring volume's unit space (both placed by their
    /// grid placement under the instance's transform, which cancels).
    pub unit_map: Mat4,
    /// The range used when `ColorByVolume::range` is `None` (the colouring volume's min..max).
    pub default_range: [f32; 2],
    /// First entry of its colour-map LUT in the LUT buffer.
    pub lut_first: u32,
}

impl ColorState {
    /// Colouring instance unit space by volume `c` (index `cb.volume` of the scene) for an
    /// instance of volume `own`.
    pub fn new(own: &Volume, c: &Volume, slot: AtlasSlot, cb: &ColorByVolume) -> Self {
        let unit_map = c.unit_to_world().inverse() * own.unit_to_world();
        Self { slot, unit_map, default_range: ColorByVolume { range: None, ..*cb }.effective_range(&c.stats), lut_first: 0 }
    }
}

impl VolumeInstanceState {
    /// The state of instance `vi` in `slot` (`None`: its volume is not uploaded), before its
    /// LUT, cells and slots are allotted.
    pub fn new(vi: &vrt_core::VolumeInstance, slot: Option<AtlasSlot>, reference_length: f32) -> Self {
        Self {
            volume: vi.volume,
            slot,
            transfer: vi.transfer.clone(),
            display: vi.display.clone(),
            lut_first: 0,
            albedo_first: NONE,
            first_macrocell: 0,
            mc_dims: [0; 3],
            reference_length,
            ao_slot: None,
            shadow_slot: None,
            iso_first: 0,
            iso_count: 0,
            clip_first: 0,
            clip_count: 0,
            color: None,
            shared: false,
        }
    }

    /// The GPU record of instance `k`, derived from this state (all zero when not uploaded).
    pub fn gpu_info(&self, k: usize, atlas: &AtlasPlan, ao_size: [u32; 3], shadow_size: [u32; 3]) -> GpuVolumeInfo {
        let Some(slot) = self.slot else { return GpuVolumeInfo::default() };
        let a = Vec3::from(atlas.size_of(&slot).map(|x| x as f32));
        let n = Vec3::from(slot.dims.map(|x| x as f32));
        let off = Vec3::new(0.0, 0.0, slot.z_offset as f32);
        let (lut_scale, lut_offset) = lut_mapping(&slot, &self.transfer);
        let mut info = GpuVolumeInfo {
            atlas_offset: (off / a).into(),
            lut_first: self.lut_first,
            atlas_scale: (n / a).into(),
            lut_scale,
            clamp_lo: ((off + Vec3::splat(0.5)) / a).into(),
            lut_offset,
            clamp_hi: ((off + n - Vec3::splat(0.5)) / a).into(),
            inv_reference_length: 1.0 / self.reference_length,
            dims: slot.dims,
            first_macrocell: self.first_macrocell,
            mc_dims: self.mc_dims,
            ao_slot: NONE,
            reference_length: self.reference_length,
            iso_first: self.iso_first,
            iso_count: self.iso_count,
            dvr: u32::from(self.display.dvr),
            lit: u32::from(self.display.lit),
            clip_first: self.clip_first,
            clip_count: self.clip_count,
            shadow_slot: NONE,
            atlas16: match slot.texels {
                Texels::Byte => 0,
                Texels::Half => ATLAS_WIDE,
                Texels::Float => ATLAS_WIDE | ATLAS_F32,
            },
            sigma_max: super::luts::instance_lut(&self.transfer, &self.display).iter().fold(0.0f32, |m, c| m.max(c[3])),
            // Sentinels for "the frame's default" (path_trace.wgsl reads them so).
            pt_albedo: self.display.albedo.unwrap_or(-1.0),
            pt_g: self.display.anisotropy.unwrap_or(2.0),
            pt_albedo_first: self.albedo_first,
            ..Default::default()
        };
        if let Some(b) = slot.bricks {
            let pool = atlas.pool_layouts[pool_index(slot.texels)];
            info.atlas16 |= ATLAS_BRICKED;
            if atlas.streams.get(self.volume).is_some_and(Option::is_some) {
                // Streamed: its bricks move between slots; filtered in the shader, a brick's
                // samples are the same bits in any slot (shaders/lib/volume_functions.wgsl).
                info.atlas16 |= ATLAS_SLOT_EXACT;
            }
            info.brick_dims = b.dims;
            info.page_first = b.page_first;
            info.brick_size = b.brick;
            info.pool_inv_size = pool.size().map(|x| 1.0 / x as f32);
            info.pool_grid_x = pool.grid[0];
            info.pool_grid_y = pool.grid[1];
        }
        if let (Some(sh), true) = (self.shadow_slot, self.display.shadows) {
            let b = Vec3::from(shadow_size.map(|x| x as f32));
            let d = Vec3::from(sh.dims.map(|x| x as f32));
            let off = Vec3::new(0.0, 0.0, sh.z_offset as f32);
            info.shadow_offset = (off / b).into();
            info.shadow_scale = (d / b).into();
            info.shadow_lo = ((off + Vec3::splat(0.5)) / b).into();
            info.shadow_hi = ((off + d - Vec3::splat(0.5)) / b).into();
            info.shadow_slot = k as u32;
        }
        if let Some(ao) = self.ao_slot {
            let b = Vec3::from(ao_size.map(|x| x as f32));
            let d = Vec3::from(ao.dims.map(|x| x as f32));
            let off = Vec3::new(0.0, 0.0, ao.z_offset as f32);
            info.ao_offset = (off / b).into();
            info.ao_scale = (d / b).into();
            info.ao_lo = ((off + Vec3::splat(0.5)) / b).into();
            info.ao_hi = ((off + d - Vec3::splat(0.5)) / b).into();
            info.ao_slot = k as u32;
        }
        if let (Some(c), Some(cb)) = (self.color, &self.display.color_by) {
            let [lo, hi] = cb.range.unwrap_or(c.default_range);
            let m = c.unit_map;
            let cn = Vec3::from(c.slot.dims.map(|x| x as f32));
            let coff = Vec3::new(0.0, 0.0, c.slot.z_offset as f32);
            let a = Vec3::from(atlas.size_of(&c.slot).map(|x| x as f32));
            info.color_on = 1;
            info.color_atlas16 = dense_index(c.slot.texels) as u32;
            info.color_ux = m.x_axis.truncate().into();
            info.color_uy = m.y_axis.truncate().into();
            info.color_uz = m.z_axis.truncate().into();
            info.color_u0 = m.w_axis.truncate().into();
            info.color_lut_first = c.lut_first;
            info.color_lut_scale = c.slot.value_range / (hi - lo);
            info.color_lut_offset = (c.slot.value_min - lo) / (hi - lo);
            info.color_atlas_offset = (coff / a).into();
            info.color_atlas_scale = (cn / a).into();
            info.color_clamp_lo = ((coff + Vec3::splat(0.5)) / a).into();
            info.color_clamp_hi = ((coff + cn - Vec3::splat(0.5)) / a).into();
        }
        info
    }

    /// Self-shadowed: asked for and given a light grid.
    pub fn self_shadowed(&self) -> bool {
        self.display.shadows && self.shadow_slot.is_some()
    }

    /// Its classification job (`None` when not uploaded); `minmax_base` is its volume's first
    /// range in the macrocell grid.
    pub fn classify_job(&self, minmax_base: u32, isos: &[GpuIsoLevel]) -> Option<MacrocellJob> {
        let slot = self.slot?;
        let (lut_scale, lut_offset) = lut_mapping(&slot, &self.transfer);
        let (iso_levels, iso_count) = job_levels(isos, self.iso_first, self.iso_count);
        Some(MacrocellJob {
            dims: slot.dims,
            atlas_z: 0,
            mc_dims: self.mc_dims,
            first_cell: self.first_macrocell,
            lut_scale,
            lut_offset,
            lut_first: self.lut_first,
            lut_size: LUT_SIZE as u32,
            macrocell_size: MACROCELL,
            first_minmax: minmax_base,
            iso_count,
            pad: 0,
            iso_levels,
        })
    }
}

/// An instance's levels (texel units) as the macrocell job carries them (at most 8), and their count.
pub fn job_levels(levels: &[GpuIsoLevel], first: u32, count: u32) -> ([[f32; 4]; 2], u32) {
    let mut out = [[0.0; 4]; 2];
    let n = (count as usize).min(8);
    for (k, l) in levels.iter().skip(first as usize).take(n).enumerate() {
        out[k / 4][k % 4] = l.texel;
    }
    (out, n as u32)
}

/// What the volume instances of a prepared scene use, which selects the primary pipeline's
/// specialisation; derived at prepare and after an update, not every frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SceneFeatures {
    /// Isosurfaces, lit DVR, self-shadowing or colour by a second volume.
    pub iso: bool,
    pub iso_levels: bool,
    pub self_shadows: bool,
    /// Some uploaded volume is bricked.
    pub bricks: bool,
}

impl SceneFeatures {
    pub fn of(states: &[VolumeInstanceState]) -> Self {
        let up = || states.iter().filter(|s| s.slot.is_some());
        Self {
            iso: up().any(|s| s.iso_count > 0 || s.display.lit || s.self_shadowed() || s.color.is_some()),
            iso_levels: up().any(|s| s.iso_count > 0),
            self_shadows: up().any(|s| s.self_shadowed()),
            bricks: up().any(|s| s.slot.is_some_and(|b| b.bricks.is_some())),
        }
    }
}
