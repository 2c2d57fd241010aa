//! Decoding one level's voxels with `zarrs`: the 3D block at a fixed channel and time point,
//! read one layer of chunks (along the slowest space axis) at a time, so that progress is
//! reported and the memory is the result plus one layer. A chunk whose file is missing reads
//! as the array's fill value (the Zarr rule); a chunk that fails to decode (or, over HTTP, is
//! missing or does not arrive in time) is found and named, and where the pyramid has a coarser
//! level, refilled from it ([`super::holes`]).

use std::ops::Range;
use std::path::Path;

use zarrs::array::data_type::{Float32DataType, Float64DataType, Int16DataType, Int32DataType, Int8DataType, UInt16DataType, UInt32DataType, UInt8DataType};
use zarrs::array::ElementOwned;

use super::holes::read_region;
pub use super::holes::{Hole, Refill};
use super::ngff::Level;
pub use super::open::{open_level, open_level_in, SUPPORTED_CODECS};
use super::store::key_location;
pub use super::store::LevelArray;
use crate::io::Progress;
use crate::{LoadErrorKind, VoxelData};

/// The in-memory voxel type of a level's data type name (v3 names after zarrs' parsing), and
/// whether values are converted to f32 on load.
fn voxel_kind(array: &LevelArray) -> Option<(&'static str, bool)> {
    let t = array.data_type();
    Some(if t.is::<UInt8DataType>() {
        ("u8", false)
    } else if t.is::<Int8DataType>() {
        ("i8", false)
    } else if t.is::<UInt16DataType>() {
        ("u16", false)
    } else if t.is::<Int16DataType>() {
        ("i16", false)
    } else if t.is::<Float32DataType>() {
        ("f32", false)
    } else if t.is::<UInt32DataType>() {
        ("u32", true)
    } else if t.is::<Int32DataType>() {
        ("i32", true)
    } else if t.is::<Float64DataType>() {
        ("f64", true)
    } else {
        return None;
    })
}

/// Bytes per voxel in memory for a level's data type as the metadata names it (v2 `"<u2"` or v3
/// `"uint16"`); `None` where vrt cannot read it.
pub fn memory_bytes_per_voxel(dtype: &str) -> Option<u64> {
    let d = dtype.trim_start_matches(['<', '>', '|', '=']);
    match d {
        "u1" | "i1" | "uint8" | "int8" => Some(1),
        "u2" | "i2" | "uint16" | "int16" => Some(2),
        "f4" | "float32" | "u4" | "i4" | "uint32" | "int32" | "f8" | "float64" => Some(4),
        _ => None,
    }
}

/// What to read: for every array axis, the fixed index (non-space axes) or `None` (space axes,
/// read whole). Space axes are listed slowest first (array order).
pub struct Selection {
    pub fixed: Vec<Option<u64>>,
}

/// Reads the 3D block; returns voxels x fastest where x is the array's fastest space axis. A
/// chunk that fails to decode (or, over HTTP, to arrive) is an error naming it.
pub fn read_block(root: &Path, level: &Level, array: &LevelArray, sel: &Selection, count: usize, progress: &Progress) -> Result<VoxelData, LoadErrorKind> {
    let mut holes = Vec::new();
    read_block_with(root, level, array, sel, count, progress, None, &mut holes)
}

/// [`read_block`] of level `refill.level` of a pyramid, where a chunk that fails is a hole
/// refilled from the next coarser level that has the data (nearest voxel by world position);
/// every hole is returned. A failed chunk of the coarsest level stays an error.
#[allow(clippy::too_many_arguments)]
pub fn read_block_refilled(
    root: &Path,
    refill: &Refill<'_>,
    array: &LevelArray,
    sel: &Selection,
    count: usize,
    progress: &Progress,
) -> Result<(VoxelData, Vec<Hole>), LoadErrorKind> {
    let mut holes = Vec::new();
    let level = &refill.ms.levels[refill.level];
    let data = read_block_with(root, level, array, sel, count, progress, Some(refill), &mut holes)?;
    Ok((data, holes))
}

#[allow(clippy::too_many_arguments)]
fn read_block_with(
    root: &Path,
    level: &Level,
    array: &LevelArray,
    sel: &Selection,
    count: usize,
    progress: &Progress,
    refill: Option<&Refill<'_>>,
    holes: &mut Vec<Hole>,
) -> Result<VoxelData, LoadErrorKind> {
    let Some((kind, _)) = voxel_kind(array) else {
        return Err(LoadErrorKind::Unsupported(format!(
            "{}: data type {:?} (vrt reads u8, i8, u16, i16, f32, and u32, i32, f64 as f32)",
            key_location(root, &level.path),
            level.dtype
        )));
    };
    let mut r = Reader { root, level, array, sel, count, progress, refill, holes };
    Ok(match kind {
        "u8" => VoxelData::U8(r.read::<u8, _>(|v| v)?),
        "i8" => VoxelData::I8(r.read::<i8, _>(|v| v)?),
        "u16" => VoxelData::U16(r.read::<u16, _>(|v| v)?),
        "i16" => VoxelData::I16(r.read::<i16, _>(|v| v)?),
        "f32" => VoxelData::F32(r.read::<f32, _>(|v| v)?),
        "u32" => VoxelData::F32(r.read::<u32, _>(|v| v as f32)?),
        "i32" => VoxelData::F32(r.read::<i32, _>(|v| v as f32)?),
        _ => VoxelData::F32(r.read::<f64, _>(|v| v as f32)?),
    })
}

struct Reader<'a, 'b> {
    root: &'a Path,
    level: &'a Level,
    array: &'a LevelArray,
    sel: &'a Selection,
    count: usize,
    progress: &'a Progress,
    refill: Option<&'a Refill<'b>>,
    holes: &'a mut Vec<Hole>,
}

impl Reader<'_, '_> {
    fn read<T: ElementOwned + Copy + Default, U>(&mut self, conv: impl Fn(T) -> U) -> Result<Vec<U>, LoadErrorKind> {
        let (sel, level) = (self.sel, self.level);
        let space: Vec<usize> = (0..sel.fixed.len()).filter(|&a| sel.fixed[a].is_none()).collect();
        let slow = space[0];
        let layer = level.chunks[slow].max(1);
        let n_slow = level.shape[slow];
        let mut out: Vec<U> = Vec::with_capacity(self.count);
        let mut z0 = 0;
        while z0 < n_slow {
            let z1 = (z0 + layer).min(n_slow);
            let ranges: Vec<Range<u64>> = (0..sel.fixed.len())
                .map(|a| match sel.fixed[a] {
                    Some(i) => i..i + 1,
                    None if a == slow => z0..z1,
                    None => 0..level.shape[a],
                })
                .collect();
            let part: Vec<T> = read_region(self.root, self.refill, self.array, level, &ranges, self.holes)?;
            out.extend(part.into_iter().map(&conv));
            self.progress.report(out.len() as u64, self.count as u64);
            z0 = z1;
        }
        Ok(out)
    }
}
