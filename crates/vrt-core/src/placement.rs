//! Numeric sanity of placements: the renderer works in 32-bit float world coordinates, whose
//! spacing near a magnitude `M` is `M / 2^23`. A volume placed so far from the world origin
//! that this spacing approaches its voxel size renders blank or blocky, silently; these checks
//! name it instead, and [`recenter`] moves a far-away scene to the origin when that keeps the
//! picture the same (everything moves together).

use glam::{DMat4, DVec3, Mat4, Vec3};

use crate::io::MAX_PLACEMENT_VOXELS;
use crate::{Light, Scene, Volume};

/// World corners of a volume instance, in f64.
fn world_corners(v: &Volume, transform: &Mat4) -> [DVec3; 8] {
    let m = transform.as_dmat4() * v.unit_to_world().as_dmat4();
    std::array::from_fn(|i| m.transform_point3(DVec3::new((i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64)))
}

/// Shortest world voxel edge of a volume instance, in f64.
fn world_voxel(v: &Volume, transform: &Mat4) -> f64 {
    let m = glam::DMat3::from_mat4(transform.as_dmat4()) * v.axes.as_dmat3();
    m.x_axis.length().min(m.y_axis.length()).min(m.z_axis.length())
}

/// How many of its shortest world voxel edges the farthest corner of a volume instance lies
/// from the world origin (infinite when not finite).
pub fn instance_reach_voxels(v: &Volume, transform: &Mat4) -> f64 {
    let reach = world_corners(v, transform).iter().map(|c| c.abs().max_element()).fold(0.0, f64::max);
    let voxel = world_voxel(v, transform);
    if !(reach.is_finite() && voxel.is_finite() && voxel > 0.0) {
        return f64::INFINITY;
    }
    reach / voxel
}

/// `Err(message)` when a volume instance lies beyond [`MAX_PLACEMENT_VOXELS`] voxels from the
/// world origin or its placement is not finite in f32.
pub fn check_instance(v: &Volume, transform: &Mat4) -> Result<(), String> {
    let corners = world_corners(v, transform);
    if corners.iter().any(|c| !c.is_finite() || c.abs().max_element() > f32::MAX as f64 / 4.0) {
        return Err(format!("its transform and grid place it at non-finite or overflowing coordinates (origin {}, transform {transform})", v.origin));
    }
    let k = instance_reach_voxels(v, transform);
    if k > MAX_PLACEMENT_VOXELS {
        let reach = corners.iter().map(|c| c.abs().max_element()).fold(0.0, f64::max);
        return Err(format!(
            "it lies {k:.3e} voxels from the world origin (coordinate {reach:.3e}, voxel {:.3e}); 32-bit float coordinates resolve voxels only up to \
             {MAX_PLACEMENT_VOXELS} voxels away, so the picture would be wrong. Check the file's origin and the instance transform",
            world_voxel(v, transform)
        ));
    }
    Ok(())
}

/// Above this many voxels from the origin, [`recenter`] moves the scene (1/128 voxel f32
/// spacing: still exact enough, but nothing is lost by moving).
pub const RECENTER_VOXELS: f64 = (1u64 << 16) as f64;

/// Moves the whole scene (every instance, the camera and point lights) by minus the centre of
/// its bounds when some volume instance lies more than [`RECENTER_VOXELS`] voxels from the
/// origin and moving brings it closer; the picture is the same, in better-resolved
/// coordinates. Returns the offset that was subtracted (say so to the user), or `None`.
pub fn recenter(scene: &mut Scene) -> Option<DVec3> {
    let far = scene.volume_instances.iter().filter(|vi| vi.visible).any(|vi| {
        scene.volumes.get(vi.volume).is_some_and(|v| {
            let k = instance_reach_voxels(v, &vi.transform);
            k.is_finite() && k > RECENTER_VOXELS
        })
    });
    if !far {
        return None;
    }
    // Bounds in f64 from the instances themselves (Scene::bounds works in f32).
    let mut lo = DVec3::splat(f64::INFINITY);
    let mut hi = DVec3::splat(f64::NEG_INFINITY);
    for vi in scene.volume_instances.iter().filter(|vi| vi.visible) {
        if let Some(v) = scene.volumes.get(vi.volume) {
            for c in world_corners(v, &vi.transform) {
                lo = lo.min(c);
                hi = hi.max(c);
            }
        }
    }
    for mi in scene.mesh_instances.iter().filter(|m| m.visible) {
        if let Some((a, b)) = scene.meshes.get(mi.mesh).and_then(|m| m.bounds()) {
            let t = mi.transform.as_dmat4();
            lo = lo.min(t.transform_point3(a.as_dvec3())).min(t.transform_point3(b.as_dvec3()));
            hi = hi.max(t.transform_point3(a.as_dvec3())).max(t.transform_point3(b.as_dvec3()));
        }
    }
    let c = (lo + hi) * 0.5;
    if !c.is_finite() {
        return None;
    }
    // Composed in f64; the f32 result places each grid within 1/32 voxel of where it was (the
    // f32 spacing of its old coordinates), and the BVH composes transform and grid in f64.
    let shift = DMat4::from_translation(-c);
    for vi in &mut scene.volume_instances {
        vi.transform = (shift * vi.transform.as_dmat4()).as_mat4();
    }
    for mi in &mut scene.mesh_instances {
        mi.transform = (shift * mi.transform.as_dmat4()).as_mat4();
    }
    let mv = |p: Vec3| (p.as_dvec3() - c).as_vec3();
    scene.camera.eye = mv(scene.camera.eye);
    scene.camera.target = mv(scene.camera.target);
    for l in &mut scene.lights {
        match l {
            Light::Point { position, .. } | Light::Sphere { position, .. } => *position = mv(*position),
            Light::Rect { corner, .. } => *corner = mv(*corner),
            Light::Directional { .. } => {}
        }
    }
    Some(c)
}
