//! The scene plan: everything [`crate::PreparedScene::new`] decides before it creates a buffer,
//! computed on the CPU with no wgpu type, so that it is unit-tested without a GPU
//! (`plan/tests.rs`):
//!
//! * [`AtlasPlan`]: which volume is dense or bricked, where, and what it costs;
//! * per volume instance its [`VolumeInstanceState`]: its LUT and macrocell cells (shared by a
//!   [`LutKey`] when one each would not fit), AO and light-grid slots, isosurface levels and
//!   clipping half-spaces, and the [`GpuVolumeInfo`] derived from it;
//! * the materials, lights and pre-integration tables;
//! * every size and limit check, with its error.
//!
//! [`ScenePlan::diff`] compares the plan with an edited scene and yields typed [`Change`]s;
//! [`ScenePlan::apply`] brings the CPU state in line, after which each GPU resource applies the
//! same change to its buffers.

pub mod atlas;
pub mod clip;
pub mod diff;
pub mod iso;
pub mod luts;
pub mod planes;
pub mod slots;
pub mod snapshot;
pub mod state;
pub mod surfaces;
#[cfg(test)]
mod tests;

use std::collections::HashMap;

use vrt_core::accel::SceneAccel;
use vrt_core::{Scene, COLOR_LUT_SIZE};

pub use atlas::AtlasPlan;
pub use diff::Change;
pub use luts::LutKey;
pub use slots::{AoSlot, AtlasSlot, BrickRef, ShadowSlot, Stack};
pub use snapshot::SceneSnapshot;
pub use state::{ColorState, SceneFeatures, VolumeInstanceState};
pub use surfaces::SurfacePlan;

use crate::bricks::StorageOptions;
use crate::error::GpuError;
use crate::jobs::{LUT_SIZE, MACROCELL, MAX_TABLES, TABLE_SIZE};
use crate::layout::{GpuIsoLevel, GpuLight, GpuMaterial, GpuVolumeInfo};
use crate::util::npot;
use luts::{albedo_lut_entries, color_lut, instance_lut, light_gpu, material_gpu, reference_length};

/// What the plan needs to know of the GPU (read from a device by
/// [`crate::scene_gpu::device_limits`]; [`Limits::default`] is WebGPU's defaults).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Limits {
    pub max_texture_3d: u32,
    pub max_texture_2d: u32,
    pub max_texture_array_layers: u32,
    pub max_storage_buffer_binding_size: u64,
    pub max_buffer_size: u64,
    /// 32-bit float textures can be filtered (precision f32 possible).
    pub float32_filterable: bool,
    /// Texture sizes are kept off the powers of two ([`crate::util::npot_textures`]).
    pub npot_textures: bool,
}

impl Default for Limits {
    fn default() -> Self {
        Self {
            max_texture_3d: 2048,
            max_texture_2d: 8192,
            max_texture_array_layers: 256,
            max_storage_buffer_binding_size: 128 << 20,
            max_buffer_size: 256 << 20,
            float32_filterable: false,
            npot_textures: false,
        }
    }
}

impl Limits {
    /// Each named buffer (what, bytes, hint) against the storage-buffer binding limit.
    pub fn check_buffer_sizes(&self, buffers: &[(&str, u64, &str)]) -> Result<(), GpuError> {
        let max = self.max_storage_buffer_binding_size.min(self.max_buffer_size);
        for &(what, bytes, hint) in buffers {
            if bytes > max {
                return Err(GpuError::Limits(format!(
                    "the {what} need a storage buffer of {} ({bytes} bytes) but this GPU binds at most {} ({max} bytes) per storage buffer; {hint}",
                    vrt_core::io::human_bytes(bytes),
                    vrt_core::io::human_bytes(max)
                )));
            }
        }
        Ok(())
    }
}

/// Slots stacked in one 3D texture (the AO atlas, the light atlas): the stack as placed and the
/// texture's size (off the powers of two where [`Limits::npot_textures`] asks).
#[derive(Clone, Copy, Debug)]
pub struct GridAtlas {
    pub stack: [u32; 3],
    pub size: [u32; 3],
}

/// Per volume with an atlas slot: its macrocell grid dims and first range; the buffers' lengths.
#[derive(Clone, Debug, Default)]
pub struct MacrocellPlan {
    pub per_volume: Vec<Option<([u32; 3], u32)>>,
    /// Entries of the range buffer (all volumes) and of the classification buffer (all LUTs).
    pub minmax_len: u32,
    pub cell_count: u32,
}

/// The pre-integration tables as planned.
#[derive(Clone, Debug, Default)]
pub struct PreintPlan {
    /// Tables held (0: not allocated).
    pub layers: u32,
    /// Why the tables are not there although the scene asked for them.
    pub unavailable: Option<String>,
}

/// Everything a prepared scene holds, decided on the CPU.
#[derive(Clone, Debug)]
pub struct ScenePlan {
    pub atlas: AtlasPlan,
    pub states: Vec<VolumeInstanceState>,
    /// The GPU records, derived from `states`.
    pub infos: Vec<GpuVolumeInfo>,
    pub macrocells: MacrocellPlan,
    /// Entries of the LUT buffer: the transfer-function LUTs (`tf_lut_blocks` of them), then the
    /// colour-map LUTs, the planes' LUTs, the path tracer's albedo LUTs.
    pub lut_len: u32,
    pub tf_lut_blocks: u32,
    /// The planes' colour-map LUTs, at the end of the LUT buffer (`planes`).
    pub plane_luts: Vec<[f32; 4]>,
    pub ao: GridAtlas,
    pub shadow: GridAtlas,
    pub isos: Vec<GpuIsoLevel>,
    /// The `clips` buffer's contents and the scene block's counts.
    pub clips: clip::ClipData,
    /// The scene-wide clipping planes, as last applied.
    pub scene_clip_planes: Vec<vrt_core::SceneClipPlane>,
    pub surfaces: SurfacePlan,
    /// The surfaces' materials, then one per isosurface (never empty).
    pub materials: Vec<GpuMaterial>,
    pub lights: Vec<GpuLight>,
    /// Lights the light buffer holds room for.
    pub light_capacity: usize,
    pub preint: PreintPlan,
    /// The structure it was planned from.
    pub snapshot: SceneSnapshot,
    pub storage: StorageOptions,
    /// Planned with AO on (AO slots were allotted).
    pub ao_prepared: bool,
    pub features: SceneFeatures,
    /// Each molecule's frame when it was uploaded (`Molecule::frame`; see `Change::MoleculeFrames`).
    pub molecule_frames: Vec<usize>,
}

impl ScenePlan {
    /// Validates `scene`, builds its BVHs and plans it (see [`ScenePlan::with_accel`]).
    pub fn new(scene: &Scene, limits: &Limits, storage: &StorageOptions) -> Result<Self, GpuError> {
        scene.validate()?;
        let accel = SceneAccel::build(scene)?;
        Self::with_accel(scene, &accel, limits, storage)
    }

    /// Plans a validated `scene` whose BVHs are `accel`.
    pub fn with_accel(scene: &Scene, accel: &SceneAccel, limits: &Limits, storage: &StorageOptions) -> Result<Self, GpuError> {
        let mut surfaces = SurfacePlan::new(scene, accel)?;
        surfaces.check_sizes(limits, accel)?;
        let atlas = AtlasPlan::for_scene(scene, limits, storage)?;
        // Per-volume macrocell grids (texel ranges computed on the GPU, or from the CPU for
        // bricked volumes).
        let mut macrocells = MacrocellPlan { per_volume: vec![None; scene.volumes.len()], ..Default::default() };
        for i in 0..scene.volumes.len() {
            if let Some(slot) = atlas.slots[i] {
                // The slot's dims: level 0's for a volume streamed from its file's levels.
                let d = slot.dims.map(|n| n.div_ceil(MACROCELL));
                macrocells.per_volume[i] = Some((d, macrocells.minmax_len));
                macrocells.minmax_len += d[0] * d[1] * d[2];
            }
        }
        let (mut states, lut_blocks) = instance_states(scene, &atlas, limits, &mut macrocells);
        let (mut lut_len, tf_lut_blocks) = (lut_blocks * LUT_SIZE as u32, lut_blocks);
        // Colour-map LUTs after every transfer-function LUT.
        for (st, vi) in states.iter_mut().zip(&scene.volume_instances) {
            if let (Some(_), Some(cb)) = (st.slot, &vi.display.color_by) {
                if let Some(cslot) = atlas.slots[cb.volume] {
                    let mut c = ColorState::new(&scene.volumes[vi.volume], &scene.volumes[cb.volume], cslot, cb);
                    c.lut_first = lut_len;
                    lut_len += COLOR_LUT_SIZE as u32;
                    st.color = Some(c);
                }
            }
        }
        // The planes' colour-map LUTs last (their materials carry the offsets).
        let plane_materials = std::mem::take(&mut surfaces.plane_materials);
        let plane_luts = planes::plane_luts(scene, &states, &plane_materials, &mut surfaces.materials, lut_len);
        surfaces.plane_materials = plane_materials;
        lut_len += plane_luts.len() as u32;
        // The path tracer's albedo LUTs of the transfer functions whose points give albedos, at
        // the very end (nothing before moves: scenes without them keep their buffer as it was).
        let mut albedo_of: HashMap<u32, u32> = HashMap::new();
        for st in states.iter_mut().filter(|st| st.slot.is_some() && st.transfer.has_albedo()) {
            st.albedo_first = *albedo_of.entry(st.lut_first).or_insert_with(|| {
                lut_len += LUT_SIZE as u32;
                lut_len - LUT_SIZE as u32
            });
        }
        let (ao, shadow) = grid_atlases(&mut states, scene, limits)?;
        let mut materials = surfaces.materials.clone();
        let isos = iso::levels(&mut states, &mut materials, material_gpu);
        if materials.is_empty() {
            materials.push(material_gpu(&Default::default()));
        }
        let clips = clip::half_spaces(scene, &mut states);
        let infos: Vec<GpuVolumeInfo> = states.iter().enumerate().map(|(k, st)| st.gpu_info(k, &atlas, ao.size, shadow.size)).collect();
        let lights: Vec<GpuLight> = scene.lights.iter().map(light_gpu).collect();
        let plan = Self {
            preint: preint_plan(limits, scene.settings.preintegrate, tf_lut_blocks),
            snapshot: SceneSnapshot::of(scene),
            storage: *storage,
            ao_prepared: scene.settings.ao.enabled,
            features: SceneFeatures::of(&states),
            molecule_frames: scene.molecules.iter().map(|m| m.frame).collect(),
            scene_clip_planes: scene.clip_planes.clone(),
            light_capacity: lights.len(),
            atlas,
            states,
            infos,
            macrocells,
            lut_len,
            tf_lut_blocks,
            plane_luts,
            ao,
            shadow,
            isos,
            clips,
            surfaces,
            materials,
            lights,
        };
        plan.check_volume_buffers(limits, accel)?;
        Ok(plan)
    }

    /// The LUT buffer's contents: each transfer-function LUT once (shared ones at their first
    /// instance), in `lut_first` order, then the colour-map LUTs, the planes' LUTs and the
    /// albedo LUTs (each once, in `albedo_first` order).
    pub fn lut_contents(&self) -> Vec<[f32; 4]> {
        let mut luts: Vec<[f32; 4]> = Vec::with_capacity(self.lut_len as usize);
        for st in self.states.iter().filter(|s| s.slot.is_some()) {
            if st.lut_first as usize == luts.len() {
                luts.extend(instance_lut(&st.transfer, &st.display));
            }
        }
        for st in &self.states {
            if let (Some(_), Some(cb)) = (st.color, &st.display.color_by) {
                luts.extend(color_lut(cb));
            }
        }
        luts.extend_from_slice(&self.plane_luts);
        for st in self.states.iter().filter(|s| s.slot.is_some()) {
            if st.albedo_first as usize == luts.len() {
                luts.extend(albedo_lut_entries(&st.transfer).expect("an albedo LUT was allotted"));
            }
        }
        luts
    }

    fn check_volume_buffers(&self, limits: &Limits, accel: &SceneAccel) -> Result<(), GpuError> {
        use std::mem::size_of;
        limits.check_buffer_sizes(&[
            ("volume instances", (accel.volume_instances.len() * size_of::<vrt_core::accel::GpuInstance>()) as u64, "use fewer volume instances"),
            ("materials", (self.materials.len() * size_of::<GpuMaterial>()) as u64, "use fewer materials"),
            ("volume info", (self.infos.len() * size_of::<GpuVolumeInfo>()) as u64, "use fewer volume instances"),
            ("transfer-function LUTs", self.lut_len as u64 * 16, "use fewer volume instances or fewer distinct transfer functions (each holds a 16 KiB LUT; instances of one volume with the same transfer function share theirs when one each does not fit)"),
            ("macrocells", (self.macrocells.cell_count as u64) * 4, "use fewer or smaller volume instances"),
            ("macrocell ranges", (self.macrocells.minmax_len as u64) * 8, "use fewer or smaller volumes"),
            ("clipping half-spaces", (self.clips.half_spaces.len() * 16) as u64, "use fewer volume instances"),
        ])
    }

    /// The GPU record of instance `k`, derived from its state.
    pub fn gpu_info(&self, k: usize) -> GpuVolumeInfo {
        self.states[k].gpu_info(k, &self.atlas, self.ao.size, self.shadow.size)
    }

    /// Whether the plan was made with pre-integration on (it holds its tables, or they did not
    /// fit: asking again would not help).
    pub fn preint_allocated(&self) -> bool {
        self.preint.layers > 0 || self.preint.unavailable.is_some() || self.states.iter().all(|s| s.slot.is_none())
    }

    /// Some uploaded instance turned self-shadowing on in `scene` but has no light grid.
    pub fn needs_light_grid(&self, scene: &Scene) -> bool {
        scene.volume_instances.iter().zip(&self.states).any(|(vi, st)| vi.display.shadows && st.slot.is_some() && st.shadow_slot.is_none())
    }

    /// Whether `scene` differs from this plan in more than an update can rewrite in place (its
    /// structure, more lights than there is room for, AO, pre-integration or self-shadowing
    /// turned on where the plan has no room for it).
    pub fn needs_prepare(&self, scene: &Scene) -> bool {
        (scene.settings.ao.enabled && !self.ao_prepared)
            || (scene.settings.preintegrate && !self.preint_allocated())
            || scene.lights.len() > self.light_capacity
            || !self.snapshot.matches(scene)
            || self.needs_light_grid(scene)
    }

    /// Classification jobs of every uploaded instance, each shared LUT once (in instance order).
    pub fn classify_jobs(&self) -> Vec<crate::jobs::MacrocellJob> {
        let mut classified = std::collections::HashSet::new();
        let mut jobs = Vec::new();
        for st in &self.states {
            if st.slot.is_some() && !classified.insert(st.first_macrocell) {
                continue; // shared with an instance already classified
            }
            jobs.extend(self.classify_job(st));
        }
        jobs
    }

    /// The classification job of one instance (`None` when not uploaded).
    pub fn classify_job(&self, st: &VolumeInstanceState) -> Option<crate::jobs::MacrocellJob> {
        let base = self.macrocells.per_volume[st.volume].map_or(0, |c| c.1);
        st.classify_job(base, &self.isos)
    }
}

/// Per instance its state: LUT and macrocell cells (shared by [`LutKey`] when one each would not
/// fit the binding), and the reference length. Returns the states and the LUT blocks allotted.
fn instance_states(scene: &Scene, atlas: &AtlasPlan, limits: &Limits, mc: &mut MacrocellPlan) -> (Vec<VolumeInstanceState>, u32) {
    let mut states: Vec<VolumeInstanceState> = Vec::with_capacity(scene.volume_instances.len());
    let mut lut_blocks = 0u32;
    // One LUT and classification per instance, unless that would not fit the storage-buffer
    // binding: then instances of the same volume, transfer function, DVR switch and isosurface
    // levels share them (10,000 copies of a map need one).
    // Each uploaded instance holds a LUT, and a second (its albedo LUT) where its transfer
    // function's points give albedos.
    let uploaded = scene.volume_instances.iter().filter(|vi| atlas.slots[vi.volume].is_some()).map(|vi| 1 + u64::from(vi.transfer.has_albedo())).sum::<u64>();
    let share = uploaded * (LUT_SIZE as u64) * 16 > limits.max_storage_buffer_binding_size;
    let mut shared_by: HashMap<LutKey, (u32, u32, usize)> = HashMap::new();
    for vi in &scene.volume_instances {
        let mut st = VolumeInstanceState::new(vi, atlas.slots[vi.volume], reference_length(&scene.volumes[vi.volume], &vi.transform));
        if st.slot.is_some() {
            let (mc_dims, _) = mc.per_volume[vi.volume].expect("an uploaded volume has cells");
            st.mc_dims = mc_dims;
            let key = share.then(|| LutKey::of(vi));
            match key.as_ref().and_then(|k| shared_by.get(k)) {
                Some(&(lut, cells, owner)) => {
                    st.lut_first = lut;
                    st.first_macrocell = cells;
                    st.shared = true;
                    states[owner].shared = true;
                }
                None => {
                    st.lut_first = lut_blocks * LUT_SIZE as u32;
                    st.first_macrocell = mc.cell_count;
                    if let Some(k) = key {
                        shared_by.insert(k, (st.lut_first, mc.cell_count, states.len()));
                    }
                    lut_blocks += 1;
                    mc.cell_count += mc_dims[0] * mc_dims[1] * mc_dims[2];
                }
            }
        }
        states.push(st);
    }
    (states, lut_blocks)
}

/// The AO slots (every uploaded instance, when AO is on) and light-grid slots (uploaded
/// self-shadowed instances), stacked into their atlases, checked against the 3D texture limit.
fn grid_atlases(states: &mut [VolumeInstanceState], scene: &Scene, limits: &Limits) -> Result<(GridAtlas, GridAtlas), GpuError> {
    let (mut ao, mut sh) = (Stack::default(), Stack::default());
    for (st, vi) in states.iter_mut().zip(&scene.volume_instances) {
        if st.slot.is_none() {
            continue;
        }
        let v = &scene.volumes[vi.volume];
        if scene.settings.ao.enabled {
            let dims = slots::ao_dims(v.dims);
            st.ao_slot = Some(AoSlot { z_offset: ao.push(dims), dims });
        }
        if vi.display.shadows {
            let (dims, factor) = slots::light_dims(v.dims);
            st.shadow_slot = Some(ShadowSlot { z_offset: sh.push(dims), dims, factor });
        }
    }
    let (ao, sh) = (ao.extent(), sh.extent());
    let max3d = limits.max_texture_3d;
    if sh[2] > max3d {
        return Err(GpuError::Limits(format!(
            "the light grids of the self-shadowed volumes stack to {} slices but this GPU's largest 3D texture is {max3d}; turn self-shadowing off for some volumes",
            sh[2]
        )));
    }
    if ao[2] > max3d {
        return Err(GpuError::Limits(format!(
            "the AO volumes stack to {} slices but this GPU's largest 3D texture is {max3d}; turn AO off or use fewer volumes",
            ao[2]
        )));
    }
    let size = |s: [u32; 3]| if limits.npot_textures { s.map(|d| npot(d, max3d)) } else { s };
    Ok((GridAtlas { stack: ao, size: size(ao) }, GridAtlas { stack: sh, size: size(sh) }))
}

/// The pre-integration tables of `layers` LUTs when `wanted`, or why they do not fit.
fn preint_plan(limits: &Limits, wanted: bool, layers: u32) -> PreintPlan {
    let max_layers = limits.max_texture_array_layers.min(MAX_TABLES);
    let mut unavailable = None;
    if wanted && layers > max_layers {
        unavailable = Some(format!(
            "the scene has {layers} transfer-function LUTs but at most {max_layers} pre-integration tables fit (adapter limit {} array layers, vrt's budget {MAX_TABLES}); the march keeps midpoint samples. Use fewer distinct transfer functions",
            limits.max_texture_array_layers
        ));
    }
    if wanted && TABLE_SIZE > limits.max_texture_2d {
        unavailable = Some(format!("the {TABLE_SIZE}^2 pre-integration tables exceed this GPU's largest 2D texture ({})", limits.max_texture_2d));
    }
    let on = wanted && layers > 0 && unavailable.is_none();
    PreintPlan { layers: if on { layers } else { 0 }, unavailable }
}
