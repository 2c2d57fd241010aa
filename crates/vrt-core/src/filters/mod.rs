//! Filters that make a new volume from one (issue 29): Gaussian smoothing, a 3x3x3 median,
//! binning, contrast inversion and normalisation, as microscopists use them to read a noisy map
//! or a tomogram (ChimeraX's `volume gaussian`, `volume median`, `volume bin`, `volume invert`).
//!
//! They run on the CPU with rayon, one output row of voxels per task, and always produce 32-bit
//! float voxels (a smoothed or normalised 8-bit map needs the fractions). The result keeps the
//! source file of the input ([`Volume::source`]), so a scene file can name the file and its
//! `filters` list. Measured on the 2-core development machine (no GPU) for a 256^3 volume: see
//! the `filters_256_timing` test in `tests/filters.rs`, which prints each filter's time.
//!
//! The text form (CLI `--filter`, scene-file `filters`, Python `filtered`) is one filter per
//! item, chained left to right: `gaussian:SIGMA` (sigma in voxels), `gaussian:SIGMA:world`
//! (sigma in world units, e.g. Å), `median`, `bin:F`, `invert`, `normalise` (or `normalize`).

mod convolve;
mod rank;
pub mod scene_key;

use glam::Vec3;

use crate::{Volume, VoxelData};

/// The unit a Gaussian's sigma is given in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SigmaUnit {
    /// Voxel steps along each grid axis (the same sigma on every axis).
    Voxels,
    /// World units (the volume's voxel size converts it per axis).
    World,
}

/// One filter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Filter {
    /// Separable Gaussian smoothing with standard deviation `sigma`; the kernel reaches
    /// `ceil(4 sigma)` voxels each side (its weights are normalised to sum to 1) and the grid's
    /// edge voxels are repeated past the border.
    Gaussian { sigma: f32, unit: SigmaUnit },
    /// The median of each voxel's 3x3x3 neighbourhood (edge voxels repeated past the border).
    Median3,
    /// The mean of each block of `f`^3 voxels, placed at the block's centre; voxels past the
    /// last whole block along an axis are left out.
    Bin(u32),
    /// `min + max - v`: the darkest voxel becomes the brightest (contrast inversion).
    Invert,
    /// `(v - mean) / std`: mean 0 and standard deviation 1 over the finite voxels.
    Normalise,
}

/// Why a filter cannot be applied.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum FilterError {
    #[error("gaussian: sigma must be a finite number > 0, got {0}")]
    BadSigma(f32),
    #[error("gaussian: sigma {sigma} world units is {voxels} voxels along axis {axis}, which is not a usable width (the voxel size there is {voxel_size})")]
    BadWorldSigma { sigma: f32, axis: usize, voxel_size: f32, voxels: f32 },
    #[error("bin: the factor must be at least 1, got {0}")]
    BadBin(u32),
    #[error("bin {factor}: the volume is {dims:?} voxels, smaller than one block along an axis")]
    BinTooLarge { factor: u32, dims: [u32; 3] },
    #[error("normalise: the volume has no spread (standard deviation {0}), so it cannot be scaled to 1")]
    NoSpread(f64),
    #[error("the volume has no voxels")]
    Empty,
    #[error("filter {text:?}: {msg}; filters are gaussian:SIGMA, gaussian:SIGMA:world, median, bin:F, invert, normalise")]
    Parse { text: String, msg: String },
}

impl Filter {
    /// Parses one filter's text form (see the module documentation).
    pub fn parse(text: &str) -> Result<Self, FilterError> {
        let t = text.trim().to_ascii_lowercase();
        let mut parts = t.split(':');
        let name = parts.next().unwrap_or_default();
        let args: Vec<&str> = parts.collect();
        let err = |msg: &str| FilterError::Parse { text: text.to_string(), msg: msg.to_string() };
        let no_args = |f: Filter| if args.is_empty() { Ok(f) } else { Err(err("takes no value")) };
        let f = match name {
            "gaussian" | "gauss" => {
                let s = args.first().ok_or_else(|| err("needs a sigma, as in gaussian:1.5"))?;
                let sigma: f32 = s.parse().map_err(|_| err("sigma is not a number"))?;
                let unit = match args.get(1).copied() {
                    None | Some("vox") | Some("voxels") => SigmaUnit::Voxels,
                    Some("world") | Some("units") => SigmaUnit::World,
                    Some(_) => return Err(err("the unit after the sigma is voxels or world")),
                };
                if args.len() > 2 {
                    return Err(err("too many values"));
                }
                Filter::Gaussian { sigma, unit }
            }
            "median" => no_args(Filter::Median3)?,
            "bin" => {
                let [f] = args[..] else { return Err(err("needs one factor, as in bin:2")) };
                Filter::Bin(f.parse().map_err(|_| err("the factor is not a whole number"))?)
            }
            "invert" => no_args(Filter::Invert)?,
            "normalise" | "normalize" => no_args(Filter::Normalise)?,
            _ => return Err(err("unknown filter")),
        };
        f.check()?;
        Ok(f)
    }

    /// Parses a comma-separated chain, e.g. `gaussian:1.5,invert`.
    pub fn parse_list(text: &str) -> Result<Vec<Self>, FilterError> {
        text.split(',').filter(|s| !s.trim().is_empty()).map(Filter::parse).collect()
    }

    /// Checks the parameters that do not depend on the volume.
    pub fn check(&self) -> Result<(), FilterError> {
        match *self {
            Filter::Gaussian { sigma, .. } if !(sigma.is_finite() && sigma > 0.0) => Err(FilterError::BadSigma(sigma)),
            Filter::Bin(0) => Err(FilterError::BadBin(0)),
            _ => Ok(()),
        }
    }

    /// The text form [`parse`](Self::parse) reads back.
    pub fn text(&self) -> String {
        match *self {
            Filter::Gaussian { sigma, unit: SigmaUnit::Voxels } => format!("gaussian:{sigma}"),
            Filter::Gaussian { sigma, unit: SigmaUnit::World } => format!("gaussian:{sigma}:world"),
            Filter::Median3 => "median".into(),
            Filter::Bin(f) => format!("bin:{f}"),
            Filter::Invert => "invert".into(),
            Filter::Normalise => "normalise".into(),
        }
    }

    /// Applies the filter to `v`, giving a new volume of f32 voxels.
    pub fn apply(&self, v: &Volume) -> Result<Volume, FilterError> {
        self.check()?;
        if v.data.is_empty() {
            return Err(FilterError::Empty);
        }
        let src = to_f32(&v.data);
        let (dims, data, origin, axes) = match *self {
            Filter::Gaussian { sigma, unit } => {
                let vs = v.voxel_size();
                let mut sig = [sigma; 3];
                if unit == SigmaUnit::World {
                    for a in 0..3 {
                        sig[a] = sigma / vs[a];
                        if !(sig[a].is_finite() && sig[a] > 0.0) {
                            return Err(FilterError::BadWorldSigma { sigma, axis: a, voxel_size: vs[a], voxels: sig[a] });
                        }
                    }
                }
                (v.dims, convolve::gaussian(&src, v.dims, sig), v.origin, v.axes)
            }
            Filter::Median3 => (v.dims, rank::median3(&src, v.dims), v.origin, v.axes),
            Filter::Bin(f) => {
                let dims = v.dims.map(|n| n / f);
                if dims.contains(&0) {
                    return Err(FilterError::BinTooLarge { factor: f, dims: v.dims });
                }
                let origin = v.index_to_world(Vec3::splat((f as f32 - 1.0) * 0.5));
                (dims, convolve::bin(&src, v.dims, f), origin, v.axes * f as f32)
            }
            Filter::Invert => {
                let (lo, hi) = (v.stats.min, v.stats.max);
                (v.dims, map_values(src, |x| lo + hi - x), v.origin, v.axes)
            }
            Filter::Normalise => {
                let (mean, std) = (v.stats.mean, v.stats.std);
                if !(std > 0.0 && std.is_finite()) {
                    return Err(FilterError::NoSpread(std));
                }
                (v.dims, map_values(src, |x| ((x as f64 - mean) / std) as f32), v.origin, v.axes)
            }
        };
        let mut out =
            Volume::new(format!("{} ({})", v.name, self.text()), dims, VoxelData::F32(data), origin, axes, format!("{} (filtered: {})", v.format, self.text()));
        out.file_format = v.file_format;
        out.source = v.source.clone();
        out.placement_override = v.placement_override;
        out.precision = v.precision;
        out.filters = v.filters.iter().copied().chain([*self]).collect();
        Ok(out)
    }
}

/// Applies `filters` in order (an empty list gives a copy).
pub fn apply_all(v: &Volume, filters: &[Filter]) -> Result<Volume, FilterError> {
    let mut cur = v.clone();
    for f in filters {
        cur = f.apply(&cur)?;
    }
    Ok(cur)
}

/// The voxels as f32, in storage order.
fn to_f32(d: &VoxelData) -> Vec<f32> {
    match d {
        VoxelData::F32(v) => v.clone(),
        _ => {
            let mut out = Vec::with_capacity(d.len());
            d.for_each(|x| out.push(x));
            out
        }
    }
}

fn map_values(mut v: Vec<f32>, f: impl Fn(f32) -> f32 + Sync) -> Vec<f32> {
    use rayon::prelude::*;
    v.par_iter_mut().for_each(|x| *x = f(*x));
    v
}
