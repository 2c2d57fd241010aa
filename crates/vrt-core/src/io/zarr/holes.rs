//! Holes: a region of a level read whole when it can, else chunk by chunk, so that a chunk that
//! fails (does not decode; over HTTP, a 404 or a stall past the timeout) is named, and, where
//! the pyramid has a coarser level, refilled from it instead of failing the load.
//!
//! Refill rule: each voxel of the missing chunk takes the value of the nearest voxel of the
//! next coarser level by world position (the levels' composed scale and translation, per
//! array axis: `round((t_f + s_f i - t_c) / s_c)`, clamped to the coarser grid); channel and
//! time keep their index. A failed chunk of that coarser level is refilled the same way from
//! the level after it; one of the coarsest level is an error. Nearest rather than trilinear:
//! the refilled voxels are the coarse level's own values, as a coarse-first viewer shows them.

use std::ops::Range;
use std::path::Path;

use zarrs::array::ElementOwned;

use super::ngff::{AxisKind, Level, Multiscale};
use super::open::open_level_in;
use super::store::{key_location, LevelArray, ZarrStore};
use crate::LoadErrorKind;

/// A pyramid to refill holes of `level` from (its coarser levels, through `store`).
#[derive(Clone, Copy)]
pub struct Refill<'a> {
    pub store: &'a ZarrStore,
    pub ms: &'a Multiscale,
    pub level: usize,
}

/// A chunk that failed and was refilled from a coarser level.
#[derive(Clone, Debug, PartialEq)]
pub struct Hole {
    /// The level the chunk belongs to.
    pub level: usize,
    /// Chunk grid index, array order.
    pub chunk: Vec<u64>,
    /// Its file or URL.
    pub location: String,
    /// Why it failed.
    pub error: String,
    /// The level its voxels came from.
    pub from_level: usize,
}

impl std::fmt::Display for Hole {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "level {} chunk {:?} ({}) failed: {}; its voxels are level {}'s, upsampled",
            self.level, self.chunk, self.location, self.error, self.from_level
        )
    }
}

/// Calls `f` with every index of the box `ranges`, last axis fastest (C order).
fn for_each_index(ranges: &[Range<u64>], mut f: impl FnMut(&[u64])) {
    if ranges.iter().any(|r| r.is_empty()) {
        return;
    }
    let mut idx: Vec<u64> = ranges.iter().map(|r| r.start).collect();
    loop {
        f(&idx);
        let mut a = idx.len();
        loop {
            if a == 0 {
                return;
            }
            a -= 1;
            idx[a] += 1;
            if idx[a] < ranges[a].end {
                break;
            }
            idx[a] = ranges[a].start;
        }
    }
}

/// C-order strides of a box.
fn strides(ranges: &[Range<u64>]) -> Vec<usize> {
    let mut s = vec![1usize; ranges.len()];
    for a in (0..ranges.len().saturating_sub(1)).rev() {
        s[a] = s[a + 1] * (ranges[a + 1].end - ranges[a + 1].start) as usize;
    }
    s
}

/// Copies `src` (C order over `src_box`) into `dst` (C order over `dst_box`, which holds it).
fn copy_box<T: Copy>(dst: &mut [T], dst_box: &[Range<u64>], src: &[T], src_box: &[Range<u64>]) {
    let st = strides(dst_box);
    let mut k = 0;
    for_each_index(src_box, |idx| {
        let off: usize = idx.iter().zip(dst_box).zip(&st).map(|((&i, r), &s)| (i - r.start) as usize * s).sum();
        dst[off] = src[k];
        k += 1;
    });
}

/// The voxels of `ranges` (array order) of `level`: whole, or chunk by chunk after a failure,
/// refilling failed chunks from coarser levels where `refill` allows.
pub(super) fn read_region<T: ElementOwned + Copy + Default>(
    root: &Path,
    refill: Option<&Refill<'_>>,
    array: &LevelArray,
    level: &Level,
    ranges: &[Range<u64>],
    holes: &mut Vec<Hole>,
) -> Result<Vec<T>, LoadErrorKind> {
    let first = match array.retrieve_array_subset::<Vec<T>>(&ranges) {
        Ok(p) => return Ok(p),
        Err(e) => e,
    };
    let chunks = &level.chunks;
    let per_axis: Vec<Range<u64>> = ranges.iter().zip(chunks).map(|(r, &c)| r.start / c.max(1)..(r.end - 1) / c.max(1) + 1).collect();
    let n: usize = ranges.iter().map(|r| (r.end - r.start) as usize).product();
    let mut out = vec![T::default(); n];
    let mut failed = false;
    let mut result = Ok(());
    for_each_index(&per_axis, |idx| {
        if result.is_err() {
            return;
        }
        let sub: Vec<Range<u64>> = idx.iter().zip(chunks).zip(ranges).map(|((&i, &c), r)| (i * c).max(r.start)..((i + 1) * c).min(r.end)).collect();
        let part = match array.retrieve_array_subset::<Vec<T>>(&sub) {
            Ok(p) => p,
            Err(e) => {
                failed = true;
                let loc = key_location(root, array.chunk_key(idx).as_str());
                let Some(r) = refill.filter(|r| r.level + 1 < r.ms.levels.len()) else {
                    let why = if refill.is_some() { " (no coarser level to refill it from)" } else { "" };
                    result = Err(LoadErrorKind::BadData(format!("{loc}: chunk {idx:?} does not decode: {e}{why}")));
                    return;
                };
                let coarse = r.level + 1;
                match coarse_fill::<T>(root, r, coarse, &sub, holes) {
                    Ok(fill) => {
                        holes.push(Hole { level: r.level, chunk: idx.to_vec(), location: loc, error: e.to_string(), from_level: coarse });
                        fill
                    }
                    Err(ce) => {
                        result = Err(LoadErrorKind::BadData(format!("{loc}: chunk {idx:?} failed ({e}), and refilling it from level {coarse} failed: {ce}")));
                        return;
                    }
                }
            }
        };
        copy_box(&mut out, ranges, &part, &sub);
    });
    result?;
    if !failed {
        // The whole read failed but no chunk alone did (e.g. a transient error): say so.
        return Err(LoadErrorKind::BadData(format!("{}: reading {ranges:?} failed: {first}", key_location(root, &level.path))));
    }
    Ok(out)
}

/// The voxels of box `sub` of level `r.level`, taken from level `coarse` (nearest voxel by world
/// position), in C order over `sub`.
fn coarse_fill<T: ElementOwned + Copy + Default>(
    root: &Path,
    r: &Refill<'_>,
    coarse: usize,
    sub: &[Range<u64>],
    holes: &mut Vec<Hole>,
) -> Result<Vec<T>, LoadErrorKind> {
    let (lf, lc) = (&r.ms.levels[r.level], &r.ms.levels[coarse]);
    let mut maps: Vec<Vec<u64>> = Vec::with_capacity(sub.len());
    for (a, s) in sub.iter().enumerate() {
        let n = lc.shape[a];
        let m: Vec<u64> = if r.ms.axes[a].kind == AxisKind::Space {
            s.clone()
                .map(|i| {
                    let x = (lf.translation[a] + lf.scale[a] * i as f64 - lc.translation[a]) / lc.scale[a];
                    (x + 0.5).floor().clamp(0.0, n.saturating_sub(1) as f64) as u64
                })
                .collect()
        } else {
            if s.end > n {
                return Err(LoadErrorKind::BadData(format!("axis {:?} has {n} entries at level {coarse}, fewer than at level {}", r.ms.axes[a].name, r.level)));
            }
            s.clone().collect()
        };
        maps.push(m);
    }
    let cbox: Vec<Range<u64>> = maps.iter().map(|m| m.iter().copied().min().unwrap_or(0)..m.iter().copied().max().unwrap_or(0) + 1).collect();
    let carr = open_level_in(r.store, root, lc)?;
    let next = Refill { level: coarse, ..*r };
    let cdata: Vec<T> = read_region(root, Some(&next), &carr, lc, &cbox, holes)?;
    let st = strides(&cbox);
    let local: Vec<Range<u64>> = sub.iter().map(|s| 0..s.end - s.start).collect();
    let mut out = Vec::with_capacity(local.iter().map(|r| r.end as usize).product());
    for_each_index(&local, |idx| {
        let off: usize = (0..idx.len()).map(|a| (maps[a][idx[a] as usize] - cbox[a].start) as usize * st[a]).sum();
        out.push(cdata[off]);
    });
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn copy_box_places_a_sub_box() {
        // A 3x4 destination, a 2x2 source at rows 1..3, columns 2..4.
        let mut dst = vec![0u8; 12];
        copy_box(&mut dst, &[0..3, 0..4], &[1, 2, 3, 4], &[1..3, 2..4]);
        assert_eq!(dst, vec![0, 0, 0, 0, 0, 0, 1, 2, 0, 0, 3, 4]);
        let mut n = 0;
        for_each_index(&[0..2, 5..5], |_| n += 1);
        assert_eq!(n, 0);
    }
}
