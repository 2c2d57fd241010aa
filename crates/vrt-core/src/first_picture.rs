//! The first picture of a freshly loaded volume: one rule, used by `vrt render`, the viewer and
//! the library, that picks what to show so that the structure is visible at once.
//!
//! - Cryo-EM and crystallographic maps (MRC / CCP4 files): an isosurface at the level that
//!   encloses 1% of the grid points (as ChimeraX opens a map), no DVR.
//! - CT / MRI scans (NRRD or raw files, or integer data in any other format): a grey DVR ramp
//!   between robust percentiles (the 50th, transparent, to the 99.5th, opaque grey-white).
//! - Signed fields (DX potentials, cube orbitals: at least 1% of the points below zero and 1%
//!   above): the diverging preset at +-level, level = the 99th percentile of |value|.
//! - Other non-negative fields (an ELF or density in a cube or DX file): the 1% isosurface.
//!
//! A scene file or a `vrt render` flag overrides it.

use crate::{TransferFunction, Volume, VolumeDisplay, VolumeFileFormat, VoxelType};

/// Which kind of data the rule took the volume for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VolumeKind {
    /// Cryo-EM / crystallographic map, or another non-negative field: the 1% isosurface.
    DensityMap,
    /// CT / MRI / integer scan: a grey DVR ramp.
    Scan,
    /// Signed field: the diverging preset.
    Signed,
}

/// What to show for a volume: its transfer function and display (isosurfaces, DVR on or off).
#[derive(Clone, Debug)]
pub struct AutoRepresentation {
    pub kind: VolumeKind,
    pub transfer: TransferFunction,
    pub display: VolumeDisplay,
    /// One line saying what was chosen and why (for logs and the viewer's status bar).
    pub reason: String,
    /// For an isosurface: the world bounds (in the volume's own frame, before any instance
    /// transform) of the voxels above the level, to frame the first view on the structure
    /// rather than the whole box (`Scene::fit_camera_to`).
    pub focus: Option<(glam::Vec3, glam::Vec3)>,
}

/// Fraction of the grid points the first isosurface of a map encloses (ChimeraX: 1%).
pub const ENCLOSED_FRACTION: f64 = 0.01;

/// Quantiles of the finite values of a volume, from a strided sample of at most 2^21 of them
/// (exact for smaller volumes).
pub struct Quantiles {
    sorted: Vec<f32>,
}

impl Quantiles {
    pub fn new(v: &Volume) -> Self {
        let n = v.data.len();
        let stride = n.div_ceil(1 << 21).max(1);
        let mut sorted: Vec<f32> = (0..n).step_by(stride).map(|i| v.data.get(i)).filter(|x| x.is_finite()).collect();
        sorted.sort_unstable_by(f32::total_cmp);
        Self { sorted }
    }

    /// The value below which a fraction `q` of the points lie (nearest rank); 0 for no values.
    pub fn at(&self, q: f64) -> f32 {
        if self.sorted.is_empty() {
            return 0.0;
        }
        let i = ((self.sorted.len() - 1) as f64 * q.clamp(0.0, 1.0)).round() as usize;
        self.sorted[i]
    }

    /// Quantiles of |value|.
    pub fn of_magnitude(&self) -> Self {
        let mut sorted: Vec<f32> = self.sorted.iter().map(|x| x.abs()).collect();
        sorted.sort_unstable_by(f32::total_cmp);
        Self { sorted }
    }
}

/// The isosurface level that encloses `fraction` of the grid points of a volume: the
/// (1 - fraction) quantile, moved below the maximum when that many points share the maximum
/// (a binary mask), so that the surface exists.
pub fn enclosing_level(v: &Volume, q: &Quantiles, fraction: f64) -> f32 {
    let level = q.at(1.0 - fraction);
    let (lo, hi) = (v.stats.min, v.stats.max);
    if level >= hi {
        0.5 * (lo + hi)
    } else {
        level
    }
}

/// The automatic representation of a volume (the module's rule).
pub fn auto_representation(v: &Volume) -> AutoRepresentation {
    let q = Quantiles::new(v);
    let s = &v.stats;
    let fmt = v.format.as_str();
    let is_map = matches!(v.file_format, VolumeFileFormat::Mrc);
    let integer = v.data.voxel_type() != VoxelType::F32;
    let is_scan = !is_map && (matches!(v.file_format, VolumeFileFormat::Nrrd | VolumeFileFormat::Raw(_)) || integer);
    let signed = !is_map && !is_scan && q.at(0.01) < 0.0 && q.at(0.99) > 0.0;
    if is_scan {
        let (mut lo, mut hi) = (q.at(0.5), q.at(0.995));
        if hi <= lo {
            // Most points share one value (a mask or a mostly empty scan): the whole range.
            (lo, hi) = (s.min, s.max.max(s.min + 1e-6));
        }
        // A grey ramp, transparent at `lo`, at most 0.3 opacity per voxel at `hi`.
        let tf = TransferFunction::grey(lo, hi, 0.3);
        return AutoRepresentation {
            kind: VolumeKind::Scan,
            transfer: tf,
            display: VolumeDisplay::default(),
            reason: format!("scan ({fmt}): grey DVR ramp from the 50th percentile {lo} to the 99.5th {hi}"),
            focus: None,
        };
    }
    if signed {
        let a = q.of_magnitude().at(0.99).max(1e-12);
        return AutoRepresentation {
            kind: VolumeKind::Signed,
            transfer: TransferFunction::diverging(a),
            display: VolumeDisplay::default(),
            reason: format!("signed field ({fmt}): diverging preset at +-{a} (99th percentile of |value|)"),
            focus: None,
        };
    }
    let level = enclosing_level(v, &q, ENCLOSED_FRACTION);
    // DVR is off; the transfer function is kept (grey over the value range) for a user who
    // turns DVR on.
    let tf = TransferFunction::grey(s.min, s.max.max(s.min + 1e-6), 0.5);
    AutoRepresentation {
        kind: VolumeKind::DensityMap,
        transfer: tf,
        display: VolumeDisplay::isosurfaces(&[level]),
        reason: format!("map ({fmt}): isosurface at {level}, enclosing 1% of the grid points"),
        focus: bounds_above(v, level),
    }
}

/// World bounds of the voxels (their cells, half a voxel around each centre) above `level`.
pub fn bounds_above(v: &Volume, level: f32) -> Option<(glam::Vec3, glam::Vec3)> {
    let [nx, ny, nz] = v.dims;
    let (mut lo, mut hi) = ([u32::MAX; 3], [0u32; 3]);
    for z in 0..nz {
        for y in 0..ny {
            for x in 0..nx {
                if v.value(x, y, z) > level {
                    for (a, i) in [x, y, z].into_iter().enumerate() {
                        lo[a] = lo[a].min(i);
                        hi[a] = hi[a].max(i);
                    }
                }
            }
        }
    }
    if lo[0] > hi[0] {
        return None;
    }
    let (a, b) = (glam::Vec3::new(lo[0] as f32, lo[1] as f32, lo[2] as f32) - 0.5, glam::Vec3::new(hi[0] as f32, hi[1] as f32, hi[2] as f32) + 0.5);
    let (mut wlo, mut whi) = (glam::Vec3::splat(f32::INFINITY), glam::Vec3::splat(f32::NEG_INFINITY));
    for k in 0..8 {
        let idx = glam::Vec3::new(if k & 1 == 0 { a.x } else { b.x }, if k & 2 == 0 { a.y } else { b.y }, if k & 4 == 0 { a.z } else { b.z });
        let w = v.origin + v.axes * idx;
        wlo = wlo.min(w);
        whi = whi.max(w);
    }
    Some((wlo, whi))
}

/// Where the first view of files opened together looks, one rule for `vrt render FILES` and the
/// web page: on the structure (the union of the volumes' [`AutoRepresentation::focus`]) when
/// every input is a volume whose first picture has one, else on the whole scene.
#[derive(Clone, Copy, Debug, Default)]
pub struct FirstView {
    focus: Option<(glam::Vec3, glam::Vec3)>,
    unfocused: bool,
}

impl FirstView {
    /// Adds `v` to `scene` as its first picture shows it (its transfer function and display, by
    /// [`auto_representation`]); returns the instance and the line saying what was chosen.
    pub fn add_volume(&mut self, scene: &mut crate::Scene, v: Volume) -> (usize, String) {
        let auto = auto_representation(&v);
        let k = scene.add_volume(v, glam::Mat4::IDENTITY, auto.transfer);
        scene.volume_instances[k].display = auto.display;
        match auto.focus {
            Some((a, b)) => self.focus = Some(self.focus.map_or((a, b), |(lo, hi)| (lo.min(a), hi.max(b)))),
            None => self.unfocused = true,
        }
        (k, auto.reason)
    }

    /// The first picture's light and camera: the default key light and a camera looking down -z,
    /// fitted to the scene in both fields of view of a `settings.width x settings.height` image,
    /// then to the structure when every input was a volume with a focus.
    pub fn frame(&self, scene: &mut crate::Scene) {
        scene.lights.push(crate::Light::default_key());
        scene.camera = crate::Camera::look_at(glam::Vec3::new(0.0, 0.0, 1.0), glam::Vec3::ZERO, glam::Vec3::Y, 40.0);
        scene.fit_camera();
        if let (false, true, Some((lo, hi))) = (self.unfocused, scene.meshes.is_empty() && scene.molecules.is_empty(), self.focus) {
            scene.fit_camera_to(lo, hi);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::VoxelData;
    use glam::{Mat3, Vec3};

    fn vol(file_format: VolumeFileFormat, data: VoxelData, n: u32) -> Volume {
        Volume::new("t", [n, n, n], data, Vec3::ZERO, Mat3::IDENTITY, format!("{file_format:?}")).with_file_format(file_format)
    }

    #[test]
    fn a_map_gets_the_level_enclosing_one_percent() {
        let n = 20u32;
        let d: Vec<f32> = (0..n * n * n).map(|i| i as f32).collect();
        let r = auto_representation(&vol(VolumeFileFormat::Mrc, VoxelData::F32(d), n));
        assert_eq!(r.kind, VolumeKind::DensityMap);
        assert!(!r.display.dvr);
        let level = r.display.isosurfaces[0].level;
        let above = (0..n * n * n).filter(|&i| i as f32 > level).count() as f64 / (n * n * n) as f64;
        assert!((above - 0.01).abs() < 0.002, "{above} of the points lie above {level}");
    }

    #[test]
    fn signed_fields_get_the_diverging_preset_and_scans_a_grey_ramp() {
        let n = 10u32;
        let d: Vec<f32> = (0..n * n * n).map(|i| (i as f32 * 0.37).sin()).collect();
        assert_eq!(auto_representation(&vol(VolumeFileFormat::Dx, VoxelData::F32(d), n)).kind, VolumeKind::Signed);
        let d: Vec<i16> = (0..n * n * n).map(|i| (i % 300) as i16 - 1000).collect();
        let r = auto_representation(&vol(VolumeFileFormat::Nrrd, VoxelData::I16(d), n));
        assert_eq!(r.kind, VolumeKind::Scan);
        assert!(r.display.dvr && r.display.isosurfaces.is_empty());
        // A mask (two values, mostly zero) still gets a ramp over its range.
        let d: Vec<u8> = (0..n * n * n).map(|i| if i % 10 == 0 { 255 } else { 0 }).collect();
        let r = auto_representation(&vol(VolumeFileFormat::Raw(crate::io::RawSpec::new([n, n, n], VoxelType::U8)), VoxelData::U8(d), n));
        assert_eq!(r.transfer.domain(), (0.0, 255.0));
    }
}
