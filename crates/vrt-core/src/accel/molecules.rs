//! The molecule group: analytic spheres and capped cylinders in one bottom-level tree per
//! molecule instance (all copies of its assembly share it), and the exact ray tests that the
//! WGSL `intersect_sphere` / `intersect_cylinder` mirror operation for operation.
//!
//! # Buffers
//!
//! * `spheres` (32 bytes each) and `cylinders` (48 bytes each): every molecule BLAS's
//!   primitives, each BLAS's block in its primitive order.
//! * `prim_refs`: one `u32` per BLAS leaf primitive, in BLAS primitive order; leaf bits index
//!   this array. `ref & PRIM_CYLINDER != 0` → `cylinders[ref & PRIM_INDEX]`, else
//!   `spheres[ref & PRIM_INDEX]`.
//! * `molecule_instances`: one [`GpuInstance`] per (visible molecule instance, assembly
//!   operator), in molecule-TLAS primitive order. `index` = the scene molecule instance,
//!   `kind_data` = the assembly copy (operator index), `flags` = [`MOLECULE_INSTANCE_FLAG`]
//!   (the GPU upload adds the first material index of the instance's representations).
//!   The molecule TLAS's `primitive_base_idx` is rebased by the number of mesh instances, so
//!   that on the GPU its leaves index one instance array (mesh instances, then molecule ones).
//!
//! # Ray tests (object space, `d` not normalised, `t` as in world space)
//!
//! Sphere (centre `c`, radius `r`), the closest-approach form of Haines et al., "Precision
//! Improvements for Ray/Sphere Intersection" (Ray Tracing Gems, ch. 7), which keeps the
//! discriminant accurate far from the sphere:
//! ```text
//! oc = o - c;  a = d.d;  b = oc.d;  q = oc - d * (b / a);  h = r^2 - q.q
//! miss if h < 0;  s = sqrt(a * h);  t_in = (-b - s) / a;  t_out = (-b + s) / a
//! ```
//! Capped cylinder (axis `p0 → p1`, radius `r`), a convex solid: the slab of the two cap planes
//! intersected with the infinite cylinder's interval; each end of the result is a cap when the
//! slab limits it, else the side.
//! ```text
//! ba = p1 - p0;  L2 = ba.ba;  oc = o - p0;  bd = ba.d;  bo = ba.oc
//! slab:  |bd| < 1e-30 * L2 ... inside iff 0 <= bo <= L2 (whole line);  else t = (0 - bo) / bd, (L2 - bo) / bd
//! side:  dp = d - ba * (bd / L2);  op = oc - ba * (bo / L2);  a = dp.dp;  b = op.dp
//!        a < 1e-30 * d.d ... inside iff op.op <= r^2 (whole line);  else closest-approach form as above
//! t_in = max(slab_in, side_in), t_out = min(slab_out, side_out); miss if t_in > t_out
//! ```
//! A hit is the nearest of `t_in`, `t_out` in `(t_min, t_max)` (a ray that starts inside, as a
//! translucent layer's continuation does, hits the exit). The surface code is 0 = sphere or
//! cylinder side, 1 = the cap at `p0`, 2 = the cap at `p1`; the axial coordinate `y` in [0, 1]
//! of the hit picks the half colour of a cylinder.

// `!(x >= 0.0)` is meant: it rejects NaN as well, exactly as the WGSL twins do.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use glam::Vec3;

use crate::molecule::{Cylinder, MoleculeGeometry, Sphere};

/// `prim_refs` bit marking a cylinder.
pub const PRIM_CYLINDER: u32 = 1 << 31;
/// `prim_refs` bits of the index.
pub const PRIM_INDEX: u32 = !PRIM_CYLINDER;
/// `GpuInstance::flags` bit of molecule instances (mesh instances keep it clear).
pub const MOLECULE_INSTANCE_FLAG: u32 = 1 << 31;

const _: () = assert!(std::mem::size_of::<GpuSphere>() == 32);
const _: () = assert!(std::mem::size_of::<GpuCylinder>() == 48);
const _: () = assert!(std::mem::offset_of!(GpuSphere, color) == 16);
const _: () = assert!(std::mem::offset_of!(GpuCylinder, p1) == 16);
const _: () = assert!(std::mem::offset_of!(GpuCylinder, color1) == 32);

crate::gpu_struct! {
    /// A sphere, 32 bytes, in the molecule's frame.
    pub struct GpuSphere as "Sphere" {
        pub center: [f32; 3],
        pub radius: f32,
        /// Linear RGB as RGBA8 (`pack4x8unorm`, alpha 255).
        pub color: u32,
        /// Representation index within its molecule instance (its material: the instance's first material + this).
        pub representation: u32,
        /// Index into `Molecule::atoms`.
        pub atom: u32,
        pub _pad: u32,
    }
}

crate::gpu_struct! {
    /// A capped cylinder `p0 -> p1`, 48 bytes, each half in its atom's colour.
    pub struct GpuCylinder as "Cylinder" {
        pub p0: [f32; 3],
        pub radius: f32,
        pub p1: [f32; 3],
        /// Colour of the half at `p0` (RGBA8).
        pub color0: u32,
        /// Colour of the half at `p1`.
        pub color1: u32,
        pub representation: u32,
        pub atom0: u32,
        pub atom1: u32,
    }
}

/// Linear RGB in [0, 1] to RGBA8 with alpha 255 (the WGSL `unpack4x8unorm` order).
pub fn pack_color(c: [f32; 3]) -> u32 {
    let q = |x: f32| ((if x.is_finite() { x } else { 0.0 }).clamp(0.0, 1.0) * 255.0).round() as u32;
    q(c[0]) | (q(c[1]) << 8) | (q(c[2]) << 16) | (255 << 24)
}

impl From<&Sphere> for GpuSphere {
    fn from(s: &Sphere) -> Self {
        GpuSphere { center: s.center.to_array(), radius: s.radius, color: pack_color(s.color), representation: s.representation, atom: s.atom, _pad: 0 }
    }
}

impl From<&Cylinder> for GpuCylinder {
    fn from(c: &Cylinder) -> Self {
        GpuCylinder {
            p0: c.p0.to_array(),
            radius: c.radius,
            p1: c.p1.to_array(),
            color0: pack_color(c.color0),
            color1: pack_color(c.color1),
            representation: c.representation,
            atom0: c.atoms[0],
            atom1: c.atoms[1],
        }
    }
}

/// Exact bounds of a sphere.
pub fn sphere_bounds(s: &Sphere) -> (Vec3, Vec3) {
    (s.center - s.radius, s.center + s.radius)
}

/// Exact bounds of a capped cylinder: each cap disc extends `r * sqrt(1 - (axis_k / |axis|)^2)`
/// along axis `k`.
pub fn cylinder_bounds(c: &Cylinder) -> (Vec3, Vec3) {
    let ax = c.p1 - c.p0;
    let l2 = ax.length_squared().max(f32::MIN_POSITIVE);
    let e = c.radius * (Vec3::ONE - ax * ax / l2).max(Vec3::ZERO).map(f32::sqrt);
    (c.p0.min(c.p1) - e, c.p0.max(c.p1) + e)
}

/// All primitive boxes of a geometry: spheres first, then cylinders (primitive `i` of the
/// build is sphere `i` for `i < spheres.len()`, else cylinder `i - spheres.len()`).
pub fn primitive_boxes(g: &MoleculeGeometry) -> Vec<(Vec3, Vec3)> {
    g.spheres.iter().map(sphere_bounds).chain(g.cylinders.iter().map(cylinder_bounds)).collect()
}

/// An entry/exit pair with the surface codes of both ends.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SolidInterval {
    pub t_in: f32,
    pub t_out: f32,
    pub code_in: u32,
    pub code_out: u32,
}

impl SolidInterval {
    /// The nearest end in `(t_min, t_max)`: `(t, surface code)`.
    #[inline]
    pub fn nearest(&self, t_min: f32, t_max: f32) -> Option<(f32, u32)> {
        if self.t_in > t_min && self.t_in < t_max {
            Some((self.t_in, self.code_in))
        } else if self.t_out > t_min && self.t_out < t_max {
            Some((self.t_out, self.code_out))
        } else {
            None
        }
    }
    /// How many of the two surface crossings lie in `(t_min, t_max)` (0, 1 or 2).
    #[inline]
    pub fn crossings(&self, t_min: f32, t_max: f32) -> u32 {
        u32::from(self.t_in > t_min && self.t_in < t_max) + u32::from(self.t_out > t_min && self.t_out < t_max)
    }
}

/// `(t_in, t_out)` of the ray with a sphere (module docs).
#[inline]
pub fn sphere_interval(center: Vec3, radius: f32, o: Vec3, d: Vec3) -> Option<SolidInterval> {
    let oc = o - center;
    let a = d.dot(d);
    let b = oc.dot(d);
    let q = oc - d * (b / a);
    let h = radius * radius - q.dot(q);
    // Also rejects NaN.
    if !(h >= 0.0) {
        return None;
    }
    let s = (a * h).sqrt();
    Some(SolidInterval { t_in: (-b - s) / a, t_out: (-b + s) / a, code_in: 0, code_out: 0 })
}

/// `(t_in, t_out)` of the ray with a capped cylinder (module docs).
#[inline]
pub fn cylinder_interval(p0: Vec3, p1: Vec3, radius: f32, o: Vec3, d: Vec3) -> Option<SolidInterval> {
    let ba = p1 - p0;
    let l2 = ba.dot(ba);
    let oc = o - p0;
    let bd = ba.dot(d);
    let bo = ba.dot(oc);
    // Slab between the cap planes.
    let (mut s_in, mut s_out, mut c_in, mut c_out) = (f32::NEG_INFINITY, f32::INFINITY, 0u32, 0u32);
    if bd.abs() < 1e-30 * l2 {
        if !(bo >= 0.0 && bo <= l2) {
            return None;
        }
    } else {
        let ta = (0.0 - bo) / bd;
        let tb = (l2 - bo) / bd;
        if ta < tb {
            (s_in, s_out, c_in, c_out) = (ta, tb, 1, 2);
        } else {
            (s_in, s_out, c_in, c_out) = (tb, ta, 2, 1);
        }
    }
    // Infinite cylinder.
    let dp = d - ba * (bd / l2);
    let op = oc - ba * (bo / l2);
    let a = dp.dot(dp);
    let (mut r_in, mut r_out) = (f32::NEG_INFINITY, f32::INFINITY);
    if a < 1e-30 * d.dot(d) {
        if !(op.dot(op) <= radius * radius) {
            return None;
        }
    } else {
        let b = op.dot(dp);
        let q = op - dp * (b / a);
        let h = radius * radius - q.dot(q);
        if !(h >= 0.0) {
            return None;
        }
        let s = (a * h).sqrt();
        r_in = (-b - s) / a;
        r_out = (-b + s) / a;
    }
    let (t_in, code_in) = if s_in > r_in { (s_in, c_in) } else { (r_in, 0) };
    let (t_out, code_out) = if s_out < r_out { (s_out, c_out) } else { (r_out, 0) };
    if !(t_in <= t_out) {
        return None;
    }
    Some(SolidInterval { t_in, t_out, code_in, code_out })
}

/// The solid interval of the primitive `prim_ref` names.
#[inline]
pub fn primitive_interval(spheres: &[GpuSphere], cylinders: &[GpuCylinder], prim_ref: u32, o: Vec3, d: Vec3) -> Option<SolidInterval> {
    let i = (prim_ref & PRIM_INDEX) as usize;
    if prim_ref & PRIM_CYLINDER != 0 {
        let c = &cylinders[i];
        cylinder_interval(Vec3::from(c.p0), Vec3::from(c.p1), c.radius, o, d)
    } else {
        let s = &spheres[i];
        sphere_interval(Vec3::from(s.center), s.radius, o, d)
    }
}

/// A closest molecule hit (CPU traversal).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MoleculeHit {
    pub t: f32,
    /// Index into `Scene::molecule_instances`.
    pub instance: u32,
    /// Assembly copy (operator index).
    pub copy: u32,
    /// Entry of `prim_refs`' target: `PRIM_CYLINDER | cylinder index` or a sphere index.
    pub prim_ref: u32,
    /// Surface code: 0 side, 1 cap at `p0`, 2 cap at `p1`.
    pub surface: u32,
}
