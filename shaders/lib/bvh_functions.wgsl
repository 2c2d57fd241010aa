// Two-level compressed wide BVH (CWBVH, Ylitie et al. 2017, "Efficient Incoherent Ray Traversal on
// GPUs Through Compressed Wide BVHs") traversal, ported from the CPU reference over the same
// flattened buffers in crates/vrt-core/src/accel. Node layout (CwBvhNode, 80 bytes = 5 x vec4<u32>):
//   q0 = (p.x, p.y, p.z, e0 | e1 << 8 | e2 << 16 | imask << 24)
//   q1 = (child_base_idx, primitive_base_idx, child_meta[0..4], child_meta[4..8])
//   q2 = (child_min_x[0..4], child_min_x[4..8], child_max_x[0..4], child_max_x[4..8])
//   q3, q4: the same for y and z.
// A node group is (base index, mask): mask bits 24..31 are inner children still to visit, bits
// 0..23 triangles (BLAS) or instances (TLAS) relative to the base index.
#import "lib/counters.wgsl"
#import "lib/scene_bindings.wgsl"


// Pipeline-overridable (passes::primary::Specialisation): the scene holds triangle meshes, or
// molecule primitives. The traversal below keeps the intersection code of only the groups the
// scene has: an adapter that runs both sides of every branch under a lane mask (SwiftShader,
// docs/performance.md) would otherwise pay for the sphere and cylinder tests at every triangle.
override HAS_MESHES: bool = true;
override HAS_MOLECULES: bool = true;
// Some scene clipping plane clips surfaces (without, the primitive tests hold no clipping loop,
// which SwiftShader would enter at every primitive for a count of zero).
override HAS_SURFACE_CLIP: bool = true;

struct Ray {
    o: vec3<f32>,
    d: vec3<f32>,
    inv_d: vec3<f32>,
    oct_inv4: u32,
};

fn safe_inverse(x: f32) -> f32 {
    // Same clamp as the CPU reference.
    if abs(x) < RCP_CLAMP {
        return 1.0 / select(-RCP_CLAMP, RCP_CLAMP, x >= 0.0);
    }
    return 1.0 / x;
}

fn make_ray(o: vec3<f32>, d: vec3<f32>) -> Ray {
    var r: Ray;
    r.o = o;
    r.d = d;
    r.inv_d = vec3<f32>(safe_inverse(d.x), safe_inverse(d.y), safe_inverse(d.z));
    r.oct_inv4 = select(0u, 0x04040404u, d.x >= 0.0) | select(0u, 0x02020202u, d.y >= 0.0) | select(0u, 0x01010101u, d.z >= 0.0);
    return r;
}

// `m`: the rows of an affine 3x4 map (Instance.world_to_object / object_to_world).
fn xform_point(m: array<vec4<f32>, 3>, p: vec3<f32>) -> vec3<f32> {
    return vec3<f32>(dot(m[0].xyz, p) + m[0].w, dot(m[1].xyz, p) + m[1].w, dot(m[2].xyz, p) + m[2].w);
}

fn xform_vector(m: array<vec4<f32>, 3>, v: vec3<f32>) -> vec3<f32> {
    return vec3<f32>(dot(m[0].xyz, v), dot(m[1].xyz, v), dot(m[2].xyz, v));
}

fn byte_of(w: u32, i: u32) -> u32 {
    return (w >> (i * 8u)) & 0xffu;
}

fn firstbithigh(x: u32) -> u32 {
    return 31u - countLeadingZeros(x);
}

// Hit bits of four children of a node (one half: their meta bytes and quantised bounds).
fn child_hits(meta4: u32, lo_x: u32, hi_x: u32, lo_y: u32, hi_y: u32, lo_z: u32, hi_z: u32, r: Ray, adj_inv: vec3<f32>, adj_o: vec3<f32>, pad: vec3<f32>, neg: vec3<bool>, tmin: f32, tmax: f32) -> u32 {
    // Inner children (meta in [24, 32)) have both bits 3 and 4 set.
    let is_inner4 = (meta4 & (meta4 << 1u)) & 0x10101010u;
    let inner_mask4 = (is_inner4 >> 4u) * 0xffu;
    let bit_index4 = (meta4 ^ (r.oct_inv4 & inner_mask4)) & 0x1f1f1f1fu;
    let child_bits4 = (meta4 >> 5u) & 0x07070707u;
    return child_hit(0u, child_bits4, bit_index4, lo_x, hi_x, lo_y, hi_y, lo_z, hi_z, adj_inv, adj_o, pad, neg, tmin, tmax)
        | child_hit(1u, child_bits4, bit_index4, lo_x, hi_x, lo_y, hi_y, lo_z, hi_z, adj_inv, adj_o, pad, neg, tmin, tmax)
        | child_hit(2u, child_bits4, bit_index4, lo_x, hi_x, lo_y, hi_y, lo_z, hi_z, adj_inv, adj_o, pad, neg, tmin, tmax)
        | child_hit(3u, child_bits4, bit_index4, lo_x, hi_x, lo_y, hi_y, lo_z, hi_z, adj_inv, adj_o, pad, neg, tmin, tmax);
}

// Hit bits of child j (a constant at each call) of a half: none for an empty slot or a miss.
fn child_hit(j: u32, child_bits4: u32, bit_index4: u32, lo_x: u32, hi_x: u32, lo_y: u32, hi_y: u32, lo_z: u32, hi_z: u32, adj_inv: vec3<f32>, adj_o: vec3<f32>, pad: vec3<f32>, neg: vec3<bool>, tmin: f32, tmax: f32) -> u32 {
    let child_bits = byte_of(child_bits4, j);
    let qlo = vec3<f32>(f32(byte_of(lo_x, j)), f32(byte_of(lo_y, j)), f32(byte_of(lo_z, j)));
    let qhi = vec3<f32>(f32(byte_of(hi_x, j)), f32(byte_of(hi_y, j)), f32(byte_of(hi_z, j)));
    let near = select(qlo, qhi, neg);
    let far = select(qhi, qlo, neg);
    let t0 = near * adj_inv + adj_o - pad;
    let t1 = far * adj_inv + adj_o + pad;
    let tn = max(max(t0.x, t0.y), max(t0.z, tmin));
    let tf = min(min(t1.x, t1.y), min(t1.z, tmax));
    // An empty slot has child_bits 0, so its bits are 0 whatever the box test says.
    return select(0u, child_bits << byte_of(bit_index4, j), tn <= tf);
}

// Hit mask of the children of node `ni` for ray `r` within (tmin, tmax): inner children in bits
// 24..31 (by traversal priority), leaf primitives in bits 0..23.
fn intersect_node(ni: u32, r: Ray, tmin: f32, tmax: f32) -> vec4<u32> {
    bvh_nodes += 1u;
    let q0 = node_row(ni * 5u + 0u);
    let q1 = node_row(ni * 5u + 1u);
    let q2 = node_row(ni * 5u + 2u);
    let q3 = node_row(ni * 5u + 3u);
    let q4 = node_row(ni * 5u + 4u);
    let p = vec3<f32>(bitcast<f32>(q0.x), bitcast<f32>(q0.y), bitcast<f32>(q0.z));
    let e = vec3<u32>(q0.w & 0xffu, (q0.w >> 8u) & 0xffu, (q0.w >> 16u) & 0xffu);
    let extent = vec3<f32>(bitcast<f32>(e.x << 23u), bitcast<f32>(e.y << 23u), bitcast<f32>(e.z << 23u));
    let adj_inv = extent * r.inv_d;
    let adj_o = (p - r.o) * r.inv_d;
    let neg = r.d < vec3<f32>(0.0);
    // Conservative padding: quantised child boxes must not miss a ray that the exact triangle
    // test would accept at an edge.
    let pad = NODE_PAD * (abs(adj_o) + 255.0 * abs(adj_inv));
    // The eight children written out (two halves of four, byte j of each word): a loop here
    // would stay a loop on an adapter whose compiler does not unroll (SwiftShader), paying its
    // mask and loop-carried bookkeeping at every child of every node.
    let h0 = child_hits(q1.z, q2.x, q2.z, q3.x, q3.z, q4.x, q4.z, r, adj_inv, adj_o, pad, neg, tmin, tmax);
    let h1 = child_hits(q1.w, q2.y, q2.w, q3.y, q3.w, q4.y, q4.w, r, adj_inv, adj_o, pad, neg, tmin, tmax);
    let hitmask = h0 | h1;
    return vec4<u32>(hitmask, q1.x, q1.y, (q0.w >> 24u) & 0xffu);
}

// One descent step of a node group (the loop body shared by both traversals): takes the
// highest-priority inner child out of `cur`, intersects it, and returns the rest of `cur` to push
// (`push.y == 0`: nothing), the child's node group and its primitive group.
struct NodeStep {
    push: vec2<u32>,
    cur: vec2<u32>,
    prim: vec2<u32>,
};

fn node_step(cur_in: vec2<u32>, r: Ray, tmin: f32, tmax: f32) -> NodeStep {
    var cur = cur_in;
    let hits_imask = cur.y;
    let child_offset = firstbithigh(hits_imask);
    cur.y &= ~(1u << child_offset);
    var out: NodeStep;
    out.push = select(vec2<u32>(0u, 0u), cur, (cur.y & 0xff000000u) != 0u);
    let slot_index = (child_offset - 24u) ^ (r.oct_inv4 & 0xffu);
    let relative = countOneBits(hits_imask & ~(0xffffffffu << slot_index));
    let res = intersect_node(cur.x + relative, r, tmin, tmax);
    // A node group keeps imask in its low byte (for the relative index); one with no inner hits
    // left is dropped, so a group without bits 24..31 is always a primitive group.
    out.cur = select(vec2<u32>(0u, 0u), vec2<u32>(res.y, (res.x & 0xff000000u) | res.w), (res.x & 0xff000000u) != 0u);
    out.prim = vec2<u32>(res.z, res.x & 0x00ffffffu);
    return out;
}

// Moller-Trumbore, two-sided. Returns (t, u, v) with t = INF on a miss outside (tmin, tmax).
fn intersect_triangle(tri: Triangle, r: Ray, tmin: f32, tmax: f32) -> vec3<f32> {
    let pv = cross(r.d, tri.e2);
    let det = dot(tri.e1, pv);
    if abs(det) < DET_EPSILON {
        return vec3<f32>(INF, 0.0, 0.0);
    }
    let inv_det = 1.0 / det;
    let tv = r.o - tri.v0;
    let u = dot(tv, pv) * inv_det;
    let qv = cross(tv, tri.e1);
    let v = dot(r.d, qv) * inv_det;
    let t = dot(tri.e2, qv) * inv_det;
    if u < 0.0 || v < 0.0 || u + v > 1.0 || t <= tmin || t >= tmax {
        return vec3<f32>(INF, 0.0, 0.0);
    }
    return vec3<f32>(t, u, v);
}

// Analytic molecule primitives (vrt_core::accel::molecules, operation for operation). Both
// return the solid's entry and exit (t_in, t_out, code_in, code_out) with t_in = INF on a miss;
// codes: 0 = sphere or cylinder side, 1 = cap at p0, 2 = cap at p1.
fn sphere_interval(c: vec3<f32>, radius: f32, r: Ray) -> vec4<f32> {
    // Closest-approach form (Haines et al., Ray Tracing Gems ch. 7): accurate far from the sphere.
    let oc = r.o - c;
    let a = dot(r.d, r.d);
    let b = dot(oc, r.d);
    let q = oc - r.d * (b / a);
    let h = radius * radius - dot(q, q);
    if !(h >= 0.0) {
        return vec4<f32>(INF, -INF, 0.0, 0.0);
    }
    let s = sqrt(a * h);
    return vec4<f32>((-b - s) / a, (-b + s) / a, 0.0, 0.0);
}

fn cylinder_interval(p0: vec3<f32>, p1: vec3<f32>, radius: f32, r: Ray) -> vec4<f32> {
    let miss = vec4<f32>(INF, -INF, 0.0, 0.0);
    let ba = p1 - p0;
    let l2 = dot(ba, ba);
    let oc = r.o - p0;
    let bd = dot(ba, r.d);
    let bo = dot(ba, oc);
    // Slab between the cap planes.
    var s_in = -INF;
    var s_out = INF;
    var c_in = 0.0;
    var c_out = 0.0;
    if abs(bd) < 1e-30 * l2 {
        if !(bo >= 0.0 && bo <= l2) {
            return miss;
        }
    } else {
        let ta = (0.0 - bo) / bd;
        let tb = (l2 - bo) / bd;
        if ta < tb {
            s_in = ta; s_out = tb; c_in = 1.0; c_out = 2.0;
        } else {
            s_in = tb; s_out = ta; c_in = 2.0; c_out = 1.0;
        }
    }
    // Infinite cylinder.
    let dp = r.d - ba * (bd / l2);
    let op = oc - ba * (bo / l2);
    let a = dot(dp, dp);
    var r_in = -INF;
    var r_out = INF;
    if a < 1e-30 * dot(r.d, r.d) {
        if !(dot(op, op) <= radius * radius) {
            return miss;
        }
    } else {
        let b = dot(op, dp);
        let q = op - dp * (b / a);
        let h = radius * radius - dot(q, q);
        if !(h >= 0.0) {
            return miss;
        }
        let s = sqrt(a * h);
        r_in = (-b - s) / a;
        r_out = (-b + s) / a;
    }
    var out = vec4<f32>(r_in, r_out, 0.0, 0.0);
    if s_in > r_in {
        out.x = s_in;
        out.z = c_in;
    }
    if s_out < r_out {
        out.y = s_out;
        out.w = c_out;
    }
    if !(out.x <= out.y) {
        return miss;
    }
    return out;
}

// Solid interval of the molecule primitive a prim_refs entry names.
fn primitive_interval(pref: u32, r: Ray) -> vec4<f32> {
    let i = pref & ~PRIM_CYLINDER;
    if (pref & PRIM_CYLINDER) != 0u {
        let c = cylinder_at(i);
        return cylinder_interval(c.p0, c.p1, c.radius, r);
    }
    let s = sphere_at(i);
    return sphere_interval(s.center, s.radius, r);
}

fn primitive_representation(pref: u32) -> u32 {
    let i = pref & ~PRIM_CYLINDER;
    if (pref & PRIM_CYLINDER) != 0u {
        return cylinder_at(i).representation;
    }
    return sphere_at(i).representation;
}

// Whether world point p lies outside a scene clipping plane that clips surfaces (the first
// frame.surface_clip_count entries of `clips`): such hits do not exist for any ray. With no
// such plane the loop does no work.
fn surface_clipped(p: vec3<f32>) -> bool {
    for (var k = 0u; k < frame.surface_clip_count; k++) {
        let h = clip_at(k);
        if dot(h.xyz, p) + h.w < 0.0 {
            return true;
        }
    }
    return false;
}

// One step of either traversal on group `cur`: a node group's highest-priority inner child
// (node_step), or a group holding only primitives (pushed, or left from a node) handed over
// whole, leaving nothing to push and `cur` empty.
fn group_step(cur: vec2<u32>, r: Ray, tmin: f32, tmax: f32) -> NodeStep {
    if (cur.y & 0xff000000u) != 0u {
        return node_step(cur, r, tmin, tmax);
    }
    var out: NodeStep;
    out.push = vec2<u32>(0u, 0u);
    out.cur = vec2<u32>(0u, 0u);
    out.prim = cur;
    return out;
}

// The node stack of both traversals (trace_surfaces, volume_intervals; neither calls the other):
// one per invocation, zeroed once at its start rather than at every call (WGSL zeroes a
// function's `var`s at each call: at each of a pixel's AO and shadow rays, 32 entries stored
// under a lane mask on SwiftShader). Entries are written before they are read.
var<private> trace_stack: array<vec2<u32>, STACK_SIZE>;

// Traversal modes of trace_surfaces.
const TRACE_CLOSEST: u32 = 0u;   // closest hit
const TRACE_ANY: u32 = 1u;       // first hit found (opaque shadow and AO rays)
const TRACE_TRANSMIT: u32 = 2u;  // product of (1 - opacity) over every surface crossing, in hit.u

// Material of a surface hit: a triangle's (or its instance's override), or a molecule
// primitive's representation (the instance's first material + representation).
fn hit_material(inst: u32, tri: u32) -> u32 {
    let flags = surface_instance_at(inst).flags;
    if !HAS_MESHES || (HAS_MOLECULES && (flags & MOLECULE_INSTANCE) != 0u) {
        return (flags & ~MOLECULE_INSTANCE) + primitive_representation(prim_ref_at(tri));
    }
    return select(tri_attr_at(tri).w, flags - 1u, flags != 0u);
}

// Surfaces with t in (tmin, tmax): the mesh group (mesh TLAS + triangle BLASes), then the
// molecule group (molecule TLAS + sphere/cylinder BLASes) on the same, then empty, stack, with
// t_max carried over. Closest hit, any hit, or the transmittance of every surface crossing (see
// the TRACE_ modes; a ray through a sphere or cylinder crosses its surface twice, as it crosses a
// closed mesh twice). Transmittance multiplies, so it does not depend on the order hits are found
// in: one traversal, no per-layer restarts; it stops once below 1e-3 (returned as 0) and then
// also sets hit.inst. Hits outside a surface clipping plane are skipped (surface_clipped), so
// a ray passes through the cut into a mesh or a sphere and sees its far side from inside.
fn trace_surfaces(wo: vec3<f32>, wd: vec3<f32>, tmin: f32, tmax_in: f32, mode: u32) -> Hit {
    var hit: Hit;
    hit.t = tmax_in;
    hit.u = 1.0;
    hit.inst = NONE;
    hit.tri = NONE;
    if !HAS_MESHES && !HAS_MOLECULES {
        // A pipeline for a scene without surfaces: the shadow and AO rays of lit volumes and
        // isosurfaces call this too, and nothing of the traversal is compiled in.
        return hit;
    }
    var group = 0u;
    var root = frame.mesh_root;
    if root == NONE {
        group = 1u;
        root = frame.molecule_root;
    }
    if root == NONE {
        return hit;
    }
    let world = make_ray(wo, wd);
    var r = world;
    var sp = 0u;
    var tlas_sp = NONE;      // stack size when the current BLAS was entered; NONE while in the TLAS
    var cur_inst = NONE;
    var cur = vec2<u32>(root, 0x80000000u);
    loop {
        // Descend: node steps, and pops where a group is used up, until this lane has
        // primitives to test (or the traversal is done). A lane that has them waits for the
        // others of its group, so that the primitive loop below runs for all of them at once:
        // an adapter that runs every block under a lane mask (SwiftShader) otherwise ran the
        // primitive loop at every node step.
        var prim = vec2<u32>(0u, 0u);
        var finished = false;
        loop {
            let ns = group_step(cur, r, tmin, hit.t);
            if ns.push.y != 0u {
                trace_stack[sp] = ns.push;
                sp += 1u;
            }
            cur = ns.cur;
            prim = ns.prim;
            if prim.y != 0u {
                break;
            }
            if cur.y == 0u {
                if sp == tlas_sp {
                    // Leaving the BLAS: back to the world-space ray.
                    tlas_sp = NONE;
                    r = world;
                }
                if sp == 0u {
                    if HAS_MOLECULES && group == 0u && frame.molecule_root != NONE {
                        // Mesh group done: the molecule group, with the t_max found so far.
                        group = 1u;
                        cur = vec2<u32>(frame.molecule_root, 0x80000000u);
                        continue;
                    }
                    finished = true;
                    break;
                }
                sp -= 1u;
                cur = trace_stack[sp];
            }
        }
        if finished {
            break;
        }
        var enter = NONE;
        while prim.y != 0u {
            let local = firstbithigh(prim.y);
            prim.y &= ~(1u << local);
            let index = prim.x + local;
            if tlas_sp == NONE {
                // TLAS leaf: an instance, entered after this loop (SwiftShader runs a loop's
                // whole body at every pass, so the rare entry stays out of the primitive loop).
                if prim.y != 0u {
                    trace_stack[sp] = prim;
                    sp += 1u;
                }
                enter = index;
                prim.y = 0u;
            } else {
                // t, then (u, v) for a triangle or (surface code, -) for a molecule primitive;
                // `crossings` surface crossings in (tmin, t_max) for TRACE_TRANSMIT.
                var h = vec3<f32>(INF, 0.0, 0.0);
                var crossings = 1.0;
                prims_tested += 1u;
                // The object-space ray shares the world ray's t, so wo + t wd is the hit point.
                let clipping = frame.surface_clip_count != 0u;
                if HAS_MESHES && (!HAS_MOLECULES || group == 0u) {
                    h = intersect_triangle(triangle_at(index), r, tmin, hit.t);
                    if HAS_SURFACE_CLIP && clipping && h.x < hit.t && surface_clipped(wo + h.x * wd) {
                        h.x = INF;
                    }
                } else {
                    let iv = primitive_interval(prim_ref_at(index), r);
                    var in_ok = iv.x > tmin && iv.x < hit.t;
                    var out_ok = iv.y > tmin && iv.y < hit.t;
                    if HAS_SURFACE_CLIP && clipping {
                        in_ok = in_ok && !surface_clipped(wo + iv.x * wd);
                        out_ok = out_ok && !surface_clipped(wo + iv.y * wd);
                    }
                    if in_ok {
                        h = vec3<f32>(iv.x, iv.z, 0.0);
                    } else if out_ok {
                        h = vec3<f32>(iv.y, iv.w, 0.0);
                    }
                    crossings = select(1.0, 2.0, in_ok && out_ok);
                }
                if h.x < hit.t {
                    if mode == TRACE_TRANSMIT {
                        hit.u *= pow(1.0 - material_at(hit_material(cur_inst, index)).opacity, crossings);
                        if hit.u < 1e-3 {
                            hit.u = 0.0;
                            hit.inst = cur_inst;
                            hit.tri = index;
                            return hit;
                        }
                        continue;
                    }
                    hit.t = h.x;
                    hit.u = h.y;
                    hit.v = h.z;
                    hit.inst = cur_inst;
                    hit.tri = index;
                    if mode == TRACE_ANY {
                        return hit;
                    }
                }
            }
        }
        if enter != NONE {
            // Save what is left of the node group, enter the instance's BLAS in object space.
            if (cur.y & 0xff000000u) != 0u {
                trace_stack[sp] = cur;
                sp += 1u;
            }
            let inst = surface_instance_at(enter);
            cur_inst = enter;
            tlas_sp = sp;
            r = make_ray(xform_point(inst.world_to_object, wo), xform_vector(inst.world_to_object, wd));
            cur = vec2<u32>(inst.blas_root, 0x80000000u);
        }
    }
    return hit;
}

// The volume boxes crossed by a ray, sorted by entry: at most MAX_INTERVALS at a time. A ray
// crossing more boxes is marched in windows: a list holds the MAX_INTERVALS nearest boxes (by
// entry) that the ray has not left, and is valid up to t_trunc, the entry of the nearest box it
// had no room for (INF: it holds them all); the march queries the next list from there. Only
// where more than MAX_INTERVALS boxes overlap at one point does a box go unmarched (`lost`).
const MAX_INTERVALS: u32 = 8u;

struct Intervals {
    n: u32,
    // The list holds every box the ray is in or enters before t_trunc.
    t_trunc: f32,
    // Boxes left out because more than MAX_INTERVALS overlap where the list begins.
    lost: u32,
    iv: array<Interval, MAX_INTERVALS>,
};

// An empty list that covers no t (the march queries one first).
fn no_intervals() -> Intervals {
    var out: Intervals;
    out.n = 0u;
    out.t_trunc = -INF;
    out.lost = 0u;
    return out;
}

fn box_unit(o: vec3<f32>, d: vec3<f32>) -> vec2<f32> {
    let inv = vec3<f32>(safe_inverse(d.x), safe_inverse(d.y), safe_inverse(d.z));
    let a = (vec3<f32>(0.0) - o) * inv;
    let b = (vec3<f32>(1.0) - o) * inv;
    let lo = min(a, b);
    let hi = max(a, b);
    return vec2<f32>(max(max(lo.x, lo.y), lo.z), min(min(hi.x, hi.y), hi.z));
}

// The part [t0, t1] of a ray's box interval inside the scene clipping planes and volume
// instance `vol`'s own half-spaces (planes and box, world space n.x + d >= 0): a convex
// region, so one interval. The scene planes are entries [0, frame.scene_clip_count).
fn clip_interval(vol: u32, wo: vec3<f32>, wd: vec3<f32>, tt: vec2<f32>) -> vec2<f32> {
    var t = tt;
    let own = volume_at(vol).clip_count;
    let first = volume_at(vol).clip_first;
    let n = frame.scene_clip_count + own;
    for (var j = 0u; j < n; j++) {
        let k = select(first + j - frame.scene_clip_count, j, j < frame.scene_clip_count);
        let h = clip_at(k);
        let num = dot(h.xyz, wo) + h.w;
        let den = dot(h.xyz, wd);
        if den > 0.0 {
            t.x = max(t.x, -num / den);
        } else if den < 0.0 {
            t.y = min(t.y, -num / den);
        } else if num < 0.0 {
            t.y = t.x - 1.0;
        }
    }
    return t;
}

// The list of the boxes crossed in (tmin, tmax) that the ray leaves after `after`: the
// MAX_INTERVALS nearest by entry, valid up to out.t_trunc (> after).
fn volume_intervals(wo: vec3<f32>, wd: vec3<f32>, tmin: f32, tmax: f32, after: f32) -> Intervals {
    var out: Intervals;
    out.n = 0u;
    out.t_trunc = INF;
    out.lost = 0u;
    let root = frame.volume_root;
    if root == NONE {
        return out;
    }
    let r = make_ray(wo, wd);
    var sp = 0u;
    var cur = vec2<u32>(root, 0x80000000u);
    loop {
        let ns = group_step(cur, r, tmin, tmax);
        if ns.push.y != 0u {
            trace_stack[sp] = ns.push;
            sp += 1u;
        }
        cur = ns.cur;
        var prim = ns.prim;
        while prim.y != 0u {
            let local = firstbithigh(prim.y);
            prim.y &= ~(1u << local);
            let slot = prim.x + local;
            let inst = volume_instance_at(slot);
            let uo = xform_point(inst.world_to_object, wo);
            let ud = xform_vector(inst.world_to_object, wd);
            let tt = clip_interval(inst.index, wo, wd, box_unit(uo, ud));
            let t0 = max(tt.x, tmin);
            let t1 = min(tt.y, tmax);
            if t0 < t1 && t1 > after {
                if out.n == MAX_INTERVALS {
                    // Full: the farthest entry leaves the list (or this box stays out); the list
                    // is valid up to the nearest entry left out.
                    let last = out.iv[MAX_INTERVALS - 1u];
                    if last.t0 <= t0 {
                        out.t_trunc = min(out.t_trunc, t0);
                        continue;
                    }
                    out.t_trunc = min(out.t_trunc, last.t0);
                    out.n -= 1u;
                }
                // insertion sort by entry
                var k = out.n;
                while k > 0u && out.iv[k - 1u].t0 > t0 {
                    out.iv[k] = out.iv[k - 1u];
                    k -= 1u;
                }
                out.iv[k] = Interval(t0, t1, inst.index, slot);
                out.n += 1u;
            }
        }
        if (cur.y & 0xff000000u) == 0u && (cur.y & 0x00ffffffu) == 0u {
            if sp == 0u {
                break;
            }
            sp -= 1u;
            cur = trace_stack[sp];
        }
    }
    if out.t_trunc <= after {
        // More than MAX_INTERVALS boxes overlap at `after`: the farthest-entered ones there are
        // left out, and the list is taken as complete (the march must progress).
        out.lost = 1u;
        out.t_trunc = INF;
    }
    return out;
}
