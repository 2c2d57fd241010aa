//! proptest properties: instance transforms and their inverses, camera ray bases, and the BVH
//! (flattening and CPU traversal) against brute force on random scenes, degenerate ones
//! included (coincident, duplicate and zero-area triangles, coincident instances). Case counts
//! are kept small so the suite stays fast; a failure prints the shrunk case.

use glam::{Mat4, Quat, Vec3};
use proptest::prelude::*;
use vrt_core::accel::reference::{brute_force_any_hit, brute_force_closest_hit, brute_force_volume_intervals};
use vrt_core::accel::{instance_matrices, xform_point, xform_vector, SceneAccel};
use vrt_core::{Camera, Material, Mesh, MeshInstance, Projection, Scene, TransferFunction, Volume, VolumeInstance, VoxelData};

fn vec3(r: f32) -> impl Strategy<Value = Vec3> {
    (-r..r, -r..r, -r..r).prop_map(|(x, y, z)| Vec3::new(x, y, z))
}

fn unit() -> impl Strategy<Value = Vec3> {
    vec3(1.0).prop_filter("not too short", |v| v.length() > 0.1).prop_map(|v| v.normalize())
}

/// Rotation, non-uniform scale, a second rotation (shear) and translation.
fn transform() -> impl Strategy<Value = Mat4> {
    (unit(), 0.0f32..6.3, (0.05f32..20.0, 0.05f32..20.0, 0.05f32..20.0), unit(), 0.0f32..6.3, vec3(100.0)).prop_map(|(a1, r1, s, a2, r2, t)| {
        Mat4::from_translation(t)
            * Mat4::from_quat(Quat::from_axis_angle(a1, r1))
            * Mat4::from_scale(Vec3::new(s.0, s.1, s.2))
            * Mat4::from_quat(Quat::from_axis_angle(a2, r2))
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 128, ..ProptestConfig::default() })]

    /// world_to_object undoes object_to_world for points and vectors, to f32 accuracy scaled
    /// by the transform's condition (scales 0.05..20: condition <= 400).
    #[test]
    fn transform_and_inverse_roundtrip(m in transform(), p in vec3(10.0), d in unit()) {
        let (o2w, w2o) = instance_matrices(m.as_dmat4()).expect("an invertible affine transform");
        let back = xform_point(&w2o, xform_point(&o2w, p));
        let scale = 1.0 + p.length() + m.w_axis.truncate().length() / 0.05;
        prop_assert!((back - p).length() <= 2e-4 * scale, "point {p} came back as {back}");
        let dv = xform_vector(&w2o, xform_vector(&o2w, d));
        prop_assert!((dv - d).length() <= 1e-3, "vector {d} came back as {dv}");
        // Also against glam's own transform.
        let w = xform_point(&o2w, p);
        prop_assert!((w - m.transform_point3(p)).length() <= 1e-4 * (1.0 + w.length()));
    }

    /// Singular and non-finite transforms are refused, never inverted.
    #[test]
    fn singular_transforms_are_refused(m in transform(), axis in 0usize..3) {
        let mut cols = m.to_cols_array_2d();
        cols[axis] = [0.0; 4];
        prop_assert!(instance_matrices(Mat4::from_cols_array_2d(&cols).as_dmat4()).is_err());
        cols = m.to_cols_array_2d();
        cols[axis][1] = f32::NAN;
        prop_assert!(instance_matrices(Mat4::from_cols_array_2d(&cols).as_dmat4()).is_err());
    }

    /// A valid camera's basis: w is the unit view direction, u and v are perpendicular to it and
    /// to each other, |v| = tan(fov/2) and |u| = aspect |v|; the centre ray points along w.
    #[test]
    fn camera_basis_is_orthogonal(eye in vec3(50.0), dir in unit(), up in unit(), fov in 1.0f32..170.0, aspect in 0.2f32..5.0, dist in 0.01f32..100.0) {
        prop_assume!(dir.cross(up).length() > 0.05);
        let cam = Camera::look_at(eye, eye + dir * dist, up, fov);
        prop_assert!(cam.validate().is_ok());
        let b = cam.basis(aspect);
        prop_assert!((b.w - dir).length() < 1e-3, "w {} vs dir {dir}", b.w);
        let h = (fov.to_radians() * 0.5).tan();
        prop_assert!(b.u.dot(b.w).abs() < 1e-3 * b.u.length() && b.v.dot(b.w).abs() < 1e-3 * b.v.length() && b.u.dot(b.v).abs() < 1e-3 * b.u.length() * b.v.length());
        prop_assert!((b.v.length() - h).abs() < 1e-3 * h && (b.u.length() - h * aspect).abs() < 1e-3 * h * aspect);
        // up side of the image is on the side of `up`.
        prop_assert!(b.v.dot(up) > 0.0);
        // Even pixel grid: the two pixels either side of the centre average to w.
        let (_, d0) = b.ray(0.0, 0.0, 2, 2);
        let (_, d1) = b.ray(1.0, 1.0, 2, 2);
        prop_assert!(((d0 + d1).normalize() - b.w).length() < 1e-3);
        let ortho = Camera { projection: Projection::Orthographic { height: dist }, ..cam };
        let (o, d) = ortho.basis(aspect).ray(0.5, 0.5, 2, 2);
        prop_assert!((d - dir).length() < 1e-3 && (o - eye).length() < 1e-3 * (1.0 + eye.length()));
    }
}

/// A random triangle soup with degenerate cases mixed in.
fn soup() -> impl Strategy<Value = Mesh> {
    let tri = (vec3(1.0), vec3(0.6), vec3(0.6), 0u8..6);
    prop::collection::vec(tri, 1..60).prop_map(|ts| {
        let mut p = Vec::new();
        let mut idx = Vec::new();
        for (a, e1, e2, kind) in ts {
            let b = p.len() as u32;
            match kind {
                0 => p.extend([a, a, a]),                 // a point
                1 => p.extend([a, a + e1, a + e1 * 2.0]), // a line
                2 if b > 0 => {
                    // a duplicate of the previous triangle (scanned meshes have them)
                    idx.push(*idx.last().unwrap());
                    continue;
                }
                _ => p.extend([a, a + e1, a + e2]),
            }
            idx.push([b, b + 1, b + 2]);
        }
        Mesh::from_triangles("soup", p, idx, Material::default())
    })
}

fn scene() -> impl Strategy<Value = Scene> {
    let inst = (0usize..2, prop::bool::weighted(0.3), transform().prop_map(|m| m * Mat4::from_scale(Vec3::splat(0.01))));
    (soup(), soup(), prop::collection::vec(inst, 1..12), prop::collection::vec((prop::bool::ANY, vec3(1.0)), 0..6), 1usize..200).prop_map(
        |(a, b, insts, vols, dup)| {
            let mut s = Scene { meshes: vec![a, b], ..Default::default() };
            for (mesh, same, t) in insts {
                // `same`: an instance at the same place as the first (coincident instances).
                let transform = if same { Mat4::IDENTITY } else { Mat4::from_translation(t.w_axis.truncate()) * Mat4::from_quat(Quat::from_mat4(&t)) };
                s.mesh_instances.push(MeshInstance { mesh, transform, material_override: None, visible: true });
            }
            s.volumes.push(Volume::new("v", [2, 2, 2], VoxelData::U8(vec![1; 8]), Vec3::splat(-0.25), glam::Mat3::from_diagonal(Vec3::splat(0.5)), "test"));
            for (stack, at) in vols {
                let n = if stack { dup } else { 1 };
                for _ in 0..n {
                    s.volume_instances.push(VolumeInstance {
                        volume: 0,
                        transform: Mat4::from_translation(at),
                        transfer: TransferFunction::grey(0.0, 1.0, 1.0),
                        visible: true,
                        display: Default::default(),
                    });
                }
            }
            s
        },
    )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    /// The flattened two-level BVH is laid out as documented, fits the traversal stack, and its
    /// CPU traversal finds what brute force finds: the closest t, any hit, and every volume box.
    #[test]
    fn bvh_traversal_matches_brute_force(s in scene(), rays in prop::collection::vec((vec3(3.0), unit()), 32)) {
        let acc = SceneAccel::build(&s).expect("every valid scene builds");
        prop_assert!(acc.check_layout().is_ok(), "{:?}", acc.check_layout());
        prop_assert!(acc.stats.mesh_stack_needed as usize <= vrt_core::accel::TRAVERSAL_STACK_SIZE);
        for (o, d) in rays {
            let got = acc.closest_hit(o, d, 0.0, f32::INFINITY);
            let want = brute_force_closest_hit(&s, o, d, 0.0, f32::INFINITY);
            match (got, want) {
                (None, None) => {}
                (Some(g), Some(w)) => prop_assert!((g.t - w.t).abs() <= 1e-5 * w.t.max(1.0), "t {} vs {}", g.t, w.t),
                (g, w) => prop_assert!(false, "ray {o} {d}: traversal {g:?}, brute force {w:?}"),
            }
            prop_assert_eq!(acc.any_hit(o, d, 0.0, f32::INFINITY), brute_force_any_hit(&s, o, d, 0.0, f32::INFINITY));
            // Matched by instance; one only one side has must be a grazing (nearly empty) one.
            let got = acc.volume_intervals(o, d, 0.0, f32::INFINITY);
            let want = brute_force_volume_intervals(&s, o, d, 0.0, f32::INFINITY);
            let tol = |t: f32| 1e-4 * (1.0 + t.abs());
            for (p, q) in [(&got, &want), (&want, &got)] {
                for x in p.iter() {
                    match q.iter().find(|y| y.instance == x.instance) {
                        Some(y) => prop_assert!((x.t_enter - y.t_enter).abs() <= tol(x.t_enter) && (x.t_exit - y.t_exit).abs() <= tol(x.t_exit)),
                        None => prop_assert!(x.t_exit - x.t_enter <= tol(x.t_exit), "interval of instance {} missing on one side", x.instance),
                    }
                }
            }
        }
    }
}
