//! Scene upload (the thesis's "compile") as typed GPU resources, each owning its buffers, its
//! upload and its incremental update:
//!
//! * [`SurfaceData`]: BVH nodes, triangles and their attributes, the surface instances, molecule
//!   primitives and every material;
//! * [`VolumeAtlas`]: the voxels of every used volume in one 3D texture;
//! * [`VolumeInstances`]: per volume instance its CPU state ([`VolumeInstanceState`], from which
//!   its [`GpuVolumeInfo`] is derived), the transfer-function LUTs (then the colour-map LUTs of
//!   the instances coloured by a second volume), isosurface levels and clipping half-spaces;
//! * [`MacrocellGrid`]: per-cell value ranges and their classification;
//! * [`AoAtlas`]: the precomputed volume AO;
//! * [`PreintTables`]: the pre-integration tables of the transfer-function LUTs;
//! * [`LightBuffer`].
//!
//! [`PreparedScene`] holds them with the `@group(0)` bind group (from
//! [`bindings::SCENE_BINDINGS`]) and a snapshot of what it was made from, so that
//! [`crate::Renderer::update`] rewrites only what changed.

pub mod bindings;

use std::cell::{Cell, RefCell};

use glam::{Mat3, Mat4, Vec3};
use vrt_core::accel::SceneAccel;
use vrt_core::{ColorByVolume, Light, Scene, TransferFunction, Volume, VolumeDisplay, VoxelData, COLOR_LUT_SIZE};

use rayon::prelude::*;

use crate::bricks::{macrocell_texel_ranges, BrickGrid, BrickMode, InstanceNeed, PoolLayout, StorageOptions, TexelMap};
use crate::gpu_error::ErrorScope;
use crate::layout::*;
use crate::passes::macrocells::{MacrocellJob, MacrocellPass};
use crate::util::*;
use crate::GpuError;
use vrt_core::precision::Texels;

/// Entries per transfer-function LUT.
pub const LUT_SIZE: usize = 1024;
/// Macrocell edge in voxels.
pub const MACROCELL: u32 = 8;

/// Where a volume lives in the atlas.
#[derive(Clone, Copy, Debug)]
pub struct AtlasSlot {
    /// How its texels are stored: R8Unorm (u8 and i8 volumes, exactly; others at precision u8),
    /// R16Float (u16, i16 and f32 volumes by default) or R32Float (precision f32, always bricked).
    pub texels: Texels,
    pub z_offset: u32,
    pub dims: [u32; 3],
    /// data value = value_min + texel * value_range
    pub value_min: f32,
    pub value_range: f32,
    /// Bricked ([`crate::bricks`]): its page table; `None`: dense, at `z_offset` of its atlas.
    pub bricks: Option<BrickRef>,
}

/// Where a bricked volume's page table is.
#[derive(Clone, Copy, Debug)]
pub struct BrickRef {
    pub page_first: u32,
    /// Bricks per axis.
    pub dims: [u32; 3],
    /// Brick edge in voxels.
    pub brick: u32,
}

/// Where a volume instance's precomputed AO lives in the AO atlas.
#[derive(Clone, Copy, Debug)]
pub struct AoSlot {
    pub z_offset: u32,
    pub dims: [u32; 3],
}

/// Where a volume instance's light grid (self-shadowing) lives in the light atlas.
#[derive(Clone, Copy, Debug)]
pub struct ShadowSlot {
    pub z_offset: u32,
    pub dims: [u32; 3],
    /// Voxels per light-grid texel along each axis.
    pub factor: u32,
}

/// What the AO atlas was last built for: (radius, directions, steps, transfer generation).
pub type AoKey = (f32, u32, u32, u64);

/// AO grid of a volume: its resolution, halved per axis above 2^24 voxels (AO is smooth).
pub fn ao_dims(dims: [u32; 3]) -> [u32; 3] {
    let voxels: u64 = dims.iter().map(|&d| d as u64).product();
    if voxels > 1 << 24 {
        dims.map(|d| d.div_ceil(2))
    } else {
        dims
    }
}

/// Per-cell value range of each volume (with a one-voxel apron for trilinear support).
#[derive(Clone, Debug)]
pub struct MacrocellRanges {
    pub dims: [u32; 3],
    pub min_max: Vec<[f32; 2]>,
}

pub fn material_gpu(m: &vrt_core::Material) -> GpuMaterial {
    GpuMaterial { diffuse: m.diffuse, opacity: m.opacity, specular: m.specular, shininess: m.shininess }
}

pub fn light_gpu(l: &Light) -> GpuLight {
    match *l {
        Light::Directional { direction, color, intensity } => {
            let d = -direction.normalize();
            GpuLight { position: d.into(), kind: LIGHT_DIRECTIONAL, color: color.map(|c| c * intensity), pad: 0 }
        }
        Light::Point { position, color, intensity } => GpuLight { position: position.into(), kind: LIGHT_POINT, color: color.map(|c| c * intensity), pad: 0 },
    }
}

/// LUT of (rgb, sigma_ref = -ln(1 - alpha)) for a transfer function.
pub fn lut_entries(tf: &TransferFunction) -> Vec<[f32; 4]> {
    tf.lut(LUT_SIZE)
        .into_iter()
        .map(|c| {
            let a = c[3].clamp(0.0, 1.0 - 1e-6);
            // 0.0 - ln(1) is +0.0 (a bare negation would give -0.0).
            [c[0], c[1], c[2], 0.0 - (1.0 - a).ln()]
        })
        .collect()
}

/// CPU reference of the GPU `minmax_main` pass (in data values): macrocell value ranges
/// including a one-voxel apron (the support of trilinear samples). Used by tests and benches.
pub fn macrocell_ranges(v: &Volume) -> MacrocellRanges {
    let [nx, ny, nz] = v.dims;
    let mc = |n: u32| n.div_ceil(MACROCELL);
    let dims = [mc(nx), mc(ny), mc(nz)];
    let mut mm = vec![[f32::INFINITY, f32::NEG_INFINITY]; (dims[0] * dims[1] * dims[2]) as usize];
    // Per voxel: contribute to every cell whose apron covers it (cells c with c*M-1 <= i <= (c+1)*M).
    let cells = |i: u32, ncell: u32| {
        let lo = (i.saturating_sub(1)) / MACROCELL;
        let hi = ((i + 1) / MACROCELL).min(ncell - 1);
        lo..=hi
    };
    for z in 0..nz {
        for y in 0..ny {
            for x in 0..nx {
                let mut val = v.value(x, y, z);
                if !val.is_finite() {
                    val = v.stats.min;
                }
                for cz in cells(z, dims[2]) {
                    for cy in cells(y, dims[1]) {
                        for cx in cells(x, dims[0]) {
                            let e = &mut mm[(cx + dims[0] * (cy + dims[1] * cz)) as usize];
                            e[0] = e[0].min(val);
                            e[1] = e[1].max(val);
                        }
                    }
                }
            }
        }
    }
    MacrocellRanges { dims, min_max: mm }
}

/// CPU reference of the GPU `classify_main` pass.
/// Per macrocell, the largest LUT extinction (sigma per reference length) of any value in the
/// cell's range (padded by one LUT entry for linear filtering), as the f32 bits the GPU stores:
/// 0 = empty (skipped), otherwise it also bounds the cell's adaptive step.
pub fn classify(r: &MacrocellRanges, lut: &[[f32; 4]], tf: &TransferFunction) -> Vec<u32> {
    let (lo, hi) = tf.domain();
    let n = lut.len();
    // prefix max of LUT extinction per index range: brute force over the range (cells are few)
    r.min_max
        .iter()
        .map(|&[a, b]| {
            if a > b {
                return 0;
            }
            let to_idx = |v: f32| ((v - lo) / (hi - lo)).clamp(0.0, 1.0) * (n - 1) as f32;
            let i0 = (to_idx(a).floor() as usize).min(n - 1);
            let i1 = (to_idx(b).ceil() as usize).min(n - 1);
            lut[i0..=i1].iter().fold(0.0f32, |m, c| m.max(c[3])).to_bits()
        })
        .collect()
}

/// World length of the shortest voxel edge of a volume instance.
pub fn reference_length(v: &Volume, transform: &glam::Mat4) -> f32 {
    let l = Mat3::from_mat4(*transform) * v.axes;
    l.x_axis.length().min(l.y_axis.length()).min(l.z_axis.length())
}

/// The LUT of an instance: its transfer function's, or all zero when its DVR is off (only
/// isosurfaces are drawn).
pub fn instance_lut(tf: &TransferFunction, display: &vrt_core::VolumeDisplay) -> Vec<[f32; 4]> {
    if display.dvr {
        lut_entries(tf)
    } else {
        vec![[0.0; 4]; LUT_SIZE]
    }
}

/// Texel value to LUT coordinate of an instance: `lc = texel * scale + offset`, from the atlas
/// slot's value range and the transfer function's domain (data = value_min + texel * range;
/// lc = (data - lo) / (hi - lo)).
pub fn lut_mapping(slot: &AtlasSlot, tf: &TransferFunction) -> (f32, f32) {
    let (lo, hi) = tf.domain();
    let span = hi - lo;
    (slot.value_range / span, (slot.value_min - lo) / span)
}

/// The colour-map LUT of an instance coloured by a second volume (rgb, 0).
pub fn color_lut(c: &ColorByVolume) -> Vec<[f32; 4]> {
    c.map.lut(COLOR_LUT_SIZE).into_iter().map(|c| [c[0], c[1], c[2], 0.0]).collect()
}

/// The volume atlases: every used volume (one with a visible instance, or colouring one) in one
/// of two 3D textures by its precision: u8 and i8 volumes in an R8Unorm atlas (one byte a voxel,
/// exact), the others in an R16Float atlas of normalised values; dense volumes stacked along z,
/// bricked ones ([`crate::bricks`]) in a brick pool of that precision through their page tables.
pub struct VolumeAtlas {
    /// The 8-bit atlas (R8Unorm): u8 and i8 volumes, one byte a voxel, exact.
    pub texture: wgpu::Texture,
    pub view: wgpu::TextureView,
    /// The 16-bit atlas (R16Float of normalised values): u16, i16 and f32 volumes.
    pub texture16: wgpu::Texture,
    pub view16: wgpu::TextureView,
    /// Sizes in texels of the 8-bit and the 16-bit atlas (1x1x1 when it holds nothing).
    pub size: [u32; 3],
    pub size16: [u32; 3],
    /// The brick pools (8-bit, 16-bit, 32-bit: [`pool_index`]), their layouts, and the page
    /// tables.
    pub pools: [wgpu::Texture; 3],
    pub pool_views: [wgpu::TextureView; 3],
    pub pool_layouts: [PoolLayout; 3],
    pub pages: wgpu::Buffer,
    /// Per scene volume: its bricks and their residency when bricked.
    pub grids: Vec<Option<BrickGrid>>,
    /// Per scene volume: where it lives; `None` when no visible instance uses it (shows it or is
    /// coloured by it).
    pub slots: Vec<Option<AtlasSlot>>,
    /// Bytes of the textures and page tables.
    pub bytes: u64,
    /// Bytes of the voxels at the stored precision (the textures without padding).
    pub voxel_bytes: u64,
    /// Per bricked volume until the scene is prepared: its macrocell texel ranges.
    pub(crate) mc_ranges: Vec<Option<Vec<[f32; 2]>>>,
}

/// What residency needs from each visible instance of volume `i` (its LUT, levels, gradients).
pub fn instance_needs(scene: &Scene, i: usize, slot: &AtlasSlot) -> Vec<InstanceNeed> {
    scene.volume_instances.iter().filter(|vi| vi.visible && vi.volume == i).map(|vi| instance_need(slot, &vi.transfer, &vi.display)).collect()
}

/// What residency needs from one instance of a volume in `slot` shown with `tf` and `display`.
pub fn instance_need(slot: &AtlasSlot, tf: &TransferFunction, display: &VolumeDisplay) -> InstanceNeed {
    let (scale, offset) = lut_mapping(slot, tf);
    InstanceNeed {
        lut: instance_lut(tf, display),
        scale,
        offset,
        levels: display.isosurfaces.iter().map(|l| crate::iso::texel_of(slot, l.level)).collect(),
        gradients: display.lit || !display.isosurfaces.is_empty(),
    }
}

/// Volumes that colour a visible instance (read everywhere: never sparse, and kept dense).
fn colouring(scene: &Scene) -> Vec<bool> {
    let mut c = vec![false; scene.volumes.len()];
    for vi in scene.volume_instances.iter().filter(|v| v.visible) {
        if let Some(cb) = &vi.display.color_by {
            c[cb.volume] = true;
        }
    }
    c
}

/// The dense atlas of texels `t` (0: 8-bit, 1: 16-bit; 32-bit volumes are always bricked).
pub fn dense_index(t: Texels) -> usize {
    usize::from(t != Texels::Byte)
}

/// The brick pool of texels `t` (0: 8-bit, 1: 16-bit, 2: 32-bit).
pub fn pool_index(t: Texels) -> usize {
    match t {
        Texels::Byte => 0,
        Texels::Half => 1,
        Texels::Float => 2,
    }
}

/// How volume `i` of `scene` is stored: as `options` say, except that a volume colouring another
/// (kept dense) holds f16 where f32 is asked.
pub fn planned_texels(scene: &Scene, colours: &[bool], options: &StorageOptions, i: usize) -> Texels {
    match options.texels(&scene.volumes[i]) {
        Texels::Float if colours[i] => Texels::Half,
        t => t,
    }
}

impl VolumeAtlas {
    /// The size of the dense atlas a slot lives in.
    pub fn size_of(&self, slot: &AtlasSlot) -> [u32; 3] {
        if dense_index(slot.texels) == 1 {
            self.size16
        } else {
            self.size
        }
    }
    /// The view of the dense atlas a slot lives in.
    pub fn view_of(&self, slot: &AtlasSlot) -> &wgpu::TextureView {
        if dense_index(slot.texels) == 1 {
            &self.view16
        } else {
            &self.view
        }
    }

    /// Bricked volumes: (resident bricks, bricks).
    pub fn brick_counts(&self) -> (usize, usize) {
        self.grids.iter().flatten().fold((0, 0), |(r, n), g| (r + g.resident_count(), n + g.count()))
    }

    /// Whether the bricks resident now hold everything `scene`'s visible instances need (an edit
    /// of transfer functions, levels or lighting can then be made in place).
    pub fn residency_covers(&self, scene: &Scene) -> bool {
        self.grids.iter().enumerate().all(|(i, g)| match (g, self.slots[i]) {
            (Some(g), Some(slot)) => g.covers(&g.needed(&instance_needs(scene, i, &slot), true, false)),
            _ => true,
        })
    }

    fn new(device: &wgpu::Device, queue: &wgpu::Queue, scene: &Scene, limits: &wgpu::Limits, options: &StorageOptions) -> Result<Self, GpuError> {
        options.validate().map_err(GpuError::Limits)?;
        let float32 = device.features().contains(wgpu::Features::FLOAT32_FILTERABLE);
        let mut used = vec![false; scene.volumes.len()];
        for vi in scene.volume_instances.iter().filter(|v| v.visible) {
            used[vi.volume] = true;
            if let Some(c) = &vi.display.color_by {
                used[c.volume] = true;
            }
        }
        let colours = colouring(scene);
        let max3d = options.max_texture_3d.map_or(limits.max_texture_dimension_3d, |m| m.min(limits.max_texture_dimension_3d));
        let texels: Vec<Texels> = (0..scene.volumes.len()).map(|i| planned_texels(scene, &colours, options, i)).collect();
        for (i, v) in scene.volumes.iter().enumerate() {
            if used[i] && v.stats.nan_count + v.stats.inf_count == v.voxel_count() {
                return Err(GpuError::Scene(vrt_core::SceneError::Invalid(format!("volume {} has no finite value", v.name))));
            }
            if used[i] && texels[i] == Texels::Float {
                if !float32 {
                    return Err(GpuError::Limits(format!(
                        "volume {} asks for precision f32, but this GPU cannot filter 32-bit float textures (wgpu FLOAT32_FILTERABLE); use precision \"auto\" (f16 of the range-normalised values: `vrt info {}` states the largest error)",
                        v.name,
                        v.source.as_deref().map_or(v.name.clone(), |p| p.display().to_string())
                    )));
                }
                if options.mode == BrickMode::Never {
                    return Err(GpuError::Limits(format!(
                        "volume {} asks for precision f32, which is stored in bricks, but bricked storage is off (--bricks never); use --bricks auto",
                        v.name
                    )));
                }
            }
        }
        // Which volumes are bricked: by the mode, then (auto) every volume over the texture
        // edge, then the largest dense ones until each precision's stack fits.
        let fits = |v: &Volume| v.dims.iter().all(|&n| n <= max3d);
        let mut bricked: Vec<bool> = scene
            .volumes
            .iter()
            .enumerate()
            .map(|(i, v)| {
                used[i]
                    && !colours[i]
                    && (texels[i] == Texels::Float
                        || match options.mode {
                            BrickMode::Always => true,
                            BrickMode::Never => false,
                            BrickMode::Auto => !fits(v),
                        })
            })
            .collect();
        for (i, v) in scene.volumes.iter().enumerate() {
            if used[i] && !bricked[i] && !fits(v) {
                let [nx, ny, nz] = v.dims;
                let why =
                    if colours[i] { "it colours another volume, and colouring volumes are kept dense" } else { "bricked storage is off (--bricks never)" };
                return Err(GpuError::Limits(format!(
                    "volume {} is {nx}x{ny}x{nz} voxels but this GPU's largest 3D texture is {max3d} on a side, and {why}; downsample or crop it (vrt render --downsample 2, or --region x0:x1,y0:y1,z0:z1; Volume::downsample / Volume::crop)",
                    v.name
                )));
            }
        }
        let stack = |bricked: &[bool], wide: bool| -> u64 {
            scene
                .volumes
                .iter()
                .enumerate()
                .filter(|(i, _)| used[*i] && !bricked[*i] && dense_index(texels[*i]) == usize::from(wide))
                .map(|(_, v)| v.dims[2] as u64)
                .sum()
        };
        for wide in [false, true] {
            while stack(&bricked, wide) > max3d as u64 {
                let largest = scene
                    .volumes
                    .iter()
                    .enumerate()
                    .filter(|(i, _)| used[*i] && !bricked[*i] && !colours[*i] && dense_index(texels[*i]) == usize::from(wide))
                    .max_by_key(|(_, v)| v.voxel_count())
                    .map(|(i, _)| i);
                match (largest, options.mode) {
                    (Some(i), BrickMode::Auto) => bricked[i] = true,
                    _ => {
                        return Err(GpuError::Limits(format!(
                            "the {} volumes stack to {} slices in the atlas but this GPU's largest 3D texture is {max3d}; use fewer or smaller volumes{}",
                            if wide { "16-bit" } else { "8-bit" },
                            stack(&bricked, wide),
                            if options.mode == BrickMode::Never { ", or let large volumes be bricked (--bricks auto)" } else { "" }
                        )))
                    }
                }
            }
        }
        let mut plan = AtlasPlan::new(scene, &used, &bricked, options, max3d)?;
        if let Some(budget) = options.memory_budget {
            if plan.bytes > budget && options.mode == BrickMode::Auto && options.sparse {
                // Dense does not fit the budget: brick every volume and keep only what is seen.
                let all: Vec<bool> = (0..scene.volumes.len()).map(|i| used[i] && !colours[i]).collect();
                if all != bricked {
                    let sparse = AtlasPlan::new(scene, &used, &all, options, max3d)?;
                    if sparse.bytes < plan.bytes {
                        plan = sparse;
                    }
                }
            }
            if plan.bytes > budget {
                return Err(GpuError::Limits(format!(
                    "the volumes need {} of GPU memory ({}) but the memory budget is {}; downsample or crop them (vrt render --downsample 2, or --region x0:x1,y0:y1,z0:z1), or hide volumes{}{}",
                    vrt_core::io::human_bytes(plan.bytes),
                    plan.describe(scene),
                    vrt_core::io::human_bytes(budget),
                    if options.precision == vrt_core::precision::Precision::U8 { "" } else { "; 8-bit storage (--precision u8) halves 16-bit volumes" },
                    if options.sparse { "" } else { "; sparse bricks (--sparse true) keep only the bricks a transfer function shows" }
                )));
            }
        }
        if npot_textures(device) {
            for e in plan.ext.iter_mut() {
                *e = e.map(|d| npot(d, max3d));
            }
        }
        Self::upload(device, queue, scene, plan)
    }

    fn upload(device: &wgpu::Device, queue: &wgpu::Queue, scene: &Scene, plan: AtlasPlan) -> Result<Self, GpuError> {
        let AtlasPlan { slots, ext, grids, pool_layouts, pages, bytes, voxel_bytes, mc_ranges, .. } = plan;
        let scope = ErrorScope::push(device);
        let texture = texture_3d(device, "volume atlas (8-bit)", ext[0], wgpu::TextureFormat::R8Unorm, wgpu::TextureUsages::empty());
        let texture16 = texture_3d(device, "volume atlas (16-bit)", ext[1], wgpu::TextureFormat::R16Float, wgpu::TextureUsages::empty());
        // Without FLOAT32_FILTERABLE no volume is stored in 32 bits and the (1-texel) 32-bit
        // pool is an R16Float placeholder, which the filterable binding accepts.
        let format32 =
            if device.features().contains(wgpu::Features::FLOAT32_FILTERABLE) { wgpu::TextureFormat::R32Float } else { wgpu::TextureFormat::R16Float };
        let pools = [
            texture_3d(device, "brick pool (8-bit)", pool_layouts[0].size(), wgpu::TextureFormat::R8Unorm, wgpu::TextureUsages::empty()),
            texture_3d(device, "brick pool (16-bit)", pool_layouts[1].size(), wgpu::TextureFormat::R16Float, wgpu::TextureUsages::empty()),
            texture_3d(device, "brick pool (32-bit)", pool_layouts[2].size(), format32, wgpu::TextureUsages::empty()),
        ];
        let page_buffer = storage_buffer(device, "brick pages", if pages.is_empty() { &[0u32][..] } else { &pages });
        let mut staged = 0u64;
        for (i, v) in scene.volumes.iter().enumerate() {
            let Some(slot) = slots[i] else { continue };
            if let (Some(g), Some(br)) = (&grids[i], slot.bricks) {
                // Resident bricks, in parallel chunks; submitted every 256 MiB so that the
                // staging memory stays bounded.
                let map = TexelMap::stored(v, slot.texels);
                let layout = pool_layouts[pool_index(slot.texels)];
                let resident: Vec<usize> = (0..g.count()).filter(|&b| g.resident[b]).collect();
                let p = layout.p;
                for chunk in resident.chunks(64) {
                    let texels: Vec<Vec<u8>> = chunk.par_iter().map(|&b| g.brick_texels(v, &map, b)).collect();
                    for (&b, t) in chunk.iter().zip(&texels) {
                        let o = layout.origin(pages[br.page_first as usize + b]);
                        queue.write_texture(
                            wgpu::TexelCopyTextureInfo {
                                texture: &pools[pool_index(slot.texels)],
                                mip_level: 0,
                                origin: wgpu::Origin3d { x: o[0], y: o[1], z: o[2] },
                                aspect: wgpu::TextureAspect::All,
                            },
                            t,
                            wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(p * map.bpp() as u32), rows_per_image: Some(p) },
                            wgpu::Extent3d { width: p, height: p, depth_or_array_layers: p },
                        );
                        staged += t.len() as u64;
                    }
                    if staged > 256 << 20 {
                        queue.submit([]);
                        staged = 0;
                    }
                }
                continue;
            }
            // In slabs of z of at most 64 MiB, each converted as it is written (no copy of the
            // whole volume) and submitted, so that staging memory stays bounded.
            let map = TexelMap::stored(v, slot.texels);
            let [nx, ny, nz] = v.dims;
            let plane = nx as u64 * ny as u64;
            let slab = ((64u64 << 20) / (plane * map.bpp())).clamp(1, nz as u64) as u32;
            let mut z0 = 0;
            while z0 < nz {
                let dz = slab.min(nz - z0);
                let range = (plane * z0 as u64) as usize..(plane * (z0 + dz) as u64) as usize;
                let bytes: std::borrow::Cow<[u8]> = match &v.data {
                    VoxelData::U8(d) => std::borrow::Cow::Borrowed(&d[range]),
                    _ => std::borrow::Cow::Owned(map.texel_bytes(&v.data, range)),
                };
                queue.write_texture(
                    wgpu::TexelCopyTextureInfo {
                        texture: if dense_index(slot.texels) == 1 { &texture16 } else { &texture },
                        mip_level: 0,
                        origin: wgpu::Origin3d { x: 0, y: 0, z: slot.z_offset + z0 },
                        aspect: wgpu::TextureAspect::All,
                    },
                    &bytes,
                    wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(nx * map.bpp() as u32), rows_per_image: Some(ny) },
                    wgpu::Extent3d { width: nx, height: ny, depth_or_array_layers: dz },
                );
                staged += bytes.len() as u64;
                if staged > 256 << 20 {
                    queue.submit([]);
                    staged = 0;
                }
                z0 += dz;
            }
        }
        scope.pop(|| {
            format!(
                "the volume atlases ({}x{}x{} R8Unorm, {}x{}x{} R16Float, brick pools {:?}, {:?} and {:?}, {}) and their upload",
                ext[0][0],
                ext[0][1],
                ext[0][2],
                ext[1][0],
                ext[1][1],
                ext[1][2],
                pool_layouts[0].size(),
                pool_layouts[1].size(),
                pool_layouts[2].size(),
                vrt_core::io::human_bytes(bytes)
            )
        })?;
        let view = texture.create_view(&Default::default());
        let view16 = texture16.create_view(&Default::default());
        let pool_views = [pools[0].create_view(&Default::default()), pools[1].create_view(&Default::default()), pools[2].create_view(&Default::default())];
        Ok(Self {
            texture,
            view,
            texture16,
            view16,
            size: ext[0],
            size16: ext[1],
            pools,
            pool_views,
            pool_layouts,
            pages: page_buffer,
            grids,
            slots,
            bytes,
            voxel_bytes,
            mc_ranges,
        })
    }
}

/// Where every volume goes (dense slot or bricks and residency) and what it costs, before any
/// GPU allocation.
pub struct AtlasPlan {
    pub slots: Vec<Option<AtlasSlot>>,
    /// Dense atlas sizes (8-bit, 16-bit).
    pub ext: [[u32; 3]; 2],
    pub grids: Vec<Option<BrickGrid>>,
    pub pool_layouts: [PoolLayout; 3],
    pub pages: Vec<u32>,
    /// Textures and page tables.
    pub bytes: u64,
    pub voxel_bytes: u64,
    /// Per volume: GPU bytes (dense texels, or resident bricks with aprons and the page table).
    pub per_volume: Vec<u64>,
    /// Per bricked volume: its macrocell texel ranges (uploaded in place of the GPU range pass).
    pub mc_ranges: Vec<Option<Vec<[f32; 2]>>>,
}

impl AtlasPlan {
    /// Plans the atlas for the used volumes, `bricked` ones in bricks of `options.brick_size`.
    pub fn new(scene: &Scene, used: &[bool], bricked: &[bool], options: &StorageOptions, max3d: u32) -> Result<Self, GpuError> {
        let n = scene.volumes.len();
        let mut slots = vec![None; n];
        let mut grids: Vec<Option<BrickGrid>> = vec![None; n];
        let mut per_volume = vec![0u64; n];
        let mut mc_ranges = vec![None; n];
        let mut ext = [[1u32, 1, 0]; 2];
        let mut pool_slots = [0u64; 3];
        let mut pages: Vec<u32> = Vec::new();
        let colours = colouring(scene);
        for (i, v) in scene.volumes.iter().enumerate() {
            if !used[i] {
                continue;
            }
            let texels = planned_texels(scene, &colours, options, i);
            let (vmin, vrange) = vrt_core::precision::atlas_value_range(v);
            let bpp = texels.bytes();
            let mut slot = AtlasSlot { texels, z_offset: 0, dims: v.dims, value_min: vmin, value_range: vrange, bricks: None };
            if bricked[i] {
                let map = TexelMap::stored(v, texels);
                let (mc_dims, mc) = macrocell_texel_ranges(v, &map, MACROCELL);
                let mut g = BrickGrid::new(v.dims, options.brick_size, MACROCELL, mc_dims, &mc);
                g.resident = g.needed(&instance_needs(scene, i, &slot), options.sparse, colours[i]);
                let k = pool_index(texels);
                let first = pages.len() as u32;
                pages.extend(g.pages(pool_slots[k] as u32));
                pool_slots[k] += g.resident_count() as u64;
                let p = options.brick_size as u64 + 1;
                per_volume[i] = g.resident_count() as u64 * p * p * p * bpp + g.count() as u64 * 4;
                slot.bricks = Some(BrickRef { page_first: first, dims: g.dims, brick: options.brick_size });
                grids[i] = Some(g);
                mc_ranges[i] = Some(mc);
            } else {
                let e = &mut ext[dense_index(texels)];
                slot.z_offset = e[2];
                e[0] = e[0].max(v.dims[0]);
                e[1] = e[1].max(v.dims[1]);
                e[2] += v.dims[2];
                per_volume[i] = v.voxel_count() * bpp;
            }
            slots[i] = Some(slot);
        }
        for e in ext.iter_mut() {
            e[2] = e[2].max(1);
        }
        let p = options.brick_size + 1;
        let mut pool_layouts = [PoolLayout { p, grid: [1, 1, 1] }; 3];
        for k in 0..3 {
            if pool_slots[k] == 0 {
                // 3 texels on a side: an empty pool's placeholder, off the powers of two as every
                // real pool is ((B + 1) x slots, B + 1 odd; see `util::npot_textures`).
                pool_layouts[k] = PoolLayout { p: 3, grid: [1, 1, 1] };
                continue;
            }
            pool_layouts[k] = PoolLayout::plan(pool_slots[k], p, max3d).ok_or_else(|| {
                GpuError::Limits(format!(
                    "the {} resident bricks of {p}³ texels ({} volumes) do not fit a brick pool within this GPU's largest 3D texture ({max3d} on a side); downsample or crop the volumes (vrt render --downsample 2, or --region x0:x1,y0:y1,z0:z1)",
                    pool_slots[k],
                    ["8-bit", "16-bit", "32-bit"][k]
                ))
            })?;
        }
        if (pages.len() as u64) * 4 > u32::MAX as u64 {
            return Err(GpuError::Limits(format!("{} brick pages are more than one buffer holds; use larger bricks", pages.len())));
        }
        let texels = |e: [u32; 3]| e.iter().map(|&x| x as u64).product::<u64>();
        let pool_bytes = pool_layouts[0].texels() + 2 * pool_layouts[1].texels() + 4 * pool_layouts[2].texels();
        let bytes = texels(ext[0]) + 2 * texels(ext[1]) + pool_bytes + pages.len() as u64 * 4;
        let voxel_bytes: u64 = scene.volumes.iter().zip(&slots).filter_map(|(v, s)| s.map(|s| v.voxel_count() * s.texels.bytes())).sum();
        Ok(Self { slots, ext, grids, pool_layouts, pages, bytes, voxel_bytes, per_volume, mc_ranges })
    }

    /// Per volume: name, storage and bytes.
    pub fn describe(&self, scene: &Scene) -> String {
        let mut parts = Vec::new();
        for (i, v) in scene.volumes.iter().enumerate() {
            let Some(s) = self.slots[i] else { continue };
            let how = match &self.grids[i] {
                Some(g) => format!("{} of {} bricks resident", g.resident_count(), g.count()),
                None => "dense".to_string(),
            };
            parts.push(format!("{}: {} at {}-bit, {how}", v.name, vrt_core::io::human_bytes(self.per_volume[i]), s.texels.bits()));
        }
        parts.join("; ")
    }
}

/// Empty-space skipping: per macrocell of every used volume its texel range (with a one-voxel
/// apron), and per cell of every uploaded volume instance the largest extinction its transfer
/// function gives that range (f32 bits, 0 = empty).
pub struct MacrocellGrid {
    pub minmax: wgpu::Buffer,
    pub cells: wgpu::Buffer,
    /// Per scene volume: its grid dims and first entry in `minmax`.
    pub per_volume: Vec<Option<([u32; 3], u32)>>,
}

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
    /// The GPU record of instance `k`, derived from this state (all zero when not uploaded).
    pub fn gpu_info(&self, k: usize, atlas: &VolumeAtlas, ao_size: [u32; 3], shadow_size: [u32; 3]) -> GpuVolumeInfo {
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
            ..Default::default()
        };
        if let Some(b) = slot.bricks {
            let pool = atlas.pool_layouts[pool_index(slot.texels)];
            info.atlas16 |= ATLAS_BRICKED;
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
        let (iso_levels, iso_count) = crate::iso::job_levels(isos, self.iso_first, self.iso_count);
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

/// Every volume instance's state and GPU record, LUTs, isosurface levels and clipping planes.
pub struct VolumeInstances {
    pub states: Vec<VolumeInstanceState>,
    /// The GPU records, as last written (derived from `states`).
    pub infos: Vec<GpuVolumeInfo>,
    pub info_buffer: wgpu::Buffer,
    pub lut_buffer: wgpu::Buffer,
    pub isos: Vec<GpuIsoLevel>,
    pub iso_buffer: wgpu::Buffer,
    /// The `clips` buffer's contents (fixed layout, see [`crate::clip`]) and the scene block's counts.
    pub clips: crate::clip::ClipData,
    pub clip_buffer: wgpu::Buffer,
    /// The scene-wide clipping planes, as last written.
    pub scene_clip_planes: Vec<vrt_core::SceneClipPlane>,
}

/// The precomputed volume AO: an R8Unorm atlas of every instance's occlusion (slots in
/// [`VolumeInstanceState::ao_slot`]), allocated when the scene is prepared with AO on.
pub struct AoAtlas {
    pub texture: wgpu::Texture,
    pub view: wgpu::TextureView,
    pub size: [u32; 3],
    /// What it was last built for.
    pub built: Cell<Option<AoKey>>,
    /// Bumped on every change of what the occlusion depends on (transfer functions, isosurface
    /// display); part of the key.
    pub generation: Cell<u64>,
}

impl AoAtlas {
    /// Forgets the current build (a transfer function or display changed).
    pub fn invalidate(&self) {
        self.generation.set(self.generation.get() + 1);
    }
}

/// The light atlas of volume self-shadowing: per instance with `VolumeDisplay::shadows`, the
/// transmittance towards each of the first four lights on its light grid (`Rgba8Unorm`, one
/// channel per light; slots in [`VolumeInstanceState::shadow_slot`]), built on the GPU by
/// [`crate::passes::light_volume`] when something it depends on changed. Holds the light pass's
/// own frame uniform and scene bind group (the same resources with that uniform).
pub struct ShadowAtlas {
    pub texture: wgpu::Texture,
    pub view: wgpu::TextureView,
    pub size: [u32; 3],
    /// The light pass's frame uniform (the frame's values with the light step).
    pub frame_buffer: wgpu::Buffer,
    pub bind_group: wgpu::BindGroup,
    /// What it was last built for.
    pub built: RefCell<Option<ShadowKey>>,
    /// Bumped on every change of what the transmittance depends on besides the lights and the
    /// frame (transfer functions, isosurfaces, clipping, display).
    pub generation: Cell<u64>,
}

/// What the light atlas depends on besides the voxels: the light pass's frame uniform (camera
/// fields cleared), the lights and [`ShadowAtlas::generation`].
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
    /// Forgets the current build.
    pub fn invalidate(&self) {
        self.generation.set(self.generation.get() + 1);
    }
    /// Texels allotted to light grids.
    pub fn bytes(&self) -> u64 {
        self.size.iter().map(|&x| x as u64).product::<u64>() * 4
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
    pub sums: wgpu::Buffer,
    /// Tables held (0: not allocated).
    pub layers: u32,
    /// Why the tables are not there although the scene asked for them.
    pub unavailable: Option<String>,
    /// What they were last built for: (step size bits, generation).
    pub built: Cell<Option<(u32, u64)>>,
    /// Bumped on every LUT rewrite.
    pub generation: Cell<u64>,
}

impl PreintTables {
    /// The tables of `layers` LUTs from `luts` (the LUT buffer's contents), or placeholders when
    /// `wanted` is off or they do not fit (then `unavailable` says why).
    fn new(device: &wgpu::Device, limits: &wgpu::Limits, wanted: bool, layers: u32, luts: &[[f32; 4]]) -> Self {
        use crate::passes::preintegration::{prefix_sums, MAX_TABLES, TABLE_SIZE};
        let max_layers = limits.max_texture_array_layers.min(MAX_TABLES);
        let mut unavailable = None;
        if wanted && layers > max_layers {
            unavailable = Some(format!(
                "the scene has {layers} transfer-function LUTs but at most {max_layers} pre-integration tables fit (adapter limit {} array layers, vrt's budget {MAX_TABLES}); the march keeps midpoint samples. Use fewer distinct transfer functions",
                limits.max_texture_array_layers
            ));
        }
        if wanted && TABLE_SIZE > limits.max_texture_dimension_2d {
            unavailable = Some(format!("the {TABLE_SIZE}^2 pre-integration tables exceed this GPU's largest 2D texture ({})", limits.max_texture_dimension_2d));
        }
        let on = wanted && layers > 0 && unavailable.is_none();
        let (size, layers) = if on { (TABLE_SIZE, layers) } else { (1, 0) };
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
        let sums: Vec<[f32; 4]> = if on { luts[..(layers as usize * LUT_SIZE)].chunks(LUT_SIZE).flat_map(prefix_sums).collect() } else { Vec::new() };
        Self {
            texture,
            view,
            sums: storage_buffer(device, "pre-integration sums", &sums),
            layers,
            unavailable,
            built: Cell::new(None),
            generation: Cell::new(0),
        }
    }
    /// Bytes of the tables and sums.
    pub fn bytes(&self) -> u64 {
        let t = crate::passes::preintegration::TABLE_SIZE as u64;
        self.layers as u64 * (t * t * 8 + LUT_SIZE as u64 * 16)
    }
}

/// Surfaces: the BVH, triangles, instances, molecule primitives and the materials.
pub struct SurfaceData {
    pub nodes: wgpu::Buffer,
    pub triangles: wgpu::Buffer,
    pub tri_attrs: wgpu::Buffer,
    pub instances: wgpu::Buffer,
    pub volume_instances: wgpu::Buffer,
    pub spheres: wgpu::Buffer,
    pub cylinders: wgpu::Buffer,
    pub prim_refs: wgpu::Buffer,
    /// Mesh, override and molecule materials (the first `base_materials`), then one per isosurface.
    pub materials: Vec<GpuMaterial>,
    pub base_materials: usize,
    pub material_buffer: wgpu::Buffer,
}

/// The scene's lights.
pub struct LightBuffer {
    pub lights: Vec<GpuLight>,
    pub buffer: wgpu::Buffer,
    /// Lights the buffer holds room for.
    pub capacity: usize,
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

/// A scene's structure: what needs a new upload when it changes (volumes, meshes, molecules,
/// instances, transforms, visibility, the number of isosurfaces of each volume instance and
/// which volume colours it, if any; not clipping, whose buffer has room for every plane). Data arrays are compared by identity (address and length), not content:
/// after editing voxels, vertices or atoms in place, prepare again.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneSnapshot {
    volumes: Vec<(usize, usize, [u32; 3], Vec3, Mat3)>,
    meshes: Vec<(usize, usize, usize, usize, Vec<vrt_core::Material>)>,
    molecules: Vec<(usize, usize, usize, usize)>,
    volume_instances: Vec<VolumeInstanceKey>,
    mesh_instances: Vec<(usize, bool, Mat4, Option<vrt_core::Material>)>,
    molecule_instances: Vec<vrt_core::MoleculeInstance>,
}

fn data_identity(d: &VoxelData) -> (usize, usize) {
    match d {
        VoxelData::U8(v) => (v.as_ptr() as usize, v.len()),
        VoxelData::I8(v) => (v.as_ptr() as usize, v.len()),
        VoxelData::U16(v) => (v.as_ptr() as usize, v.len()),
        VoxelData::I16(v) => (v.as_ptr() as usize, v.len()),
        VoxelData::F32(v) => (v.as_ptr() as usize, v.len()),
    }
}

type VolumeKey = (usize, usize, [u32; 3], Vec3, Mat3);
type MeshKey = (usize, usize, usize, usize);

fn volume_key(v: &Volume) -> VolumeKey {
    let (p, n) = data_identity(&v.data);
    (p, n, v.dims, v.origin, v.axes)
}
fn mesh_key(m: &vrt_core::Mesh) -> MeshKey {
    (m.positions.as_ptr() as usize, m.positions.len(), m.indices.as_ptr() as usize, m.indices.len())
}
fn molecule_key(m: &vrt_core::Molecule) -> (usize, usize, usize, usize) {
    (m.atoms.as_ptr() as usize, m.atoms.len(), m.bonds.as_ptr() as usize, m.bonds.len())
}
type VolumeInstanceKey = (usize, bool, Mat4, usize, Option<usize>);
fn volume_instance_key(v: &vrt_core::VolumeInstance) -> VolumeInstanceKey {
    (v.volume, v.visible, v.transform, v.display.isosurfaces.len(), v.display.color_by.map(|c| c.volume))
}
fn mesh_instance_key(m: &vrt_core::MeshInstance) -> (usize, bool, Mat4, Option<vrt_core::Material>) {
    (m.mesh, m.visible, m.transform, m.material_override)
}

/// Element-wise equality of a snapshot's list with the keys of a scene's list.
fn same<T, K: PartialEq>(snap: &[K], items: &[T], key: impl Fn(&T) -> K) -> bool {
    snap.len() == items.len() && snap.iter().zip(items).all(|(k, t)| *k == key(t))
}

impl SceneSnapshot {
    pub fn of(scene: &Scene) -> Self {
        Self {
            volumes: scene.volumes.iter().map(volume_key).collect(),
            meshes: scene
                .meshes
                .iter()
                .map(|m| (m.positions.as_ptr() as usize, m.positions.len(), m.indices.as_ptr() as usize, m.indices.len(), m.materials.clone()))
                .collect(),
            molecules: scene.molecules.iter().map(molecule_key).collect(),
            volume_instances: scene.volume_instances.iter().map(volume_instance_key).collect(),
            mesh_instances: scene.mesh_instances.iter().map(mesh_instance_key).collect(),
            molecule_instances: scene.molecule_instances.clone(),
        }
    }

    /// Whether `scene` has this structure (the same as `*self == SceneSnapshot::of(scene)`,
    /// without building a snapshot: the viewer asks every frame).
    pub fn matches(&self, scene: &Scene) -> bool {
        same(&self.volumes, &scene.volumes, volume_key)
            && self.meshes.len() == scene.meshes.len()
            && self.meshes.iter().zip(&scene.meshes).all(|(k, m)| (k.0, k.1, k.2, k.3) == mesh_key(m) && k.4 == m.materials)
            && same(&self.molecules, &scene.molecules, molecule_key)
            && same(&self.volume_instances, &scene.volume_instances, volume_instance_key)
            && same(&self.mesh_instances, &scene.mesh_instances, mesh_instance_key)
            && self.molecule_instances == scene.molecule_instances
    }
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

/// A scene on the GPU: everything the passes bind at `@group(0)`.
pub struct PreparedScene {
    pub accel: SceneAccel,
    pub surfaces: SurfaceData,
    pub atlas: VolumeAtlas,
    pub volumes: VolumeInstances,
    pub macrocells: MacrocellGrid,
    pub ao: AoAtlas,
    pub shadow: ShadowAtlas,
    pub preint: PreintTables,
    pub lights: LightBuffer,
    pub frame_buffer: wgpu::Buffer,
    pub bind_group: wgpu::BindGroup,
    pub memory: GpuMemory,
    /// The structure it was prepared from.
    pub snapshot: SceneSnapshot,
    /// The storage options it was prepared with.
    pub storage: StorageOptions,
    /// Prepared with AO on (AO slots were allotted).
    ao_prepared: bool,
    features: SceneFeatures,
}

impl PreparedScene {
    /// Validates, checks GPU limits and uploads the scene.
    pub fn new(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        scene: &Scene,
        layout: &wgpu::BindGroupLayout,
        mc_pass: &MacrocellPass,
        storage: &StorageOptions,
    ) -> Result<Self, GpuError> {
        scene.validate()?;
        let limits = device.limits();
        let accel = SceneAccel::build(scene)?;
        let (mut materials, mesh_instances, tri_attrs) = surface_records(scene, &accel)?;
        let base_materials = materials.len();
        check_surface_sizes(&limits, &accel, mesh_instances.len(), tri_attrs.len())?;
        let mut atlas = VolumeAtlas::new(device, queue, scene, &limits, storage)?;

        // Per-volume macrocell grids (texel ranges computed on the GPU below).
        let mut per_volume = vec![None; scene.volumes.len()];
        let mut minmax_len = 0u32;
        for (i, v) in scene.volumes.iter().enumerate() {
            if atlas.slots[i].is_some() {
                let d = v.dims.map(|n| n.div_ceil(MACROCELL));
                per_volume[i] = Some((d, minmax_len));
                minmax_len += d[0] * d[1] * d[2];
            }
        }
        // Per-instance state: LUT and macrocell ranges, AO slots, isosurfaces, clipping.
        let mut states: Vec<VolumeInstanceState> = Vec::with_capacity(scene.volume_instances.len());
        let (mut lut_len, mut cell_count) = (0u32, 0u32);
        // One LUT and classification per instance, unless that would not fit the storage-buffer
        // binding: then instances of the same volume, transfer function, DVR switch and
        // isosurface levels share them (10,000 copies of a map need one).
        let uploaded = scene.volume_instances.iter().filter(|vi| atlas.slots[vi.volume].is_some()).count() as u64;
        let share = uploaded * (LUT_SIZE as u64) * 16 > limits.max_storage_buffer_binding_size;
        let mut shared_by: std::collections::HashMap<String, (u32, u32, usize)> = std::collections::HashMap::new();
        let (mut bx, mut by, mut bz) = (1u32, 1u32, 0u32);
        let (mut sx, mut sy, mut sz) = (1u32, 1u32, 0u32);
        for vi in &scene.volume_instances {
            let v = &scene.volumes[vi.volume];
            let slot = atlas.slots[vi.volume];
            let mut st = VolumeInstanceState {
                volume: vi.volume,
                slot,
                transfer: vi.transfer.clone(),
                display: vi.display.clone(),
                lut_first: 0,
                first_macrocell: 0,
                mc_dims: [0; 3],
                reference_length: reference_length(v, &vi.transform),
                ao_slot: None,
                shadow_slot: None,
                iso_first: 0,
                iso_count: 0,
                clip_first: 0,
                clip_count: 0,
                color: None,
                shared: false,
            };
            if slot.is_some() {
                let (mc_dims, _) = per_volume[vi.volume].expect("an uploaded volume has cells");
                st.mc_dims = mc_dims;
                let key = share.then(|| {
                    let levels: Vec<u32> = vi.display.isosurfaces.iter().map(|s| s.level.to_bits()).collect();
                    format!("{}|{:?}|{}|{levels:?}", vi.volume, vi.transfer, vi.display.dvr)
                });
                match key.as_ref().and_then(|k| shared_by.get(k)) {
                    Some(&(lut, cells, owner)) => {
                        st.lut_first = lut;
                        st.first_macrocell = cells;
                        st.shared = true;
                        states[owner].shared = true;
                    }
                    None => {
                        st.lut_first = lut_len;
                        st.first_macrocell = cell_count;
                        if let Some(k) = key {
                            shared_by.insert(k, (lut_len, cell_count, states.len()));
                        }
                        lut_len += LUT_SIZE as u32;
                        cell_count += mc_dims[0] * mc_dims[1] * mc_dims[2];
                    }
                }
                if scene.settings.ao.enabled {
                    let d = ao_dims(v.dims);
                    st.ao_slot = Some(AoSlot { z_offset: bz, dims: d });
                    bx = bx.max(d[0]);
                    by = by.max(d[1]);
                    bz += d[2];
                }
                if vi.display.shadows {
                    let (d, factor) = crate::passes::light_volume::light_dims(v.dims);
                    st.shadow_slot = Some(ShadowSlot { z_offset: sz, dims: d, factor });
                    sx = sx.max(d[0]);
                    sy = sy.max(d[1]);
                    sz += d[2];
                }
            }
            states.push(st);
        }
        // Colour-map LUTs after every transfer-function LUT.
        let tf_lut_blocks = lut_len / LUT_SIZE as u32;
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
        let bz = bz.max(1);
        let sz = sz.max(1);
        let max3d = limits.max_texture_dimension_3d;
        if sz > max3d {
            return Err(GpuError::Limits(format!(
                "the light grids of the self-shadowed volumes stack to {sz} slices but this GPU's largest 3D texture is {max3d}; turn self-shadowing off for some volumes"
            )));
        }
        if bz > max3d {
            return Err(GpuError::Limits(format!(
                "the AO volumes stack to {bz} slices but this GPU's largest 3D texture is {max3d}; turn AO off or use fewer volumes"
            )));
        }
        let isos = crate::iso::levels(&mut states, &mut materials, material_gpu);
        let clips = crate::clip::half_spaces(scene, &mut states);
        let (mut ao_size, mut shadow_size) = ([bx, by, bz], [sx, sy, sz]);
        if npot_textures(device) {
            ao_size = ao_size.map(|d| npot(d, max3d));
            shadow_size = shadow_size.map(|d| npot(d, max3d));
        }
        let infos: Vec<GpuVolumeInfo> = states.iter().enumerate().map(|(k, st)| st.gpu_info(k, &atlas, ao_size, shadow_size)).collect();
        let mut luts: Vec<[f32; 4]> = Vec::with_capacity(lut_len as usize);
        for st in states.iter().filter(|s| s.slot.is_some()) {
            // Each LUT once (shared ones at their first instance), in lut_first order.
            if st.lut_first as usize == luts.len() {
                luts.extend(instance_lut(&st.transfer, &st.display));
            }
        }
        for st in &states {
            if let (Some(_), Some(cb)) = (st.color, &st.display.color_by) {
                luts.extend(color_lut(cb));
            }
        }
        crate::gpu_error::check_buffer_sizes(
            &limits,
            &[
                ("volume instances", (accel.volume_instances.len() * std::mem::size_of::<vrt_core::accel::GpuInstance>()) as u64, "use fewer volume instances"),
                ("materials", (materials.len() * std::mem::size_of::<GpuMaterial>()) as u64, "use fewer materials"),
                ("volume info", (infos.len() * std::mem::size_of::<GpuVolumeInfo>()) as u64, "use fewer volume instances"),
                ("transfer-function LUTs", (luts.len() * 16) as u64, "use fewer volume instances or fewer distinct transfer functions (each holds a 16 KiB LUT; instances of one volume with the same transfer function share theirs when one each does not fit)"),
                ("macrocells", (cell_count as u64) * 4, "use fewer or smaller volume instances"),
                ("macrocell ranges", (minmax_len as u64) * 8, "use fewer or smaller volumes"),
                ("clipping half-spaces", (clips.half_spaces.len() * 16) as u64, "use fewer volume instances"),
            ],
        )?;
        let scope = ErrorScope::push(device);
        // COPY_SRC: tests read the occlusion back.
        let ao_texture = texture_3d(device, "ao atlas", ao_size, wgpu::TextureFormat::R8Unorm, wgpu::TextureUsages::COPY_SRC);
        let ao =
            AoAtlas { view: ao_texture.create_view(&Default::default()), texture: ao_texture, size: ao_size, built: Cell::new(None), generation: Cell::new(0) };
        let frame_uniform = |label| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: std::mem::size_of::<GpuFrame>() as u64,
                // STORAGE: bound as a storage buffer on CPU adapters (`bindings::FrameBlock`).
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            })
        };
        let frame_buffer = frame_uniform("frame");
        let shadow_frame = frame_uniform("light volume frame");
        let shadow_texture = texture_3d(device, "light atlas", shadow_size, wgpu::TextureFormat::Rgba8Unorm, wgpu::TextureUsages::COPY_SRC);
        let shadow_view = shadow_texture.create_view(&Default::default());
        let preint = PreintTables::new(device, &limits, scene.settings.preintegrate, tf_lut_blocks, &luts);
        if materials.is_empty() {
            materials.push(material_gpu(&Default::default()));
        }
        let surfaces = SurfaceData {
            nodes: storage_buffer(device, "bvh nodes", &accel.nodes),
            triangles: storage_buffer(device, "triangles", &accel.triangles),
            tri_attrs: storage_buffer(device, "triangle attributes", &tri_attrs),
            instances: storage_buffer(device, "surface instances", &mesh_instances),
            volume_instances: storage_buffer(device, "volume instances", &accel.volume_instances),
            spheres: storage_buffer(device, "molecule spheres", &accel.spheres),
            cylinders: storage_buffer(device, "molecule cylinders", &accel.cylinders),
            prim_refs: storage_buffer(device, "molecule primitive references", &accel.prim_refs),
            material_buffer: storage_buffer(device, "materials", &materials),
            materials,
            base_materials,
        };
        let gpu_lights: Vec<GpuLight> = scene.lights.iter().map(light_gpu).collect();
        let lights = LightBuffer { buffer: storage_buffer(device, "lights", &gpu_lights), capacity: gpu_lights.len(), lights: gpu_lights };
        let volumes = VolumeInstances {
            info_buffer: storage_buffer(device, "volume info", &infos),
            lut_buffer: storage_buffer(device, "luts", &luts),
            iso_buffer: storage_buffer(device, "isosurfaces", &isos),
            clip_buffer: storage_buffer(device, "clipping half-spaces", &clips.half_spaces),
            scene_clip_planes: scene.clip_planes.clone(),
            states,
            infos,
            isos,
            clips,
        };
        let macrocells = MacrocellGrid {
            minmax: storage_buffer(device, "macrocell ranges", &vec![[0f32; 2]; minmax_len as usize]),
            cells: storage_buffer(device, "macrocells", &vec![0u32; cell_count as usize]),
            per_volume,
        };
        for (i, c) in macrocells.per_volume.iter().enumerate() {
            if let (Some((d, base)), Some(slot)) = (c, atlas.slots[i]) {
                if slot.bricks.is_some() {
                    // Bricked: the ranges come from the CPU (the pass reads a dense atlas).
                    let ranges = atlas.mc_ranges[i].take().expect("a bricked volume has its ranges");
                    queue.write_buffer(&macrocells.minmax, *base as u64 * 8, bytemuck::cast_slice(&ranges));
                    continue;
                }
                let job =
                    MacrocellJob { dims: slot.dims, atlas_z: slot.z_offset, mc_dims: *d, macrocell_size: MACROCELL, first_minmax: *base, ..Default::default() };
                mc_pass.run(device, queue, atlas.view_of(&slot), &macrocells.minmax, &volumes.lut_buffer, &macrocells.cells, &job, false);
            }
        }
        let mut classified = std::collections::HashSet::new();
        for st in &volumes.states {
            let base = macrocells.per_volume[st.volume].map_or(0, |c| c.1);
            if st.slot.is_some() && !classified.insert(st.first_macrocell) {
                continue; // shared with an instance already classified
            }
            if let Some(job) = st.classify_job(base, &volumes.isos) {
                mc_pass.run(device, queue, &atlas.view, &macrocells.minmax, &volumes.lut_buffer, &macrocells.cells, &job, true);
            }
        }
        let sampler = linear_clamp_sampler(device, "linear clamp");
        use wgpu::BindingResource::{Sampler, TextureView};
        // The scene group, with the given frame uniform (the light pass has its own).
        let scene_group = |frame: &wgpu::Buffer| {
            bindings::bind_group(
                device,
                layout,
                vec![
                    ("frame", frame.as_entire_binding()),
                    ("nodes", surfaces.nodes.as_entire_binding()),
                    ("triangles", surfaces.triangles.as_entire_binding()),
                    ("tri_attrs", surfaces.tri_attrs.as_entire_binding()),
                    ("surface_instances", surfaces.instances.as_entire_binding()),
                    ("volume_instances", surfaces.volume_instances.as_entire_binding()),
                    ("materials", surfaces.material_buffer.as_entire_binding()),
                    ("lights", lights.buffer.as_entire_binding()),
                    ("volumes", volumes.info_buffer.as_entire_binding()),
                    ("luts", volumes.lut_buffer.as_entire_binding()),
                    ("atlas", TextureView(&atlas.view)),
                    ("atlas16", TextureView(&atlas.view16)),
                    ("linear_clamp", Sampler(&sampler)),
                    ("macrocells", macrocells.cells.as_entire_binding()),
                    ("ao_atlas", TextureView(&ao.view)),
                    ("spheres", surfaces.spheres.as_entire_binding()),
                    ("cylinders", surfaces.cylinders.as_entire_binding()),
                    ("prim_refs", surfaces.prim_refs.as_entire_binding()),
                    ("isos", volumes.iso_buffer.as_entire_binding()),
                    ("clips", volumes.clip_buffer.as_entire_binding()),
                    ("shadow_atlas", TextureView(&shadow_view)),
                    ("bricks", TextureView(&atlas.pool_views[0])),
                    ("bricks16", TextureView(&atlas.pool_views[1])),
                    ("bricks32", TextureView(&atlas.pool_views[2])),
                    ("pages", atlas.pages.as_entire_binding()),
                    ("preint_sums", preint.sums.as_entire_binding()),
                    ("preint_table", TextureView(&preint.view)),
                ],
            )
        };
        let bind_group = scene_group(&frame_buffer)?;
        let shadow = ShadowAtlas {
            bind_group: scene_group(&shadow_frame)?,
            frame_buffer: shadow_frame,
            texture: shadow_texture,
            view: shadow_view,
            size: shadow_size,
            built: RefCell::new(None),
            generation: Cell::new(0),
        };
        let ao_bytes = bx as u64 * by as u64 * bz as u64 + shadow.bytes() + preint.bytes();
        let buffers = [
            &surfaces.nodes,
            &surfaces.triangles,
            &surfaces.tri_attrs,
            &surfaces.instances,
            &surfaces.volume_instances,
            &surfaces.spheres,
            &surfaces.cylinders,
            &surfaces.prim_refs,
            &surfaces.material_buffer,
            &lights.buffer,
            &volumes.info_buffer,
            &volumes.lut_buffer,
            &volumes.iso_buffer,
            &volumes.clip_buffer,
            &macrocells.minmax,
            &macrocells.cells,
            &frame_buffer,
            &shadow.frame_buffer,
        ];
        let buffer_bytes: u64 = buffers.iter().map(|b| b.size()).sum();
        scope.pop(|| {
            format!(
                "the scene buffers ({} in all, AO atlas {bx}x{by}x{bz}, light atlas {sx}x{sy}x{sz}) and the scene bind group",
                vrt_core::io::human_bytes(ao_bytes + buffer_bytes)
            )
        })?;
        let memory = GpuMemory { gpu_bytes: atlas.bytes + ao_bytes + buffer_bytes, atlas_bytes: atlas.bytes, voxel_bytes: atlas.voxel_bytes };
        Ok(Self {
            snapshot: SceneSnapshot::of(scene),
            storage: *storage,
            ao_prepared: scene.settings.ao.enabled,
            features: SceneFeatures::of(&volumes.states),
            accel,
            surfaces,
            atlas,
            volumes,
            macrocells,
            ao,
            shadow,
            preint,
            lights,
            frame_buffer,
            bind_group,
            memory,
        })
    }

    /// Whether `scene` differs from this upload in more than [`crate::Renderer::update`] can
    /// rewrite in place (its structure, more lights than there is room for, or AO turned on
    /// for a scene prepared without it).
    pub fn needs_prepare(&self, scene: &Scene) -> bool {
        (scene.settings.ao.enabled && !self.ao_allocated())
            || (scene.settings.preintegrate && !self.preint_allocated())
            || scene.lights.len() > self.lights.capacity
            || !self.snapshot.matches(scene)
            || self.needs_light_grid(scene)
    }
    /// Some uploaded instance turned self-shadowing on but has no light grid.
    fn needs_light_grid(&self, scene: &Scene) -> bool {
        scene.volume_instances.iter().zip(&self.volumes.states).any(|(vi, st)| vi.display.shadows && st.slot.is_some() && st.shadow_slot.is_none())
    }
    /// Whether the scene was prepared with pre-integration on (it holds its tables, or they
    /// did not fit: asking again would not help).
    fn preint_allocated(&self) -> bool {
        self.preint.layers > 0 || self.preint.unavailable.is_some() || self.volumes.states.iter().all(|s| s.slot.is_none())
    }
    /// Whether frames can use pre-integrated transfer functions (the tables are allocated).
    pub fn preint_ready(&self) -> bool {
        self.preint.layers > 0
    }
    /// Why pre-integration is unavailable although the scene was prepared with it on (too many
    /// LUTs for the adapter's array layers or vrt's budget).
    pub fn preint_unavailable(&self) -> Option<&str> {
        self.preint.unavailable.as_deref()
    }
    /// Whether the scene was prepared with AO on (it holds an AO atlas, possibly empty).
    fn ao_allocated(&self) -> bool {
        self.ao_prepared
    }

    /// Some visible volume instance has isosurfaces, lit DVR, self-shadowing or colour by a
    /// second volume (selects the primary pipeline).
    pub fn has_iso(&self) -> bool {
        self.features.iso
    }
    /// Some visible volume instance has isosurface levels.
    pub fn has_iso_levels(&self) -> bool {
        self.features.iso_levels
    }
    /// Some visible volume instance is self-shadowed (needs the light atlas).
    pub fn has_self_shadows(&self) -> bool {
        self.features.self_shadows
    }
    /// Some uploaded volume is bricked (needs the page-table path).
    pub fn has_bricks(&self) -> bool {
        self.features.bricks
    }
    /// Derives the features from the instance states again (after `Renderer::update` changed
    /// displays); the frame reads the cached ones.
    pub(crate) fn refresh_features(&mut self) {
        self.features = SceneFeatures::of(&self.volumes.states);
    }
    /// Forgets what the precomputed AO and light atlas were built for (a transfer function,
    /// isosurface or clipping plane changed).
    pub(crate) fn invalidate_derived(&self) {
        self.ao.invalidate();
        self.shadow.invalidate();
    }
    /// Whether the scene holds a precomputed AO volume (prepared with AO on).
    pub fn has_ao_volume(&self) -> bool {
        self.volumes.states.iter().any(|s| s.ao_slot.is_some())
    }
    pub fn mesh_instance_count(&self) -> u32 {
        self.accel.mesh_instances.len() as u32
    }
    pub fn volume_instance_count(&self) -> u32 {
        self.accel.volume_instances.len() as u32
    }
    /// The transfer function instance `k` was last uploaded with.
    pub fn transfer(&self, k: usize) -> Option<&TransferFunction> {
        self.volumes.states.get(k).map(|s| &s.transfer)
    }

    /// Rewrites instance `k`'s record from its state.
    pub(crate) fn write_info(&mut self, queue: &wgpu::Queue, k: usize) {
        let info = self.volumes.states[k].gpu_info(k, &self.atlas, self.ao.size, self.shadow.size);
        self.volumes.infos[k] = info;
        queue.write_buffer(&self.volumes.info_buffer, (k * std::mem::size_of::<GpuVolumeInfo>()) as u64, bytemuck::bytes_of(&info));
    }

    /// Rewrites instance `k`'s LUT from its state (and its pre-integration sums, marking the
    /// tables for a rebuild).
    pub(crate) fn write_lut(&self, queue: &wgpu::Queue, k: usize) {
        let st = &self.volumes.states[k];
        let lut = instance_lut(&st.transfer, &st.display);
        queue.write_buffer(&self.volumes.lut_buffer, st.lut_first as u64 * 16, bytemuck::cast_slice(&lut));
        if self.preint.layers > 0 {
            let sums = crate::passes::preintegration::prefix_sums(&lut);
            queue.write_buffer(&self.preint.sums, st.lut_first as u64 * 16, bytemuck::cast_slice(&sums));
            self.preint.generation.set(self.preint.generation.get() + 1);
        }
    }

    /// Rewrites instance `k`'s colour-map LUT from its state (when it is coloured by a volume).
    pub(crate) fn write_color_lut(&self, queue: &wgpu::Queue, k: usize) {
        let st = &self.volumes.states[k];
        if let (Some(c), Some(cb)) = (st.color, &st.display.color_by) {
            queue.write_buffer(&self.volumes.lut_buffer, c.lut_first as u64 * 16, bytemuck::cast_slice(&color_lut(cb)));
        }
    }

    /// Classifies instance `k`'s macrocells again (after its LUT or levels changed).
    pub(crate) fn reclassify(&self, device: &wgpu::Device, queue: &wgpu::Queue, mc_pass: &MacrocellPass, k: usize) {
        let st = &self.volumes.states[k];
        let base = self.macrocells.per_volume[st.volume].map_or(0, |c| c.1);
        if let Some(job) = st.classify_job(base, &self.volumes.isos) {
            mc_pass.run(device, queue, &self.atlas.view, &self.macrocells.minmax, &self.volumes.lut_buffer, &self.macrocells.cells, &job, true);
        }
    }
}

/// Materials (each mesh's, instance overrides, molecule representations), the surface instance
/// array (mesh instances, then molecule instances) and per-triangle normals and material.
/// Materials, surface instances and per-triangle attributes (see [`surface_records`]).
type SurfaceRecords = (Vec<GpuMaterial>, Vec<vrt_core::accel::GpuInstance>, Vec<[u32; 4]>);

fn surface_records(scene: &Scene, accel: &SceneAccel) -> Result<SurfaceRecords, GpuError> {
    let mut materials = Vec::new();
    let mut mat_base = Vec::new();
    for m in &scene.meshes {
        mat_base.push(materials.len() as u32);
        materials.extend(m.materials.iter().map(material_gpu));
    }
    let mut instances = accel.mesh_instances.clone();
    for gi in &mut instances {
        gi.flags = 0;
        if let Some(mo) = &scene.mesh_instances[gi.index as usize].material_override {
            materials.push(material_gpu(mo));
            gi.flags = materials.len() as u32; // override index + 1
        }
    }
    // Molecule instances: their representations' materials (the colour comes from each
    // primitive), and the first one's index in the instance flags.
    let mut molecule_material_base = vec![0u32; scene.molecule_instances.len()];
    for (i, mi) in scene.molecule_instances.iter().enumerate() {
        molecule_material_base[i] = materials.len() as u32;
        materials.extend(mi.representations.iter().map(|r| material_gpu(&r.material)));
    }
    if materials.len() as u64 >= vrt_core::accel::MOLECULE_INSTANCE_FLAG as u64 {
        return Err(GpuError::Limits(format!("{} materials do not fit the 31-bit material index", materials.len())));
    }
    // The molecule TLAS's leaves are rebased past the mesh instances.
    for gi in &accel.molecule_instances {
        let mut gi = *gi;
        gi.flags = vrt_core::accel::MOLECULE_INSTANCE_FLAG | molecule_material_base[gi.index as usize];
        instances.push(gi);
    }
    let tri_attrs: Vec<[u32; 4]> = accel
        .triangles
        .iter()
        .map(|t| {
            let mesh = &scene.meshes[t.mesh as usize];
            let idx = mesh.indices[t.prim as usize];
            let n = idx.map(|i| oct_encode(mesh.normals[i as usize]));
            [n[0], n[1], n[2], mat_base[t.mesh as usize] + mesh.material_ids[t.prim as usize]]
        })
        .collect();
    Ok((materials, instances, tri_attrs))
}

/// The surface buffers against the binding limit, before anything large is allocated.
fn check_surface_sizes(limits: &wgpu::Limits, accel: &SceneAccel, instances: usize, tri_attrs: usize) -> Result<(), GpuError> {
    use std::mem::size_of;
    crate::gpu_error::check_buffer_sizes(
        limits,
        &[
            ("BVH nodes", (accel.nodes.len() * 80) as u64, "use a smaller mesh or molecule, or fewer instances"),
            ("triangles", (accel.triangles.len() * size_of::<vrt_core::accel::GpuTriangle>()) as u64, "use a smaller mesh"),
            ("triangle attributes", (tri_attrs * 16) as u64, "use a smaller mesh"),
            ("molecule spheres", (accel.spheres.len() * size_of::<vrt_core::accel::GpuSphere>()) as u64, "use a smaller molecule or representation"),
            ("molecule cylinders", (accel.cylinders.len() * size_of::<vrt_core::accel::GpuCylinder>()) as u64, "use a smaller molecule or representation"),
            ("molecule primitive references", (accel.prim_refs.len() * 4) as u64, "use a smaller molecule"),
            ("surface instances", (instances * size_of::<vrt_core::accel::GpuInstance>()) as u64, "use fewer mesh or molecule instances"),
        ],
    )
}
