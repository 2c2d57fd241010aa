//! Volumes: a regular grid of scalar samples placed in world space by an affine map.

use glam::{Mat3, Mat4, Vec3};

/// Storage type of the voxels as read from the file.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum VoxelType {
    U8,
    I8,
    U16,
    I16,
    F32,
}

impl VoxelType {
    pub fn size_bytes(self) -> usize {
        match self {
            VoxelType::U8 | VoxelType::I8 => 1,
            VoxelType::U16 | VoxelType::I16 => 2,
            VoxelType::F32 => 4,
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            VoxelType::U8 => "u8",
            VoxelType::I8 => "i8",
            VoxelType::U16 => "u16",
            VoxelType::I16 => "i16",
            VoxelType::F32 => "f32",
        }
    }
}

/// Voxel values, x fastest: `index = x + nx * (y + ny * z)`.
#[derive(Clone, Debug, PartialEq)]
pub enum VoxelData {
    U8(Vec<u8>),
    I8(Vec<i8>),
    U16(Vec<u16>),
    I16(Vec<i16>),
    F32(Vec<f32>),
}

impl VoxelData {
    pub fn voxel_type(&self) -> VoxelType {
        match self {
            VoxelData::U8(_) => VoxelType::U8,
            VoxelData::I8(_) => VoxelType::I8,
            VoxelData::U16(_) => VoxelType::U16,
            VoxelData::I16(_) => VoxelType::I16,
            VoxelData::F32(_) => VoxelType::F32,
        }
    }
    pub fn len(&self) -> usize {
        match self {
            VoxelData::U8(v) => v.len(),
            VoxelData::I8(v) => v.len(),
            VoxelData::U16(v) => v.len(),
            VoxelData::I16(v) => v.len(),
            VoxelData::F32(v) => v.len(),
        }
    }
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Value at a linear index, as f32.
    #[inline]
    pub fn get(&self, i: usize) -> f32 {
        match self {
            VoxelData::U8(v) => v[i] as f32,
            VoxelData::I8(v) => v[i] as f32,
            VoxelData::U16(v) => v[i] as f32,
            VoxelData::I16(v) => v[i] as f32,
            VoxelData::F32(v) => v[i],
        }
    }
    /// Calls `f` with every value as f32, in storage order.
    pub fn for_each(&self, mut f: impl FnMut(f32)) {
        match self {
            VoxelData::U8(v) => v.iter().for_each(|&x| f(x as f32)),
            VoxelData::I8(v) => v.iter().for_each(|&x| f(x as f32)),
            VoxelData::U16(v) => v.iter().for_each(|&x| f(x as f32)),
            VoxelData::I16(v) => v.iter().for_each(|&x| f(x as f32)),
            VoxelData::F32(v) => v.iter().for_each(|&x| f(x)),
        }
    }
}

/// Value statistics over the finite voxels.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct VolumeStats {
    pub min: f32,
    pub max: f32,
    pub mean: f64,
    pub rms: f64,
    /// Standard deviation about the mean.
    pub std: f64,
    pub nan_count: u64,
    pub inf_count: u64,
}

impl VolumeStats {
    pub fn compute(data: &VoxelData) -> Self {
        let (mut min, mut max) = (f32::INFINITY, f32::NEG_INFINITY);
        let (mut sum, mut sum2, mut n) = (0f64, 0f64, 0u64);
        let (mut nan_count, mut inf_count) = (0u64, 0u64);
        data.for_each(|x| {
            if x.is_nan() {
                nan_count += 1;
            } else if x.is_infinite() {
                inf_count += 1;
            } else {
                min = min.min(x);
                max = max.max(x);
                sum += x as f64;
                sum2 += (x as f64) * (x as f64);
                n += 1;
            }
        });
        if n == 0 {
            return Self { min: 0.0, max: 0.0, mean: 0.0, rms: 0.0, std: 0.0, nan_count, inf_count };
        }
        let mean = sum / n as f64;
        let rms = (sum2 / n as f64).sqrt();
        let var = (sum2 / n as f64 - mean * mean).max(0.0);
        Self { min, max, mean, rms, std: var.sqrt(), nan_count, inf_count }
    }
}

/// What a volume was read from, as a type: the readers set it, and code that must know (the
/// first picture's choice of representation, saving a scene file) matches on it instead of
/// parsing [`Volume::format`], which is a description for people.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum VolumeFileFormat {
    /// MRC 2014 or CCP4 map (one reader, [`crate::io::mrc`]).
    Mrc,
    /// OpenDX scalar grid.
    Dx,
    /// Gaussian cube file; `forced_units` is the length unit the load was told to use
    /// (`LoadOptions::cube_units`), `None` when the file's sign convention decided.
    Cube { forced_units: Option<crate::io::Units> },
    /// NRRD (attached or detached, any encoding).
    Nrrd,
    /// Headerless voxels read with this layout (byte order, header bytes, voxel type, dims,
    /// spacing: what reloading needs).
    Raw(crate::io::RawSpec),
    /// One level, channel and time point of an OME-Zarr image.
    Zarr(crate::io::zarr::ZarrSource),
    /// Made by vrt (the C60 test density, the synthetic generators).
    Synthetic,
    /// Voxels handed over in memory (e.g. a numpy array): no file behind them. The default of
    /// [`Volume::new`].
    #[default]
    InMemory,
}

impl VolumeFileFormat {
    /// The reader that loads this format, for formats read from files.
    pub fn reader(&self) -> Option<crate::io::VolumeFormat> {
        use crate::io::VolumeFormat as F;
        match self {
            VolumeFileFormat::Mrc => Some(F::Mrc),
            VolumeFileFormat::Dx => Some(F::Dx),
            VolumeFileFormat::Cube { .. } => Some(F::Cube),
            VolumeFileFormat::Nrrd => Some(F::Nrrd),
            VolumeFileFormat::Raw(_) => Some(F::Raw),
            VolumeFileFormat::Zarr(_) => Some(F::Zarr),
            VolumeFileFormat::Synthetic | VolumeFileFormat::InMemory => None,
        }
    }
}

/// A scalar volume on a regular (possibly skewed) grid.
///
/// World placement: the centre of voxel `(i, j, k)` lies at `origin + axes * (i, j, k)`.
/// Column `a` of `axes` is the world step between neighbouring voxels along grid axis `a`
/// (non-orthogonal for skewed crystallographic cells). The rendered box spans the index range
/// `[-0.5, n - 0.5]` on each axis, so texture coordinates are `(index + 0.5) / n`.
#[derive(Clone, Debug)]
pub struct Volume {
    pub name: String,
    pub dims: [u32; 3],
    pub data: VoxelData,
    pub origin: Vec3,
    pub axes: Mat3,
    pub stats: VolumeStats,
    /// Format description for people, e.g. "MRC mode 2 (f32), axes 1,2,3"; code matches on
    /// [`file_format`](Self::file_format) instead.
    pub format: String,
    /// What the voxels were read from (set by the readers; [`VolumeFileFormat::InMemory`] from
    /// [`Volume::new`], change it with [`with_file_format`](Self::with_file_format)).
    pub file_format: VolumeFileFormat,
    /// File it was read from, if any (scene files save this path).
    pub source: Option<std::path::PathBuf>,
    /// Placement given instead of the file header's (scene-file `origin` / `voxel_size`), already
    /// applied to `origin` and `axes`; kept so that saving the scene writes it again.
    pub placement_override: PlacementOverride,
    /// GPU precision asked for this volume (scene-file `precision`); `Auto` follows the
    /// renderer's default (`vrt render --precision`).
    pub precision: crate::precision::Precision,
    /// The filters that made this volume from the voxels of `source` (`crate::filters`), in
    /// order; saved as the scene file's `filters` key.
    pub filters: Vec<crate::filters::Filter>,
    /// The zone this volume was masked to (`crate::zone`), if any; saved as the scene file's
    /// `zone` key.
    pub zone: Option<crate::zone::Zone>,
    /// What the reader noticed but did not fail on (e.g. OME-Zarr chunks refilled from a
    /// coarser level); `scene_warnings` reports them.
    pub warnings: Vec<String>,
    /// Finer levels read on demand (an OME-Zarr pyramid streamed from its own levels: the voxels
    /// here are its coarsest level; `vrt_core::pyramid::LevelSource`); `None` for a volume whose
    /// voxels are all here.
    pub levels: Option<std::sync::Arc<dyn crate::pyramid::LevelSource>>,
}

/// A grid placement that replaces the file header's: the world position of voxel (0, 0, 0)'s
/// centre, and the voxel edge lengths along the grid axes (their directions are kept).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PlacementOverride {
    pub origin: Option<Vec3>,
    pub voxel_size: Option<Vec3>,
}

impl Volume {
    /// Builds a volume and computes its statistics. `data.len()` must equal the product of `dims`.
    pub fn new(name: impl Into<String>, dims: [u32; 3], data: VoxelData, origin: Vec3, axes: Mat3, format: impl Into<String>) -> Self {
        assert_eq!(data.len() as u64, dims.iter().map(|&d| d as u64).product::<u64>(), "voxel count does not match dims");
        let stats = VolumeStats::compute(&data);
        Self {
            name: name.into(),
            dims,
            data,
            origin,
            axes,
            stats,
            format: format.into(),
            file_format: VolumeFileFormat::default(),
            source: None,
            placement_override: PlacementOverride::default(),
            precision: Default::default(),
            filters: Vec::new(),
            zone: None,
            warnings: Vec::new(),
            levels: None,
        }
    }

    /// The volume with its [`file_format`](Self::file_format) set.
    pub fn with_file_format(mut self, file_format: VolumeFileFormat) -> Self {
        self.file_format = file_format;
        self
    }

    pub fn voxel_count(&self) -> u64 {
        self.dims.iter().map(|&d| d as u64).product()
    }

    #[inline]
    pub fn index(&self, x: u32, y: u32, z: u32) -> usize {
        (x as usize) + (self.dims[0] as usize) * ((y as usize) + (self.dims[1] as usize) * (z as usize))
    }

    #[inline]
    pub fn value(&self, x: u32, y: u32, z: u32) -> f32 {
        self.data.get(self.index(x, y, z))
    }

    /// Replaces the grid placement (origin and / or voxel size; the axis directions are kept) and
    /// records it in [`placement_override`](Self::placement_override). Errors on a non-finite
    /// origin or a voxel size that is not finite and positive.
    pub fn override_placement(&mut self, origin: Option<Vec3>, voxel_size: Option<Vec3>) -> Result<(), String> {
        if let Some(o) = origin {
            if !o.is_finite() {
                return Err(format!("origin {o} is not finite"));
            }
        }
        if let Some(s) = voxel_size {
            if !(s.is_finite() && s.min_element() > 0.0) {
                return Err(format!("voxel_size {s} must be finite and positive"));
            }
            let dir = |a: Vec3| if a.length() > 0.0 { a / a.length() } else { a };
            self.axes = Mat3::from_cols(dir(self.axes.x_axis) * s.x, dir(self.axes.y_axis) * s.y, dir(self.axes.z_axis) * s.z);
            self.placement_override.voxel_size = Some(s);
        }
        if let Some(o) = origin {
            self.origin = o;
            self.placement_override.origin = Some(o);
        }
        Ok(())
    }

    /// Length of one voxel step along each grid axis, in world units.
    pub fn voxel_size(&self) -> Vec3 {
        Vec3::new(self.axes.x_axis.length(), self.axes.y_axis.length(), self.axes.z_axis.length())
    }

    /// Affine map from the unit texture cube `[0,1]^3` to world (before any instance transform).
    pub fn unit_to_world(&self) -> Mat4 {
        let n = Vec3::new(self.dims[0] as f32, self.dims[1] as f32, self.dims[2] as f32);
        // unit u -> index i = u * n - 0.5 -> world = origin + axes * i
        let lin = self.axes * Mat3::from_diagonal(n);
        let trans = self.origin - self.axes * Vec3::splat(0.5);
        Mat4::from_cols(lin.x_axis.extend(0.0), lin.y_axis.extend(0.0), lin.z_axis.extend(0.0), trans.extend(1.0))
    }

    /// World position of the centre of voxel (i, j, k) (fractional indices allowed).
    pub fn index_to_world(&self, ijk: Vec3) -> Vec3 {
        self.origin + self.axes * ijk
    }

    /// The eight corners of the rendered box in world space.
    pub fn world_corners(&self) -> [Vec3; 8] {
        let m = self.unit_to_world();
        let mut c = [Vec3::ZERO; 8];
        for (i, c) in c.iter_mut().enumerate() {
            let u = Vec3::new((i & 1) as f32, ((i >> 1) & 1) as f32, ((i >> 2) & 1) as f32);
            *c = m.transform_point3(u);
        }
        c
    }

    /// Axis-aligned world bounds of the rendered box.
    pub fn world_bounds(&self) -> (Vec3, Vec3) {
        let c = self.world_corners();
        let mut lo = Vec3::splat(f32::INFINITY);
        let mut hi = Vec3::splat(f32::NEG_INFINITY);
        for p in c {
            lo = lo.min(p);
            hi = hi.max(p);
        }
        (lo, hi)
    }

    /// Whether the grid axes are orthogonal (within 1e-5 relative).
    pub fn is_orthogonal(&self) -> bool {
        let a = self.axes;
        let d = |u: Vec3, v: Vec3| (u.dot(v) / (u.length() * v.length()).max(1e-30)).abs();
        d(a.x_axis, a.y_axis) < 1e-5 && d(a.x_axis, a.z_axis) < 1e-5 && d(a.y_axis, a.z_axis) < 1e-5
    }
}
