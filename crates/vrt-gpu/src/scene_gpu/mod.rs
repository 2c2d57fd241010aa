//! A scene on the GPU (the thesis's "compile"): the [`ScenePlan`] decided on the CPU, and one
//! typed resource per kind of GPU data, each made from the plan (`new`) and bringing its
//! buffers in line with a [`Change`] (`apply`):
//!
//! * [`surfaces::SurfaceData`]: BVH nodes, triangles and their attributes, the instance tables,
//!   molecule primitives and every material; [`surfaces::LightBuffer`];
//! * [`atlas::VolumeAtlas`]: the voxels of every used volume in 3D textures and brick pools;
//! * [`instances::VolumeInstances`]: per volume instance its record, LUTs, isosurface levels and
//!   clipping half-spaces;
//! * [`macrocells::MacrocellGrid`]: per-cell value ranges and their classification;
//! * [`derived`]: the precomputed AO, the light atlas and the pre-integration tables.
//!
//! [`PreparedScene`] holds them with the `@group(0)` bind group ([`bindings::SCENE_BINDINGS`]).

pub mod atlas;
pub mod bindings;
pub mod budget;
pub mod derived;
pub mod group;
pub mod instances;
pub mod macrocells;
mod molecule_frame;
pub mod pack;
pub mod surfaces;

use vrt_core::accel::SceneAccel;
use vrt_core::{Scene, TransferFunction};

pub use crate::jobs::{LUT_SIZE, MACROCELL};
pub use crate::plan::luts::{
    classify, color_lut, instance_lut, light_gpu, lut_entries, lut_mapping, macrocell_ranges, material_gpu, reference_length, MacrocellRanges,
};
pub use crate::plan::slots::{ao_dims, dense_index, pool_index};
pub use crate::plan::{
    AoSlot, AtlasPlan, AtlasSlot, BrickRef, Change, ColorState, Limits, SceneFeatures, ScenePlan, SceneSnapshot, ShadowSlot, VolumeInstanceState,
};
pub use derived::{AoAtlas, AoKey, PreintTables, ShadowAtlas, ShadowKey};

use crate::error::GpuError;
use crate::gpu_error::ErrorScope;
use crate::layout::{GpuFrame, GpuView};
use atlas::VolumeAtlas;
use instances::VolumeInstances;
use macrocells::MacrocellGrid;
use pack::{PackLayout, Part, ScenePack, Slot};
use surfaces::{LightBuffer, SurfaceData};

/// Where every scene table lies in the packed buffers ([`pack`]), from the element counts.
fn pack_layout(device: &wgpu::Device, accel: &SceneAccel, plan: &ScenePlan, luts: &[[f32; 4]]) -> PackLayout {
    let mut counts = surfaces::part_counts(accel, plan);
    counts.extend(instances::part_counts(plan, luts));
    counts.extend([
        (Part::PreintSums, plan.preint.layers as usize * LUT_SIZE),
        (Part::Macrocells, plan.macrocells.cell_count as usize),
        (Part::Pages, plan.atlas.pages.len()),
    ]);
    PackLayout::new(&counts, device.limits().min_storage_buffer_offset_alignment as u64)
}

/// What the plan needs to know of `device`.
pub fn device_limits(device: &wgpu::Device) -> Limits {
    let l = device.limits();
    Limits {
        max_texture_3d: l.max_texture_dimension_3d,
        max_texture_2d: l.max_texture_dimension_2d,
        max_texture_array_layers: l.max_texture_array_layers,
        max_storage_buffer_binding_size: l.max_storage_buffer_binding_size,
        max_buffer_size: l.max_buffer_size,
        float32_filterable: device.features().contains(wgpu::Features::FLOAT32_FILTERABLE),
        npot_textures: crate::util::npot_textures(device),
    }
}

/// Bytes a prepared scene holds on the GPU.
#[derive(Clone, Copy, Debug, Default)]
pub struct GpuMemory {
    /// All buffers and textures of the scene.
    pub gpu_bytes: u64,
    /// The volume atlas.
    pub atlas_bytes: u64,
    /// The voxels at the stored precision (the atlas without padding).
    pub voxel_bytes: u64,
}

/// A GPU write made by [`crate::Renderer::update`] (or the setters it uses).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GpuWrite {
    /// The whole scene was prepared again.
    Full,
    /// One instance's transfer-function LUT.
    Lut(usize),
    /// One instance's `GpuVolumeInfo`.
    VolumeInfo(usize),
    /// One instance's macrocell classification.
    Classify(usize),
    /// One instance's colour-by-volume colour map (its colour-map LUT; the range is in its
    /// `GpuVolumeInfo`, reported as `VolumeInfo`).
    ColorByVolume(usize),
    Isosurfaces,
    Materials,
    /// The acceleration structure and molecule primitives, rebuilt for new molecule frames.
    MoleculeFrame,
    Clips,
    Lights,
}

/// What `Renderer::update` did.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct SceneUpdate {
    pub writes: Vec<GpuWrite>,
}

impl SceneUpdate {
    pub fn is_full(&self) -> bool {
        self.writes.contains(&GpuWrite::Full)
    }
    pub fn is_empty(&self) -> bool {
        self.writes.is_empty()
    }
}

/// A scene on the GPU: everything the passes bind at `@group(0)`.
pub struct PreparedScene {
    pub accel: SceneAccel,
    pub memory: GpuMemory,
    plan: ScenePlan,
    pub(crate) surfaces: SurfaceData,
    pub(crate) lights: LightBuffer,
    pub(crate) atlas: VolumeAtlas,
    pub(crate) volumes: VolumeInstances,
    pub(crate) macrocells: MacrocellGrid,
    pub(crate) ao: AoAtlas,
    pub(crate) shadow: ShadowAtlas,
    pub(crate) preint: PreintTables,
    /// The packed read-only tables (`scene_geometry`, `scene_tables`) the resources' slots lie in.
    pub(crate) pack: ScenePack,
    /// The scene block (`GpuFrame`), written by the renderer before each frame and precompute.
    pub(crate) frame_buffer: wgpu::Buffer,
    /// The per-view block (`GpuView`), written by the renderer before each frame.
    pub(crate) view_buffer: wgpu::Buffer,
    pub(crate) bind_group: wgpu::BindGroup,
}

/// A frame block of `size` bytes (`STORAGE` too: bound as a storage buffer on CPU adapters,
/// `bindings::FrameBlock`).
fn frame_uniform(device: &wgpu::Device, label: &str, size: usize) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size: size as u64,
        usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}

impl PreparedScene {
    /// Validates and plans the scene (checking GPU limits) and uploads it. The macrocells are
    /// left to classify ([`crate::Renderer::prepare`] dispatches that).
    pub fn new(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        scene: &Scene,
        layout: &wgpu::BindGroupLayout,
        storage: &crate::StorageOptions,
    ) -> Result<Self, GpuError> {
        scene.validate()?;
        let accel = SceneAccel::build(scene)?;
        let mut plan = ScenePlan::with_accel(scene, &accel, &device_limits(device), storage)?;
        let luts = plan.lut_contents();
        let pack = ScenePack::new(device, pack_layout(device, &accel, &plan, &luts))?;
        let atlas = VolumeAtlas::new(device, queue, scene, &plan.atlas, pack.slot(Part::Pages))?;
        let scope = ErrorScope::push(device);
        let ranges = std::mem::take(&mut plan.atlas.mc_ranges);
        let volumes = VolumeInstances::new(queue, &plan, &luts, &pack);
        let macrocells = MacrocellGrid::new(device, queue, &plan, ranges, pack.slot(Part::Macrocells));
        let (ao, preint) = (AoAtlas::new(device, &plan), PreintTables::new(device, queue, &plan, &luts, pack.slot(Part::PreintSums)));
        let (surfaces, lights) = (SurfaceData::new(queue, scene, &accel, &plan, &pack), LightBuffer::new(queue, &plan, &pack));
        let frame_buffer = frame_uniform(device, "scene block", std::mem::size_of::<GpuFrame>());
        let view_buffer = frame_uniform(device, "view block", std::mem::size_of::<GpuView>());
        let shadow_texture = ShadowAtlas::texture(device, &plan);
        let parts = group::SceneParts { pack: &pack, atlas: &atlas, ao: &ao, shadow: &shadow_texture.1, preint: &preint };
        let sampler = crate::util::linear_clamp_sampler(device, "linear clamp");
        let bind_group = parts.bind_group(device, layout, (&frame_buffer, &view_buffer), &sampler)?;
        let shadow = ShadowAtlas::new(&plan, shadow_texture);
        let mut scene = Self {
            accel,
            memory: GpuMemory::default(),
            plan,
            surfaces,
            lights,
            atlas,
            volumes,
            macrocells,
            ao,
            shadow,
            preint,
            pack,
            frame_buffer,
            view_buffer,
            bind_group,
        };
        scene.memory = scene.measure();
        scope.pop(|| scene.buffers_description())?;
        Ok(scene)
    }

    /// What `new` allocated besides the volume atlas, for an out-of-memory error's message.
    fn buffers_description(&self) -> String {
        let ([ax, ay, az], [lx, ly, lz]) = (self.plan.ao.stack, self.plan.shadow.stack);
        let bytes = vrt_core::io::human_bytes(self.memory.gpu_bytes - self.memory.atlas_bytes);
        format!("the scene buffers ({bytes} in all, AO atlas {ax}x{ay}x{az}, light atlas {lx}x{ly}x{lz}) and the scene bind group")
    }

    /// The bytes of every buffer and texture.
    fn measure(&self) -> GpuMemory {
        let [bx, by, bz] = self.plan.ao.stack;
        let derived = bx as u64 * by as u64 * bz as u64 + self.shadow.bytes() + self.preint.bytes();
        let buffers = self.pack.buffers.iter().chain([&self.macrocells.minmax, &self.atlas.feedback, &self.frame_buffer, &self.view_buffer]);
        let buffer_bytes: u64 = buffers.map(|b| b.size()).sum();
        let atlas = &self.plan.atlas;
        GpuMemory { gpu_bytes: atlas.bytes + derived + buffer_bytes, atlas_bytes: atlas.bytes, voxel_bytes: atlas.voxel_bytes }
    }

    /// Writes what `change` (already applied to the plan) changed into every resource; returns
    /// the writes, a `Classify(k)` for each instance whose macrocells must be classified again.
    fn write_change(&self, queue: &wgpu::Queue, change: &Change) -> Vec<GpuWrite> {
        let plan = &self.plan;
        let mut writes = self.volumes.apply(queue, plan, change);
        writes.extend(self.surfaces.apply(queue, plan, change));
        writes.extend(self.lights.apply(queue, plan, change));
        writes.extend(self.preint.apply(queue, plan, change));
        self.ao.apply(plan, change);
        self.shadow.apply(plan, change);
        match change {
            &Change::Transfer(k) if plan.states[k].slot.is_some() => writes.push(GpuWrite::Classify(k)),
            Change::Isosurfaces { reclassify } => writes.extend(reclassify.iter().map(|&k| GpuWrite::Classify(k))),
            _ => {}
        }
        writes
    }

    /// Applies `change` to the plan (from `scene`) and to the resources; returns the writes (a
    /// `Classify(k)` asks the caller to classify instance `k` again).
    pub(crate) fn apply(&mut self, queue: &wgpu::Queue, scene: &Scene, change: &Change) -> Vec<GpuWrite> {
        self.plan.apply(scene, change);
        if let Change::MoleculeFrames(_) = change {
            return self.molecule_frame(queue, scene);
        }
        self.write_change(queue, change)
    }

    /// Replaces instance `k`'s transfer function (validated by the caller) and rewrites what
    /// depends on it.
    pub(crate) fn set_transfer(&mut self, queue: &wgpu::Queue, k: usize, tf: &TransferFunction) -> Vec<GpuWrite> {
        self.plan.states[k].transfer = tf.clone();
        if self.plan.states[k].slot.is_some() {
            self.plan.infos[k] = self.plan.gpu_info(k);
        }
        self.write_change(queue, &Change::Transfer(k))
    }

    /// Replaces the lights (validated, at most the capacity).
    pub(crate) fn set_lights(&mut self, queue: &wgpu::Queue, lights: &[vrt_core::Light]) {
        self.plan.lights = lights.iter().map(light_gpu).collect();
        self.lights.write(queue, &self.plan);
    }

    /// What this upload was planned as.
    pub fn plan(&self) -> &ScenePlan {
        &self.plan
    }
    /// The plan's atlas (which volume is where, bricks and residency, bytes).
    pub fn atlas(&self) -> &AtlasPlan {
        &self.plan.atlas
    }
    /// Every volume instance's state.
    pub fn states(&self) -> &[VolumeInstanceState] {
        &self.plan.states
    }
    /// The LUTs' part of the packed tables (`luts`: transfer-function LUTs, then colour-map
    /// LUTs; tests read it).
    pub fn lut_buffer(&self) -> &Slot {
        &self.volumes.lut_buffer
    }
    /// The macrocell classification's part of the packed tables (`macrocells`; tests read it).
    pub fn macrocell_buffer(&self) -> &Slot {
        &self.macrocells.cells
    }
    /// A scene block holding only where each packed table starts (`Frame.*_base`); the
    /// renderer fills in the rest.
    pub fn pack_bases(&self) -> GpuFrame {
        let mut frame = GpuFrame::default();
        self.pack.layout.set_bases(&mut frame);
        frame
    }
    /// The structure it was prepared from.
    pub fn snapshot(&self) -> &SceneSnapshot {
        &self.plan.snapshot
    }
    /// The storage options it was prepared with.
    pub fn storage(&self) -> crate::StorageOptions {
        self.plan.storage
    }

    /// Whether `scene` differs from this upload in more than [`crate::Renderer::update`] can
    /// rewrite in place (its structure, more lights than there is room for, or AO turned on
    /// for a scene prepared without it).
    pub fn needs_prepare(&self, scene: &Scene) -> bool {
        self.plan.needs_prepare(scene)
    }
    /// Whether frames can use pre-integrated transfer functions (the tables are allocated).
    pub fn preint_ready(&self) -> bool {
        self.preint.layers > 0
    }
    /// Why pre-integration is unavailable although the scene was prepared with it on (too many
    /// LUTs for the adapter's array layers or vrt's budget).
    pub fn preint_unavailable(&self) -> Option<&str> {
        self.plan.preint.unavailable.as_deref()
    }
    /// Some visible volume instance has isosurfaces, lit DVR, self-shadowing or colour by a
    /// second volume (selects the primary pipeline).
    pub fn has_iso(&self) -> bool {
        self.plan.features.iso
    }
    /// Some visible volume instance has isosurface levels.
    pub fn has_iso_levels(&self) -> bool {
        self.plan.features.iso_levels
    }
    /// Some visible volume instance is self-shadowed (needs the light atlas).
    pub fn has_self_shadows(&self) -> bool {
        self.plan.features.self_shadows
    }
    /// Some uploaded volume is bricked (needs the page-table path).
    pub fn has_bricks(&self) -> bool {
        self.plan.features.bricks
    }
    /// Whether the scene holds a precomputed AO volume (prepared with AO on).
    pub fn has_ao_volume(&self) -> bool {
        self.plan.states.iter().any(|s| s.ao_slot.is_some())
    }
    /// Whether every volume instance has its precomputed AO volume (then no march needs AO rays).
    pub fn every_ao_volume(&self) -> bool {
        self.plan.states.iter().all(|s| s.ao_slot.is_some())
    }
    pub fn mesh_instance_count(&self) -> u32 {
        self.accel.mesh_instances.len() as u32
    }
    pub fn volume_instance_count(&self) -> u32 {
        self.accel.volume_instances.len() as u32
    }
    /// The transfer function instance `k` was last uploaded with.
    pub fn transfer(&self, k: usize) -> Option<&TransferFunction> {
        self.plan.states.get(k).map(|s| &s.transfer)
    }
}
