//! Two-level BVH for the ray tracer: one bottom-level tree (BLAS) per mesh over its object-space
//! triangles, one top-level tree (TLAS) over the visible mesh instances and a second TLAS over the
//! visible volume instances. Every tree is a compressed wide BVH8 (CWBVH, Ylitie, Karras and
//! Laine, "Efficient Incoherent Ray Traversal on GPUs Through Compressed Wide BVHs", HPG 2017),
//! built by `obvhs` and then flattened into the GPU-ready buffers of [`SceneAccel`]. The CPU
//! traversal in this module ([`SceneAccel::closest_hit`], [`SceneAccel::any_hit`],
//! [`SceneAccel::volume_intervals`]) walks exactly those buffers and is the reference the WGSL
//! port is tested against; [`reference`](mod@reference) holds brute-force versions that test it in turn.
//!
//! # Buffers
//!
//! * `nodes`: every mesh's BLAS (in `Scene::meshes` order, meshes without triangles skipped), then
//!   the mesh TLAS, then the volume TLAS. Each tree is obvhs's node array copied unchanged except
//!   that **every** node's `child_base_idx` has the tree's first node index added, and **every**
//!   node's `primitive_base_idx` has the tree's first primitive index added (the mesh's first
//!   entry in `triangles` for a BLAS, 0 for both TLASes). Both fields are rebased in all nodes,
//!   including nodes that have no inner or no leaf children (the field is then unused). A tree's
//!   root is its first node (`blas_roots[m]`, `mesh_tlas_root`, `volume_tlas_root`).
//! * `triangles`: all meshes' triangles, each mesh's block in its BLAS's primitive order, i.e.
//!   `triangles[first + j]` is triangle `cwbvh.primitive_indices[j]` of the mesh. Leaf bits
//!   therefore index `triangles` directly; `GpuTriangle::prim` gives the index in `Mesh::indices`.
//! * `mesh_instances` / `volume_instances`: the visible instances in the primitive order of their
//!   TLAS, so TLAS leaf bits index these arrays directly; `GpuInstance::index` gives the index in
//!   `Scene::mesh_instances` / `Scene::volume_instances`.
//!
//! # Node layout (`CwBvhNode`, 80 bytes = 20 little-endian u32 words = 5 `vec4<u32>`)
//!
//! | words | bytes | content |
//! |---|---|---|
//! | 0..3 | 0..12 | `p`: f32 x, y, z, origin of the node's quantisation grid (min corner of its box) |
//! | 3 | 12..16 | `e[0] \| e[1] << 8 \| e[2] << 16 \| imask << 24` |
//! | 4 | 16..20 | `child_base_idx`: absolute node index of the node's first inner child |
//! | 5 | 20..24 | `primitive_base_idx`: absolute index of the node's first leaf primitive |
//! | 6, 7 | 24..32 | `child_meta[0..4]`, `child_meta[4..8]` (byte `i` of a word = child `i % 4`) |
//! | 8, 9 / 10, 11 | 32..48 | `child_min_x[0..8]` / `child_max_x[0..8]` |
//! | 12, 13 / 14, 15 | 48..64 | `child_min_y` / `child_max_y` |
//! | 16, 17 / 18, 19 | 64..80 | `child_min_z` / `child_max_z` |
//!
//! * Grid scale per axis `a`: `scale[a] = bitcast<f32>(e[a] << 23)` (a power of two). Child `i`'s
//!   box is `p + scale * (child_min_*[i], ...)` to `p + scale * (child_max_*[i], ...)`; the
//!   quantised boxes are conservative (rounded outwards).
//! * `imask` bit `i` is set when child slot `i` is an inner node.
//! * `child_meta[i]`: `0` = empty slot. Inner child: `0b001_11sss`, i.e. low 5 bits `24 + i`
//!   (`sss = i`) and high 3 bits `001`. Leaf child: `0bccc_ooooo`, `ooooo` = offset (0..23) of
//!   its first primitive from `primitive_base_idx`, `ccc` = primitive count 1..3 in unary (`001`,
//!   `011`, `111`). A node's leaf primitives are contiguous from `primitive_base_idx`. An inner
//!   child's low 5 bits are always >= 24 and a leaf's < 24, so `imask` and `child_meta` agree.
//! * The inner children of a node are contiguous from `child_base_idx` in slot order: slot `i` is
//!   node `child_base_idx + countOneBits(imask & ((1 << i) - 1))`.
//!
//! # Ray setup (done once in world space and again in each instance's object space)
//!
//! ```text
//! rcp(x)  = 1 / (|x| < 1e-20 ? (x < 0 ? -1e-20 : 1e-20) : x)      // never inf, so never 0*inf
//! inv     = (rcp(d.x), rcp(d.y), rcp(d.z))
//! oct_inv = (d.x < 0 ? 0 : 4) | (d.y < 0 ? 0 : 2) | (d.z < 0 ? 0 : 1)   // 7 - ray octant
//! ```
//! Object space: `o' = world_to_object * (o, 1)`, `d' = world_to_object * (d, 0)`, **not**
//! renormalised, so `t` means the same in both spaces and `t_max` carries over unchanged.
//!
//! # Node test (`intersect_node`): returns the node's hit mask
//!
//! ```text
//! s   = (scale.x, scale.y, scale.z) * inv          // per axis
//! b   = (p - o) * inv
//! pad = NODE_PAD * (abs(b) + 255 * abs(s))         // NODE_PAD = 2^-16, see "epsilons"
//! hits = 0
//! for i in 0..8:
//!     meta = child_meta[i]; if meta == 0: continue
//!     t_lo = (child_min_x[i], child_min_y[i], child_min_z[i]) * s + b   // u8 -> f32
//!     t_hi = (child_max_x[i], child_max_y[i], child_max_z[i]) * s + b
//!     tn = min(t_lo, t_hi) - pad;  tf = max(t_lo, t_hi) + pad           // per axis
//!     t0 = max(tn.x, tn.y, tn.z, t_min);  t1 = min(tf.x, tf.y, tf.z, t_max)
//!     if t0 <= t1:
//!         if imask & (1 << i): hits |= 1 << ((meta & 31) ^ oct_inv)     // = bit 24 + (i ^ oct_inv)
//!         else:                hits |= (meta >> 5) << (meta & 31)       // primitive bits 0..23
//! ```
//! Inner children land in bits 24..31 at `24 + (i ^ oct_inv)`; the builder placed children so
//! that visiting the highest bit first visits them roughly front to back for the ray's octant.
//! `(meta & 31) ^ oct_inv` equals `24 + (i ^ oct_inv)` because `oct_inv < 8`.
//!
//! # Groups and the traversal loop (meshes: TLAS and BLAS on one stack)
//!
//! A group is `(base, bits)` (`vec2<u32>`). A *node group* has inner-child hit bits in 24..31
//! and the node's `imask` in bits 0..7 (needed for the relative index); a node group with no
//! inner hits is dropped at once. A *primitive group* has primitive bits in 0..23 (bits 24..31
//! zero): triangles in a BLAS, instances in a TLAS. So a group with bits 24..31 zero is always a
//! primitive group. `firstbithigh(x) = 31 - countLeadingZeros(x)` (`firstLeadingBit` for u32).
//!
//! ```text
//! if mesh_tlas_root == NONE: return miss
//! world = ray setup(o, d); r = world
//! stack: array<vec2<u32>, 32>; sp = 0
//! tlas_sp = NONE               // stack size when the current BLAS was entered; NONE = in TLAS
//! cur = (mesh_tlas_root, 0x80000000)           // virtual group: bit 31 -> relative index 0
//! loop:
//!     prim = (0, 0)
//!     if cur.bits & 0xff000000 != 0:           // visit the next inner child of `cur`
//!         bit = firstbithigh(cur.bits)
//!         cur.bits &= ~(1 << bit)
//!         slot = (bit - 24) ^ r.oct_inv
//!         child = cur.base + countOneBits(cur.bits & ~(0xffffffff << slot))   // imask bits below slot
//!         if cur.bits & 0xff000000 != 0: stack[sp++] = cur
//!         h = intersect_node(nodes[child], r, t_min, t_max)
//!         cur  = h & 0xff000000 != 0 ? (node.child_base_idx, (h & 0xff000000) | node.imask) : (0, 0)
//!         prim = (node.primitive_base_idx, h & 0x00ffffff)
//!     else:                                    // a primitive group (popped) or nothing
//!         prim = cur; cur = (0, 0)
//!     while prim.bits != 0:
//!         k = firstbithigh(prim.bits); prim.bits &= ~(1 << k); idx = prim.base + k
//!         if tlas_sp == NONE:                  // TLAS leaf: enter mesh_instances[idx]
//!             if cur.bits & 0xff000000 != 0: stack[sp++] = cur
//!             if prim.bits != 0:             stack[sp++] = prim
//!             tlas_sp = sp; inst = idx
//!             r = ray setup(world_to_object * (o, 1), world_to_object * (d, 0))
//!             cur = (mesh_instances[idx].blas_root, 0x80000000); prim.bits = 0   // leaves the while
//!         else:                                // BLAS leaf: triangles[idx]
//!             if moller_trumbore(triangles[idx], r, t_min, t_max) hits at t:
//!                 t_max = t; record (t, u, v, inst, idx); if any-hit: return hit
//!     if cur.bits == 0:                        // both masks empty: refill from the stack
//!         if sp == tlas_sp: tlas_sp = NONE; r = world      // BLAS finished
//!         if sp == 0: break
//!         cur = stack[--sp]
//! ```
//! (`cur.bits == 0` here is the same as `cur.bits & 0xff000000 == 0` because node groups without
//! inner hits are dropped; the CPU code tests the high byte.) Order of the two pushes on instance
//! entry: the node group first, the remaining instances of the same leaf on top, so they are
//! tried next.
//!
//! Volumes use the same loop over the volume TLAS without the BLAS part: each instance bit
//! transforms the ray into the unit cube and clips the slab interval (see
//! [`SceneAccel::volume_intervals`]); primitive groups are never pushed there.
//!
//! # Stack size
//!
//! With the root at depth 0 and `D` the deepest inner node, a traversal holds at most `D`
//! entries within one tree; entering an instance adds at most 2 (the node group and the rest of
//! the leaf). So the mesh traversal needs at most `mesh_tlas_depth + 2 + max_blas_depth`
//! entries and the volume traversal `volume_tlas_depth`. Typical BLAS depths are 4..8 and a
//! TLAS over a few instances 0..3, but PLOC chains coincident primitives (duplicate faces, a
//! fan polygon, instances at one place) into trees of depth 30 and more: any tree deeper than
//! `(stack_size - 2) / 2` is rebuilt by [`bounded`] (a Morton-ordered median split: `ceil(log2 n)`
//! binary levels, about a third of that once collapsed 8 wide; 3 for 300 triangles).
//! [`SceneAccel::build`] still checks the bound and fails with [`AccelError::TooDeep`] when a
//! smaller `stack_size` is asked for than the trees need.
//!
//! # Triangle test and epsilons
//!
//! Möller–Trumbore in object space, two-sided (no backface culling), on `v0, e1 = v1 - v0,
//! e2 = v2 - v0`:
//! ```text
//! pv = cross(d, e2); det = dot(e1, pv)
//! if |det| < 1e-30: miss                  // parallel or degenerate; keeps 1/det finite (no denormals)
//! inv_det = 1 / det; tv = o - v0
//! u = dot(tv, pv) * inv_det;  qv = cross(tv, e1)
//! v = dot(d, qv) * inv_det;   t = dot(e2, qv) * inv_det
//! hit iff u >= 0 && v >= 0 && u + v <= 1 && t > t_min && t < t_max
//! ```
//! The barycentric bounds are inclusive with no epsilon, so a ray through a shared edge hits at
//! least one of the two triangles (up to rounding). `t` is strictly inside `(t_min, t_max)`;
//! callers avoid self-intersection with `t_min` (no built-in offset). Hit point:
//! `v0 + u * e1 + v * e2` (object space) = `o + t * d` (world space).
//!
//! The node test is conservative: `NODE_PAD = 2^-16` widens each slab by a relative amount of the
//! terms it is computed from, which covers the rounding of the quantised test and the
//! world/object transform round trip (TLAS boxes are additionally grown by 1e-5 of their size and
//! distance from the origin), so no triangle that the exact test accepts is culled. This only
//! costs a few extra node visits.
//!
//! # Transforms
//!
//! `GpuInstance` rows `r0, r1, r2` of an affine 3x4 map: `p' = (dot(r0.xyz, p) + r0.w, ...)`,
//! vectors without the `w` column. Mesh instance: object = the mesh's coordinates,
//! `object_to_world = instance.transform`. Volume instance: object = the unit texture cube
//! `[0,1]^3`, `object_to_world = instance.transform * volume.unit_to_world()`. `world_to_object`
//! is the inverse computed in f64 and rounded to f32. TLAS primitive boxes are the world AABBs of
//! the 8 transformed corners of the BLAS root bounds (meshes) or of the unit cube (volumes).

pub mod bounded;
pub mod budget;
mod build;
mod check;
mod cwbvh_build;
mod depth;
pub mod molecules;
#[doc(hidden)]
pub mod reference;
mod split_convert;
mod traverse;

use std::time::Duration;

use glam::{DMat4, Mat4, Vec3, Vec4};
pub use obvhs::cwbvh::node::CwBvhNode;
pub use obvhs::BvhBuildParams;

pub use molecules::{GpuCylinder, GpuSphere, MoleculeHit, MOLECULE_INSTANCE_FLAG, PRIM_CYLINDER, PRIM_INDEX};
pub use traverse::TraceStats;

/// Entries of the fixed-size traversal stack the GPU uses (`array<vec2<u32>, 32>`). The build
/// fails if a traversal could need more (see the module docs, "Stack size").
pub const TRAVERSAL_STACK_SIZE: usize = 32;

/// "No node / no index" marker (`0xffffffff`).
pub const INVALID: u32 = u32::MAX;

/// Mask bits of the group that starts a traversal at a root node: bit 31 alone, which decodes to
/// relative index 0 for any `oct_inv`.
pub const ROOT_GROUP_BITS: u32 = 0x8000_0000;

/// Relative slab padding of the node test (2^-16); see the module docs.
pub const NODE_PAD: f32 = 1.0 / 65536.0;

/// `|det|` below this is a miss in the triangle test.
pub const DET_EPSILON: f32 = 1e-30;

/// Direction components with `|x|` below this are replaced by `±RCP_CLAMP` before taking `1/x`.
pub const RCP_CLAMP: f32 = 1e-20;

/// Relative growth of TLAS primitive boxes (of their extent and of their distance from the
/// origin) so that world/object rounding never culls a hit.
pub const TLAS_BOX_PAD: f32 = 1e-5;

const _: () = assert!(std::mem::size_of::<CwBvhNode>() == 80);
const _: () = assert!(std::mem::size_of::<GpuTriangle>() == 48);
const _: () = assert!(std::mem::size_of::<GpuInstance>() == 112);
const _: () = assert!(std::mem::offset_of!(CwBvhNode, e) == 12);
const _: () = assert!(std::mem::offset_of!(CwBvhNode, imask) == 15);
const _: () = assert!(std::mem::offset_of!(CwBvhNode, child_base_idx) == 16);
const _: () = assert!(std::mem::offset_of!(CwBvhNode, primitive_base_idx) == 20);
const _: () = assert!(std::mem::offset_of!(CwBvhNode, child_meta) == 24);
const _: () = assert!(std::mem::offset_of!(CwBvhNode, child_min_x) == 32);
const _: () = assert!(std::mem::offset_of!(CwBvhNode, child_max_x) == 40);
const _: () = assert!(std::mem::offset_of!(CwBvhNode, child_min_y) == 48);
const _: () = assert!(std::mem::offset_of!(CwBvhNode, child_max_y) == 56);
const _: () = assert!(std::mem::offset_of!(CwBvhNode, child_min_z) == 64);
const _: () = assert!(std::mem::offset_of!(CwBvhNode, child_max_z) == 72);
const _: () = assert!(std::mem::offset_of!(GpuTriangle, prim) == 12);
const _: () = assert!(std::mem::offset_of!(GpuTriangle, e1) == 16);
const _: () = assert!(std::mem::offset_of!(GpuTriangle, mesh) == 28);
const _: () = assert!(std::mem::offset_of!(GpuTriangle, e2) == 32);
const _: () = assert!(std::mem::offset_of!(GpuInstance, object_to_world) == 48);
const _: () = assert!(std::mem::offset_of!(GpuInstance, blas_root) == 96);
const _: () = assert!(std::mem::offset_of!(GpuInstance, index) == 100);
const _: () = assert!(std::mem::offset_of!(GpuInstance, kind_data) == 104);
const _: () = assert!(std::mem::offset_of!(GpuInstance, flags) == 108);

crate::gpu_struct! {
    /// One triangle in object space, 48 bytes, in BVH primitive order.
    pub struct GpuTriangle as "Triangle" {
        /// First vertex, object space (the mesh's own coordinates).
        pub v0: [f32; 3],
        /// Index of the triangle in its `Mesh::indices`.
        pub prim: u32,
        /// Edge `v1 - v0`, object space.
        pub e1: [f32; 3],
        /// Index of the mesh in `Scene::meshes`.
        pub mesh: u32,
        /// Edge `v2 - v0`, object space.
        pub e2: [f32; 3],
        /// Always 0.
        pub _pad: u32,
    }
}

crate::gpu_struct! {
    /// One visible instance, 112 bytes: rows of 3x4 affine maps.
    pub struct GpuInstance as "Instance" {
        /// Rows of the affine 3x4 world-to-object map (the inverse of `object_to_world`):
        /// `p_obj.x = dot(row0.xyz, p) + row0.w`, and so on; directions leave out `w`.
        pub world_to_object: [[f32; 4]; 3],
        /// Rows of the affine 3x4 object-to-world map: the instance transform for meshes,
        /// `transform * volume.unit_to_world()` for volumes (object space = unit cube).
        pub object_to_world: [[f32; 4]; 3],
        /// Node index of the mesh's or molecule's BLAS root; `INVALID` for volumes.
        pub blas_root: u32,
        /// Index into `Scene::mesh_instances`, `Scene::volume_instances` or `Scene::molecule_instances`.
        pub index: u32,
        /// Mesh index (`Scene::meshes`) for meshes, volume index (`Scene::volumes`) for volumes, the assembly copy for molecules.
        pub kind_data: u32,
        /// Meshes: material override + 1 (0 = none); molecules: `MOLECULE_INSTANCE_FLAG` | first material.
        pub flags: u32,
    }
}

impl GpuInstance {
    /// World point to object space.
    #[inline]
    pub fn to_object_point(&self, p: Vec3) -> Vec3 {
        xform_point(&self.world_to_object, p)
    }
    /// World vector to object space (not renormalised).
    #[inline]
    pub fn to_object_vector(&self, v: Vec3) -> Vec3 {
        xform_vector(&self.world_to_object, v)
    }
    /// Object point to world space.
    #[inline]
    pub fn to_world_point(&self, p: Vec3) -> Vec3 {
        xform_point(&self.object_to_world, p)
    }
    /// Object vector to world space.
    #[inline]
    pub fn to_world_vector(&self, v: Vec3) -> Vec3 {
        xform_vector(&self.object_to_world, v)
    }
}

/// Applies the affine map given by 3 rows to a point.
#[inline]
pub fn xform_point(rows: &[[f32; 4]; 3], p: Vec3) -> Vec3 {
    let r = |i: usize| Vec4::from_array(rows[i]);
    Vec3::new(r(0).truncate().dot(p) + rows[0][3], r(1).truncate().dot(p) + rows[1][3], r(2).truncate().dot(p) + rows[2][3])
}

/// Applies the linear part of the affine map given by 3 rows to a vector.
#[inline]
pub fn xform_vector(rows: &[[f32; 4]; 3], v: Vec3) -> Vec3 {
    let r = |i: usize| Vec3::new(rows[i][0], rows[i][1], rows[i][2]);
    Vec3::new(r(0).dot(v), r(1).dot(v), r(2).dot(v))
}

/// Rows of an affine 3x4 map, as stored in [`GpuInstance`].
pub type AffineRows = [[f32; 4]; 3];

/// The first three rows of an affine matrix (glam is column-major).
pub fn affine_rows(m: Mat4) -> AffineRows {
    [m.row(0).to_array(), m.row(1).to_array(), m.row(2).to_array()]
}

/// `(object_to_world, world_to_object)` rows for an object-to-world matrix, checking that it is
/// affine, finite and invertible; the inverse is computed in f64.
pub fn instance_matrices(object_to_world: DMat4) -> Result<(AffineRows, AffineRows), &'static str> {
    let m = object_to_world;
    if !m.is_finite() {
        return Err("transform is not finite");
    }
    let last = m.row(3);
    if last != glam::DVec4::new(0.0, 0.0, 0.0, 1.0) {
        return Err("transform is not affine (last row is not 0 0 0 1)");
    }
    let det = m.determinant();
    let cols = m.x_axis.truncate().length() * m.y_axis.truncate().length() * m.z_axis.truncate().length();
    if det == 0.0 || det.is_nan() || det.abs() <= 1e-12 * cols {
        return Err("transform is singular");
    }
    let inv = m.inverse();
    let (o2w, w2o) = (m.as_mat4(), inv.as_mat4());
    if !o2w.is_finite() || !w2o.is_finite() {
        return Err("transform or its inverse does not fit in f32");
    }
    Ok((affine_rows(o2w), affine_rows(w2o)))
}

/// A closest (or any) triangle hit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TriHit {
    /// Ray parameter: the hit point is `origin + t * dir` (world) and the same `t` in object space.
    pub t: f32,
    /// Barycentric weight of `v1` (object point = `v0 + u * e1 + v * e2`).
    pub u: f32,
    /// Barycentric weight of `v2`.
    pub v: f32,
    /// Index into `Scene::mesh_instances`.
    pub instance: u32,
    /// Index of the triangle in `Mesh::indices`.
    pub triangle: u32,
    /// Index into `Scene::meshes`.
    pub mesh: u32,
}

/// The part of a ray inside one volume instance's box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VolumeInterval {
    /// Index into `Scene::volume_instances`.
    pub instance: u32,
    /// Entry parameter, `>= t_min` (equal to it when the ray starts inside the box).
    pub t_enter: f32,
    /// Exit parameter, `<= t_max`; always `> t_enter`.
    pub t_exit: f32,
}

/// Which kind of instance an error is about.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InstanceKind {
    Mesh,
    Volume,
    Molecule,
}

impl std::fmt::Display for InstanceKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            InstanceKind::Mesh => "mesh",
            InstanceKind::Volume => "volume",
            InstanceKind::Molecule => "molecule",
        })
    }
}

/// Why [`SceneAccel::build`] failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AccelError {
    #[error("mesh {mesh} ({name}): vertex {vertex} is NaN or infinite")]
    NonFiniteVertex { mesh: usize, name: String, vertex: usize },
    #[error("mesh {mesh} ({name}): triangle {triangle} indexes vertex {index} but there are {vertex_count}")]
    IndexOutOfRange { mesh: usize, name: String, triangle: usize, index: u32, vertex_count: usize },
    #[error("{kind} instance {instance} names {kind} {target} but the scene has {count}")]
    BadReference { kind: InstanceKind, instance: usize, target: usize, count: usize },
    #[error("{kind} instance {instance}: {reason}")]
    BadTransform { kind: InstanceKind, instance: usize, reason: &'static str },
    #[error("{what} is too deep: its traversal needs {needed} stack entries but the stack holds {stack_size}")]
    TooDeep { what: String, needed: usize, stack_size: usize },
    #[error("molecule instance {instance}: {reason}")]
    BadMolecule { instance: usize, reason: String },
    #[error("too many {0} for 32-bit indices")]
    TooLarge(&'static str),
    /// Refused from the counts, before anything was built (see [`budget`]).
    #[error("{0}")]
    Budget(#[from] budget::BudgetError),
}

/// Build settings. [`AccelParams::default`] is what [`SceneAccel::build`] uses.
#[derive(Clone, Copy, Debug)]
pub struct AccelParams {
    /// obvhs preset for each BLAS (default `BvhBuildParams::medium_build()`); `pre_split` is
    /// always turned off (every triangle must be in exactly one leaf).
    pub blas: BvhBuildParams,
    /// obvhs preset for the two TLASes (default `BvhBuildParams::medium_build()`).
    pub tlas: BvhBuildParams,
    /// obvhs preset for each molecule BLAS (default `BvhBuildParams::fast_build()`: molecules
    /// reach millions of primitives and are rebuilt when a representation changes).
    pub molecule_blas: BvhBuildParams,
    /// Stack entries available to the traversal (default [`TRAVERSAL_STACK_SIZE`]).
    pub stack_size: usize,
    /// Build BLASes of different meshes on several threads (default true).
    pub parallel: bool,
}

impl Default for AccelParams {
    fn default() -> Self {
        Self {
            blas: BvhBuildParams::medium_build(),
            tlas: BvhBuildParams::medium_build(),
            molecule_blas: BvhBuildParams::fast_build(),
            stack_size: TRAVERSAL_STACK_SIZE,
            parallel: true,
        }
    }
}

/// Per-mesh BLAS facts.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BlasStats {
    /// Index in `Scene::meshes`.
    pub mesh: usize,
    /// Root node index (first node of the tree).
    pub root: u32,
    pub node_count: u32,
    /// First entry in `SceneAccel::triangles`.
    pub first_triangle: u32,
    /// Entries in `SceneAccel::triangles`: the mesh's triangle count, or more with a preset that
    /// uses spatial splits (`pre_split`, e.g. `slow_build`), which can list a triangle in several
    /// leaves (the default presets do not).
    pub triangle_count: u32,
    /// Depth of the deepest inner node (root = 0).
    pub depth: u32,
    /// obvhs core build time (PLOC + reinsertion + conversion) of this tree.
    pub build_time: Duration,
}

/// Build statistics.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct AccelStats {
    /// Wall time of the whole build (BLASes, TLASes and flattening).
    pub build_time: Duration,
    /// Wall time of all BLAS builds (several threads when `AccelParams::parallel`).
    pub blas_build_time: Duration,
    /// Wall time of the two TLAS builds.
    pub tlas_build_time: Duration,
    /// One entry per mesh that has triangles, in `Scene::meshes` order.
    pub blas: Vec<BlasStats>,
    pub blas_node_count: u32,
    pub mesh_tlas_node_count: u32,
    pub volume_tlas_node_count: u32,
    /// Deepest BLAS (root = 0); 0 without meshes.
    pub max_blas_depth: u32,
    /// Depth of the mesh TLAS; 0 when absent.
    pub mesh_tlas_depth: u32,
    /// Depth of the volume TLAS; 0 when absent.
    pub volume_tlas_depth: u32,
    /// Bound on the stack entries a mesh traversal uses (`mesh_tlas_depth + 2 + max_blas_depth`
    /// of the BLASes that have visible instances; 0 without mesh instances).
    pub mesh_stack_needed: u32,
    /// Bound on the stack entries a volume traversal uses (`volume_tlas_depth`).
    pub volume_stack_needed: u32,
    /// Nodes of all molecule BLASes.
    pub molecule_blas_node_count: u32,
    pub molecule_tlas_node_count: u32,
    /// Deepest molecule BLAS; 0 without molecules.
    pub max_molecule_blas_depth: u32,
    pub molecule_tlas_depth: u32,
    /// `molecule_tlas_depth + 2 + max_molecule_blas_depth` (0 without molecule instances). The
    /// surface traversal runs the mesh group and then the molecule group on one empty stack, so
    /// it needs the larger of this and `mesh_stack_needed`.
    pub molecule_stack_needed: u32,
    /// Wall time of the molecule group (representations to primitives, BLASes, TLAS).
    pub molecule_build_time: Duration,
    /// Part of it spent turning representations into spheres and cylinders.
    pub molecule_geometry_time: Duration,
    /// Part of it spent checking the primitives and computing their boxes.
    pub molecule_boxes_time: Duration,
    /// Part of it spent in obvhs building the molecule BLASes (and the bounded-depth fallback).
    pub molecule_blas_time: Duration,
    /// Part of it spent writing the primitives in BLAS order (`spheres`, `cylinders`,
    /// `prim_refs`) and appending the nodes.
    pub molecule_flatten_time: Duration,
}

/// Per molecule-instance BLAS facts.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MoleculeBlasStats {
    /// Index in `Scene::molecule_instances` of the first instance that uses it (instances of
    /// one molecule with equal representations share their BLASes).
    pub instance: usize,
    pub root: u32,
    pub node_count: u32,
    /// First entry in `SceneAccel::prim_refs`.
    pub first_ref: u32,
    pub sphere_count: u32,
    pub cylinder_count: u32,
    pub depth: u32,
}

/// The flattened two-level BVH; see the module docs for the layout and traversal.
#[derive(Clone, Debug, Default)]
pub struct SceneAccel {
    /// Every BLAS, then the mesh TLAS, then the volume TLAS, indices rebased (module docs).
    pub nodes: Vec<CwBvhNode>,
    /// All meshes' triangles, each mesh's block in its BLAS primitive order.
    pub triangles: Vec<GpuTriangle>,
    /// Visible mesh instances (of meshes with triangles) in mesh-TLAS primitive order.
    pub mesh_instances: Vec<GpuInstance>,
    /// Visible volume instances in volume-TLAS primitive order.
    pub volume_instances: Vec<GpuInstance>,
    /// Node index of the mesh TLAS root; `INVALID` when there are no mesh instances.
    pub mesh_tlas_root: u32,
    /// Node index of the volume TLAS root; `INVALID` when there are no volume instances.
    pub volume_tlas_root: u32,
    /// BLAS root node per `Scene::meshes` entry; `INVALID` for meshes without triangles.
    pub blas_roots: Vec<u32>,
    /// Molecule group (see [`molecules`]): spheres and cylinders of every molecule BLAS.
    pub spheres: Vec<GpuSphere>,
    pub cylinders: Vec<GpuCylinder>,
    /// Leaf primitive references of the molecule BLASes (`PRIM_CYLINDER | index` or an index).
    pub prim_refs: Vec<u32>,
    /// One entry per (visible molecule instance, assembly copy), in molecule-TLAS order.
    pub molecule_instances: Vec<GpuInstance>,
    /// Node index of the molecule TLAS root; `INVALID` without molecule instances.
    pub molecule_tlas_root: u32,
    /// One entry per molecule BLAS (per distinct molecule, representations and assembly part
    /// with primitives).
    pub molecule_blas: Vec<MoleculeBlasStats>,
    pub stats: AccelStats,
}

impl SceneAccel {
    /// Builds every BLAS and both TLASes with [`AccelParams::default`].
    pub fn build(scene: &crate::Scene) -> Result<SceneAccel, AccelError> {
        Self::build_with(scene, &AccelParams::default())
    }

    /// Builds with explicit settings.
    pub fn build_with(scene: &crate::Scene, params: &AccelParams) -> Result<SceneAccel, AccelError> {
        build::build(scene, params)
    }

    /// Entries in `triangles`.
    pub fn triangle_count(&self) -> usize {
        self.triangles.len()
    }
    /// Entries in `nodes` (all trees).
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }
    /// Visible mesh instances.
    pub fn mesh_instance_count(&self) -> usize {
        self.mesh_instances.len()
    }
    /// Visible volume instances.
    pub fn volume_instance_count(&self) -> usize {
        self.volume_instances.len()
    }
    /// Whether nothing can be hit (no mesh, molecule or volume instance).
    pub fn is_empty(&self) -> bool {
        self.mesh_tlas_root == INVALID && self.volume_tlas_root == INVALID && self.molecule_tlas_root == INVALID
    }
    /// Whether a surface (triangle or molecule primitive) can be hit.
    pub fn has_surfaces(&self) -> bool {
        self.mesh_tlas_root != INVALID || self.molecule_tlas_root != INVALID
    }

    /// `nodes` as bytes for upload (80 bytes per node).
    pub fn node_bytes(&self) -> &[u8] {
        bytemuck::cast_slice(&self.nodes)
    }
    /// `triangles` as bytes (48 per triangle).
    pub fn triangle_bytes(&self) -> &[u8] {
        bytemuck::cast_slice(&self.triangles)
    }
    /// `mesh_instances` as bytes (112 per instance).
    pub fn mesh_instance_bytes(&self) -> &[u8] {
        bytemuck::cast_slice(&self.mesh_instances)
    }
    /// `volume_instances` as bytes (112 per instance).
    pub fn volume_instance_bytes(&self) -> &[u8] {
        bytemuck::cast_slice(&self.volume_instances)
    }
    /// GPU bytes of the molecule group: spheres, cylinders, references and instances.
    pub fn molecule_bytes(&self) -> usize {
        std::mem::size_of_val(&self.spheres[..])
            + std::mem::size_of_val(&self.cylinders[..])
            + 4 * self.prim_refs.len()
            + std::mem::size_of_val(&self.molecule_instances[..])
    }

    /// Total bytes of the four buffers (any of which may be empty: pad before creating GPU
    /// buffers if zero-sized bindings are not allowed).
    pub fn gpu_bytes(&self) -> usize {
        self.node_bytes().len() + self.triangle_bytes().len() + self.mesh_instance_bytes().len() + self.volume_instance_bytes().len()
    }

    /// Closest triangle hit with `t` in `(t_min, t_max)`; `dir` need not be normalised.
    pub fn closest_hit(&self, origin: Vec3, dir: Vec3, t_min: f32, t_max: f32) -> Option<TriHit> {
        self.trace_meshes(origin, dir, t_min, t_max, false).0
    }

    /// Whether any triangle is hit with `t` in `(t_min, t_max)` (stops at the first hit found).
    pub fn any_hit(&self, origin: Vec3, dir: Vec3, t_min: f32, t_max: f32) -> bool {
        self.trace_meshes(origin, dir, t_min, t_max, true).0.is_some()
    }

    /// [`closest_hit`](Self::closest_hit) (or, with `any_hit`, the first hit found) plus
    /// traversal counters.
    pub fn trace_with_stats(&self, origin: Vec3, dir: Vec3, t_min: f32, t_max: f32, any_hit: bool) -> (Option<TriHit>, TraceStats) {
        self.trace_meshes(origin, dir, t_min, t_max, any_hit)
    }

    /// Closest molecule primitive hit with `t` in `(t_min, t_max)` (the molecule group alone).
    pub fn closest_molecule_hit(&self, origin: Vec3, dir: Vec3, t_min: f32, t_max: f32) -> Option<MoleculeHit> {
        self.trace_molecules(origin, dir, t_min, t_max, false).0
    }

    /// [`closest_molecule_hit`](Self::closest_molecule_hit) (or, with `any_hit`, the first hit
    /// found) plus traversal counters.
    pub fn trace_molecules_with_stats(&self, origin: Vec3, dir: Vec3, t_min: f32, t_max: f32, any_hit: bool) -> (Option<MoleculeHit>, TraceStats) {
        self.trace_molecules(origin, dir, t_min, t_max, any_hit)
    }

    /// Every volume instance box the ray crosses: the interval `[t_enter, t_exit]` of the ray
    /// inside the box (object-space unit cube, so rotated, sheared and scaled boxes are exact),
    /// clipped to `[t_min, t_max]`, kept when `t_enter < t_exit`, sorted by `t_enter` (then by
    /// instance). A ray starting inside a box gets `t_enter = t_min`.
    pub fn volume_intervals(&self, origin: Vec3, dir: Vec3, t_min: f32, t_max: f32) -> Vec<VolumeInterval> {
        self.trace_volumes(origin, dir, t_min, t_max).0
    }

    /// [`volume_intervals`](Self::volume_intervals) plus traversal counters.
    pub fn volume_intervals_with_stats(&self, origin: Vec3, dir: Vec3, t_min: f32, t_max: f32) -> (Vec<VolumeInterval>, TraceStats) {
        self.trace_volumes(origin, dir, t_min, t_max)
    }

    /// Checks the flattened layout: every tree's child indices stay inside the tree, primitive
    /// ranges inside their array, each BLAS reaches each of its triangles exactly once and each
    /// TLAS each instance exactly once, and the recorded depths. For tests.
    #[doc(hidden)]
    pub fn check_layout(&self) -> Result<(), String> {
        check::check_layout(self)
    }
}
