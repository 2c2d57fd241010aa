//! Gaussian molecular surfaces (the idea of VMD's QuickSurf: Krone et al., EuroVis short papers
//! 2012): each atom adds a Gaussian to a density grid, and the surface is the isosurface of that
//! grid at `level`, drawn by vrt's exact isosurface (with its shadows, AO, translucency and
//! clipping). Computed on the CPU with rayon (one z slice of the grid per task).
//!
//! density(x) = sum over atoms of exp(-|x - x_i|^2 / (2 sigma_i^2)), sigma_i = radius_scale *
//! the atom's van der Waals radius. An isolated atom's surface is the sphere of radius
//! sigma sqrt(2 ln(1 / level)); two equal atoms 2a apart meet in a neck of radius
//! sqrt(2 sigma^2 ln(2 / level) - a^2) in their mid-plane. Each Gaussian is cut off at
//! `CUTOFF_SIGMAS` sigma (where it is below 1.2e-4 of its peak).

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

    /// The radius of an isolated atom's surface for a Gaussian of width `sigma`.
    pub fn sphere_radius(&self, sigma: f32) -> f32 {
        sigma * (2.0 * (1.0 / self.level).ln()).max(0.0).sqrt()
    }
}

/// The density grid of the atoms of `m` that `sel` selects (and `keep` accepts), padded so the
/// surface closes inside it. `None` when no atom is selected.
pub fn gaussian_density(m: &Molecule, sel: &Selection, keep: impl Fn(&Atom) -> bool + Sync, p: &SurfaceParams) -> Result<Option<Volume>, String> {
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
    let voxels = dims.x as u64 * dims.y as u64 * dims.z as u64;
    if voxels > MAX_SURFACE_VOXELS {
        return Err(format!(
            "molecule {}: a surface at {} Å spacing needs a {}x{}x{} grid, more than {MAX_SURFACE_VOXELS} voxels; use a coarser spacing",
            m.name, p.spacing, dims.x, dims.y, dims.z
        ));
    }
    // Atoms sorted by z, so each slice looks at the atoms within reach of it only.
    let mut sorted = atoms;
    sorted.sort_unstable_by(|a, b| a.0.z.total_cmp(&b.0.z));
    let zs: Vec<f32> = sorted.iter().map(|a| a.0.z).collect();
    let (nx, ny) = (dims.x as usize, dims.y as usize);
    let mut data = vec![0.0f32; voxels as usize];
    data.par_chunks_mut(nx * ny).enumerate().for_each(|(k, slice)| {
        let z = lo.z + k as f32 * p.spacing;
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
                let a = (((c - rxy) - lo_w) / p.spacing).ceil().max(0.0) as usize;
                let b = ((((c + rxy) - lo_w) / p.spacing).floor().max(-1.0) + 1.0) as usize;
                (a.min(n), b.min(n))
            };
            let (y0, y1) = range(lo.y, c.y, ny);
            let (x0, x1) = range(lo.x, c.x, nx);
            for j in y0..y1 {
                let dy = lo.y + j as f32 * p.spacing - c.y;
                let row = &mut slice[j * nx..(j + 1) * nx];
                let d2yz = dy * dy + dz * dz;
                for (i, v) in row.iter_mut().enumerate().take(x1).skip(x0) {
                    let dx = lo.x + i as f32 * p.spacing - c.x;
                    *v += ((dx * dx + d2yz) * inv).exp();
                }
            }
        }
    });
    let v = Volume::new(
        format!("{} surface", m.name),
        dims.to_array(),
        VoxelData::F32(data),
        lo,
        Mat3::from_diagonal(Vec3::splat(p.spacing)),
        "Gaussian molecular surface density",
    );
    Ok(Some(v))
}
