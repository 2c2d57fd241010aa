//! The volume atlas as planned: which used volume is dense (and where in which atlas) or bricked
//! (its bricks, their residency and its page table), the atlas and pool sizes, and what it all
//! costs, with the checks against the GPU's limits and the memory budget. No GPU allocation.

use vrt_core::precision::Texels;
use vrt_core::{Scene, TransferFunction, Volume, VolumeDisplay};

use super::luts::{instance_lut, lut_mapping};
use super::slots::{dense_index, pool_index, AtlasSlot, BrickRef};
use super::Limits;
use crate::bricks::{macrocell_texel_ranges, BrickGrid, BrickMode, InstanceNeed, PoolLayout, StorageOptions, TexelMap};
use crate::error::GpuError;
use crate::jobs::MACROCELL;
use crate::util::npot;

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
        levels: display.isosurfaces.iter().map(|l| super::slots::texel_of(slot, l.level)).collect(),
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

/// How volume `i` of `scene` is stored: as `options` say, except that a volume colouring another
/// (kept dense) holds f16 where f32 is asked.
pub fn planned_texels(scene: &Scene, colours: &[bool], options: &StorageOptions, i: usize) -> Texels {
    match options.texels(&scene.volumes[i]) {
        Texels::Float if colours[i] => Texels::Half,
        t => t,
    }
}

#[derive(Clone, Debug)]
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
    /// Per streamed volume ([`BrickMode::Streamed`]): its levels' page tables and pool slots.
    pub streams: Vec<Option<crate::stream::StreamSlot>>,
}

impl AtlasPlan {
    /// Decides how every used volume of `scene` is stored (dense or bricked, by `options` and
    /// the limits) and plans the atlas; checks the sizes against the limits and the memory budget.
    pub fn for_scene(scene: &Scene, limits: &Limits, options: &StorageOptions) -> Result<Self, GpuError> {
        options.validate().map_err(GpuError::Limits)?;
        let float32 = limits.float32_filterable;
        let mut used = vec![false; scene.volumes.len()];
        for vi in scene.volume_instances.iter().filter(|v| v.visible) {
            used[vi.volume] = true;
            if let Some(c) = &vi.display.color_by {
                used[c.volume] = true;
            }
        }
        let colours = colouring(scene);
        let max3d = options.max_texture_3d.map_or(limits.max_texture_3d, |m| m.min(limits.max_texture_3d));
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
                            BrickMode::Always | BrickMode::Streamed => true,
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
        if limits.npot_textures {
            for e in plan.ext.iter_mut() {
                *e = e.map(|d| npot(d, max3d));
            }
        }
        Ok(plan)
    }

    /// The size of the dense atlas a slot lives in.
    pub fn size_of(&self, slot: &AtlasSlot) -> [u32; 3] {
        self.ext[dense_index(slot.texels)]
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

    /// Plans the atlas for the used volumes, `bricked` ones in bricks of `options.brick_size`.
    pub fn new(scene: &Scene, used: &[bool], bricked: &[bool], options: &StorageOptions, max3d: u32) -> Result<Self, GpuError> {
        let n = scene.volumes.len();
        let mut slots = vec![None; n];
        let mut grids: Vec<Option<BrickGrid>> = vec![None; n];
        let mut per_volume = vec![0u64; n];
        let mut mc_ranges = vec![None; n];
        let mut streams = vec![None; n];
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
            // A volume streamed from its file's levels (`Volume::levels`) is laid out at level 0,
            // whose voxels are not in memory: its macrocells start at the bound its coarsest
            // level gives (`stream::bounds`; the streamer tightens them as level-0 bricks arrive).
            let from_file = bricked[i] && options.mode == BrickMode::Streamed && v.levels.is_some();
            let dims = if from_file { vrt_core::pyramid::finest_dims(v) } else { v.dims };
            let mut slot = AtlasSlot { texels, z_offset: 0, dims, value_min: vmin, value_range: vrange, bricks: None };
            if bricked[i] {
                let map = TexelMap::stored(v, texels);
                let (mc_dims, mc) = if let (true, Some(l)) = (from_file, &v.levels) {
                    crate::stream::bounds::CoarseBounds::new(v, map, l.level_dims()).macrocells(MACROCELL)
                } else {
                    macrocell_texel_ranges(v, &map, MACROCELL)
                };
                let mut g = BrickGrid::new(dims, options.brick_size, MACROCELL, mc_dims, &mc);
                g.resident = g.needed(&instance_needs(scene, i, &slot), options.sparse, colours[i]);
                let k = pool_index(texels);
                let first = pages.len() as u32;
                if options.mode == BrickMode::Streamed {
                    let levels = match (&v.levels, from_file) {
                        (Some(l), true) => l.level_dims().to_vec(),
                        _ => vrt_core::pyramid::level_dims(v.dims, options.brick_size),
                    };
                    let st = crate::stream::StreamSlot::plan(&levels, options.brick_size, bpp, options.stream.gpu_bytes, first, pool_slots[k] as u32, max3d)
                        .map_err(|e| GpuError::Limits(format!("volume {}: {e}", v.name)))?;
                    g.resident = vec![false; g.count()];
                    pages.extend(st.initial_words());
                    pool_slots[k] += st.capacity as u64;
                    per_volume[i] = st.pool_bytes(bpp) + st.words as u64 * 4;
                    streams[i] = Some(st);
                } else {
                    pages.extend(g.pages(pool_slots[k] as u32));
                    pool_slots[k] += g.resident_count() as u64;
                    let p = options.brick_size as u64 + 1;
                    per_volume[i] = g.resident_count() as u64 * p * p * p * bpp + g.count() as u64 * 4;
                }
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
        Ok(Self { slots, ext, grids, pool_layouts, pages, bytes, voxel_bytes, per_volume, mc_ranges, streams })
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
