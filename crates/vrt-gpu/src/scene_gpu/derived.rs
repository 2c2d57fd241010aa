//! What the GPU derives from the scene and rebuilds when its inputs change: the precomputed
//! volume AO ([`AoAtlas`]), the light atlas of self-shadowed volumes ([`ShadowAtlas`]) and the
//! pre-integration tables ([`PreintTables`]). Each knows what it was built for and which changes
//! make it stale; the renderer encodes the builds.

use std::cell::{Cell, RefCell};

use super::GpuWrite;
use crate::jobs::{LUT_SIZE, TABLE_SIZE};
use crate::layout::{GpuFrame, GpuLight};
use crate::plan::luts::{instance_lut, prefix_sums};
use crate::plan::{Change, ScenePlan};
use crate::util::texture_3d;

/// What the AO atlas was last built for: (radius, directions, steps, transfer generation).
pub type AoKey = (f32, u32, u32, u64);

/// The precomputed volume AO: an R8Unorm atlas of every instance's occlusion (slots in
/// [`crate::plan::VolumeInstanceState::ao_slot`]), allocated when the scene is prepared with AO on.
pub struct AoAtlas {
    pub texture: wgpu::Texture,
    pub view: wgpu::TextureView,
    /// What it was last built for.
    pub built: Cell<Option<AoKey>>,
    /// Bumped on every change of what the occlusion depends on (transfer functions, isosurface
    /// display); part of the key.
    pub generation: Cell<u64>,
}

impl AoAtlas {
    pub fn new(device: &wgpu::Device, plan: &ScenePlan) -> Self {
        // COPY_SRC: tests read the occlusion back.
        let texture = texture_3d(device, "ao atlas", plan.ao.size, wgpu::TextureFormat::R8Unorm, wgpu::TextureUsages::COPY_SRC);
        Self { view: texture.create_view(&Default::default()), texture, built: Cell::new(None), generation: Cell::new(0) }
    }
    /// Forgets the current build (a transfer function or display changed).
    pub fn invalidate(&self) {
        self.generation.set(self.generation.get() + 1);
    }
    /// A transfer function (of an uploaded instance) or an isosurface changes the occlusion.
    pub fn apply(&self, plan: &ScenePlan, change: &Change) {
        match *change {
            Change::Transfer(k) if plan.states[k].slot.is_some() => self.invalidate(),
            Change::Isosurfaces { .. } => self.invalidate(),
            _ => {}
        }
    }
}

/// The light atlas of volume self-shadowing: per instance with `VolumeDisplay::shadows`, the
/// transmittance towards each of the first four lights on its light grid (`Rgba8Unorm`, one
/// channel per light; slots in [`crate::plan::VolumeInstanceState::shadow_slot`]), built on the
/// GPU by [`crate::passes::light_volume`] (over the scene group, like every pass) when something
/// it depends on changed.
pub struct ShadowAtlas {
    pub texture: wgpu::Texture,
    pub view: wgpu::TextureView,
    pub size: [u32; 3],
    /// What it was last built for.
    pub built: RefCell<Option<ShadowKey>>,
    /// Bumped on every change of what the transmittance depends on besides the lights and the
    /// frame (transfer functions, isosurfaces, clipping, display).
    pub generation: Cell<u64>,
}

/// What the light atlas depends on besides the voxels: the scene block as the light pass reads
/// it (`Renderer`'s `light_key`: the flags it does not read and the primary step cleared), the
/// lights and [`ShadowAtlas::generation`].
#[derive(Clone, Debug)]
pub struct ShadowKey {
    pub frame: GpuFrame,
    pub lights: Vec<GpuLight>,
    pub generation: u64,
}

impl ShadowKey {
    /// Whether the atlas built for this key is current for these inputs (compared in place: asked
    /// every frame).
    pub fn matches(&self, frame: &GpuFrame, lights: &[GpuLight], generation: u64) -> bool {
        self.generation == generation && bytemuck::bytes_of(&self.frame) == bytemuck::bytes_of(frame) && self.lights == lights
    }
}

impl ShadowAtlas {
    /// The light atlas texture of `plan` and its view (made before the scene bind groups, which
    /// bind it; [`ShadowAtlas::new`] then takes them).
    pub fn texture(device: &wgpu::Device, plan: &ScenePlan) -> (wgpu::Texture, wgpu::TextureView) {
        let texture = texture_3d(device, "light atlas", plan.shadow.size, wgpu::TextureFormat::Rgba8Unorm, wgpu::TextureUsages::COPY_SRC);
        let view = texture.create_view(&Default::default());
        (texture, view)
    }
    pub fn new(plan: &ScenePlan, (texture, view): (wgpu::Texture, wgpu::TextureView)) -> Self {
        Self { texture, view, size: plan.shadow.size, built: RefCell::new(None), generation: Cell::new(0) }
    }
    /// Forgets the current build.
    pub fn invalidate(&self) {
        self.generation.set(self.generation.get() + 1);
    }
    /// Texels allotted to light grids.
    pub fn bytes(&self) -> u64 {
        self.size.iter().map(|&x| x as u64).product::<u64>() * 4
    }
    /// What an uploaded instance absorbs or whether it is shadowed, its levels and clipping
    /// change the transmittance.
    pub fn apply(&self, plan: &ScenePlan, change: &Change) {
        match *change {
            Change::Transfer(k) | Change::Display(k) if plan.states[k].slot.is_some() => self.invalidate(),
            Change::Isosurfaces { .. } | Change::Clips { .. } => self.invalidate(),
            _ => {}
        }
    }
}

/// Pre-integrated transfer functions ([`crate::passes::preintegration`]): per transfer-function
/// LUT (layer `lut_first / LUT_SIZE`) its prefix sums (`sums`, one vec4 per LUT entry, the
/// layout of the LUT buffer's transfer-function part) and its table (one layer of `texture`),
/// allocated when the scene is prepared with `RenderSettings::preintegrate` on, and the tables
/// built on the GPU when a frame asks for them and a LUT or the step changed since.
pub struct PreintTables {
    /// Rgba16Float, `TABLE_SIZE`^2 x `layers` (1 x 1 x 1 when not allocated).
    pub texture: wgpu::Texture,
    pub view: wgpu::TextureView,
    /// The `preint_sums` part of the packed scene tables ([`super::pack`]).
    pub sums: super::pack::Slot,
    /// Tables held (0: not allocated).
    pub layers: u32,
    /// What they were last built for: (step size bits, generation).
    pub built: Cell<Option<(u32, u64)>>,
    /// Bumped on every LUT rewrite.
    pub generation: Cell<u64>,
}

impl PreintTables {
    /// The tables of the plan's LUTs from `luts` (the LUT buffer's contents), or placeholders
    /// when the plan has none.
    pub fn new(device: &wgpu::Device, queue: &wgpu::Queue, plan: &ScenePlan, luts: &[[f32; 4]], sums: super::pack::Slot) -> Self {
        let layers = plan.preint.layers;
        let size = if layers > 0 { TABLE_SIZE } else { 1 };
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("pre-integration tables"),
            size: wgpu::Extent3d { width: size, height: size, depth_or_array_layers: layers.max(1) },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::Rgba16Float,
            usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        });
        let view = texture.create_view(&wgpu::TextureViewDescriptor { dimension: Some(wgpu::TextureViewDimension::D2Array), ..Default::default() });
        let contents: Vec<[f32; 4]> = luts[..(layers as usize * LUT_SIZE)].chunks(LUT_SIZE).flat_map(prefix_sums).collect();
        sums.write(queue, 0, bytemuck::cast_slice(&contents));
        Self { texture, view, sums, layers, built: Cell::new(None), generation: Cell::new(0) }
    }
    /// Bytes of the tables' texture as allocated (one layer at least). The prefix sums are not
    /// counted here: they lie in the packed scene tables, which `GpuMemory` counts as buffers.
    pub fn bytes(&self) -> u64 {
        let t = TABLE_SIZE as u64;
        self.layers.max(1) as u64 * t * t * 8
    }
    /// A rewritten LUT rewrites its sums and marks the tables for a rebuild.
    pub fn apply(&self, queue: &wgpu::Queue, plan: &ScenePlan, change: &Change) -> Vec<GpuWrite> {
        if let (&Change::Transfer(k), true) = (change, self.layers > 0) {
            let st = &plan.states[k];
            if st.slot.is_some() {
                let sums = prefix_sums(&instance_lut(&st.transfer, &st.display));
                self.sums.write(queue, st.lut_first as u64 * 16, bytemuck::cast_slice(&sums));
                self.generation.set(self.generation.get() + 1);
            }
        }
        Vec::new()
    }
}
