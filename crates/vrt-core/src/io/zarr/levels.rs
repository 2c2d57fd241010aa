//! Streaming an OME-Zarr image from its own levels ([`open_streamed`]): opening reads the
//! metadata and the coarsest level only (the [`Volume`]'s voxels, always resident), and the
//! returned volume's [`Volume::levels`] reads any block of any finer level on demand, chunk by
//! chunk through `zarrs` (local or HTTP), a chunk that fails refilled from coarser levels and
//! named in a warning, as a whole-level load does. Level 0 never has to fit in host memory.
//!
//! The levels must halve every space axis: each level's `coordinateTransformations` scale is
//! twice the one before on every space axis (within 1e-6), and its shape is the one before
//! halved (rounded up or down). Any other pyramid is refused naming the level and the axis (load
//! one level with `--zarr-level` instead).
//!
//! Placement: the volume spans level 0's box, and every level's voxel is that box over its
//! dims (the streamed sampler's convention), so the in-memory (coarsest) volume's axes are level
//! 0's scaled by `dims0 / dims`; a level whose shape was rounded down is stretched over level
//! 0's box by under one of its voxels.

use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use glam::{Mat3, Vec3};
use zarrs::array::ElementOwned;

use super::holes::{read_region, Refill};
use super::ngff::{AxisKind, Multiscale};
use super::store::{LevelArray, ZarrStore};
use super::{err, load_from, open_pyramid, pick, Channel};
use crate::io::LoadOptions;
use crate::pyramid::LevelSource;
use crate::{LoadError, LoadErrorKind, Volume, VoxelData};

/// The levels of an OME-Zarr image read block by block ([`LevelSource`]).
pub struct ZarrLevels {
    root: PathBuf,
    store: ZarrStore,
    ms: Multiscale,
    arrays: Vec<LevelArray>,
    /// Per array axis: the fixed index (channel, time, size-1 custom axes), or `None` (space).
    fixed: Vec<Option<u64>>,
    /// Array axis of volume axis k (k < number of space axes).
    space: Vec<usize>,
    dims: Vec<[u32; 3]>,
    dtype: String,
    range: (f32, f32),
    warnings: Mutex<Vec<String>>,
}

impl std::fmt::Debug for ZarrLevels {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ZarrLevels").field("root", &self.root).field("dims", &self.dims).field("dtype", &self.dtype).finish()
    }
}

/// Opens the OME-Zarr image at `path` for streaming from its own levels: reads its metadata and
/// its coarsest level (at `opts.zarr`'s channel and time point; `opts.zarr.level` is ignored) into
/// a [`Volume`] placed over level 0's box, whose [`Volume::levels`] reads the finer levels.
pub fn open_streamed(path: &Path, opts: &LoadOptions) -> Result<Volume, LoadError> {
    let (store, ms) = open_pyramid(path, &opts.zarr)?;
    open_in(path, store, ms, opts).map_err(|k| err(path, k))
}

pub(super) fn open_in(root: &Path, store: ZarrStore, ms: Multiscale, opts: &LoadOptions) -> Result<Volume, LoadErrorKind> {
    let n = ms.levels.len();
    let top = n - 1;
    let (want_c, label) = match &opts.zarr.channel {
        Some(Channel::Index(i)) => (Some(*i), None),
        Some(Channel::Label(s)) => (None, Some(s.as_str())),
        None => (None, None),
    };
    let l0 = &ms.levels[0];
    let chan = pick(&ms, l0, AxisKind::Channel, want_c, label, "channel")?;
    let time = pick(&ms, l0, AxisKind::Time, opts.zarr.time, None, "time point")?;
    let mut fixed: Vec<Option<u64>> = ms.axes.iter().map(|a| (a.kind != AxisKind::Space).then_some(0)).collect();
    for (a, i) in chan.into_iter().chain(time) {
        fixed[a] = Some(i);
    }
    let array_space: Vec<usize> = (0..ms.axes.len()).filter(|&a| fixed[a].is_none()).collect();
    let ns = array_space.len();
    let space: Vec<usize> = (0..ns).map(|k| array_space[ns - 1 - k]).collect();
    let dims: Vec<[u32; 3]> = ms.levels.iter().map(|l| std::array::from_fn(|k| space.get(k).map_or(1, |&a| l.shape[a] as u32))).collect();
    halving(&ms, &space).map_err(LoadErrorKind::Unsupported)?;
    let mut coarse_opts = opts.clone();
    coarse_opts.zarr.level = Some(top);
    let mut v = load_from(root, &store, &ms, &coarse_opts)?;
    let arrays = ms.levels.iter().map(|l| super::open::open_level_in(&store, root, l)).collect::<Result<Vec<_>, _>>()?;
    // Level 0's placement from the coarsest level's: the same world axis per volume axis, its
    // scale and translation.
    let (lt, l0) = (&ms.levels[top], &ms.levels[0]);
    let mut cols = [v.axes.x_axis, v.axes.y_axis, v.axes.z_axis];
    let mut origin0 = v.origin;
    for (k, &a) in space.iter().enumerate() {
        let w = (0..3).max_by(|&i, &j| cols[k][i].abs().total_cmp(&cols[k][j].abs())).unwrap_or(k);
        cols[k] *= (l0.scale[a] / lt.scale[a]) as f32;
        origin0[w] = l0.translation[a] as f32;
    }
    let d0 = dims[0];
    let box_lo = origin0 - 0.5 * (cols[0] + cols[1] + cols[2]);
    let stretched: [Vec3; 3] = std::array::from_fn(|k| cols[k] * (d0[k] as f32 / v.dims[k] as f32));
    v.axes = Mat3::from_cols(stretched[0], stretched[1], stretched[2]);
    v.origin = box_lo + 0.5 * (stretched[0] + stretched[1] + stretched[2]);
    let range = match v.data {
        VoxelData::U8(_) => (0.0, 255.0),
        VoxelData::I8(_) => (-128.0, 255.0),
        VoxelData::U16(_) => (0.0, 65535.0),
        VoxelData::I16(_) => (-32768.0, 65535.0),
        VoxelData::F32(_) => {
            let (lo, hi) = (v.stats.min, v.stats.max);
            (lo, if hi > lo { hi - lo } else { 1.0 })
        }
    };
    let [x, y, z] = d0;
    v.format.push_str(&format!("; streamed from its {n} levels (level 0: {x}x{y}x{z} voxels, read by bricks on demand; in memory: level {top})"));
    let src = ZarrLevels { root: root.to_path_buf(), store, dtype: l0.dtype.clone(), ms, arrays, fixed, space, dims, range, warnings: Mutex::new(Vec::new()) };
    v.levels = Some(Arc::new(src));
    Ok(v)
}

/// Whether every level of `ms` halves the one before along the array axes `space` (scale ratio 2
/// within 2e-6, shape halved rounding up or down); else why not, naming the level and axis.
fn halving(ms: &Multiscale, space: &[usize]) -> Result<(), String> {
    for l in 1..ms.levels.len() {
        for &a in space {
            let (f, c) = (&ms.levels[l - 1], &ms.levels[l]);
            let ratio = c.scale[a] / f.scale[a];
            let halved = [(f.shape[a]).div_ceil(2), f.shape[a] / 2];
            if (ratio - 2.0).abs() > 2e-6 || !halved.contains(&c.shape[a]) || c.shape[a] == 0 {
                return Err(format!(
                    "level {l} (\"{}\") is not level {}'s halved along axis {:?}: scale ratio {ratio}, shape {} from {}; streaming from the file's levels needs 2x steps in every space axis (load one level with --zarr-level N instead)",
                    c.path,
                    l - 1,
                    ms.axes[a].name,
                    c.shape[a],
                    f.shape[a]
                ));
            }
        }
    }
    Ok(())
}

/// `vrt info`'s line on streaming the image from its own levels (`--bricks streamed`).
pub fn describe_streaming(ms: &Multiscale) -> String {
    let space: Vec<usize> = (0..ms.axes.len()).filter(|&a| ms.axes[a].kind == AxisKind::Space).collect();
    match (ms.levels.len(), halving(ms, &space)) {
        (1, _) => "one level: --bricks streamed builds a pyramid from it on load".to_string(),
        (n, Ok(())) => format!("from its {n} levels with --bricks streamed (reads the metadata and level {} now, finer bricks on demand)", n - 1),
        (_, Err(e)) => format!("not from its levels: {e}"),
    }
}

impl ZarrLevels {
    fn region<T: ElementOwned + Copy + Default>(&self, level: usize, ranges: &[Range<u64>]) -> Result<Vec<T>, LoadErrorKind> {
        let refill = Refill { store: &self.store, ms: &self.ms, level };
        let mut holes = Vec::new();
        let data = read_region(&self.root, Some(&refill), &self.arrays[level], &self.ms.levels[level], ranges, &mut holes)?;
        if !holes.is_empty() {
            let mut w = self.warnings.lock().unwrap_or_else(|e| e.into_inner());
            w.extend(holes.iter().map(|h| h.to_string()));
        }
        Ok(data)
    }
}

impl LevelSource for ZarrLevels {
    fn level_dims(&self) -> &[[u32; 3]] {
        &self.dims
    }

    fn read(&self, level: usize, lo: [u32; 3], hi: [u32; 3]) -> Result<VoxelData, String> {
        let mut ranges: Vec<Range<u64>> = self.fixed.iter().map(|f| f.map_or(0..0, |i| i..i + 1)).collect();
        for (k, &a) in self.space.iter().enumerate() {
            ranges[a] = lo[k] as u64..hi[k] as u64;
        }
        let d = self.dtype.trim_start_matches(['<', '>', '|', '=']);
        let r = &ranges;
        let out = match d {
            "u1" | "uint8" => self.region::<u8>(level, r).map(VoxelData::U8),
            "i1" | "int8" => self.region::<i8>(level, r).map(VoxelData::I8),
            "u2" | "uint16" => self.region::<u16>(level, r).map(VoxelData::U16),
            "i2" | "int16" => self.region::<i16>(level, r).map(VoxelData::I16),
            "f4" | "float32" => self.region::<f32>(level, r).map(VoxelData::F32),
            "u4" | "uint32" => self.region::<u32>(level, r).map(|v| VoxelData::F32(v.into_iter().map(|x| x as f32).collect())),
            "i4" | "int32" => self.region::<i32>(level, r).map(|v| VoxelData::F32(v.into_iter().map(|x| x as f32).collect())),
            _ => self.region::<f64>(level, r).map(|v| VoxelData::F32(v.into_iter().map(|x| x as f32).collect())),
        };
        out.map_err(|e| format!("{} level {level} voxels {lo:?}..{hi:?}: {e}", self.root.display()))
    }

    fn value_range(&self) -> (f32, f32) {
        self.range
    }

    fn take_warnings(&self) -> Vec<String> {
        std::mem::take(&mut *self.warnings.lock().unwrap_or_else(|e| e.into_inner()))
    }
}
