//! Decoding one level's voxels with `zarrs`: the 3D block at a fixed channel and time point,
//! read one layer of chunks (along the slowest space axis) at a time, so that progress is
//! reported and the memory is the result plus one layer. A chunk whose file is missing reads
//! as the array's fill value (the Zarr rule); a chunk that fails to decode is found and named.

use std::ops::Range;
use std::path::Path;
use std::sync::Arc;

use zarrs::array::data_type::{Float32DataType, Float64DataType, Int16DataType, Int32DataType, Int8DataType, UInt16DataType, UInt32DataType, UInt8DataType};
use zarrs::array::{Array, ElementOwned};
use zarrs::filesystem::FilesystemStore;

use super::ngff::Level;
use crate::io::Progress;
use crate::{LoadErrorKind, VoxelData};

/// Codecs (Zarr v3 names and v2 compressor ids) this build decodes.
pub const SUPPORTED_CODECS: &[&str] = &["raw", "bytes", "gzip", "zstd", "sharding_indexed", "crc32c"];

/// The in-memory voxel type of a level's data type name (v3 names after zarrs' parsing), and
/// whether values are converted to f32 on load.
fn voxel_kind(array: &Array<FilesystemStore>) -> Option<(&'static str, bool)> {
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

pub use super::memory_bytes_per_voxel;

/// The opened array of a level, with the codec check done first so that an unsupported codec
/// is named as such.
pub fn open_level(root: &Path, level: &Level) -> Result<Array<FilesystemStore>, LoadErrorKind> {
    let dir = root.join(&level.path);
    for c in &level.codecs {
        let base = c.split('[').next().unwrap_or(c);
        let inner: Vec<&str> = c.split(['[', ']', ',']).skip(1).map(str::trim).filter(|s| !s.is_empty()).collect();
        if let Some(bad) = std::iter::once(base).chain(inner).find(|n| !SUPPORTED_CODECS.contains(n)) {
            return Err(LoadErrorKind::Unsupported(format!(
                "{}: codec {bad:?} (vrt decodes {})",
                dir.display(),
                SUPPORTED_CODECS.iter().filter(|n| **n != "sharding_indexed").cloned().collect::<Vec<_>>().join(", ")
            )));
        }
    }
    let store = FilesystemStore::new(root).map_err(|e| LoadErrorKind::Io(std::io::Error::other(format!("{}: {e}", root.display()))))?;
    let node = format!("/{}", level.path);
    Array::open(Arc::new(store), &node).map_err(|e| LoadErrorKind::BadHeader(format!("{}: cannot open the array: {e}", dir.display())))
}

/// What to read: for every array axis, the fixed index (non-space axes) or `None` (space axes,
/// read whole). Space axes are listed slowest first (array order).
pub struct Selection {
    pub fixed: Vec<Option<u64>>,
}

/// Reads the 3D block; returns voxels x fastest where x is the array's fastest space axis.
pub fn read_block(
    root: &Path,
    level: &Level,
    array: &Array<FilesystemStore>,
    sel: &Selection,
    count: usize,
    progress: &Progress,
) -> Result<VoxelData, LoadErrorKind> {
    let dir = root.join(&level.path);
    let Some((kind, _)) = voxel_kind(array) else {
        return Err(LoadErrorKind::Unsupported(format!(
            "{}: data type {:?} (vrt reads u8, i8, u16, i16, f32, and u32, i32, f64 as f32)",
            dir.display(),
            level.dtype
        )));
    };
    Ok(match kind {
        "u8" => VoxelData::U8(read_typed::<u8, _>(root, level, array, sel, count, progress, |v| v)?),
        "i8" => VoxelData::I8(read_typed::<i8, _>(root, level, array, sel, count, progress, |v| v)?),
        "u16" => VoxelData::U16(read_typed::<u16, _>(root, level, array, sel, count, progress, |v| v)?),
        "i16" => VoxelData::I16(read_typed::<i16, _>(root, level, array, sel, count, progress, |v| v)?),
        "f32" => VoxelData::F32(read_typed::<f32, _>(root, level, array, sel, count, progress, |v| v)?),
        "u32" => VoxelData::F32(read_typed::<u32, _>(root, level, array, sel, count, progress, |v| v as f32)?),
        "i32" => VoxelData::F32(read_typed::<i32, _>(root, level, array, sel, count, progress, |v| v as f32)?),
        _ => VoxelData::F32(read_typed::<f64, _>(root, level, array, sel, count, progress, |v| v as f32)?),
    })
}

fn read_typed<T: ElementOwned + Copy, U>(
    root: &Path,
    level: &Level,
    array: &Array<FilesystemStore>,
    sel: &Selection,
    count: usize,
    progress: &Progress,
    conv: impl Fn(T) -> U,
) -> Result<Vec<U>, LoadErrorKind> {
    let space: Vec<usize> = (0..sel.fixed.len()).filter(|&a| sel.fixed[a].is_none()).collect();
    let slow = space[0];
    let layer = level.chunks[slow].max(1);
    let n_slow = level.shape[slow];
    let mut out: Vec<U> = Vec::with_capacity(count);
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
        let part: Vec<T> = match array.retrieve_array_subset::<Vec<T>>(&ranges) {
            Ok(p) => p,
            Err(e) => return Err(locate_failure(root, array, &ranges, &level.chunks, e)),
        };
        out.extend(part.into_iter().map(&conv));
        progress.report(out.len() as u64, count as u64);
        z0 = z1;
    }
    Ok(out)
}

/// After a layer failed, decodes its chunks one by one to name the file that fails.
fn locate_failure(root: &Path, array: &Array<FilesystemStore>, ranges: &[Range<u64>], chunks: &[u64], err: zarrs::array::ArrayError) -> LoadErrorKind {
    let per_axis: Vec<Range<u64>> = ranges.iter().zip(chunks).map(|(r, &c)| r.start / c.max(1)..(r.end - 1) / c.max(1) + 1).collect();
    let mut idx: Vec<u64> = per_axis.iter().map(|r| r.start).collect();
    loop {
        if let Err(e) = array.retrieve_chunk::<zarrs::array::ArrayBytes<'static>>(&idx) {
            // The store key includes the array's path inside the group.
            let key = array.chunk_key(&idx);
            return LoadErrorKind::BadData(format!("{}: chunk {idx:?} does not decode: {e}", root.join(key.as_str()).display()));
        }
        // Next index, last axis fastest.
        let mut a = idx.len();
        loop {
            if a == 0 {
                return LoadErrorKind::BadData(format!("{}: reading {ranges:?} failed: {err}", root.display()));
            }
            a -= 1;
            idx[a] += 1;
            if idx[a] < per_axis[a].end {
                break;
            }
            idx[a] = per_axis[a].start;
        }
    }
}
