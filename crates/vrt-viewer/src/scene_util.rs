//! Per-object geometry of a scene: world bounds of one instance, and the check for objects of
//! very different sizes (a mesh in metres next to a map in Angstrom).

use glam::{Mat3, Mat4, Vec3};
use vrt_core::Scene;

/// Uniform scale factor of a transform's linear part (cube root of |det|).
pub fn uniform_scale(t: &Mat4) -> f32 {
    Mat3::from_mat4(*t).determinant().abs().cbrt()
}

/// Scales a transform by `k` about the world point `centre`.
pub fn scale_about(t: &Mat4, centre: Vec3, k: f32) -> Mat4 {
    Mat4::from_translation(centre) * Mat4::from_scale(Vec3::splat(k)) * Mat4::from_translation(-centre) * *t
}

/// The scene's length unit as its files imply it: millimetres for medical NRRD, Angstrom for
/// maps and models from structural biology, else plain units.
pub fn length_unit(scene: &Scene) -> String {
    if scene.volumes.iter().any(|v| vrt_core::slice::Space::of(v).is_some()) {
        return "mm".into();
    }
    let em = scene.volumes.iter().any(|v| matches!(v.file_format, vrt_core::VolumeFileFormat::Mrc | vrt_core::VolumeFileFormat::Cube { .. }));
    if em || !scene.molecules.is_empty() {
        return "Å".into();
    }
    "units".into()
}

/// One object of the scene list.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ObjectRef {
    Volume(usize),
    Mesh(usize),
    Molecule(usize),
}

impl std::fmt::Display for ObjectRef {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ObjectRef::Volume(i) => write!(f, "volume {i}"),
            ObjectRef::Mesh(i) => write!(f, "mesh {i}"),
            ObjectRef::Molecule(i) => write!(f, "molecule {i}"),
        }
    }
}

fn box_corners(lo: Vec3, hi: Vec3) -> [Vec3; 8] {
    std::array::from_fn(|i| Vec3::new(if i & 1 == 0 { lo.x } else { hi.x }, if i & 2 == 0 { lo.y } else { hi.y }, if i & 4 == 0 { lo.z } else { hi.z }))
}

/// World-space axis-aligned bounds of one instance (visible or not).
pub fn object_bounds(scene: &Scene, o: ObjectRef) -> Option<(Vec3, Vec3)> {
    let (t, corners) = match o {
        ObjectRef::Volume(i) => {
            let vi = scene.volume_instances.get(i)?;
            (vi.transform, scene.volumes.get(vi.volume)?.world_corners())
        }
        ObjectRef::Mesh(i) => {
            let mi = scene.mesh_instances.get(i)?;
            let (lo, hi) = scene.meshes.get(mi.mesh)?.bounds()?;
            (mi.transform, box_corners(lo, hi))
        }
        ObjectRef::Molecule(i) => {
            let mi = scene.molecule_instances.get(i)?;
            let m = scene.molecules.get(mi.molecule)?;
            let (lo, hi) = vrt_core::molecule::geometry_bounds(m, &mi.representations)?;
            // Every copy of the assembly.
            let ops = m.assembly_operators(mi.assembly.as_deref()).ok()?;
            let pts: Vec<Vec3> = ops.iter().flat_map(|op| box_corners(lo, hi).map(|p| (mi.transform * *op).transform_point3(p))).collect();
            let lo = pts.iter().fold(Vec3::splat(f32::INFINITY), |m, p| m.min(*p));
            let hi = pts.iter().fold(Vec3::splat(f32::NEG_INFINITY), |m, p| m.max(*p));
            return (lo.is_finite() && hi.is_finite()).then_some((lo, hi));
        }
    };
    let pts = corners.map(|p| t.transform_point3(p));
    let lo = pts.iter().fold(Vec3::splat(f32::INFINITY), |m, p| m.min(*p));
    let hi = pts.iter().fold(Vec3::splat(f32::NEG_INFINITY), |m, p| m.max(*p));
    (lo.is_finite() && hi.is_finite()).then_some((lo, hi))
}

/// Every instance, volumes first.
pub fn objects(scene: &Scene) -> impl Iterator<Item = ObjectRef> {
    (0..scene.volume_instances.len())
        .map(ObjectRef::Volume)
        .chain((0..scene.mesh_instances.len()).map(ObjectRef::Mesh))
        .chain((0..scene.molecule_instances.len()).map(ObjectRef::Molecule))
}

/// Objects whose sizes differ by more than this factor get a warning.
pub const SIZE_RATIO_WARNING: f32 = 100.0;

/// The size check over the visible objects: the largest and the smallest (by bounding-box
/// diagonal) and their ratio, when it exceeds [`SIZE_RATIO_WARNING`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SizeMismatch {
    pub largest: ObjectRef,
    pub smallest: ObjectRef,
    pub ratio: f32,
}

pub fn size_mismatch(scene: &Scene) -> Option<SizeMismatch> {
    let visible = |o: &ObjectRef| match *o {
        ObjectRef::Volume(i) => scene.volume_instances[i].visible,
        ObjectRef::Mesh(i) => scene.mesh_instances[i].visible,
        ObjectRef::Molecule(i) => scene.molecule_instances[i].visible,
    };
    let sizes: Vec<(ObjectRef, f32)> =
        objects(scene).filter(visible).filter_map(|o| object_bounds(scene, o).map(|(lo, hi)| (o, (hi - lo).length()))).filter(|(_, s)| *s > 0.0).collect();
    let big = sizes.iter().copied().max_by(|a, b| a.1.total_cmp(&b.1))?;
    let small = sizes.iter().copied().min_by(|a, b| a.1.total_cmp(&b.1))?;
    let ratio = big.1 / small.1;
    (ratio > SIZE_RATIO_WARNING).then_some(SizeMismatch { largest: big.0, smallest: small.0, ratio })
}

/// The object a mesh should be scaled to match: the largest visible volume, else the largest
/// other visible object.
pub fn match_reference(scene: &Scene, mesh: usize) -> Option<ObjectRef> {
    let size = |o: ObjectRef| object_bounds(scene, o).map(|(lo, hi)| (hi - lo).length()).unwrap_or(0.0);
    let vols = (0..scene.volume_instances.len()).filter(|&i| scene.volume_instances[i].visible).map(ObjectRef::Volume);
    if let Some(v) = vols.max_by(|a, b| size(*a).total_cmp(&size(*b))) {
        return Some(v);
    }
    (0..scene.mesh_instances.len()).filter(|&i| i != mesh && scene.mesh_instances[i].visible).map(ObjectRef::Mesh).max_by(|a, b| size(*a).total_cmp(&size(*b)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scale_about_keeps_the_centre() {
        let t = Mat4::from_scale_rotation_translation(Vec3::splat(1.1), glam::Quat::from_rotation_y(0.4), Vec3::new(0.2, -0.1, 0.1));
        let local = Vec3::new(0.1, 0.2, 0.3);
        let c = t.transform_point3(local);
        let t2 = scale_about(&t, c, 2.0);
        assert!((t2.transform_point3(local) - c).length() < 1e-5);
        assert!((uniform_scale(&t2) - 2.2).abs() < 1e-4);
    }

    #[test]
    fn mismatch_of_a_tiny_mesh_next_to_a_map() {
        let mut scene = vrt_core::default_scene();
        assert_eq!(size_mismatch(&scene), None, "the default scene's objects are of similar size");
        let mi = 0;
        let t = scene.mesh_instances[mi].transform;
        scene.mesh_instances[mi].transform = Mat4::from_scale(Vec3::splat(1e-4)) * t;
        let m = size_mismatch(&scene).expect("a 10,000x smaller mesh is flagged");
        assert_eq!(m.smallest, ObjectRef::Mesh(mi));
        assert!(m.ratio > 1000.0, "ratio {}", m.ratio);
        // Hidden objects do not count.
        scene.mesh_instances[mi].visible = false;
        assert_eq!(size_mismatch(&scene), None);
        assert_eq!(match_reference(&scene, mi), Some(ObjectRef::Volume(0)));
    }
}
