//! The residency loop of one streamed volume: between frames, [`Streamer::update`] picks the
//! bricks the camera wants ([`super::select`]), asks the loader pool for those neither on the
//! GPU nor in the host cache, uploads what has arrived into free or least recently used pool
//! slots and rewrites the volume's page tables (resident slot, constant for an empty brick, or
//! fallback to the next coarser level). The coarsest level's needed bricks are uploaded once and
//! never leave.

use std::collections::HashSet;
use std::sync::Arc;
use std::time::{Duration, Instant};

use vrt_core::precision::{f16_to_f32, f32_to_f16};
use vrt_core::pyramid::TexelPyramid;
use vrt_core::{Camera, Scene};

use super::cache::{BrickKey, HostCache, SlotCache};
use super::loader::Loader;
use super::select::{wanted, View};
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
    /// Wanted bricks still not on the GPU after the update (drawn from a coarser level).
    pub missing: u32,
    /// Bricks on the GPU.
    pub resident: u32,
    /// Level-0 bricks the rays of the frames since the last update sampled while not resident
    /// (the GPU feedback; 0 when none was read).
    pub flagged: u32,
}

pub struct Streamer {
    volume: usize,
    slot: StreamSlot,
    pool: usize,
    layout: PoolLayout,
    pyramid: Arc<TexelPyramid>,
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
        let plan = prepared.atlas();
        let (Some(slot), Some(stream)) = (plan.slots.get(volume).copied().flatten(), plan.streams.get(volume).cloned().flatten()) else {
            return Err(GpuError::Limits(format!("volume {volume} is not stored streamed (prepare it with BrickMode::Streamed)")));
        };
        let v = &scene.volumes[volume];
        let map = TexelMap::stored(v, slot.texels);
        let pyramid = Arc::new(TexelPyramid::build(v, &map, stream.brick));
        let needs = instance_needs(scene, volume, &slot);
        let (mut ranges, mut needed) = (Vec::new(), Vec::new());
        for (l, lp) in stream.levels.iter().enumerate() {
            let mut r = pyramid.brick_ranges(l, stream.brick);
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
        let mut s = Self {
            volume,
            layout: plan.pool_layouts[pool],
            pool,
            loader: Loader::new(pyramid.clone(), stream.brick, options.threads as usize),
            pyramid,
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
                let data = s.pyramid.brick_texels(top, s.slot.levels[top].coords(i), s.slot.brick);
                let (slot, _) = s.cache.insert(key, 0, true).expect("the plan leaves room for the coarsest level");
                s.upload(queue, prepared, slot, &data);
            }
        }
        s.write_pages(queue, prepared);
        Ok(s)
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
        self.slot.pool_bytes(self.pyramid.format.bytes())
    }
    /// Host bytes of decoded bricks held now.
    pub fn host_bytes(&self) -> u64 {
        self.host.bytes()
    }
    /// Host bytes of the pyramid the bricks are cut from (the built-on-load source).
    pub fn source_bytes(&self) -> u64 {
        self.pyramid.bytes()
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
        // view (kept, so that it is used, not evicted).
        let mut want: Vec<BrickKey> = wanted(&self.slot.levels, self.slot.brick, &self.needed, flagged.as_deref(), &view)
            .into_iter()
            .filter(|&(k, asked)| asked || self.cache.slot(k).is_some())
            .map(|(k, _)| k)
            .collect();
        want.truncate(self.cache.capacity() as usize - self.cache.pinned());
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
        loop {
            for (k, d) in self.loader.receive(wait, Duration::from_millis(50)) {
                let d = Arc::new(d);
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
        // Best first, at most uploads_per_frame; the rest wait in the host cache.
        let rank: std::collections::HashMap<BrickKey, usize> = want.iter().enumerate().map(|(i, &k)| (k, i)).collect();
        ready.sort_by_key(|(k, _)| rank.get(k).copied().unwrap_or(usize::MAX));
        ready.dedup_by_key(|(k, _)| *k);
        for (k, d) in ready.into_iter().take(self.options.uploads_per_frame as usize) {
            let Some((slot, evicted)) = self.cache.insert(k, f, false) else { break };
            self.upload(queue, prepared, slot, &d);
            stats.uploaded += 1;
            stats.evicted += u32::from(evicted.is_some());
        }
        self.write_pages(queue, prepared);
        stats.missing = want.iter().filter(|&&k| self.cache.slot(k).is_none()).count() as u32;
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
            wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(p * self.pyramid.format.bytes() as u32), rows_per_image: Some(p) },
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
