//! The residency loop of one streamed volume: between frames, [`Streamer::update`] picks the
//! bricks the camera wants ([`super::select`]), asks the loader pool for those neither on the
//! GPU nor in the host cache, uploads what has arrived into free or least recently used pool
//! slots and rewrites the volume's page tables (resident slot, constant for an empty brick, or
//! fallback to the next coarser level). The coarsest level's needed bricks are uploaded once and
//! never leave.
//!
//! Two sources: a pyramid built on load from a volume in memory (its coarse voxels keep the
//! min/max of the level-0 texels under them, so residency and skipping are exact from the
//! start), or a file's own levels (`Volume::levels`: an OME-Zarr read brick by brick), whose
//! coarse levels bound nothing: there every brick counts as holding the whole texel range until
//! its level-0 data is read, and the level-0 macrocells are tightened as those bricks arrive
//! ([`super::tighten`]; the caller then reclassifies the volume,
//! `Renderer::reclassify_volume`, when [`StreamStats::tightened`] is not 0).

use std::collections::{HashMap, HashSet};
use std::sync::Arc;
use std::time::{Duration, Instant};

use vrt_core::precision::{f16_to_f32, f32_to_f16, Texels};
use vrt_core::pyramid::{decode_texel, source_brick_texels, LevelSource, TexelPyramid};
use vrt_core::{Camera, Scene};

use super::bounds::CoarseBounds;
use super::cache::{BrickKey, HostCache, SlotCache};
use super::loader::{BrickFn, Loader};
use super::select::{wanted, View};
use super::tighten::Tightener;
use super::{StreamOptions, StreamSlot, PAGE_FALLBACK};
use crate::bricks::{BrickGrid, PoolLayout, TexelMap, PAGE_CONSTANT};
use crate::error::GpuError;
use crate::plan::atlas::instance_needs;
use crate::plan::slots::pool_index;
use crate::scene_gpu::PreparedScene;

/// What one update did (adapter-independent counters: the same on every GPU).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct StreamStats {
    /// Bricks the view wants (within the cache's room).
    pub wanted: u32,
    /// Bricks asked of the loader pool.
    pub requested: u32,
    /// Bricks uploaded to the GPU.
    pub uploaded: u32,
    /// Bricks that left the GPU for them.
    pub evicted: u32,
    /// Wanted bricks still not on the GPU after the update (drawn from a coarser level), and
    /// bricks rays asked for that did not fit the cache this time.
    pub missing: u32,
    /// Bricks on the GPU.
    pub resident: u32,
    /// Level-0 bricks the rays of the frames since the last update sampled while not resident
    /// (the GPU feedback; 0 when none was read).
    pub flagged: u32,
    /// Level-0 macrocells that became exact in this update (a volume streamed from its file's
    /// levels): reclassify the volume (`Renderer::reclassify_volume`) before the next frame.
    pub tightened: u32,
    /// Bricks that failed to read in this update (each named in [`Streamer::warnings`]; drawn from
    /// a coarser level, not asked for again).
    pub failed: u32,
}

/// Counters summed over volumes (the CLI's and the viewer's totals).
impl std::ops::AddAssign for StreamStats {
    fn add_assign(&mut self, o: Self) {
        self.wanted += o.wanted;
        self.requested += o.requested;
        self.uploaded += o.uploaded;
        self.evicted += o.evicted;
        self.missing += o.missing;
        self.resident += o.resident;
        self.flagged += o.flagged;
        self.tightened += o.tightened;
        self.failed += o.failed;
    }
}

pub struct Streamer {
    volume: usize,
    slot: StreamSlot,
    pool: usize,
    layout: PoolLayout,
    format: Texels,
    /// The pyramid built on load (`None` when streaming from the file's own levels).
    pyramid: Option<Arc<TexelPyramid>>,
    /// Level-0 macrocells refined as bricks arrive (file levels only), and the index of the
    /// volume's first macrocell range in the GPU buffer.
    tighten: Option<(Tightener, u32)>,
    failed: HashSet<BrickKey>,
    /// What the visible instances need (residency of a brick from its range).
    needs: Vec<crate::bricks::InstanceNeed>,
    /// Bricks that failed to read and chunks refilled from coarser levels, in order.
    pub warnings: Vec<String>,
    ranges: Vec<Vec<[f32; 2]>>,
    needed: Vec<Vec<bool>>,
    cache: SlotCache,
    host: HostCache,
    loader: Loader,
    options: StreamOptions,
    frame: u64,
    /// Most bytes the host cache held after any update.
    pub host_peak: u64,
    /// The rays' feedback since the last update (level-0 bricks), once read.
    feedback: Option<Vec<bool>>,
}

impl Streamer {
    /// Starts streaming volume `volume` of `scene`, prepared in streamed mode as `prepared`:
    /// builds its pyramid, uploads the coarsest level and writes its page tables.
    pub fn new(queue: &wgpu::Queue, prepared: &PreparedScene, scene: &Scene, volume: usize, options: StreamOptions) -> Result<Self, GpuError> {
        Self::with_pyramid(queue, prepared, scene, volume, options, None)
    }

    /// The CPU half of [`Streamer::new`] for volume `volume` (the pyramid it cuts bricks from),
    /// to be built on another thread ([`PyramidJob::build`]) and passed to
    /// [`Streamer::with_pyramid`]; `None` when the volume streams from its file's levels (no
    /// pyramid to build). The job holds a copy of the volume.
    pub fn pyramid_job(prepared: &PreparedScene, scene: &Scene, volume: usize) -> Result<Option<PyramidJob>, GpuError> {
        let (slot, stream) = streamed_slot(prepared, volume)?;
        let v = &scene.volumes[volume];
        Ok(file_levels(v, &stream).is_none().then(|| PyramidJob { volume: v.clone(), map: TexelMap::stored(v, slot.texels), brick: stream.brick }))
    }

    /// [`Streamer::new`] with the pyramid built beforehand (`Some`, from [`Streamer::pyramid_job`]
    /// of this prepared scene and volume); `None` builds it here (or reads the file's levels).
    pub fn with_pyramid(
        queue: &wgpu::Queue,
        prepared: &PreparedScene,
        scene: &Scene,
        volume: usize,
        options: StreamOptions,
        built: Option<Arc<TexelPyramid>>,
    ) -> Result<Self, GpuError> {
        let plan = prepared.atlas();
        let (slot, stream) = streamed_slot(prepared, volume)?;
        let v = &scene.volumes[volume];
        let map = TexelMap::stored(v, slot.texels);
        let brick = stream.brick;
        let bricks: Vec<[u32; 3]> = stream.levels.iter().map(|l| l.bricks).collect();
        let coords = move |k: BrickKey| {
            let d = bricks[k.level as usize];
            [k.index % d[0], (k.index / d[0]) % d[1], k.index / (d[0] * d[1])]
        };
        let level_dims: Vec<[u32; 3]> = stream.levels.iter().map(|x| x.dims).collect();
        let source = file_levels(v, &stream);
        let (pyramid, make): (Option<Arc<TexelPyramid>>, BrickFn) = match &source {
            Some(src) => {
                let src = src.clone();
                (None, Arc::new(move |k| source_brick_texels(&*src, &map, k.level as usize, coords(k), brick)))
            }
            None => {
                let p = match built {
                    Some(p) if p.format == map.texels && p.levels.iter().map(|l| l.dims).eq(level_dims.iter().copied()) => p,
                    Some(_) => return Err(GpuError::Other(format!("volume {}: the pyramid given was built for other storage", v.name))),
                    None => Arc::new(TexelPyramid::build(v, &map, brick)),
                };
                let q = p.clone();
                (Some(p), Arc::new(move |k| Ok(q.brick_texels(k.level as usize, coords(k), brick))))
            }
        };
        let needs = instance_needs(scene, volume, &slot);
        let (mut ranges, mut needed) = (Vec::new(), Vec::new());
        for (l, lp) in stream.levels.iter().enumerate() {
            // A file's levels: each brick's bound from the coarsest level until its level-0 data
            // is read (`super::bounds`).
            let mut r = match &pyramid {
                Some(p) => p.brick_ranges(l, brick),
                None => CoarseBounds::new(v, map, &level_dims).bricks(lp.dims, brick),
            };
            // An empty brick reads as the f16 of its range minimum: keep that inside the range
            // residency is decided on (as `BrickGrid::new` does).
            for x in r.iter_mut().filter(|x| x[0].is_finite()) {
                let c = f16_to_f32(f32_to_f16(x[0]));
                x[0] = x[0].min(c);
                x[1] = x[1].max(c);
            }
            let g = BrickGrid { brick: stream.brick, dims: lp.bricks, resident: vec![false; r.len()], ranges: r };
            needed.push(g.needed(&needs, true, false));
            ranges.push(g.ranges);
        }
        let pool = pool_index(slot.texels);
        let tighten = match (&pyramid, prepared.plan().macrocells.per_volume.get(volume).copied().flatten()) {
            (None, Some((_, base))) => {
                let (_, initial) = CoarseBounds::new(v, map, &level_dims).macrocells(crate::jobs::MACROCELL);
                Some((Tightener::new(stream.levels[0].dims, brick, initial), base))
            }
            _ => None,
        };
        let mut s = Self {
            volume,
            layout: plan.pool_layouts[pool],
            pool,
            format: slot.texels,
            loader: Loader::new(make.clone(), options.threads as usize),
            pyramid,
            tighten,
            failed: HashSet::new(),
            needs,
            warnings: Vec::new(),
            ranges,
            needed,
            cache: SlotCache::new(stream.capacity),
            host: HostCache::new(options.host_bytes),
            options,
            frame: 0,
            host_peak: 0,
            feedback: None,
            slot: stream,
        };
        let top = s.slot.levels.len() - 1;
        for i in 0..s.slot.levels[top].count() {
            if s.needed[top][i as usize] {
                let key = BrickKey { level: top as u32, index: i };
                let data = make(key).map_err(|e| GpuError::Other(format!("volume {}: the coarsest level: {e}", v.name)))?;
                if top == 0 {
                    s.tighten_with(key, &data);
                }
                let (slot, _) = s.cache.insert(key, 0, true).expect("the plan leaves room for the coarsest level");
                s.upload(queue, prepared, slot, &data);
            }
        }
        s.write_pages(queue, prepared);
        Ok(s)
    }

    /// Folds a level-0 brick's texels into the macrocells (file levels); the cells now exact.
    fn tighten_with(&mut self, key: BrickKey, data: &[u8]) -> Vec<u32> {
        match (&mut self.tighten, key.level) {
            (Some((t, _)), 0) => t.add(key.index, data, self.format),
            _ => Vec::new(),
        }
    }

    /// Writes the macrocell ranges of `cells` to the GPU, in runs of consecutive cells.
    fn write_macrocells(&self, queue: &wgpu::Queue, prepared: &PreparedScene, cells: &mut [u32]) {
        let Some((t, base)) = &self.tighten else { return };
        cells.sort_unstable();
        let mut i = 0;
        while i < cells.len() {
            let mut j = i + 1;
            while j < cells.len() && cells[j] == cells[j - 1] + 1 {
                j += 1;
            }
            let run: Vec<[f32; 2]> = (cells[i]..=cells[j - 1]).map(|c| t.range(c as usize)).collect();
            queue.write_buffer(&prepared.macrocells.minmax, (*base as u64 + cells[i] as u64) * 8, bytemuck::cast_slice(&run));
            i = j;
        }
    }

    pub fn volume(&self) -> usize {
        self.volume
    }
    /// Levels of the pyramid.
    pub fn levels(&self) -> usize {
        self.slot.levels.len()
    }
    /// GPU bytes of this volume's pool slots (fixed at prepare).
    pub fn pool_bytes(&self) -> u64 {
        self.slot.pool_bytes(self.format.bytes())
    }
    /// Host bytes of decoded bricks held now.
    pub fn host_bytes(&self) -> u64 {
        self.host.bytes()
    }
    /// Host bytes of the pyramid the bricks are cut from (the built-on-load source; 0 when the
    /// bricks are read from the file's levels).
    pub fn source_bytes(&self) -> u64 {
        self.pyramid.as_ref().map_or(0, |p| p.bytes())
    }
    /// Whether the bricks are read from the volume's file levels (`Volume::levels`).
    pub fn from_file(&self) -> bool {
        self.pyramid.is_none()
    }
    pub fn capacity(&self) -> u32 {
        self.cache.capacity()
    }
    pub fn resident(&self) -> impl Iterator<Item = BrickKey> + '_ {
        self.cache.resident().map(|(k, _)| k)
    }

    /// Between frames: brings the bricks `camera` wants (for a `width` x `height` image) closer
    /// to the GPU. With `wait`, blocks until every wanted brick asked for has arrived (the CLI,
    /// which renders until nothing is missing); without, takes what the loader has finished
    /// (the viewer, which keeps drawing).
    pub fn update(
        &mut self,
        queue: &wgpu::Queue,
        prepared: &PreparedScene,
        scene: &Scene,
        camera: &Camera,
        (width, height): (u32, u32),
        wait: bool,
    ) -> Result<StreamStats, GpuError> {
        self.frame += 1;
        let f = self.frame;
        let inst = scene.volume_instances.iter().find(|vi| vi.visible && vi.volume == self.volume);
        let Some(inst) = inst else { return Ok(StreamStats { resident: self.cache.len() as u32, ..Default::default() }) };
        let view = View { camera, width, height, unit_to_world: inst.transform * scene.volumes[self.volume].unit_to_world(), lod_bias: self.options.lod_bias };
        let flagged = self.feedback.take();
        let mut stats = StreamStats { flagged: flagged.as_ref().map_or(0, |f| f.iter().filter(|&&x| x).count() as u32), ..Default::default() };
        // Wanted: what a ray asked for (all, without feedback), and what is resident and in
        // view (kept, so that it is used, not evicted). When both do not fit, the level-0 bricks
        // rays asked for that were never read from the file get at least half the room (read
        // once, a brick has its exact range and may turn out empty, so the set a view needs
        // shrinks; each is read once, so this ends); the rest wait, counted missing.
        let room = self.cache.capacity() as usize - self.cache.pinned();
        let (mut kept, mut fresh, mut asked) = (Vec::new(), Vec::new(), Vec::new());
        for (k, a) in wanted(&self.slot.levels, self.slot.brick, &self.needed, flagged.as_deref(), &view) {
            if self.failed.contains(&k) {
                continue;
            }
            if self.cache.slot(k).is_some() {
                kept.push(k);
            } else if a && self.tighten.as_ref().is_some_and(|(t, _)| k.level == 0 && !t.seen(k.index)) {
                fresh.push(k);
            } else if a {
                asked.push(k);
            }
        }
        let reserve = fresh.len().min(room.div_ceil(2));
        fresh.append(&mut asked);
        let mut asked = fresh;
        kept.truncate(room - reserve);
        let take = asked.len().min(room - kept.len());
        let waiting = asked.len() - take;
        asked.truncate(take);
        let want: Vec<BrickKey> = kept.into_iter().chain(asked).collect();
        stats.wanted = want.len() as u32;
        let wanted_set: HashSet<BrickKey> = want.iter().copied().collect();
        let mut ready: Vec<(BrickKey, Arc<Vec<u8>>)> = Vec::new();
        for &k in &want {
            if self.cache.touch(k, f) {
                continue;
            }
            match self.host.get(k) {
                Some(d) => ready.push((k, d)),
                None => stats.requested += u32::from(self.loader.request(k)),
            }
        }
        let deadline = Instant::now() + Duration::from_secs(60);
        let mut exact = Vec::new();
        let mut refresh = false;
        loop {
            for (k, d) in self.loader.receive(wait, Duration::from_millis(50)) {
                let d = match d {
                    Ok(d) => Arc::new(d),
                    Err(e) => {
                        self.failed.insert(k);
                        stats.failed += 1;
                        self.warnings.push(format!(
                            "level {} brick {:?}: {e}; drawn from a coarser level",
                            k.level,
                            self.slot.levels[k.level as usize].coords(k.index)
                        ));
                        continue;
                    }
                };
                exact.extend(self.tighten_with(k, &d));
                if self.tighten.is_some() && k.level == 0 {
                    // Its exact range replaces the coarse bound (residency as bricked storage's).
                    let r = (0..d.len() / self.format.bytes() as usize)
                        .map(|i| decode_texel(self.format, &d, i))
                        .fold([f32::INFINITY, f32::NEG_INFINITY], |r, t| [r[0].min(t), r[1].max(t)]);
                    let c = f16_to_f32(f32_to_f16(r[0]));
                    self.ranges[0][k.index as usize] = [r[0].min(c), r[1].max(c)];
                    refresh = true;
                }
                self.host.insert(k, d.clone());
                if wanted_set.contains(&k) && self.cache.slot(k).is_none() {
                    ready.push((k, d));
                }
            }
            if !wait || Instant::now() > deadline || !want.iter().any(|&k| self.loader.is_in_flight(k)) {
                break;
            }
        }
        self.host_peak = self.host_peak.max(self.host.bytes());
        if let Some(src) = self.pyramid.is_none().then(|| scene.volumes[self.volume].levels.clone()).flatten() {
            self.warnings.extend(src.take_warnings());
        }
        if refresh {
            let l0 = &self.slot.levels[0];
            let g = BrickGrid { brick: self.slot.brick, dims: l0.bricks, resident: vec![false; l0.count() as usize], ranges: self.ranges[0].clone() };
            self.needed[0] = g.needed(&self.needs, true, false);
        }
        stats.tightened = exact.len() as u32;
        if !exact.is_empty() {
            self.write_macrocells(queue, prepared, &mut exact);
        }
        // Best first, at most uploads_per_frame; the rest wait in the host cache.
        let rank: HashMap<BrickKey, usize> = want.iter().enumerate().map(|(i, &k)| (k, i)).collect();
        ready.sort_by_key(|(k, _)| rank.get(k).copied().unwrap_or(usize::MAX));
        ready.dedup_by_key(|(k, _)| *k);
        for (k, d) in ready.into_iter().take(self.options.uploads_per_frame as usize) {
            let Some((slot, evicted)) = self.cache.insert(k, f, false) else { break };
            self.upload(queue, prepared, slot, &d);
            stats.uploaded += 1;
            stats.evicted += u32::from(evicted.is_some());
        }
        self.write_pages(queue, prepared);
        stats.missing = (want.iter().filter(|&&k| self.cache.slot(k).is_none()).count() + waiting) as u32;
        stats.resident = self.cache.len() as u32;
        Ok(stats)
    }

    /// Reads and clears the rays' feedback of the frames rendered since the last call (call it
    /// after rendering, before [`Streamer::update`]); blocks on the read-back.
    pub fn read_feedback(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, prepared: &PreparedScene) -> Result<(), GpuError> {
        let l0 = &self.slot.levels[0];
        let (offset, size) = (l0.table as u64 * 4, l0.count() as u64 * 4);
        let bytes = crate::util::read_buffer_range(device, queue, &prepared.atlas.feedback, offset, size, true)?;
        self.feedback = Some(bytes.chunks_exact(4).map(|w| w != [0, 0, 0, 0]).collect());
        Ok(())
    }

    fn upload(&self, queue: &wgpu::Queue, prepared: &PreparedScene, slot: u32, data: &[u8]) {
        let p = self.layout.p;
        let o = self.layout.origin(self.slot.first_slot + slot);
        queue.write_texture(
            wgpu::TexelCopyTextureInfo {
                texture: &prepared.atlas.pools[self.pool],
                mip_level: 0,
                origin: wgpu::Origin3d { x: o[0], y: o[1], z: o[2] },
                aspect: wgpu::TextureAspect::All,
            },
            data,
            wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(p * self.format.bytes() as u32), rows_per_image: Some(p) },
            wgpu::Extent3d { width: p, height: p, depth_or_array_layers: p },
        );
    }

    /// The page words of every level (from the volume's `page_first`).
    pub fn page_words(&self) -> Vec<u32> {
        let mut w = self.slot.initial_words();
        let first = self.slot.levels[0].table;
        let n = self.slot.levels.len();
        for (l, lp) in self.slot.levels.iter().enumerate() {
            for i in 0..lp.count() {
                let key = BrickKey { level: l as u32, index: i };
                let r = self.ranges[l][i as usize];
                w[(lp.table - first + i) as usize] = match self.cache.slot(key) {
                    Some(s) => self.slot.first_slot + s,
                    None if self.needed[l][i as usize] && l + 1 < n => PAGE_FALLBACK | self.slot.levels[l + 1].descriptor.unwrap_or(0),
                    None => PAGE_CONSTANT | f32_to_f16(if r[0].is_finite() { r[0] } else { 0.0 }) as u32,
                };
            }
        }
        w
    }

    fn write_pages(&self, queue: &wgpu::Queue, prepared: &PreparedScene) {
        let w = self.page_words();
        prepared.atlas.pages.write(queue, self.slot.levels[0].table as u64 * 4, bytemuck::cast_slice(&w));
    }
}

/// The CPU work of a streamer (a volume's texel pyramid), movable to another thread.
pub struct PyramidJob {
    volume: vrt_core::Volume,
    map: TexelMap,
    brick: u32,
}

impl PyramidJob {
    pub fn build(self) -> Arc<TexelPyramid> {
        Arc::new(TexelPyramid::build(&self.volume, &self.map, self.brick))
    }
}

/// Volume `volume`'s atlas slot and stream layout, or why it does not stream.
fn streamed_slot(prepared: &PreparedScene, volume: usize) -> Result<(crate::plan::slots::AtlasSlot, StreamSlot), GpuError> {
    let plan = prepared.atlas();
    match (plan.slots.get(volume).copied().flatten(), plan.streams.get(volume).cloned().flatten()) {
        (Some(slot), Some(stream)) => Ok((slot, stream)),
        _ => Err(GpuError::Limits(format!("volume {volume} is not stored streamed (prepare it with BrickMode::Streamed)"))),
    }
}

/// The file's own levels when `v` streams from them (they match the stream's level dims).
fn file_levels(v: &vrt_core::Volume, stream: &StreamSlot) -> Option<Arc<dyn LevelSource>> {
    v.levels.clone().filter(|l| l.level_dims() == stream.levels.iter().map(|x| x.dims).collect::<Vec<_>>())
}
