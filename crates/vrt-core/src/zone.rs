//! Zone: show a map only within a distance of selected atoms (ChimeraX `volume zone`; issues 26
//! item 4 and 29 item 3).
//!
//! The zone is applied to the voxels: a new volume in which every voxel whose centre lies farther
//! than `distance` (world units, Å for molecules) from all selected atoms is set to the map's
//! minimum, so DVR, isosurfaces, planes and every other representation show the map only near the
//! atoms. An isosurface that runs out of the zone is closed off where the kept voxels end (within
//! one voxel of the zone's edge) rather than cut open as ChimeraX's surface zone does.
//!
//! Cost: per selected atom, the voxels of its bounding box of radius `distance`, O(atoms x
//! (distance / voxel)^3).

use glam::{Mat4, Vec3};
use serde::{Deserialize, Serialize};

use crate::molecule::{Molecule, Selection};
use crate::{Scene, Volume, VoxelData};

/// A zone: the atoms of `selection` in the `molecule`-th molecule and the distance around them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Zone {
    /// Index of the molecule (the scene's molecules, a scene file's `[[molecules]]` entries,
    /// 0-based) whose atoms define the zone.
    #[serde(default)]
    pub molecule: usize,
    /// Which of its atoms (the molecule selection language, e.g. "chain A", "ligand").
    #[serde(default = "all_atoms")]
    pub selection: String,
    /// World distance from the atoms' centres (Å for molecules).
    pub distance: f32,
}

fn all_atoms() -> String {
    "all".into()
}

/// Why a zone cannot be applied.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ZoneError {
    #[error("zone: distance must be a finite number > 0, got {0}")]
    BadDistance(f32),
    #[error("zone: molecule {molecule} does not exist (the scene has {count} molecules)")]
    NoMolecule { molecule: usize, count: usize },
    #[error("zone: volume {volume} does not exist (the scene has {count} volumes)")]
    NoVolume { volume: usize, count: usize },
    #[error("zone: {0}")]
    Selection(String),
    #[error("zone: selection {selection:?} matches no atom of molecule {molecule} ({name})")]
    NoAtoms { selection: String, molecule: usize, name: String },
    #[error("zone: the volume's placement or transform cannot be inverted")]
    Singular,
}

impl Zone {
    /// A zone of `distance` around the atoms of `selection` in molecule 0.
    pub fn new(selection: impl Into<String>, distance: f32) -> Self {
        Self { molecule: 0, selection: selection.into(), distance }
    }

    /// Parses the CLI form `DISTANCE` or `DISTANCE:SELECTION` (e.g. `3:chain A`), molecule 0.
    pub fn parse(text: &str) -> Result<Self, ZoneError> {
        let (d, sel) = text.split_once(':').unwrap_or((text, "all"));
        let distance: f32 = d.trim().parse().map_err(|_| ZoneError::BadDistance(f32::NAN))?;
        let z = Self::new(sel.trim(), distance);
        z.check()?;
        Ok(z)
    }

    pub fn check(&self) -> Result<(), ZoneError> {
        if !(self.distance.is_finite() && self.distance > 0.0) {
            return Err(ZoneError::BadDistance(self.distance));
        }
        Selection::parse(&self.selection).map_err(|e| ZoneError::Selection(e.to_string()))?;
        Ok(())
    }

    /// World positions of the selected atoms of `mol` placed by `to_world`.
    pub fn points(&self, mol: &Molecule, to_world: Mat4) -> Result<Vec<Vec3>, ZoneError> {
        let sel = Selection::parse(&self.selection).map_err(|e| ZoneError::Selection(e.to_string()))?;
        Ok(mol.atoms.iter().filter(|a| sel.matches(a)).map(|a| to_world.transform_point3(a.position)).collect())
    }
}

/// `vol` (placed in the world by `to_world`) with every voxel farther than `distance` from all
/// `points` (world) set to its minimum; the voxel type is kept.
pub fn mask_volume(vol: &Volume, to_world: Mat4, points: &[Vec3], distance: f32) -> Result<Volume, ZoneError> {
    if !(distance.is_finite() && distance > 0.0) {
        return Err(ZoneError::BadDistance(distance));
    }
    // voxel index -> world, and back.
    let ijk_to_world =
        to_world * Mat4::from_cols(vol.axes.x_axis.extend(0.0), vol.axes.y_axis.extend(0.0), vol.axes.z_axis.extend(0.0), vol.origin.extend(1.0));
    if ijk_to_world.determinant().abs() < f32::MIN_POSITIVE || !ijk_to_world.is_finite() {
        return Err(ZoneError::Singular);
    }
    let world_to_ijk = ijk_to_world.inverse();
    // A world ball of radius `distance` spans at most distance * |row a| index steps along axis a.
    let rows = world_to_ijk.transpose();
    let reach = Vec3::new(rows.x_axis.truncate().length(), rows.y_axis.truncate().length(), rows.z_axis.truncate().length()) * distance;
    let dims = vol.dims;
    let mut keep = vec![false; vol.data.len()];
    let d2 = distance * distance;
    for &p in points {
        let c = world_to_ijk.transform_point3(p);
        let lo = (c - reach).ceil().max(Vec3::ZERO);
        let hi = (c + reach).floor().min(Vec3::new(dims[0] as f32 - 1.0, dims[1] as f32 - 1.0, dims[2] as f32 - 1.0));
        if lo.cmpgt(hi).any() {
            continue;
        }
        for z in lo.z as u32..=hi.z as u32 {
            for y in lo.y as u32..=hi.y as u32 {
                for x in lo.x as u32..=hi.x as u32 {
                    let w = ijk_to_world.transform_point3(Vec3::new(x as f32, y as f32, z as f32));
                    if w.distance_squared(p) <= d2 {
                        keep[vol.index(x, y, z)] = true;
                    }
                }
            }
        }
    }
    let mut data = vol.data.clone();
    set_outside(&mut data, &keep, vol.stats.min);
    // The name is kept (scene files find builtins by it); the format says it is zoned.
    let mut out = Volume::new(vol.name.clone(), vol.dims, data, vol.origin, vol.axes, format!("{} (zone {distance})", vol.format));
    out.file_format = vol.file_format;
    out.source = vol.source.clone();
    out.placement_override = vol.placement_override;
    out.precision = vol.precision;
    out.filters = vol.filters.clone();
    Ok(out)
}

/// Sets every voxel not in `keep` to `min` (the data's own minimum, exact in its type).
fn set_outside(data: &mut VoxelData, keep: &[bool], min: f32) {
    fn fill<T: Copy>(v: &mut [T], keep: &[bool], x: T) {
        for (d, &k) in v.iter_mut().zip(keep) {
            if !k {
                *d = x;
            }
        }
    }
    match data {
        VoxelData::U8(v) => fill(v, keep, min as u8),
        VoxelData::I8(v) => fill(v, keep, min as i8),
        VoxelData::U16(v) => fill(v, keep, min as u16),
        VoxelData::I16(v) => fill(v, keep, min as i16),
        VoxelData::F32(v) => fill(v, keep, min),
    }
}

/// Applies `zone` to volume `volume` of `scene` in place: its atoms are those of the scene's
/// molecule `zone.molecule` placed by that molecule's first instance (the identity if it has
/// none), the volume placed by its first instance's transform.
pub fn apply(scene: &mut Scene, volume: usize, zone: &Zone) -> Result<(), ZoneError> {
    zone.check()?;
    let count = scene.molecules.len();
    let mol = scene.molecules.get(zone.molecule).ok_or(ZoneError::NoMolecule { molecule: zone.molecule, count })?;
    let mol_to_world = scene.molecule_instances.iter().find(|m| m.molecule == zone.molecule).map_or(Mat4::IDENTITY, |m| m.transform);
    let points = zone.points(mol, mol_to_world)?;
    if points.is_empty() {
        return Err(ZoneError::NoAtoms { selection: zone.selection.clone(), molecule: zone.molecule, name: mol.name.clone() });
    }
    let count = scene.volumes.len();
    let vol = scene.volumes.get(volume).ok_or(ZoneError::NoVolume { volume, count })?;
    let to_world = scene.volume_instances.iter().find(|v| v.volume == volume).map_or(Mat4::IDENTITY, |v| v.transform);
    let mut out = mask_volume(vol, to_world, &points, zone.distance)?;
    out.zone = Some(zone.clone());
    scene.volumes[volume] = out;
    Ok(())
}
