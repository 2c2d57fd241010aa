//! Volume and mesh loaders.
//!
//! [`load_volume`] picks a reader by file extension (case-insensitive, a trailing `.gz` is
//! stripped first; gzip is detected by its magic bytes, so a compressed file without `.gz`
//! loads too):
//!
//! | extension | reader |
//! |---|---|
//! | `.mrc .map .ccp4 .mrcs` | [`mrc`]: MRC 2014 / CCP4 maps, modes 0, 1, 2, 6 and 12 |
//! | `.dx` | [`dx`]: OpenDX scalar grids (APBS, GridDataFormats, PyMOL) |
//! | `.cube .cub` | [`cube`]: Gaussian cube files |
//! | `.nrrd .nhdr` | [`nrrd`]: NRRD, attached or detached, raw / gzip / text encodings |
//! | `.raw` | [`raw`]: headerless voxels described by a [`RawSpec`] |
//! | `.zarr` (a directory) | [`zarr`]: OME-Zarr multiscale images, one level, channel and time point |
//!
//! Every loader returns voxels x fastest in the file's own grid frame and places them with
//! `Volume::origin` (centre of voxel 0,0,0) and `Volume::axes` (one column per grid step), in
//! the file's length unit (Å for MRC, DX and cube; NRRD's space unit, usually mm). Loaders never
//! panic on bad input: every problem is a [`LoadError`] naming the file.
//!
//! Memory: [`LoadOptions::max_bytes`] caps the voxel memory and is checked against the header
//! dims before anything is allocated. Files whose axes must be reordered (MRC with
//! MAPC/MAPR/MAPS other than 1,2,3, DX, cube) need a second buffer of that size while loading.

pub mod obj;
pub use obj::{load_obj, parse_obj_bytes, parse_obj_str};

pub mod compress;
pub mod cube;
pub mod dx;
pub mod exr;
pub mod mrc;
pub mod nrrd;
pub mod quote;
pub mod raw;
mod size;
pub use size::{human_bytes, parse_bytes};
pub(crate) mod text;
pub mod zarr;

use std::io::Read;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::{LoadError, LoadErrorKind, Mesh, Volume, VoxelData, VoxelType};

/// Default [`LoadOptions::max_bytes`]: 8 GiB.
pub const DEFAULT_MAX_BYTES: u64 = 8 << 30;

/// Length unit of a Gaussian cube file.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Units {
    /// Bohr radii (0.529177210903 Å); converted to Å on load.
    Bohr,
    /// Ångström.
    Angstrom,
}

/// Description of a headerless `.raw` volume.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSpec {
    /// Grid size, x fastest in the file.
    pub dims: [u32; 3],
    /// Voxel type (`"u8"`, `"i8"`, `"u16"`, `"i16"`, `"f32"`); `type` in scene files.
    #[serde(rename = "type", alias = "voxel_type")]
    pub voxel_type: VoxelType,
    /// Byte order of multi-byte voxels (default little-endian).
    #[serde(default)]
    pub big_endian: bool,
    /// Bytes to skip at the start of the file.
    #[serde(default)]
    pub header_bytes: u64,
    /// Voxel spacing in world units (default 1).
    #[serde(default = "unit_spacing")]
    pub spacing: [f32; 3],
}

fn unit_spacing() -> [f32; 3] {
    [1.0; 3]
}

impl RawSpec {
    /// Little-endian, no header, unit spacing.
    pub fn new(dims: [u32; 3], voxel_type: VoxelType) -> Self {
        Self { dims, voxel_type, big_endian: false, header_bytes: 0, spacing: [1.0; 3] }
    }
}

/// Options for [`load_volume_with`].
#[derive(Clone, Debug, PartialEq)]
pub struct LoadOptions {
    /// Largest voxel array (in memory) a loader may allocate, checked against the header
    /// before the data are read; also caps the decompressed size of gzip input that a reader
    /// holds whole. Text grids (DX, cube, NRRD text data) are streamed a line at a time, each
    /// line capped, so their text may be larger than this. Default 8 GiB.
    pub max_bytes: u64,
    /// Layout of a headerless `.raw` file (required for `.raw`, ignored otherwise).
    pub raw: Option<RawSpec>,
    /// Forces the length unit of cube files, overriding both the sign convention of the axis
    /// counts and the bond-length check (see [`cube`]).
    pub cube_units: Option<Units>,
    /// Called as voxel data are read (MRC/CCP4, raw, NRRD, DX and cube, compressed or not):
    /// bytes read so far and bytes in all, of the voxel data (text formats: 4 bytes a value).
    pub progress: Progress,
    /// Level, channel and time point of an OME-Zarr image (ignored for other formats).
    pub zarr: zarr::ZarrOptions,
}

impl Default for LoadOptions {
    fn default() -> Self {
        Self { max_bytes: DEFAULT_MAX_BYTES, raw: None, cube_units: None, progress: Progress::default(), zarr: Default::default() }
    }
}

/// A load-progress callback (`bytes read, bytes in all`), e.g. for a progress bar.
#[derive(Clone, Default)]
pub struct Progress(pub Option<std::sync::Arc<dyn Fn(u64, u64) + Send + Sync>>);

impl Progress {
    pub fn new(f: impl Fn(u64, u64) + Send + Sync + 'static) -> Self {
        Self(Some(std::sync::Arc::new(f)))
    }
    pub(crate) fn report(&self, done: u64, total: u64) {
        if let Some(f) = &self.0 {
            f(done, total);
        }
    }
}

impl std::fmt::Debug for Progress {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(if self.0.is_some() { "Progress(callback)" } else { "Progress(none)" })
    }
}

impl PartialEq for Progress {
    /// Callbacks do not change what is loaded: any two compare equal.
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

/// The volume formats [`load_volume`] knows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VolumeFormat {
    Mrc,
    Dx,
    Cube,
    Nrrd,
    Raw,
    Zarr,
}

/// Lower-case extension of a path after removing a trailing `.gz`, and whether `.gz` was there.
fn effective_extension(path: &Path) -> (Option<String>, bool) {
    let name = match path.file_name() {
        Some(n) => n.to_string_lossy().to_ascii_lowercase(),
        None => return (None, false),
    };
    let (stem, gz) = match name.strip_suffix(".gz") {
        Some(s) => (s.to_string(), true),
        None => (name, false),
    };
    (Path::new(&stem).extension().map(|e| e.to_string_lossy().into_owned()), gz)
}

/// The volume format for a path, from its extension (case-insensitive, `.gz` stripped).
pub fn volume_format(path: &Path) -> Option<VolumeFormat> {
    match effective_extension(path).0?.as_str() {
        "mrc" | "map" | "ccp4" | "mrcs" => Some(VolumeFormat::Mrc),
        "dx" => Some(VolumeFormat::Dx),
        "cube" | "cub" => Some(VolumeFormat::Cube),
        "nrrd" | "nhdr" => Some(VolumeFormat::Nrrd),
        "raw" => Some(VolumeFormat::Raw),
        "zarr" => Some(VolumeFormat::Zarr),
        _ => None,
    }
}

/// Whether [`load_volume`] would try to read this path (by extension only).
pub fn is_volume_path(path: &Path) -> bool {
    volume_format(path).is_some()
}

/// Whether [`load_mesh`] would try to read this path (`.obj`, case-insensitive).
pub fn is_mesh_path(path: &Path) -> bool {
    matches!(effective_extension(path), (Some(e), false) if e == "obj")
}

/// Loads a volume with default options.
pub fn load_volume(path: &Path) -> Result<Volume, LoadError> {
    load_volume_with(path, &LoadOptions::default())
}

/// Loads a volume, dispatching on the extension.
pub fn load_volume_with(path: &Path, opts: &LoadOptions) -> Result<Volume, LoadError> {
    let fmt = volume_format(path).ok_or_else(|| {
        let ext = effective_extension(path).0.unwrap_or_default();
        LoadError::new(path, LoadErrorKind::UnknownFormat(ext))
    })?;
    let vol = match fmt {
        VolumeFormat::Mrc => mrc::load_mrc(path, opts),
        VolumeFormat::Dx => dx::load_dx(path, opts),
        VolumeFormat::Cube => cube::load_cube(path, opts),
        VolumeFormat::Nrrd => nrrd::load_nrrd(path, opts),
        VolumeFormat::Zarr => zarr::load_zarr(path, opts),
        VolumeFormat::Raw => match &opts.raw {
            Some(spec) => raw::load_raw(path, spec, opts),
            None => Err(LoadError::new(
                path,
                LoadErrorKind::Unsupported(
                    "a .raw file has no header: give its layout (dims, voxel type, and optionally byte order, header bytes and spacing), \
                     e.g. `--raw-dims 32,32,32 --raw-type u8` on the command line or a `raw = { dims = [32, 32, 32], type = \"u8\" }` table in a scene file"
                        .into(),
                ),
            )),
        },
    }?;
    Ok(vol)
}

/// Loads a volume from bytes in memory (the web page's dropped file; gzip detected by its magic
/// bytes): `name` is the file name, which picks the reader as [`load_volume_with`] does and
/// names the volume and every error.
pub fn load_volume_from_bytes(name: &str, bytes: std::sync::Arc<Vec<u8>>, opts: &LoadOptions) -> Result<Volume, LoadError> {
    let path = Path::new(name);
    compress::with_file_bytes(path, bytes, || load_volume_with(path, opts))
}

/// Loads an OBJ mesh from bytes in memory (`name`: its file name; materials from `.mtl` files
/// are not read: there are no other files).
pub fn load_mesh_from_bytes(name: &str, bytes: std::sync::Arc<Vec<u8>>) -> Result<Mesh, LoadError> {
    let path = Path::new(name);
    compress::with_file_bytes(path, bytes, || load_mesh(path))
}

/// Loads a triangle mesh (Wavefront OBJ with its `.mtl` materials).
pub fn load_mesh(path: &Path) -> Result<Mesh, LoadError> {
    if !is_mesh_path(path) {
        let ext = effective_extension(path).0.unwrap_or_default();
        return Err(LoadError::new(path, LoadErrorKind::UnknownFormat(ext)));
    }
    load_obj(path)
}

/// The default volume name for a path: the file name without `.gz` and without its extension.
pub fn volume_name(path: &Path) -> String {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let name = if name.to_ascii_lowercase().ends_with(".gz") { name[..name.len() - 3].to_string() } else { name };
    match Path::new(&name).file_stem() {
        Some(s) => s.to_string_lossy().into_owned(),
        None => name,
    }
}

// ---------------------------------------------------------------------------------------------
// Helpers shared by the loaders.

/// Element type as stored in a file (a superset of [`VoxelType`]; the wide types are converted
/// to f32 on load).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum FileType {
    U8,
    I8,
    U16,
    I16,
    F32,
    I32,
    U32,
    I64,
    U64,
    F64,
    F16,
}

impl FileType {
    pub(crate) fn size(self) -> u64 {
        match self {
            FileType::U8 | FileType::I8 => 1,
            FileType::U16 | FileType::I16 | FileType::F16 => 2,
            FileType::F32 | FileType::I32 | FileType::U32 => 4,
            FileType::F64 | FileType::I64 | FileType::U64 => 8,
        }
    }
    /// Type held in memory.
    pub(crate) fn voxel_type(self) -> VoxelType {
        match self {
            FileType::U8 => VoxelType::U8,
            FileType::I8 => VoxelType::I8,
            FileType::U16 => VoxelType::U16,
            FileType::I16 => VoxelType::I16,
            _ => VoxelType::F32,
        }
    }
    pub(crate) fn name(self) -> &'static str {
        match self {
            FileType::U8 => "u8",
            FileType::I8 => "i8",
            FileType::U16 => "u16",
            FileType::I16 => "i16",
            FileType::F32 => "f32",
            FileType::I32 => "i32",
            FileType::U32 => "u32",
            FileType::I64 => "i64",
            FileType::U64 => "u64",
            FileType::F64 => "f64",
            FileType::F16 => "f16",
        }
    }
    pub(crate) fn from_voxel_type(t: VoxelType) -> Self {
        match t {
            VoxelType::U8 => FileType::U8,
            VoxelType::I8 => FileType::I8,
            VoxelType::U16 => FileType::U16,
            VoxelType::I16 => FileType::I16,
            VoxelType::F32 => FileType::F32,
        }
    }
}

/// Number of voxels of `dims`, rejecting zero and overflowing sizes and anything whose memory
/// (at `mem_elem` bytes a voxel) would pass `max_bytes`. Runs before any allocation.
pub(crate) fn checked_voxel_count(dims: [u64; 3], mem_elem: u64, max_bytes: u64) -> Result<usize, LoadErrorKind> {
    if dims.contains(&0) {
        return Err(LoadErrorKind::BadHeader(format!("grid size {}x{}x{} has a zero dimension", dims[0], dims[1], dims[2])));
    }
    if dims.iter().any(|&d| d > u32::MAX as u64) {
        return Err(LoadErrorKind::TooLarge(format!("grid size {}x{}x{}: each dimension must fit in 32 bits", dims[0], dims[1], dims[2])));
    }
    let n = dims[0].checked_mul(dims[1]).and_then(|n| n.checked_mul(dims[2]));
    let bytes = n.and_then(|n| n.checked_mul(mem_elem));
    match (n, bytes) {
        (Some(n), Some(b)) if b <= max_bytes && usize::try_from(b).is_ok() => Ok(n as usize),
        (_, Some(b)) => Err(LoadErrorKind::TooLarge(format!(
            "grid size {}x{}x{} needs {} in memory, more than the limit of {}",
            dims[0],
            dims[1],
            dims[2],
            human_bytes(b),
            human_bytes(max_bytes)
        ))),
        _ => Err(LoadErrorKind::TooLarge(format!("grid size {}x{}x{}: the voxel count overflows 64 bits", dims[0], dims[1], dims[2]))),
    }
}

fn f16_to_f32(h: u16) -> f32 {
    let sign = ((h as u32) & 0x8000) << 16;
    let exp = ((h >> 10) & 0x1f) as u32;
    let man = (h & 0x3ff) as u32;
    let bits = match (exp, man) {
        (0, 0) => sign,
        (0, m) => {
            // Subnormal: normalise.
            let mut e = 127 - 15 + 1;
            let mut m = m;
            while m & 0x400 == 0 {
                m <<= 1;
                e -= 1;
            }
            sign | ((e as u32) << 23) | ((m & 0x3ff) << 13)
        }
        (0x1f, 0) => sign | 0x7f80_0000,
        (0x1f, m) => sign | 0x7fc0_0000 | (m << 13),
        (e, m) => sign | ((e + 127 - 15) << 23) | (m << 13),
    };
    f32::from_bits(bits)
}

/// Reads `file_dims` voxels of file type `ty` (fastest axis first) straight into the in-memory
/// array in the axis order `map` gives (file axis i becomes grid axis `map[i]`), converting each
/// value as it is read: the only full-size allocation is the result (peak memory the voxel array
/// plus one 8 MiB read buffer when `exact`: the size is known to be there; see [`stream`]), and
/// `progress` hears of every buffer.
/// Errors are short reads: `Truncated` with the byte counts.
pub(crate) fn read_voxels_mapped(
    r: &mut dyn Read,
    ty: FileType,
    big_endian: bool,
    file_dims: [usize; 3],
    map: [usize; 3],
    exact: bool,
    progress: &Progress,
) -> Result<VoxelData, LoadErrorKind> {
    let n = file_dims[0] * file_dims[1] * file_dims[2];
    let need = n as u64 * ty.size();
    let trunc = |(got, e): (u64, std::io::Error)| match e.kind() {
        std::io::ErrorKind::UnexpectedEof => LoadErrorKind::Truncated(format!("expected {need} bytes of voxel data ({n} x {}), found only {got}", ty.name())),
        std::io::ErrorKind::InvalidData => LoadErrorKind::BadData(format!("{e} (after {got} of {need} voxel bytes)")),
        _ => LoadErrorKind::Io(e),
    };
    let be = big_endian;
    let b2 = move |b: &[u8]| if be { u16::from_be_bytes([b[0], b[1]]) } else { u16::from_le_bytes([b[0], b[1]]) };
    let b4 = move |b: &[u8]| {
        let a = [b[0], b[1], b[2], b[3]];
        if be {
            u32::from_be_bytes(a)
        } else {
            u32::from_le_bytes(a)
        }
    };
    let b8 = move |b: &[u8]| {
        let a = [b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7]];
        if be {
            u64::from_be_bytes(a)
        } else {
            u64::from_le_bytes(a)
        }
    };
    let go = |esize: usize| StreamSpec { esize, file_dims, map, need, exact };
    Ok(match ty {
        FileType::U8 => VoxelData::U8(stream(r, go(1), |b| b[0], progress).map_err(trunc)?),
        FileType::I8 => VoxelData::I8(stream(r, go(1), |b| b[0] as i8, progress).map_err(trunc)?),
        FileType::U16 => VoxelData::U16(stream(r, go(2), b2, progress).map_err(trunc)?),
        FileType::I16 => VoxelData::I16(stream(r, go(2), move |b| b2(b) as i16, progress).map_err(trunc)?),
        FileType::F16 => VoxelData::F32(stream(r, go(2), move |b| f16_to_f32(b2(b)), progress).map_err(trunc)?),
        FileType::F32 => VoxelData::F32(stream(r, go(4), move |b| f32::from_bits(b4(b)), progress).map_err(trunc)?),
        FileType::I32 => VoxelData::F32(stream(r, go(4), move |b| b4(b) as i32 as f32, progress).map_err(trunc)?),
        FileType::U32 => VoxelData::F32(stream(r, go(4), move |b| b4(b) as f32, progress).map_err(trunc)?),
        FileType::I64 => VoxelData::F32(stream(r, go(8), move |b| b8(b) as i64 as f32, progress).map_err(trunc)?),
        FileType::U64 => VoxelData::F32(stream(r, go(8), move |b| b8(b) as f32, progress).map_err(trunc)?),
        FileType::F64 => VoxelData::F32(stream(r, go(8), move |b| f64::from_bits(b8(b)) as f32, progress).map_err(trunc)?),
    })
}

struct StreamSpec {
    esize: usize,
    file_dims: [usize; 3],
    map: [usize; 3],
    need: u64,
    exact: bool,
}

/// The reading loop of [`read_voxels_mapped`] for one element type.
fn stream<T: Copy + Default>(r: &mut dyn Read, spec: StreamSpec, conv: impl Fn(&[u8]) -> T, progress: &Progress) -> Result<Vec<T>, (u64, std::io::Error)> {
    const BUF: usize = 8 << 20;
    let StreamSpec { esize, file_dims, map, need, exact } = spec;
    let n = file_dims[0] * file_dims[1] * file_dims[2];
    let mut d = [0usize; 3];
    for i in 0..3 {
        d[map[i]] = file_dims[i];
    }
    let axis_stride = [1, d[0], d[0] * d[1]];
    let st = [axis_stride[map[0]], axis_stride[map[1]], axis_stride[map[2]]];
    let identity = map == [0, 1, 2];
    // The array is allocated whole when the size is known to be there (`exact`: an uncompressed
    // file whose length was checked) or the axes are permuted (writes land anywhere); else it
    // grows with the data read, so a compressed stream whose header lies about its size costs no
    // more than the data really present.
    let mut out: Vec<T> = if exact || !identity { vec![T::default(); n] } else { Vec::new() };
    let mut buf = vec![0u8; ((BUF / esize).max(1) * esize).min(n * esize)];
    let (mut k, mut a, mut b, mut c) = (0usize, 0usize, 0usize, 0usize);
    let mut done = 0u64;
    while k < n {
        let want = ((n - k) * esize).min(buf.len());
        let mut got = 0;
        while got < want {
            match r.read(&mut buf[got..want]) {
                Ok(0) => return Err((done + got as u64, std::io::Error::from(std::io::ErrorKind::UnexpectedEof))),
                Ok(m) => got += m,
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(e) => return Err((done + got as u64, e)),
            }
        }
        let chunk = &buf[..want];
        if identity && out.len() < n {
            out.extend(chunk.chunks_exact(esize).map(&conv));
            k += want / esize;
        } else if identity {
            for (o, e) in out[k..k + want / esize].iter_mut().zip(chunk.chunks_exact(esize)) {
                *o = conv(e);
            }
            k += want / esize;
        } else {
            for e in chunk.chunks_exact(esize) {
                out[a * st[0] + b * st[1] + c * st[2]] = conv(e);
                k += 1;
                a += 1;
                if a == file_dims[0] {
                    a = 0;
                    b += 1;
                    if b == file_dims[1] {
                        b = 0;
                        c += 1;
                    }
                }
            }
        }
        done += want as u64;
        progress.report(done, need);
    }
    Ok(out)
}

/// Whether the reader has at least one more byte.
pub(crate) fn has_more(r: &mut dyn Read) -> Result<bool, LoadErrorKind> {
    let mut b = [0u8; 1];
    loop {
        match r.read(&mut b) {
            Ok(0) => return Ok(false),
            Ok(_) => return Ok(true),
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(LoadErrorKind::Io(e)),
        }
    }
}

/// Skips `n` bytes; `Truncated` if the stream ends first.
pub(crate) fn skip_bytes(r: &mut dyn Read, n: u64, what: &str) -> Result<(), LoadErrorKind> {
    let got = std::io::copy(&mut r.take(n), &mut std::io::sink())?;
    if got < n {
        return Err(LoadErrorKind::Truncated(format!("{what}: expected {n} bytes, found only {got}")));
    }
    Ok(())
}

/// Reorders a grid stored with file axis 0 fastest into x-fastest order, where file axis `i`
/// is grid axis `map[i]` (a permutation of 0, 1, 2). `file_dims[i]` is the size of file axis i.
pub(crate) fn permute<T: Copy>(src: &[T], file_dims: [usize; 3], map: [usize; 3]) -> Vec<T> {
    if map == [0, 1, 2] {
        return src.to_vec();
    }
    let mut d = [0usize; 3];
    for i in 0..3 {
        d[map[i]] = file_dims[i];
    }
    let axis_stride = [1, d[0], d[0] * d[1]];
    let s = [axis_stride[map[0]], axis_stride[map[1]], axis_stride[map[2]]];
    if src.is_empty() {
        return Vec::new();
    }
    let mut out = vec![src[0]; src.len()];
    let mut k = 0;
    for c in 0..file_dims[2] {
        for b in 0..file_dims[1] {
            let base = c * s[2] + b * s[1];
            for a in 0..file_dims[0] {
                out[base + a * s[0]] = src[k];
                k += 1;
            }
        }
    }
    out
}

/// How many of its smallest voxel steps a grid may lie from the world origin. f32 coordinates
/// near a magnitude `M` are spaced `M / 2^23` apart; at `2^19` voxels that is 1/16 voxel,
/// still below the march step. Farther out, sample positions lose the voxel size and the
/// picture comes out blank or blocky, so the loaders refuse such placements.
pub const MAX_PLACEMENT_VOXELS: f64 = (1u64 << 19) as f64;

/// Refuses a placement whose farthest corner lies more than [`MAX_PLACEMENT_VOXELS`] smallest
/// voxel steps from the origin. `field` names the header field that placed the grid.
pub(crate) fn check_placement(dims: [u32; 3], origin: glam::DVec3, axes: glam::DMat3, field: &str) -> Result<(), LoadErrorKind> {
    let step = axes.x_axis.length().min(axes.y_axis.length()).min(axes.z_axis.length());
    let far = axes * glam::DVec3::new(dims[0] as f64, dims[1] as f64, dims[2] as f64);
    let reach = origin.abs().max_element().max((origin + far).abs().max_element());
    if !reach.is_finite() || !step.is_finite() {
        return Err(LoadErrorKind::BadHeader(format!(
            "{field}: the grid placement is not finite (origin {origin}, voxel steps {}, {}, {})",
            axes.x_axis, axes.y_axis, axes.z_axis
        )));
    }
    if step > 0.0 && reach > MAX_PLACEMENT_VOXELS * step {
        return Err(LoadErrorKind::BadHeader(format!(
            "{field}: the grid lies {:.3e} voxels from the origin (coordinate {reach:.3e}, voxel size {step:.3e}); 32-bit float coordinates \
             resolve the voxels only up to {MAX_PLACEMENT_VOXELS} voxels away, so the picture would be wrong. The header's placement is probably corrupt",
            reach / step
        )));
    }
    if reach > f32::MAX as f64 / 4.0 {
        return Err(LoadErrorKind::BadHeader(format!("{field}: grid coordinate {reach:.3e} overflows 32-bit floats")));
    }
    Ok(())
}

/// Builds the volume, checks geometry and values, and sets `name` and `source`.
pub(crate) fn finish(
    path: &Path,
    dims: [u32; 3],
    data: VoxelData,
    origin: glam::Vec3,
    axes: glam::Mat3,
    format: String,
    file_format: crate::VolumeFileFormat,
) -> Result<Volume, LoadErrorKind> {
    if data.len() as u64 != dims.iter().map(|&d| d as u64).product::<u64>() {
        return Err(LoadErrorKind::BadData(format!("{} voxels read for a {}x{}x{} grid", data.len(), dims[0], dims[1], dims[2])));
    }
    if !axes.is_finite() || !origin.is_finite() {
        return Err(LoadErrorKind::BadHeader(format!("grid placement is not finite (origin {origin}, axes {axes})")));
    }
    check_placement(dims, origin.as_dvec3(), axes.as_dmat3(), "origin")?;
    let det = axes.determinant();
    let scale = axes.x_axis.length() * axes.y_axis.length() * axes.z_axis.length();
    if scale <= 0.0 || det.is_nan() || det.abs() <= 1e-6 * scale {
        return Err(LoadErrorKind::BadHeader(format!(
            "grid axes are degenerate (zero or coplanar voxel steps {}, {}, {})",
            axes.x_axis, axes.y_axis, axes.z_axis
        )));
    }
    let mut v = Volume::new(volume_name(path), dims, data, origin, axes, format).with_file_format(file_format);
    let bad = v.stats.nan_count + v.stats.inf_count;
    if bad == v.voxel_count() {
        return Err(LoadErrorKind::BadData(format!(
            "no finite voxel: all {} values are NaN or infinite ({} NaN, {} Inf)",
            bad, v.stats.nan_count, v.stats.inf_count
        )));
    }
    v.source = Some(PathBuf::from(path));
    Ok(v)
}

/// Layout hints needed to reload a volume exactly, from its typed
/// [`file_format`](Volume::file_format): the raw layout of a `.raw` volume (byte order and
/// header bytes as loaded; dims, voxel type and spacing as the volume has them now) and the
/// forced unit of a cube. Used by scene files when saving.
pub fn reload_hints(v: &Volume) -> (Option<RawSpec>, Option<Units>) {
    match v.file_format {
        crate::VolumeFileFormat::Raw(spec) => {
            let s = v.voxel_size();
            (Some(RawSpec { dims: v.dims, voxel_type: v.data.voxel_type(), spacing: [s.x, s.y, s.z], ..spec }), None)
        }
        crate::VolumeFileFormat::Cube { forced_units } => (None, forced_units),
        _ => (None, None),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn extensions() {
        assert_eq!(volume_format(Path::new("a/3pqr.CCP4.gz")), Some(VolumeFormat::Mrc));
        assert_eq!(volume_format(Path::new("x.Map")), Some(VolumeFormat::Mrc));
        assert_eq!(volume_format(Path::new("x.dx.gz")), Some(VolumeFormat::Dx));
        assert_eq!(volume_format(Path::new("x.cub")), Some(VolumeFormat::Cube));
        assert_eq!(volume_format(Path::new("x.nhdr")), Some(VolumeFormat::Nrrd));
        assert_eq!(volume_format(Path::new("x.RAW")), Some(VolumeFormat::Raw));
        assert_eq!(volume_format(Path::new("x.obj")), None);
        assert_eq!(volume_format(Path::new("x.gz")), None);
        assert!(is_mesh_path(Path::new("a/B.OBJ")));
        assert!(!is_mesh_path(Path::new("a/b.mrc")));
        assert_eq!(volume_name(Path::new("d/3pqr.ccp4.gz")), "3pqr");
        assert_eq!(volume_name(Path::new("EMD-3001.map")), "EMD-3001");
    }

    #[test]
    fn permutation_roundtrip() {
        // File axes (fast to slow) = z, y, x with sizes 2, 3, 4 -> grid dims 4, 3, 2.
        let (nx, ny, nz) = (4usize, 3usize, 2usize);
        let src: Vec<u32> = (0..24).collect();
        let out = permute(&src, [nz, ny, nx], [2, 1, 0]);
        for x in 0..nx {
            for y in 0..ny {
                for z in 0..nz {
                    assert_eq!(out[x + nx * (y + ny * z)], src[z + nz * (y + ny * x)]);
                }
            }
        }
    }

    #[test]
    fn half_floats() {
        assert_eq!(f16_to_f32(0x3c00), 1.0);
        assert_eq!(f16_to_f32(0xc000), -2.0);
        assert_eq!(f16_to_f32(0x7bff), 65504.0);
        assert_eq!(f16_to_f32(0x0001), 2f32.powi(-24));
        assert!(f16_to_f32(0x7e00).is_nan());
        assert_eq!(f16_to_f32(0xfc00), f32::NEG_INFINITY);
    }

    #[test]
    fn voxel_count_limits() {
        assert!(matches!(checked_voxel_count([0, 1, 1], 4, 100), Err(LoadErrorKind::BadHeader(_))));
        assert!(matches!(checked_voxel_count([1 << 30, 1 << 30, 1 << 30], 4, u64::MAX), Err(LoadErrorKind::TooLarge(_))));
        assert!(matches!(checked_voxel_count([10, 10, 10], 4, 3999), Err(LoadErrorKind::TooLarge(_))));
        assert_eq!(checked_voxel_count([10, 10, 10], 4, 4000).unwrap(), 1000);
    }
}
