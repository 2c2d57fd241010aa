//! Headerless raw volumes (`.raw`), described by a [`RawSpec`]: `dims` voxels of one type,
//! x fastest, after `header_bytes` bytes. The file (after decompression, if it is gzip) must
//! hold exactly the header and the voxels. The first voxel's centre is at the world origin and
//! the grid steps are `spacing` along x, y and z.

use std::path::Path;

use glam::{Mat3, Vec3};

use super::{checked_voxel_count, compress, finish, has_more, skip_bytes, FileType, LoadOptions, RawSpec};
use crate::{LoadError, LoadErrorKind, Volume};

/// Loads a raw volume with the given layout.
pub fn load_raw(path: &Path, spec: &RawSpec, opts: &LoadOptions) -> Result<Volume, LoadError> {
    read(path, spec, opts).map_err(|k| LoadError::new(path, k))
}

fn read(path: &Path, spec: &RawSpec, opts: &LoadOptions) -> Result<Volume, LoadErrorKind> {
    let ty = FileType::from_voxel_type(spec.voxel_type);
    if spec.spacing.iter().any(|s| !s.is_finite() || *s <= 0.0) {
        return Err(LoadErrorKind::BadHeader(format!("raw spacing {:?} must be positive and finite", spec.spacing)));
    }
    let d = spec.dims.map(|x| x as u64);
    let n = checked_voxel_count(d, ty.size(), opts.max_bytes)?;
    let data_bytes = n as u64 * ty.size();
    let mut inp = compress::open(path)?;
    let need = spec.header_bytes.saturating_add(data_bytes);
    let describe = || format!("{}x{}x{} {} voxels ({data_bytes} bytes) after a {}-byte header", d[0], d[1], d[2], ty.name(), spec.header_bytes);
    if !inp.compressed {
        if inp.file_len == 0 {
            return Err(LoadErrorKind::Truncated("the file is empty".into()));
        }
        if inp.file_len < need {
            return Err(LoadErrorKind::Truncated(format!("{} need {need} bytes, the file has {}", describe(), inp.file_len)));
        }
        if inp.file_len > need {
            return Err(LoadErrorKind::BadData(format!(
                "{} need {need} bytes, but the file has {} ({} extra): the dims, type or header size do not match the file",
                describe(),
                inp.file_len,
                inp.file_len - need
            )));
        }
    }
    skip_bytes(&mut inp.reader, spec.header_bytes, "raw header")?;
    let data = super::read_voxels_mapped(
        &mut inp.reader,
        ty,
        spec.big_endian,
        [spec.dims[0] as usize, spec.dims[1] as usize, spec.dims[2] as usize],
        [0, 1, 2],
        !inp.compressed,
        &opts.progress,
    )?;
    if inp.compressed && has_more(&mut inp.reader)? {
        return Err(LoadErrorKind::BadData(format!("the decompressed file is longer than the {} it should hold", describe())));
    }
    let format = format!(
        "raw {}, {}, {}-byte header{}",
        ty.name(),
        if spec.big_endian { "big-endian" } else { "little-endian" },
        spec.header_bytes,
        if inp.compressed { ", gzip" } else { "" }
    );
    let axes = Mat3::from_diagonal(Vec3::from_array(spec.spacing));
    finish(path, spec.dims, data, Vec3::ZERO, axes, format, crate::VolumeFileFormat::Raw(*spec))
}
