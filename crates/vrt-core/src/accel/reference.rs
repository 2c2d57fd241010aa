//! Brute-force references for testing the BVH traversal: they loop over every visible instance
//! and every triangle of the `Scene` itself, with no acceleration structure.
//!
//! The triangle references use the same object-space ray (the same f32 `world_to_object` rows,
//! from [`instance_matrices`]) and the same Möller–Trumbore test as the traversal, so any
//! difference comes from the trees, the flattening or the traversal. The volume reference is
//! independent: f64 matrices and divisions.

use glam::{DVec3, Vec3};

use super::traverse::{intersect_triangle, sort_intervals};
use super::{instance_matrices, xform_point, xform_vector, GpuTriangle, TriHit, VolumeInterval};
use crate::Scene;

/// Calls `f(instance index, mesh index, object-space origin, object-space dir)` for every
/// visible mesh instance with a valid mesh and transform.
fn for_each_mesh_instance(scene: &Scene, origin: Vec3, dir: Vec3, mut f: impl FnMut(usize, usize, Vec3, Vec3) -> bool) {
    for (ii, mi) in scene.mesh_instances.iter().enumerate() {
        if !mi.visible || mi.mesh >= scene.meshes.len() {
            continue;
        }
        let Ok((_, w2o)) = instance_matrices(mi.transform.as_dmat4()) else { continue };
        if !f(ii, mi.mesh, xform_point(&w2o, origin), xform_vector(&w2o, dir)) {
            return;
        }
    }
}

fn triangle(scene: &Scene, mesh: usize, ti: usize) -> GpuTriangle {
    let m = &scene.meshes[mesh];
    let [a, b, c] = m.indices[ti].map(|i| m.positions[i as usize]);
    GpuTriangle { v0: a.to_array(), prim: ti as u32, e1: (b - a).to_array(), mesh: mesh as u32, e2: (c - a).to_array(), _pad: 0 }
}

/// The closest triangle hit with `t` in `(t_min, t_max)` by testing every triangle of every
/// visible instance.
pub fn brute_force_closest_hit(scene: &Scene, origin: Vec3, dir: Vec3, t_min: f32, t_max: f32) -> Option<TriHit> {
    let mut best: Option<TriHit> = None;
    let mut t_best = t_max;
    for_each_mesh_instance(scene, origin, dir, |ii, mesh, o, d| {
        for ti in 0..scene.meshes[mesh].indices.len() {
            if let Some((t, u, v)) = intersect_triangle(&triangle(scene, mesh, ti), o, d, t_min, t_best) {
                t_best = t;
                best = Some(TriHit { t, u, v, instance: ii as u32, triangle: ti as u32, mesh: mesh as u32 });
            }
        }
        true
    });
    best
}

/// Whether any triangle of any visible instance is hit with `t` in `(t_min, t_max)`.
pub fn brute_force_any_hit(scene: &Scene, origin: Vec3, dir: Vec3, t_min: f32, t_max: f32) -> bool {
    let mut hit = false;
    for_each_mesh_instance(scene, origin, dir, |_, mesh, o, d| {
        hit = (0..scene.meshes[mesh].indices.len()).any(|ti| intersect_triangle(&triangle(scene, mesh, ti), o, d, t_min, t_max).is_some());
        !hit
    });
    hit
}

/// Every visible volume instance box crossed by the ray, computed in f64: the ray is mapped into
/// the unit cube with the inverse of `transform * unit_to_world` and clipped against the six
/// planes by division. Same clipping and order as `SceneAccel::volume_intervals`.
pub fn brute_force_volume_intervals(scene: &Scene, origin: Vec3, dir: Vec3, t_min: f32, t_max: f32) -> Vec<VolumeInterval> {
    let mut out = Vec::new();
    for (ii, vi) in scene.volume_instances.iter().enumerate() {
        if !vi.visible || vi.volume >= scene.volumes.len() {
            continue;
        }
        let m = vi.transform.as_dmat4() * scene.volumes[vi.volume].unit_to_world().as_dmat4();
        if m.determinant() == 0.0 {
            continue;
        }
        let inv = m.inverse();
        let o = inv.transform_point3(origin.as_dvec3());
        let d = inv.transform_vector3(dir.as_dvec3());
        let (mut t0, mut t1) = (t_min as f64, t_max as f64);
        let mut empty = false;
        for a in 0..3 {
            let (oa, da) = (o[a], d[a]);
            if da == 0.0 {
                if !(0.0..=1.0).contains(&oa) {
                    empty = true;
                }
                continue;
            }
            let (ta, tb) = ((0.0 - oa) / da, (1.0 - oa) / da);
            t0 = t0.max(ta.min(tb));
            t1 = t1.min(ta.max(tb));
        }
        if !empty && t0 < t1 {
            out.push(VolumeInterval { instance: ii as u32, t_enter: t0 as f32, t_exit: t1 as f32 });
        }
    }
    sort_intervals(&mut out);
    out
}

/// World-space point of a hit: `object_to_world * (v0 + u e1 + v e2)` of the hit triangle,
/// computed in f64 from the scene (for checking `t`, `u` and `v`).
pub fn hit_point_world(scene: &Scene, hit: &TriHit) -> DVec3 {
    let mi = &scene.mesh_instances[hit.instance as usize];
    let m = &scene.meshes[hit.mesh as usize];
    let [a, b, c] = m.indices[hit.triangle as usize].map(|i| m.positions[i as usize].as_dvec3());
    let p = a + (b - a) * hit.u as f64 + (c - a) * hit.v as f64;
    mi.transform.as_dmat4().transform_point3(p)
}
