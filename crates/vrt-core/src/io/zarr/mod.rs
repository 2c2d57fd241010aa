//! OME-Zarr multiscale images (OME-NGFF 0.4 on Zarr v2, 0.5 on Zarr v3) from a local directory
//! or an `http(s)://` URL ([`store`], [`http`]).
//!
//! [`read_pyramid`] reads the group's metadata (axes, levels, transforms, codecs) without
//! touching a chunk; [`load_zarr`] loads one level's 3D block at one channel and time point as
//! a [`Volume`]. Chunks are decoded by the `zarrs` crate (codecs: raw/bytes, gzip, zstd,
//! sharding with crc32c; blosc with the `blosc` cargo feature); a chunk file that is missing
//! reads as the array's fill value, as the Zarr spec says. A chunk that fails (does not decode;
//! over HTTP, answers 404 or stalls past [`ZarrOptions::http_timeout`]) is refilled from the
//! next coarser level and named in [`Volume::warnings`](crate::Volume::warnings)
//! (`holes.rs`); one of the coarsest level is an error naming it.
//!
//! Placement: the level's composed `coordinateTransformations` (dataset scale and translation,
//! then the multiscale's) give the world step per voxel and the centre of voxel 0; the space
//! axis that is fastest in the array is the volume's x. Space axes named x, y, z step along
//! those world axes whatever their order in the array; a 2D image is one voxel thick. Units are
//! kept as the file gives them (no conversion).
//!
//! Level: [`ZarrOptions::level`], or by default the finest level whose voxels fit in
//! [`ZarrOptions::level_budget`] (default [`DEFAULT_LEVEL_BUDGET`]) and in
//! [`LoadOptions::max_bytes`](crate::io::LoadOptions::max_bytes); the volume's `format` then
//! says which level was chosen and why.

// Everything that reads an image needs zarrs (and ureq for URLs): the `zarr` feature. Without
// it (the web build) only the options and the source record are here, and `off.rs` stands in:
// a load or `vrt info` says the build lacks OME-Zarr.
#[cfg(feature = "zarr")]
mod holes;
#[cfg(feature = "zarr")]
pub mod http;
#[cfg(feature = "zarr")]
pub mod levels;
#[cfg(feature = "zarr")]
pub mod ngff;
#[cfg(not(feature = "zarr"))]
mod off;
#[cfg(feature = "zarr")]
mod open;
#[cfg(feature = "zarr")]
pub mod read;
#[cfg(feature = "zarr")]
pub mod store;
mod url;

#[cfg(feature = "zarr")]
use std::fmt::Write;
use std::path::Path;
use std::time::Duration;

#[cfg(feature = "zarr")]
use glam::{Mat3, Vec3};
use serde::{Deserialize, Serialize};

#[cfg(feature = "zarr")]
pub use ngff::{Axis, AxisKind, Level, Multiscale};
#[cfg(not(feature = "zarr"))]
pub use off::{describe_pyramid, http, load_zarr, store};

#[cfg(feature = "zarr")]
use super::{human_bytes, LoadOptions};
use crate::{LoadError, LoadErrorKind};
#[cfg(feature = "zarr")]
use crate::{Volume, VolumeFileFormat};

/// Default [`ZarrOptions::level_budget`]: 4 GiB of voxels in memory.
pub const DEFAULT_LEVEL_BUDGET: u64 = 4 << 30;

/// A channel by index or by its `omero` label.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Channel {
    Index(u64),
    Label(String),
}

impl std::fmt::Display for Channel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Channel::Index(i) => write!(f, "{i}"),
            Channel::Label(l) => write!(f, "{l:?}"),
        }
    }
}

/// Which part of an OME-Zarr image to load (`--zarr-level`, scene-file `level`, ...).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ZarrOptions {
    /// Resolution level (0 = finest); `None`: the finest within the budget.
    pub level: Option<usize>,
    /// Channel (default the first).
    pub channel: Option<Channel>,
    /// Time point (default the first).
    pub time: Option<u64>,
    /// Voxel bytes in memory the default level may take (default [`DEFAULT_LEVEL_BUDGET`]).
    pub level_budget: Option<u64>,
    /// Connect and read timeout of an `http(s)://` image (default: the `VRT_HTTP_TIMEOUT`
    /// environment variable in seconds, else [`http::DEFAULT_HTTP_TIMEOUT`]).
    pub http_timeout: Option<Duration>,
    /// Stream from the file's own levels ([`levels::open_streamed`]: only the metadata and the
    /// coarsest level are read now, finer bricks on demand) when no [`ZarrOptions::level`] is
    /// asked for and the image has more than one level (`--bricks streamed`, a scene file's
    /// `storage = "streamed"`).
    pub stream: bool,
}

/// What an OME-Zarr volume was loaded from: enough to load the same block again.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ZarrSource {
    pub level: u32,
    pub levels: u32,
    pub channel: u32,
    pub time: u32,
    /// The level was chosen by the budget rule, not asked for.
    pub auto_level: bool,
}

fn err(path: &Path, kind: LoadErrorKind) -> LoadError {
    LoadError::new(path, kind)
}

#[cfg(feature = "zarr")]
/// Reads the multiscale metadata of the OME-Zarr group at `path` (a directory or an
/// `http(s)://` URL).
pub fn read_pyramid(path: &Path) -> Result<Multiscale, LoadError> {
    ngff::read_multiscale(path).map_err(|k| err(path, k))
}

#[cfg(feature = "zarr")]
/// [`read_pyramid`] with its store (HTTP timeout from `z`), for reading chunks after it.
pub fn open_pyramid(path: &Path, z: &ZarrOptions) -> Result<(store::ZarrStore, Multiscale), LoadError> {
    let s = store::open_store(path, z.http_timeout).map_err(|k| err(path, k))?;
    let ms = ngff::read_multiscale_in(&s, path).map_err(|k| err(path, k))?;
    Ok((s, ms))
}

#[cfg(feature = "zarr")]
/// Voxels of a level's 3D block (one channel, one time point).
fn block_voxels(ms: &Multiscale, l: &Level) -> u64 {
    ms.axes.iter().zip(&l.shape).filter(|(a, _)| a.kind == AxisKind::Space).map(|(_, &n)| n).product()
}

#[cfg(feature = "zarr")]
/// Bytes in memory of a level's block; `Unsupported` for a data type vrt cannot read.
fn block_bytes(root: &Path, ms: &Multiscale, l: &Level) -> Result<u64, LoadErrorKind> {
    let per = read::memory_bytes_per_voxel(&l.dtype).ok_or_else(|| {
        LoadErrorKind::Unsupported(format!(
            "{}: data type {:?} (vrt reads u8, i8, u16, i16, f32, and u32, i32, f64 as f32)",
            root.join(&l.path).display(),
            l.dtype
        ))
    })?;
    Ok(block_voxels(ms, l).saturating_mul(per))
}

#[cfg(feature = "zarr")]
/// The level to load and, when chosen by the budget, why.
pub fn choose_level(root: &Path, ms: &Multiscale, z: &ZarrOptions, max_bytes: u64) -> Result<(usize, Option<String>), LoadErrorKind> {
    let n = ms.levels.len();
    if let Some(l) = z.level {
        if l >= n {
            return Err(LoadErrorKind::Unsupported(format!("level {l} asked for, but the image has {n} levels (0 to {})", n - 1)));
        }
        return Ok((l, None));
    }
    let budget = z.level_budget.unwrap_or(DEFAULT_LEVEL_BUDGET).min(max_bytes);
    let mut sizes = Vec::with_capacity(n);
    for (i, l) in ms.levels.iter().enumerate() {
        let b = block_bytes(root, ms, l)?;
        if b <= budget {
            let why = (n > 1).then(|| {
                let fit = match i {
                    0 => format!("fits the {} load budget", human_bytes(budget)),
                    _ => format!("the finest within the {} load budget (level 0 needs {})", human_bytes(budget), human_bytes(sizes[0])),
                };
                format!("level {i} of {n} ({}): {fit}; choose one with --zarr-level N or a scene file's `level`", human_bytes(b))
            });
            return Ok((i, why));
        }
        sizes.push(b);
    }
    Err(LoadErrorKind::TooLarge(format!(
        "even the coarsest level ({}) needs {}, more than the load budget of {}",
        n - 1,
        human_bytes(sizes[n - 1]),
        human_bytes(budget)
    )))
}

#[cfg(feature = "zarr")]
/// The index of the asked-for position along the axis of `kind` (0 by default).
fn pick(ms: &Multiscale, l: &Level, kind: AxisKind, want: Option<u64>, label: Option<&str>, what: &str) -> Result<Option<(usize, u64)>, LoadErrorKind> {
    let Some(a) = ms.axes.iter().position(|x| x.kind == kind) else {
        return match (want, label) {
            (None | Some(0), None) => Ok(None),
            _ => Err(LoadErrorKind::Unsupported(format!("a {what} was asked for, but the image has no {what} axis"))),
        };
    };
    let n = l.shape[a];
    let i = match label {
        Some(lab) => ms.channel_labels.iter().position(|c| c == lab).ok_or_else(|| {
            LoadErrorKind::Unsupported(format!(
                "no channel labelled {lab:?} (labels: {})",
                ms.channel_labels.iter().map(|c| format!("{c:?}")).collect::<Vec<_>>().join(", ")
            ))
        })? as u64,
        None => want.unwrap_or(0),
    };
    if i >= n {
        return Err(LoadErrorKind::Unsupported(format!("{what} {i} asked for, but axis {:?} has {n} (0 to {})", ms.axes[a].name, n.saturating_sub(1))));
    }
    Ok(Some((a, i)))
}

#[cfg(feature = "zarr")]
/// Loads one level, channel and time point of the OME-Zarr image at `path`.
///
/// A chunk that fails (does not decode; over HTTP, is missing or stalls past the timeout) is
/// refilled from the next coarser level and named in the volume's `warnings`; where no coarser
/// level exists it is an error naming the chunk.
pub fn load_zarr(path: &Path, opts: &LoadOptions) -> Result<Volume, LoadError> {
    let (store, ms) = open_pyramid(path, &opts.zarr)?;
    if opts.zarr.stream && opts.zarr.level.is_none() && ms.levels.len() > 1 {
        return levels::open_in(path, store, ms, opts).map_err(|k| err(path, k));
    }
    load_from(path, &store, &ms, opts).map_err(|k| err(path, k))
}

#[cfg(feature = "zarr")]
fn load_from(root: &Path, store: &store::ZarrStore, ms: &Multiscale, opts: &LoadOptions) -> Result<Volume, LoadErrorKind> {
    let z = &opts.zarr;
    let (li, why) = choose_level(root, ms, z, opts.max_bytes)?;
    let l = &ms.levels[li];
    let (want_c, label) = match &z.channel {
        Some(Channel::Index(i)) => (Some(*i), None),
        Some(Channel::Label(s)) => (None, Some(s.as_str())),
        None => (None, None),
    };
    let chan = pick(ms, l, AxisKind::Channel, want_c, label, "channel")?;
    let time = pick(ms, l, AxisKind::Time, z.time, None, "time point")?;
    let mut fixed: Vec<Option<u64>> = vec![None; ms.axes.len()];
    for (a, ax) in ms.axes.iter().enumerate() {
        match ax.kind {
            AxisKind::Space => {}
            AxisKind::Other if l.shape[a] != 1 => {
                return Err(LoadErrorKind::Unsupported(format!("axis {:?} of custom type has {} entries (only size 1 is read)", ax.name, l.shape[a])));
            }
            _ => fixed[a] = Some(0),
        }
    }
    for (a, i) in chan.into_iter().chain(time) {
        fixed[a] = Some(i);
    }
    // Space axes, array order (slowest first); volume axis k is space[ns - 1 - k].
    let space: Vec<usize> = (0..ms.axes.len()).filter(|&a| fixed[a].is_none()).collect();
    let ns = space.len();
    let vol_axis = |k: usize| (k < ns).then(|| space[ns - 1 - k]);
    let dims64: [u64; 3] = std::array::from_fn(|k| vol_axis(k).map_or(1, |a| l.shape[a]));
    let bytes_per = block_bytes(root, ms, l)? / block_voxels(ms, l).max(1);
    let count = super::checked_voxel_count(dims64, bytes_per, opts.max_bytes)?;
    let dims = dims64.map(|d| d as u32);
    let array = read::open_level_in(store, root, l)?;
    if array.shape() != l.shape.as_slice() {
        return Err(LoadErrorKind::BadHeader(format!(
            "{}: zarrs reads shape {:?}, the metadata says {:?}",
            root.join(&l.path).display(),
            array.shape(),
            l.shape
        )));
    }
    let refill = read::Refill { store, ms, level: li };
    let (data, holes) = read::read_block_refilled(root, &refill, &array, &read::Selection { fixed }, count, &opts.progress)?;
    // World axis of each volume axis: by name where the space axes are named x, y, z.
    let names: Vec<String> = (0..ns).map(|k| ms.axes[vol_axis(k).unwrap()].name.to_ascii_lowercase()).collect();
    let by_name: Option<Vec<usize>> = names.iter().map(|n| ["x", "y", "z"].iter().position(|w| w == n)).collect();
    let distinct = |w: &Vec<usize>| (0..w.len()).all(|i| !w[..i].contains(&w[i]));
    let mut world: Vec<usize> = by_name.filter(distinct).unwrap_or_else(|| (0..ns).collect());
    if ns == 2 {
        world.push(3 - world[0] - world[1]);
    }
    let mut origin = Vec3::ZERO;
    let mut cols = [Vec3::ZERO; 3];
    let thin = (0..ns).map(|k| l.scale[vol_axis(k).unwrap()]).fold(f64::INFINITY, f64::min);
    for k in 0..3 {
        let (s, t) = match vol_axis(k) {
            Some(a) => (l.scale[a], l.translation[a]),
            None => (thin, 0.0),
        };
        cols[k][world[k]] = s as f32;
        origin[world[k]] = t as f32;
    }
    let unit = ms.axes.iter().find(|a| a.kind == AxisKind::Space).and_then(|a| a.unit.clone());
    let mut format =
        format!("OME-Zarr {} (Zarr v{}), level {li} of {} ({}, codecs {})", ms.version, ms.zarr_format, ms.levels.len(), l.dtype, l.codecs.join(", "));
    let c_idx = chan.map_or(0, |(_, i)| i);
    let t_idx = time.map_or(0, |(_, i)| i);
    if let Some((a, i)) = chan {
        let label = ms.channel_labels.get(i as usize).map(|s| format!(" {s:?}")).unwrap_or_default();
        let _ = write!(format, ", channel {i}{label} of {}", l.shape[a]);
    }
    if let Some((a, i)) = time {
        let _ = write!(format, ", time point {i} of {}", l.shape[a]);
    }
    if let Some(u) = &unit {
        let _ = write!(format, ", unit {u}");
    }
    if let Some(w) = &why {
        let _ = write!(format, "; {w}");
    }
    if !holes.is_empty() {
        let _ = write!(format, "; {} failed chunk{} refilled from coarser levels", holes.len(), if holes.len() == 1 { "" } else { "s" });
    }
    let source = ZarrSource { level: li as u32, levels: ms.levels.len() as u32, channel: c_idx as u32, time: t_idx as u32, auto_level: why.is_some() };
    let mut v = super::finish(root, dims, data, origin, Mat3::from_cols(cols[0], cols[1], cols[2]), format, VolumeFileFormat::Zarr(source))?;
    let name = v.name.strip_suffix(".ome").map(str::to_string);
    if let Some(n) = name {
        v.name = n;
    }
    v.warnings.extend(holes.iter().map(|h| h.to_string()));
    Ok(v)
}

#[cfg(feature = "zarr")]
/// `vrt info`'s text for an OME-Zarr image: its axes, channels, time points and every level.
pub fn describe_pyramid(path: &Path, opts: &LoadOptions) -> Result<String, LoadError> {
    let (_, ms) = open_pyramid(path, &opts.zarr)?;
    let mut s = String::new();
    let w = &mut s;
    let _ = writeln!(w, "file:        {}", path.display());
    let _ = writeln!(
        w,
        "format:      OME-Zarr {} (Zarr v{}){}",
        ms.version,
        ms.zarr_format,
        ms.name.as_ref().map(|n| format!(", image {n:?}")).unwrap_or_default()
    );
    let axes: Vec<String> = ms
        .axes
        .iter()
        .map(|a| format!("{} ({}{})", a.name, format!("{:?}", a.kind).to_lowercase(), a.unit.as_ref().map(|u| format!(", {u}")).unwrap_or_default()))
        .collect();
    let _ = writeln!(w, "axes:        {}", axes.join(", "));
    let l0 = &ms.levels[0];
    for (kind, what) in [(AxisKind::Channel, "channels:   "), (AxisKind::Time, "time points:")] {
        if let Some(a) = ms.axes.iter().position(|x| x.kind == kind) {
            let labels =
                if kind == AxisKind::Channel && !ms.channel_labels.is_empty() { format!(" ({})", ms.channel_labels.join(", ")) } else { String::new() };
            let _ = writeln!(w, "{what} {}{labels}", l0.shape[a]);
        }
    }
    let space: Vec<usize> = (0..ms.axes.len()).filter(|&a| ms.axes[a].kind == AxisKind::Space).collect();
    let join = |xs: Vec<String>| xs.join(" x ");
    let names: Vec<&str> = space.iter().map(|&a| ms.axes[a].name.as_str()).collect();
    let _ = writeln!(w, "levels:      {} (voxel and origin along {})", ms.levels.len(), names.join(", "));
    for (i, l) in ms.levels.iter().enumerate() {
        let bytes = block_bytes(path, &ms, l).map(human_bytes).unwrap_or_else(|_| "unsupported type".into());
        let origin = space.iter().map(|&a| l.translation[a].to_string()).collect::<Vec<_>>().join(", ");
        let _ = writeln!(
            w,
            "  level {i} (\"{}\"): shape {}, {}, chunks {}, voxel {}, origin ({origin}), codecs {}, {} a block",
            l.path,
            join(l.shape.iter().map(u64::to_string).collect()),
            l.dtype,
            join(l.chunks.iter().map(u64::to_string).collect()),
            join(space.iter().map(|&a| l.scale[a].to_string()).collect()),
            l.codecs.join(", "),
            bytes
        );
    }
    let _ = match choose_level(path, &ms, &opts.zarr, opts.max_bytes) {
        Ok((li, why)) => write!(w, "loads:       level {li}{}", why.map(|y| format!(" ({y})")).unwrap_or_default()),
        Err(e) => write!(w, "loads:       nothing by default: {e}"),
    };
    let _ = write!(w, "\nstreams:     {}", levels::describe_streaming(&ms));
    Ok(s)
}
