//! CPU traversal over the flattened buffers: the reference the WGSL port follows line by line
//! (see the module docs of `accel` for the pseudo-code).

use glam::{UVec2, Vec3};

use super::molecules::{primitive_interval, MoleculeHit};
use super::{CwBvhNode, GpuTriangle, SceneAccel, TriHit, VolumeInterval, DET_EPSILON, INVALID, NODE_PAD, RCP_CLAMP, ROOT_GROUP_BITS, TRAVERSAL_STACK_SIZE};

/// Counters of one traversal.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct TraceStats {
    /// Nodes whose children were tested (TLAS and BLAS).
    pub nodes_visited: u32,
    /// Triangles tested.
    pub triangles_tested: u32,
    /// Instances entered (meshes) or instance boxes tested (volumes).
    pub instances_visited: u32,
    /// Most stack entries in use at once.
    pub max_stack: u32,
}

/// A hit of [`SceneAccel::trace_two_level`]: (t, a, b, instance slot, primitive index).
type GroupHit = (f32, f32, f32, u32, u32);

/// Inner-child bits of a group's mask.
const INNER_BITS: u32 = 0xff00_0000;
/// Primitive bits of a group's mask.
const PRIM_BITS: u32 = 0x00ff_ffff;

/// A ray prepared for node tests in one space.
#[derive(Clone, Copy, Debug)]
pub(crate) struct RayState {
    pub o: Vec3,
    pub d: Vec3,
    pub inv: Vec3,
    /// 7 - octant: bit 2 set when d.x >= 0, bit 1 for y, bit 0 for z.
    pub oct_inv: u32,
}

/// `1 / x`, with `|x| < RCP_CLAMP` replaced by `±RCP_CLAMP` (`-0.0` counts as positive).
#[inline]
pub(crate) fn safe_rcp(x: f32) -> f32 {
    if x.abs() < RCP_CLAMP {
        1.0 / if x < 0.0 { -RCP_CLAMP } else { RCP_CLAMP }
    } else {
        1.0 / x
    }
}

impl RayState {
    #[inline]
    pub(crate) fn new(o: Vec3, d: Vec3) -> Self {
        let inv = Vec3::new(safe_rcp(d.x), safe_rcp(d.y), safe_rcp(d.z));
        let oct_inv = (if d.x < 0.0 { 0 } else { 4 }) | (if d.y < 0.0 { 0 } else { 2 }) | (if d.z < 0.0 { 0 } else { 1 });
        Self { o, d, inv, oct_inv }
    }
}

/// `31 - leading_zeros(x)`; `x != 0`.
#[inline]
fn firstbithigh(x: u32) -> u32 {
    31 - x.leading_zeros()
}

/// The hit mask of a node's children for `r` within `[t_min, t_max]` (slabs padded by
/// `NODE_PAD`): inner children at bit `24 + (slot ^ oct_inv)`, leaf primitives at their offset
/// from `primitive_base_idx` (bits 0..23).
#[inline]
pub(crate) fn intersect_node(n: &CwBvhNode, r: &RayState, t_min: f32, t_max: f32) -> u32 {
    let scale = Vec3::new(f32::from_bits((n.e[0] as u32) << 23), f32::from_bits((n.e[1] as u32) << 23), f32::from_bits((n.e[2] as u32) << 23));
    let s = scale * r.inv;
    let b = (n.p - r.o) * r.inv;
    let pad = NODE_PAD * (b.abs() + 255.0 * s.abs());
    let mut hits = 0u32;
    for i in 0..8 {
        let meta = n.child_meta[i] as u32;
        if meta == 0 {
            continue;
        }
        let q_lo = Vec3::new(n.child_min_x[i] as f32, n.child_min_y[i] as f32, n.child_min_z[i] as f32);
        let q_hi = Vec3::new(n.child_max_x[i] as f32, n.child_max_y[i] as f32, n.child_max_z[i] as f32);
        let t_lo = q_lo * s + b;
        let t_hi = q_hi * s + b;
        let tn = t_lo.min(t_hi) - pad;
        let tf = t_lo.max(t_hi) + pad;
        let t0 = tn.x.max(tn.y).max(tn.z.max(t_min));
        let t1 = tf.x.min(tf.y).min(tf.z.min(t_max));
        if t0 <= t1 {
            if (n.imask as u32 >> i) & 1 != 0 {
                hits |= 1 << ((meta & 31) ^ r.oct_inv);
            } else {
                hits |= (meta >> 5) << (meta & 31);
            }
        }
    }
    hits
}

/// Two-sided Möller–Trumbore: `(t, u, v)` when `t` is in `(t_min, t_max)`.
#[inline]
pub(crate) fn intersect_triangle(tri: &GpuTriangle, o: Vec3, d: Vec3, t_min: f32, t_max: f32) -> Option<(f32, f32, f32)> {
    let (v0, e1, e2) = (Vec3::from(tri.v0), Vec3::from(tri.e1), Vec3::from(tri.e2));
    let pv = d.cross(e2);
    let det = e1.dot(pv);
    // Also rejects NaN.
    if det.abs() < DET_EPSILON || det.is_nan() {
        return None;
    }
    let inv_det = 1.0 / det;
    let tv = o - v0;
    let u = tv.dot(pv) * inv_det;
    let qv = tv.cross(e1);
    let v = d.dot(qv) * inv_det;
    let t = e2.dot(qv) * inv_det;
    if u >= 0.0 && v >= 0.0 && u + v <= 1.0 && t > t_min && t < t_max {
        Some((t, u, v))
    } else {
        None
    }
}

/// Slab interval `(t_near, t_far)` of the ray `o + t d` with the unit cube `[0,1]^3`.
#[inline]
pub(crate) fn unit_box_interval(o: Vec3, d: Vec3) -> (f32, f32) {
    let inv = Vec3::new(safe_rcp(d.x), safe_rcp(d.y), safe_rcp(d.z));
    let a = (Vec3::ZERO - o) * inv;
    let b = (Vec3::ONE - o) * inv;
    let lo = a.min(b);
    let hi = a.max(b);
    (lo.x.max(lo.y).max(lo.z), hi.x.min(hi.y).min(hi.z))
}

/// The fixed-size traversal stack.
struct Stack {
    items: [UVec2; TRAVERSAL_STACK_SIZE],
    sp: usize,
    max: usize,
}

impl Stack {
    fn new() -> Self {
        Self { items: [UVec2::ZERO; TRAVERSAL_STACK_SIZE], sp: 0, max: 0 }
    }
    #[inline]
    fn push(&mut self, g: UVec2) {
        // Overflow panics: the build guarantees it cannot happen (see "Stack size").
        self.items[self.sp] = g;
        self.sp += 1;
        self.max = self.max.max(self.sp);
    }
    #[inline]
    fn pop(&mut self) -> UVec2 {
        self.sp -= 1;
        self.items[self.sp]
    }
}

/// Takes the next (highest-priority) inner child out of node group `cur`, pushing what is left;
/// returns its node index.
#[inline]
fn next_child(cur: &mut UVec2, stack: &mut Stack, oct_inv: u32) -> u32 {
    let bit = firstbithigh(cur.y);
    cur.y &= !(1u32 << bit);
    let slot = (bit - 24) ^ oct_inv;
    // Bits below `slot` (< 8) are the node's imask bits: inner children stored before this one.
    let child = cur.x + (cur.y & !(0xffff_ffffu32 << slot)).count_ones();
    if cur.y & INNER_BITS != 0 {
        stack.push(*cur);
    }
    child
}

/// Node group and primitive group of a visited node.
#[inline]
fn groups(n: &CwBvhNode, hits: u32) -> (UVec2, UVec2) {
    let cur = if hits & INNER_BITS != 0 { UVec2::new(n.child_base_idx, (hits & INNER_BITS) | n.imask as u32) } else { UVec2::ZERO };
    (cur, UVec2::new(n.primitive_base_idx, hits & PRIM_BITS))
}

impl SceneAccel {
    /// Two-level traversal of one surface group (meshes or molecules): TLAS and BLASes on one
    /// stack. `instances[idx - inst_base]` is the instance a TLAS leaf `idx` enters; `leaf(prim,
    /// instance slot, ray, t_min, t_max)` tests one BLAS primitive and returns `(t, a, b)` for a
    /// hit strictly inside `(t_min, t_max)`. Returns the closest (or, with `any`, the first) hit
    /// as `(t, a, b, instance slot, primitive index)`.
    #[allow(clippy::too_many_arguments)]
    fn trace_two_level<L>(
        &self,
        root: u32,
        instances: &[super::GpuInstance],
        inst_base: u32,
        origin: Vec3,
        dir: Vec3,
        t_min: f32,
        t_max: f32,
        any: bool,
        mut leaf: L,
    ) -> (Option<GroupHit>, TraceStats)
    where
        L: FnMut(u32, u32, &RayState, f32, f32) -> Option<(f32, f32, f32)>,
    {
        let mut st = TraceStats::default();
        if root == INVALID {
            return (None, st);
        }
        let mut t_max = t_max;
        let world = RayState::new(origin, dir);
        let mut r = world;
        let mut stack = Stack::new();
        let mut tlas_sp = usize::MAX; // stack size when the current BLAS was entered; MAX = in TLAS
        let mut inst = 0u32; // current instance slot
        let mut best = None;
        let mut cur = UVec2::new(root, ROOT_GROUP_BITS);
        loop {
            let mut prim;
            if cur.y & INNER_BITS != 0 {
                let ni = next_child(&mut cur, &mut stack, r.oct_inv);
                let n = &self.nodes[ni as usize];
                st.nodes_visited += 1;
                let hits = intersect_node(n, &r, t_min, t_max);
                (cur, prim) = groups(n, hits);
            } else {
                prim = cur;
                cur = UVec2::ZERO;
            }
            while prim.y != 0 {
                let k = firstbithigh(prim.y);
                prim.y &= !(1u32 << k);
                let idx = prim.x + k;
                if tlas_sp == usize::MAX {
                    // TLAS leaf: enter the instance's BLAS in object space.
                    if cur.y & INNER_BITS != 0 {
                        stack.push(cur);
                    }
                    if prim.y != 0 {
                        stack.push(prim);
                    }
                    tlas_sp = stack.sp;
                    inst = idx - inst_base;
                    let gi = &instances[inst as usize];
                    st.instances_visited += 1;
                    r = RayState::new(gi.to_object_point(origin), gi.to_object_vector(dir));
                    cur = UVec2::new(gi.blas_root, ROOT_GROUP_BITS);
                    prim.y = 0;
                } else {
                    st.triangles_tested += 1;
                    if let Some((t, a, b)) = leaf(idx, inst, &r, t_min, t_max) {
                        t_max = t;
                        best = Some((t, a, b, inst, idx));
                        if any {
                            st.max_stack = stack.max as u32;
                            return (best, st);
                        }
                    }
                }
            }
            if cur.y & INNER_BITS == 0 {
                if stack.sp == tlas_sp {
                    // BLAS finished: back to the world-space ray.
                    tlas_sp = usize::MAX;
                    r = world;
                }
                if stack.sp == 0 {
                    break;
                }
                cur = stack.pop();
            }
        }
        st.max_stack = stack.max as u32;
        (best, st)
    }

    /// Mesh traversal: TLAS and BLASes on one stack (closest hit, or the first hit with `any`).
    pub(super) fn trace_meshes(&self, origin: Vec3, dir: Vec3, t_min: f32, t_max: f32, any: bool) -> (Option<TriHit>, TraceStats) {
        let leaf = |idx: u32, _inst: u32, r: &RayState, t0: f32, t1: f32| intersect_triangle(&self.triangles[idx as usize], r.o, r.d, t0, t1);
        let (hit, st) = self.trace_two_level(self.mesh_tlas_root, &self.mesh_instances, 0, origin, dir, t_min, t_max, any, leaf);
        let hit = hit.map(|(t, u, v, inst, idx)| {
            let tri = &self.triangles[idx as usize];
            TriHit { t, u, v, instance: self.mesh_instances[inst as usize].index, triangle: tri.prim, mesh: tri.mesh }
        });
        (hit, st)
    }

    /// Molecule traversal: the molecule TLAS (leaves rebased past the mesh instances) and the
    /// molecule BLASes of spheres and cylinders.
    pub(super) fn trace_molecules(&self, origin: Vec3, dir: Vec3, t_min: f32, t_max: f32, any: bool) -> (Option<MoleculeHit>, TraceStats) {
        let leaf = |idx: u32, _inst: u32, r: &RayState, t0: f32, t1: f32| {
            let iv = primitive_interval(&self.spheres, &self.cylinders, self.prim_refs[idx as usize], r.o, r.d)?;
            iv.nearest(t0, t1).map(|(t, code)| (t, code as f32, 0.0))
        };
        let base = self.mesh_instances.len() as u32;
        let (hit, st) = self.trace_two_level(self.molecule_tlas_root, &self.molecule_instances, base, origin, dir, t_min, t_max, any, leaf);
        let hit = hit.map(|(t, code, _, inst, idx)| {
            let gi = &self.molecule_instances[inst as usize];
            MoleculeHit { t, instance: gi.index, copy: gi.kind_data, prim_ref: self.prim_refs[idx as usize], surface: code as u32 }
        });
        (hit, st)
    }

    /// Volume traversal: every instance box on the ray, sorted by entry.
    pub(super) fn trace_volumes(&self, origin: Vec3, dir: Vec3, t_min: f32, t_max: f32) -> (Vec<VolumeInterval>, TraceStats) {
        let mut st = TraceStats::default();
        let mut out = Vec::new();
        if self.volume_tlas_root == INVALID {
            return (out, st);
        }
        let r = RayState::new(origin, dir);
        let mut stack = Stack::new();
        let mut cur = UVec2::new(self.volume_tlas_root, ROOT_GROUP_BITS);
        loop {
            let mut prim = UVec2::ZERO;
            if cur.y & INNER_BITS != 0 {
                let ni = next_child(&mut cur, &mut stack, r.oct_inv);
                let n = &self.nodes[ni as usize];
                st.nodes_visited += 1;
                let hits = intersect_node(n, &r, t_min, t_max);
                (cur, prim) = groups(n, hits);
            }
            while prim.y != 0 {
                let k = firstbithigh(prim.y);
                prim.y &= !(1u32 << k);
                let gi = &self.volume_instances[(prim.x + k) as usize];
                st.instances_visited += 1;
                let (tn, tf) = unit_box_interval(gi.to_object_point(origin), gi.to_object_vector(dir));
                let (t0, t1) = (tn.max(t_min), tf.min(t_max));
                if t0 < t1 {
                    out.push(VolumeInterval { instance: gi.index, t_enter: t0, t_exit: t1 });
                }
            }
            if cur.y & INNER_BITS == 0 {
                if stack.sp == 0 {
                    break;
                }
                cur = stack.pop();
            }
        }
        sort_intervals(&mut out);
        st.max_stack = stack.max as u32;
        (out, st)
    }
}

/// Sorts by `t_enter`, then by instance.
pub(crate) fn sort_intervals(v: &mut [VolumeInterval]) {
    v.sort_by(|a, b| a.t_enter.total_cmp(&b.t_enter).then(a.instance.cmp(&b.instance)));
}
