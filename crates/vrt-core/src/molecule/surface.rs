//! Gaussian molecular surfaces (the idea of VMD's QuickSurf: Krone et al., EuroVis short papers
//! 2012): each atom adds a Gaussian to a density grid, and the surface is the isosurface of that
//! grid at `level`, drawn by vrt's exact isosurface (with its shadows, AO, translucency and
//! clipping). Computed on the CPU with rayon (one z slice of the grid per task), or by a
//! [`DensityProvider`] (the GPU pass `vrt_gpu::GpuDensity`) into the same grid.
//!
//! density(x) = sum over atoms of g_i(x) - t, g_i(x) = exp(-|x - x_i|^2 / (2 sigma_i^2)),
//! sigma_i = radius_scale * the atom's van der Waals radius, summed where |x - x_i| is within
//! `CUTOFF_SIGMAS` sigma_i, and t = g at the cutoff (1.2e-4, [`cutoff_tail`]) so that every
//! contribution ends continuously. An isolated atom's surface is the sphere of radius
//! sigma sqrt(2 ln(1 / (level + t))); two equal atoms 2a apart meet in a neck of radius
//! sqrt(2 sigma^2 ln(2 / (level + 2t)) - a^2) in their mid-plane.

use glam::{Mat3, Vec3};
use rayon::prelude::*;

use super::{Atom, Molecule, Selection};
use crate::{Volume, VoxelData};

/// Gaussians are summed out to this many sigma from their atom.
pub const CUTOFF_SIGMAS: f32 = 4.25;

/// Largest grid a surface may take (voxels): 512^3.
pub const MAX_SURFACE_VOXELS: u64 = 1 << 27;

/// Settings of a Gaussian surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceParams {
    /// Grid spacing in Å.
    pub spacing: f32,
    /// Gaussian width as a multiple of the van der Waals radius.
    pub radius_scale: f32,
    /// Isosurface level of the density (0 < level < 1 for an isolated atom to show).
    pub level: f32,
    /// Colour the surface by a volume of the scene (an electrostatic potential from a DX file,
    /// a local-resolution map) sampled at each surface point, through a colour map and range:
    /// the volumes' colour-by-volume ([`crate::ColorByVolume`]).
    pub color_by: Option<crate::ColorByVolume>,
}

impl Default for SurfaceParams {
    fn default() -> Self {
        // An isolated carbon (1.7 Å) becomes a sphere of 0.7 * 1.7 * 1.177 = 1.4 Å; neighbours
        // 1.5 Å apart merge into one smooth body. The grid's trilinear interpolation puts that
        // sphere's crossing within 0.63% of its radius at 0.25 Å spacing, 2.7% at 0.5 Å and 15%
        // at 1 Å (tests/surface.rs), so 0.5 Å.
        SurfaceParams { spacing: 0.5, radius_scale: 0.7, level: 0.5, color_by: None }
    }
}

impl SurfaceParams {
    pub fn validate(&self) -> Result<(), String> {
        let ok = |x: f32| x.is_finite() && x > 0.0;
        if !ok(self.spacing) || !ok(self.radius_scale) || !ok(self.level) {
            return Err(format!("surface spacing {}, radius_scale {} and level {} must be finite and > 0", self.spacing, self.radius_scale, self.level));
        }
        Ok(())
    }

    /// The radius of an isolated atom's surface for a Gaussian of width `sigma` (its value at
    /// the cutoff subtracted, see [`cutoff_tail`]: 1.7e-4 of the radius at level 0.5).
    pub fn sphere_radius(&self, sigma: f32) -> f32 {
        sigma * (2.0 * (1.0 / (self.level + cutoff_tail())).ln()).max(0.0).sqrt()
    }
}

/// The value of a Gaussian at the cutoff (relative to its peak): subtracted from every
/// contribution, so each one falls continuously to 0 at `CUTOFF_SIGMAS` and the density has no
/// steps. Without it, a voxel lying within float rounding of an atom's cutoff sphere is counted
/// or not depending on the order of operations (the CPU's ranges versus a GPU's distance test),
/// a step of 1.2e-4 between two correct grids; with it, the two agree to rounding.
pub fn cutoff_tail() -> f32 {
    (-0.5 * CUTOFF_SIGMAS * CUTOFF_SIGMAS).exp()
}

/// What a density grid is computed from: the selected atoms (centre, sigma), the grid's corner,
/// size and spacing. [`density_grid`] makes it; a [`DensityProvider`] fills it (the CPU's
/// [`CpuDensity`], or a GPU pass: `vrt_gpu::GpuDensity`); [`DensityGrid::into_volume`] makes the
/// volume the surface is drawn from.
#[derive(Clone, Debug)]
pub struct DensityGrid {
    /// Name of the molecule (for the volume and for errors).
    pub name: String,
    /// The atoms: centre and Gaussian width sigma (Å).
    pub atoms: Vec<(Vec3, f32)>,
    /// World position of voxel (0, 0, 0).
    pub lo: Vec3,
    pub dims: glam::UVec3,
    pub spacing: f32,
    /// The largest cutoff distance of any atom (`CUTOFF_SIGMAS` * largest sigma).
    pub reach: f32,
}

impl DensityGrid {
    pub fn voxels(&self) -> u64 {
        self.dims.x as u64 * self.dims.y as u64 * self.dims.z as u64
    }

    /// The grid's volume from its values (x fastest, then y, then z).
    pub fn into_volume(self, data: Vec<f32>) -> Volume {
        Volume::new(
            format!("{} surface", self.name),
            self.dims.to_array(),
            VoxelData::F32(data),
            self.lo,
            Mat3::from_diagonal(Vec3::splat(self.spacing)),
            "Gaussian molecular surface density",
        )
    }

    /// The density on the CPU with rayon (one z slice per task): the reference every other
    /// provider is tested against.
    pub fn fill_cpu(&self) -> Vec<f32> {
        let (lo, reach, spacing) = (self.lo, self.reach, self.spacing);
        let (tail, min_exponent) = (cutoff_tail(), -0.5 * CUTOFF_SIGMAS * CUTOFF_SIGMAS);
        // Atoms sorted by z, so each slice looks at the atoms within reach of it only.
        let mut sorted = self.atoms.clone();
        sorted.sort_unstable_by(|a, b| a.0.z.total_cmp(&b.0.z));
        let zs: Vec<f32> = sorted.iter().map(|a| a.0.z).collect();
        let (nx, ny) = (self.dims.x as usize, self.dims.y as usize);
        let mut data = vec![0.0f32; self.voxels() as usize];
        data.par_chunks_mut(nx * ny).enumerate().for_each(|(k, slice)| {
            let z = lo.z + k as f32 * spacing;
            let first = zs.partition_point(|&az| az < z - reach);
            let last = zs.partition_point(|&az| az <= z + reach);
            for &(c, sigma) in &sorted[first..last] {
                let r = sigma * CUTOFF_SIGMAS;
                let dz = z - c.z;
                if dz.abs() > r {
                    continue;
                }
                let inv = -0.5 / (sigma * sigma);
                let rxy2 = r * r - dz * dz;
                let rxy = rxy2.sqrt();
                let range = |lo_w: f32, c: f32, n: usize| {
                    let a = (((c - rxy) - lo_w) / spacing).ceil().max(0.0) as usize;
                    let b = ((((c + rxy) - lo_w) / spacing).floor().max(-1.0) + 1.0) as usize;
                    (a.min(n), b.min(n))
                };
                let (y0, y1) = range(lo.y, c.y, ny);
                let (x0, x1) = range(lo.x, c.x, nx);
                for j in y0..y1 {
                    let dy = lo.y + j as f32 * spacing - c.y;
                    let row = &mut slice[j * nx..(j + 1) * nx];
                    let d2yz = dy * dy + dz * dz;
                    for (i, v) in row.iter_mut().enumerate().take(x1).skip(x0) {
                        let dx = lo.x + i as f32 * spacing - c.x;
                        // The ranges bound a box around the cutoff sphere; its corners are out.
                        let e = (dx * dx + d2yz) * inv;
                        if e >= min_exponent {
                            *v += e.exp() - tail;
                        }
                    }
                }
            }
        });
        data
    }
}

/// Who computes a density grid's values (x fastest, then y, then z): the CPU ([`CpuDensity`])
/// or a GPU pass (`vrt_gpu::GpuDensity`). Derived geometry takes one (see
/// `derived::DerivedGeometry::density`).
pub trait DensityProvider: Send + Sync {
    /// The grid's values, `grid.voxels()` of them.
    fn fill(&self, grid: &DensityGrid) -> Result<Vec<f32>, String>;
    /// Where it runs, for logs ("CPU", "GPU").
    fn name(&self) -> &'static str;
}

/// The CPU density (rayon): [`DensityGrid::fill_cpu`].
#[derive(Clone, Copy, Debug, Default)]
pub struct CpuDensity;

impl DensityProvider for CpuDensity {
    fn fill(&self, grid: &DensityGrid) -> Result<Vec<f32>, String> {
        Ok(grid.fill_cpu())
    }
    fn name(&self) -> &'static str {
        "CPU"
    }
}

/// The grid of the atoms of `m` that `sel` selects (and `keep` accepts), padded so the surface
/// closes inside it, checked against [`MAX_SURFACE_VOXELS`]. `None` when no atom is selected.
pub fn density_grid(m: &Molecule, sel: &Selection, keep: impl Fn(&Atom) -> bool, p: &SurfaceParams) -> Result<Option<DensityGrid>, String> {
    p.validate()?;
    let mask = sel.mask(m);
    let atoms: Vec<(Vec3, f32)> = m
        .atoms
        .iter()
        .zip(&mask)
        .filter(|(a, &s)| s && a.position.is_finite() && keep(a))
        .map(|(a, _)| (a.position, p.radius_scale * a.element.vdw_radius()))
        .collect();
    if atoms.is_empty() {
        return Ok(None);
    }
    let reach = atoms.iter().fold(0.0f32, |r, a| r.max(a.1)) * CUTOFF_SIGMAS;
    let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
    for (c, _) in &atoms {
        lo = lo.min(*c);
        hi = hi.max(*c);
    }
    // One voxel beyond the reach of every Gaussian, so the grid's border is below any level.
    let (lo, hi) = (lo - reach - p.spacing, hi + reach + p.spacing);
    let dims = ((hi - lo) / p.spacing).ceil().as_uvec3() + 1;
    let grid = DensityGrid { name: m.name.clone(), atoms, lo, dims, spacing: p.spacing, reach };
    if grid.voxels() > MAX_SURFACE_VOXELS {
        return Err(format!(
            "molecule {}: a surface at {} Å spacing needs a {}x{}x{} grid, more than {MAX_SURFACE_VOXELS} voxels; use a coarser spacing",
            m.name, p.spacing, dims.x, dims.y, dims.z
        ));
    }
    Ok(Some(grid))
}

/// The density grid of the atoms of `m` that `sel` selects (and `keep` accepts), computed on the
/// CPU. `None` when no atom is selected.
pub fn gaussian_density(m: &Molecule, sel: &Selection, keep: impl Fn(&Atom) -> bool, p: &SurfaceParams) -> Result<Option<Volume>, String> {
    gaussian_density_with(m, sel, keep, p, &CpuDensity)
}

/// [`gaussian_density`] with the values computed by `provider`.
pub fn gaussian_density_with(
    m: &Molecule,
    sel: &Selection,
    keep: impl Fn(&Atom) -> bool,
    p: &SurfaceParams,
    provider: &dyn DensityProvider,
) -> Result<Option<Volume>, String> {
    let Some(grid) = density_grid(m, sel, keep, p)? else { return Ok(None) };
    let data = provider.fill(&grid)?;
    if data.len() as u64 != grid.voxels() {
        return Err(format!("molecule {}: the {} density gave {} values for {} voxels", m.name, provider.name(), data.len(), grid.voxels()));
    }
    Ok(Some(grid.into_volume(data)))
}
