//! Streamed volume storage ([`BrickMode::Streamed`](crate::BrickMode::Streamed)): a volume kept
//! as a resolution pyramid (`vrt_core::pyramid`), every level cut in bricks of the same size,
//! with a page table per level, in a brick pool of a fixed number of slots
//! ([`StreamOptions::gpu_bytes`]). Only the bricks a view needs are on the GPU; one that is
//! missing is drawn from the finest resident coarser level (the shader follows
//! [`PAGE_FALLBACK`] pages down the levels; the coarsest level is always resident), so the
//! picture is never holed and refines as bricks arrive ([`Streamer::update`], between frames).
//!
//! Page words (the `pages` buffer), beside the bricked mode's slot and
//! [`PAGE_CONSTANT`](crate::bricks::PAGE_CONSTANT) pages: `PAGE_FALLBACK | d`, where `d` is the
//! index in `pages` of the next coarser level's descriptor: 8 words, its dims (3), its bricks
//! per axis (3), the index of its table, 0. Level 0's table is at the volume's `page_first`
//! (its dims are the volume's), so a fully resident level 0 reads exactly as bricked storage.

pub mod bounds;
pub mod cache;
pub mod loader;
pub mod refine;
pub mod select;
pub mod streamer;
pub mod tighten;

pub use cache::{BrickKey, HostCache, SlotCache};
pub use refine::{refine, streamers_for, Progress, RefineEnd, Refinement};
pub use streamer::{PyramidJob, StreamStats, Streamer};

use crate::bricks::{PoolLayout, PAGE_CONSTANT};

/// Page flag of a streamed volume's brick that is needed but not resident: the low 30 bits are
/// the index of the next coarser level's descriptor in `pages`.
pub const PAGE_FALLBACK: u32 = 0x4000_0000;
/// Words of a level descriptor.
pub const DESCRIPTOR_WORDS: u32 = 8;

pub use crate::bricks::StreamOptions;

/// One level of a streamed volume as laid out in `pages`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LevelPages {
    pub dims: [u32; 3],
    /// Bricks per axis.
    pub bricks: [u32; 3],
    /// Index of the level's table in `pages`.
    pub table: u32,
    /// Index of its descriptor (`None` for level 0, described by the volume's own info).
    pub descriptor: Option<u32>,
}

impl LevelPages {
    pub fn count(&self) -> u32 {
        self.bricks.iter().product()
    }
    /// Brick coordinates of index `i`.
    pub fn coords(&self, i: u32) -> [u32; 3] {
        let d = self.bricks;
        [i % d[0], (i / d[0]) % d[1], i / (d[0] * d[1])]
    }
}

/// Where a streamed volume lives: its levels' page tables and its pool slots.
#[derive(Clone, Debug, PartialEq)]
pub struct StreamSlot {
    pub levels: Vec<LevelPages>,
    /// Pool slots `first_slot .. first_slot + capacity` are the volume's.
    pub first_slot: u32,
    pub capacity: u32,
    /// Page words from the volume's `page_first` (tables and descriptors).
    pub words: u32,
    pub brick: u32,
}

impl StreamSlot {
    /// Lays out `levels` (their dims, finest first: `vrt_core::pyramid::level_dims` of a pyramid
    /// built on load, or a file's own levels) in bricks of `brick` from `page_first`, with
    /// `gpu_bytes` of pool (bricks of `bpp` bytes a texel) from pool slot `first_slot`, in a pool
    /// texture of at most `max3d` texels a side. The slots are as many as the pool's near-cubic
    /// grid holds within the budget (a grid rounds up: a volume alone in its pool gets exactly
    /// the grid's slots, so the texture itself stays within `gpu_bytes`).
    pub fn plan(level_dims: &[[u32; 3]], brick: u32, bpp: u64, gpu_bytes: u64, page_first: u32, first_slot: u32, max3d: u32) -> Result<Self, String> {
        let mut levels = Vec::new();
        let mut at = page_first;
        for (l, &d) in level_dims.iter().enumerate() {
            let bricks = d.map(|n| n.div_ceil(brick));
            let descriptor = (l > 0).then(|| {
                at += DESCRIPTOR_WORDS;
                at - DESCRIPTOR_WORDS
            });
            levels.push(LevelPages { dims: d, bricks, table: at, descriptor });
            at += bricks.iter().product::<u32>();
        }
        let p = brick as u64 + 1;
        let per = p * p * p * bpp;
        let mut capacity = (gpu_bytes / per).min(u32::MAX as u64 / 4);
        while capacity > 0 {
            let total = PoolLayout::plan(first_slot as u64 + capacity, p as u32, max3d).map(|l| l.grid.iter().map(|&g| g as u64).product::<u64>());
            match total {
                Some(t) if (t - first_slot as u64) * per <= gpu_bytes => {
                    capacity = t - first_slot as u64;
                    break;
                }
                _ => capacity -= 1,
            }
        }
        let capacity = capacity as u32;
        let coarsest = levels.last().unwrap().count();
        if capacity < coarsest + 1 {
            return Err(format!(
                "a streamed brick cache of {} holds {capacity} bricks of {p}³ texels, but the coarsest level needs {coarsest} and refinement at least one more; give it at least {} (--gpu-memory)",
                vrt_core::io::human_bytes(gpu_bytes),
                vrt_core::io::human_bytes((coarsest as u64 + 1) * per)
            ));
        }
        Ok(Self { levels, first_slot, capacity, words: at - page_first, brick })
    }

    /// Pool bytes of the volume's slots.
    pub fn pool_bytes(&self, bpp: u64) -> u64 {
        let p = self.brick as u64 + 1;
        self.capacity as u64 * p * p * p * bpp
    }

    /// Page words with nothing resident yet (every brick a constant 0; the streamer writes the
    /// real ones before the first frame), descriptors filled in.
    pub fn initial_words(&self) -> Vec<u32> {
        let first = self.levels[0].table;
        let mut w = vec![PAGE_CONSTANT; self.words as usize];
        for l in &self.levels {
            if let Some(d) = l.descriptor {
                let d = (d - first) as usize;
                w[d..d + 8].copy_from_slice(&[l.dims[0], l.dims[1], l.dims[2], l.bricks[0], l.bricks[1], l.bricks[2], l.table, 0]);
            }
        }
        w
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Levels follow each other in `pages` (descriptor, then table), the descriptors say where
    /// the tables are, and the cache holds the pool bytes it was given at most.
    #[test]
    fn layout_of_the_levels() {
        let s = StreamSlot::plan(&vrt_core::pyramid::level_dims([64, 64, 32], 16), 16, 2, 64 * 17 * 17 * 17 * 2 + 5, 100, 0, 2048).unwrap();
        assert_eq!(s.capacity, 64);
        assert_eq!(s.levels.len(), 3);
        assert_eq!(s.levels[0], LevelPages { dims: [64, 64, 32], bricks: [4, 4, 2], table: 100, descriptor: None });
        assert_eq!(s.levels[1], LevelPages { dims: [32, 32, 16], bricks: [2, 2, 1], table: 100 + 32 + 8, descriptor: Some(132) });
        assert_eq!(s.levels[2].descriptor, Some(144));
        assert_eq!(s.words, 32 + 8 + 4 + 8 + 1);
        let w = s.initial_words();
        assert_eq!(&w[32..40], &[32, 32, 16, 2, 2, 1, 140, 0]);
        assert_eq!(w[44 + 6], 152);
        assert!(s.pool_bytes(2) <= 64 * 17 * 17 * 17 * 2 + 5);
        // 70 bricks' bytes: a grid of 5x5x3 = 75 would overshoot, so the slots are 5x5x2 = 50...
        // unless another grid of at most 70 holds more: whatever is chosen fits the budget.
        let s = StreamSlot::plan(&vrt_core::pyramid::level_dims([64, 64, 32], 16), 16, 2, 70 * 17 * 17 * 17 * 2, 0, 0, 2048).unwrap();
        let l = PoolLayout::plan(s.capacity as u64, 17, 2048).unwrap();
        assert_eq!(l.grid.iter().product::<u32>(), s.capacity);
        assert!(s.pool_bytes(2) <= 70 * 17 * 17 * 17 * 2 && s.capacity >= 50, "{}", s.capacity);
        let err = StreamSlot::plan(&vrt_core::pyramid::level_dims([64, 64, 32], 16), 16, 2, 17 * 17 * 17 * 2, 0, 0, 2048).unwrap_err();
        assert!(err.contains("--gpu-memory"), "{err}");
    }
}
