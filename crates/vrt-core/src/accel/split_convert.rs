//! A parallel BVH2 → CWBVH conversion for large trees (the 1M-primitive molecule BLAS).
//!
//! obvhs builds the binary tree (PLOC) on all cores, but `bvh2_to_cwbvh` is one recursive
//! walk on one thread: for 1M spheres it was about half of the whole BLAS build (946 ms of
//! 2015 ms on a 2-core machine; on 16 cores PLOC shrinks and the conversion does not).
//!
//! This splits the binary tree instead: the nodes above a fixed binary depth (`cut_depth`) are
//! collapsed here into a few 8-wide *top* nodes, and every subtree hanging below them (a *cut*)
//! is converted by obvhs's `bvh2_to_cwbvh` on its own, all cuts in parallel (rayon). The pieces
//! are then stitched into one [`CwBvh`] in the node layout the traversal expects (module docs
//! of `accel`): each node's inner children contiguous from `child_base_idx`, its leaf
//! primitives contiguous from `primitive_base_idx`.
//!
//! * A top node gathers up to 8 binary descendants by repeatedly opening the candidate with the
//!   largest surface area (the usual greedy wide collapse), so it is the same kind of node the
//!   cost-based conversion makes near the root. Its children are placed in slots by the greedy
//!   octant assignment of Ylitie et al. (HPG 2017, section 3.2; slot `s` prefers the child whose
//!   centre lies furthest along `-dir(s)`, `dir(s) = (s & 4 ? -1 : 1, s & 2 ? -1 : 1, s & 1 ? -1
//!   : 1)`), which the traversal's `bit = 24 + (slot ^ oct_inv)` order relies on.
//! * Children at binary depth `< cut_depth` become top nodes, deeper ones cuts; binary leaves met
//!   on the way (one primitive each in a PLOC tree) become leaf children of the top node.
//! * Layout: the top nodes and the cut roots first (every top node's inner children in one
//!   block, cut roots included), then the rest of every converted cut, rebased. Primitives: the
//!   top nodes' leaf primitives first, then every cut's.
//!
//! Only the few top nodes differ from what obvhs would make; the test below compares the SAH
//! cost of both trees and checks the stitched one against brute force.

use obvhs::aabb::Aabb;
use obvhs::bvh2::node::Bvh2Node;
use obvhs::bvh2::Bvh2;
use obvhs::cwbvh::bvh2_to_cwbvh::bvh2_to_cwbvh;
use obvhs::cwbvh::node::CwBvhNode;
use obvhs::cwbvh::CwBvh;
use rayon::prelude::*;

/// When to split.
#[derive(Clone, Copy, Debug)]
pub(super) struct SplitParams {
    /// Trees over fewer primitives are converted by obvhs in one piece.
    pub min_prims: usize,
    /// Binary depth at which subtrees are handed to obvhs (up to `2^cut_depth` cuts for a
    /// balanced tree: 64 for 6, enough to keep 16 threads busy).
    pub cut_depth: u32,
}

impl Default for SplitParams {
    fn default() -> Self {
        SplitParams { min_prims: 1 << 16, cut_depth: 6 }
    }
}

/// A child slot of a top node.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Child {
    Empty,
    /// Another top node (index into the top list).
    Top(usize),
    /// A subtree converted by obvhs (index into the cut list).
    Cut(usize),
    /// A binary leaf (its node index) stored in the top node itself.
    Leaf(u32),
}

struct Top {
    bvh2_node: u32,
    children: [Child; 8],
    /// The binary node in each slot (unused for empty slots).
    child_nodes: [u32; 8],
}

/// Converts `bvh2` (PLOC output: one primitive per leaf) to a compressed wide BVH with at most
/// `max_prims_per_leaf` (1..=3) primitives per leaf, splitting the work as the module docs say
/// when the tree is large enough.
pub(super) fn bvh2_to_cwbvh_split(bvh2: &Bvh2, max_prims_per_leaf: u32, split: SplitParams) -> CwBvh {
    let max_prims_per_leaf = max_prims_per_leaf.clamp(1, 3);
    if bvh2.nodes.len() < 3 || bvh2.primitive_indices.len() < split.min_prims || bvh2.nodes[0].is_leaf() || split.cut_depth == 0 {
        return bvh2_to_cwbvh(bvh2, max_prims_per_leaf, true, false);
    }
    let Some((tops, cuts)) = plan_top(bvh2, split.cut_depth) else { return bvh2_to_cwbvh(bvh2, max_prims_per_leaf, true, false) };

    // Node slots: top nodes and cut roots, each top node's inner children in one block.
    let mut top_index = vec![0u32; tops.len()];
    let mut child_base = vec![0u32; tops.len()];
    let mut cut_slot = vec![0u32; cuts.len()];
    let mut next = 1u32;
    for (t, top) in tops.iter().enumerate() {
        child_base[t] = next;
        for c in &top.children {
            match *c {
                Child::Top(u) => top_index[u] = next,
                Child::Cut(k) => cut_slot[k] = next,
                Child::Empty | Child::Leaf(_) => continue,
            }
            next += 1;
        }
    }
    let top_region = next as usize;

    // Primitives: the top nodes' leaves, then each cut's.
    let mut primitive_indices = Vec::with_capacity(bvh2.primitive_indices.len());
    let mut prim_base = vec![0u32; tops.len()];
    for (t, top) in tops.iter().enumerate() {
        prim_base[t] = primitive_indices.len() as u32;
        for c in &top.children {
            if let Child::Leaf(ni) = *c {
                let n = &bvh2.nodes[ni as usize];
                primitive_indices.extend_from_slice(&bvh2.primitive_indices[n.first_index as usize..(n.first_index + n.prim_count) as usize]);
            }
        }
    }

    let converted: Vec<CwBvh> = cuts.par_iter().map(|&root| bvh2_to_cwbvh(&extract_subtree(bvh2, root), max_prims_per_leaf, true, false)).collect();

    let body: usize = converted.iter().map(|c| c.nodes.len().saturating_sub(1)).sum();
    let mut nodes = vec![CwBvhNode::default(); top_region + body];
    for (t, top) in tops.iter().enumerate() {
        nodes[top_index[t] as usize] = encode_top(bvh2, top, child_base[t], prim_base[t]);
    }
    let mut body_base = top_region as u32;
    for (k, cw) in converted.iter().enumerate() {
        let prim_offset = primitive_indices.len() as u32;
        primitive_indices.extend_from_slice(&cw.primitive_indices);
        // Cut node j >= 1 moves to body_base + j - 1, its root to cut_slot[k]; every child index
        // inside the cut is >= 1, so one shift rebases them all.
        let rebase = |n: &CwBvhNode| {
            let mut n = *n;
            n.child_base_idx = n.child_base_idx.wrapping_add(body_base).wrapping_sub(1);
            n.primitive_base_idx = n.primitive_base_idx.wrapping_add(prim_offset);
            n
        };
        nodes[cut_slot[k] as usize] = rebase(&cw.nodes[0]);
        let start = body_base as usize;
        for (dst, src) in nodes[start..start + cw.nodes.len() - 1].iter_mut().zip(&cw.nodes[1..]) {
            *dst = rebase(src);
        }
        body_base += cw.nodes.len() as u32 - 1;
    }
    debug_assert_eq!(body_base as usize, nodes.len());
    debug_assert_eq!(primitive_indices.len(), bvh2.primitive_indices.len());
    CwBvh { nodes, primitive_indices, total_aabb: *bvh2.nodes[0].aabb(), exact_node_aabbs: None, uses_spatial_splits: bvh2.uses_spatial_splits }
}

/// Plans the top nodes (breadth first, root first) and lists the cuts (binary node indices);
/// `None` when a binary leaf above the cut holds more than 3 primitives (not a PLOC tree).
fn plan_top(bvh2: &Bvh2, cut_depth: u32) -> Option<(Vec<Top>, Vec<u32>)> {
    let mut tops = vec![Top { bvh2_node: 0, children: [Child::Empty; 8], child_nodes: [0; 8] }];
    let mut depth_of_top = vec![0u32];
    let mut cuts = Vec::new();
    let mut t = 0;
    while t < tops.len() {
        // Greedy collapse: open the largest-area inner candidate until there are 8.
        let root = &bvh2.nodes[tops[t].bvh2_node as usize];
        let d0 = depth_of_top[t] + 1;
        let mut cand: Vec<(u32, u32)> = vec![(root.first_index, d0), (root.first_index + 1, d0)];
        while cand.len() < 8 {
            let best = cand
                .iter()
                .enumerate()
                .filter(|(_, &(ni, _))| !bvh2.nodes[ni as usize].is_leaf())
                .max_by(|a, b| half_area(bvh2, a.1 .0).total_cmp(&half_area(bvh2, b.1 .0)))
                .map(|(i, _)| i);
            let Some(i) = best else { break };
            let (ni, d) = cand.swap_remove(i);
            let n = &bvh2.nodes[ni as usize];
            cand.push((n.first_index, d + 1));
            cand.push((n.first_index + 1, d + 1));
        }
        let parent_centre = bvh2.nodes[tops[t].bvh2_node as usize].aabb().center();
        let centres: Vec<glam::Vec3A> = cand.iter().map(|&(ni, _)| bvh2.nodes[ni as usize].aabb().center()).collect();
        let slots = assign_slots(parent_centre, &centres);
        let mut children = [Child::Empty; 8];
        let mut child_nodes = [0u32; 8];
        for (s, c) in slots.iter().enumerate() {
            let Some(ci) = *c else { continue };
            let (ni, d) = cand[ci];
            child_nodes[s] = ni;
            children[s] = if bvh2.nodes[ni as usize].is_leaf() {
                if bvh2.nodes[ni as usize].prim_count > 3 {
                    return None;
                }
                Child::Leaf(ni)
            } else if d < cut_depth {
                tops.push(Top { bvh2_node: ni, children: [Child::Empty; 8], child_nodes: [0; 8] });
                depth_of_top.push(d);
                Child::Top(tops.len() - 1)
            } else {
                cuts.push(ni);
                Child::Cut(cuts.len() - 1)
            };
        }
        tops[t].children = children;
        tops[t].child_nodes = child_nodes;
        t += 1;
    }
    Some((tops, cuts))
}

/// The subtree under binary node `root` as a tree of its own (root at 0, siblings adjacent,
/// leaves indexing its own `primitive_indices`, which hold the original primitive ids).
fn extract_subtree(bvh2: &Bvh2, root: u32) -> Bvh2 {
    let mut nodes = vec![Bvh2Node::default()];
    let mut prims = Vec::new();
    let mut stack = vec![(root, 0usize)];
    while let Some((src, dst)) = stack.pop() {
        let n = &bvh2.nodes[src as usize];
        if n.is_leaf() {
            let first = prims.len() as u32;
            prims.extend_from_slice(&bvh2.primitive_indices[n.first_index as usize..(n.first_index + n.prim_count) as usize]);
            nodes[dst] = Bvh2Node::new(*n.aabb(), n.prim_count, first);
        } else {
            let c = nodes.len();
            nodes.push(Bvh2Node::default());
            nodes.push(Bvh2Node::default());
            nodes[dst] = Bvh2Node::new(*n.aabb(), 0, c as u32);
            stack.push((n.first_index, c));
            stack.push((n.first_index + 1, c + 1));
        }
    }
    Bvh2 { nodes, primitive_indices: prims, uses_spatial_splits: bvh2.uses_spatial_splits, ..Default::default() }
}

fn half_area(bvh2: &Bvh2, ni: u32) -> f32 {
    bvh2.nodes[ni as usize].aabb().half_area()
}

/// Greedy octant slot assignment (module docs): repeatedly gives the cheapest free
/// (child, slot) pair, cost `dot(dir(slot), centre - parent_centre)`.
fn assign_slots(parent_centre: glam::Vec3A, centres: &[glam::Vec3A]) -> [Option<usize>; 8] {
    let dir = |s: usize| glam::Vec3A::new(if s & 4 != 0 { -1.0 } else { 1.0 }, if s & 2 != 0 { -1.0 } else { 1.0 }, if s & 1 != 0 { -1.0 } else { 1.0 });
    let mut slots = [None; 8];
    let mut placed = vec![false; centres.len()];
    for _ in 0..centres.len().min(8) {
        let mut best: Option<(f32, usize, usize)> = None;
        for (c, centre) in centres.iter().enumerate() {
            if placed[c] {
                continue;
            }
            for (s, slot) in slots.iter().enumerate() {
                if slot.is_some() {
                    continue;
                }
                let cost = dir(s).dot(*centre - parent_centre);
                // The first pair always counts, so a child with a NaN centre still gets a slot.
                if best.is_none_or(|(b, _, _)| cost < b || b.is_nan()) {
                    best = Some((cost, c, s));
                }
            }
        }
        let Some((_, c, s)) = best else { break };
        placed[c] = true;
        slots[s] = Some(c);
    }
    slots
}

/// Smallest power of two `>= x` as its biased f32 exponent (the node's `e` byte), for
/// `x = extent / 255`, clamped to a normal exponent.
fn scale_exponent(extent: f32) -> u8 {
    let x = (extent.max(1e-20) / 255.0).max(f32::MIN_POSITIVE);
    let bits = x.to_bits();
    let mut exp = (bits >> 23) & 0xff;
    if bits & 0x7f_ffff != 0 {
        exp += 1;
    }
    exp.clamp(1, 254) as u8
}

/// The 80-byte node of a top node: quantised child boxes (rounded outwards, and checked to
/// contain the exact box), inner children from `child_base`, leaf primitives from `prim_base`.
fn encode_top(bvh2: &Bvh2, top: &Top, child_base: u32, prim_base: u32) -> CwBvhNode {
    let b = bvh2.nodes[top.bvh2_node as usize].aabb();
    let extent = b.max - b.min;
    let e = [scale_exponent(extent.x), scale_exponent(extent.y), scale_exponent(extent.z)];
    let scale = glam::Vec3A::new(f32::from_bits((e[0] as u32) << 23), f32::from_bits((e[1] as u32) << 23), f32::from_bits((e[2] as u32) << 23));
    let p = b.min;
    let mut n = CwBvhNode { p: p.into(), e, imask: 0, child_base_idx: child_base, primitive_base_idx: prim_base, ..Default::default() };
    let mut leaf_prims = 0u8;
    for (i, c) in top.children.iter().enumerate() {
        match *c {
            Child::Empty => continue,
            Child::Top(_) | Child::Cut(_) => {
                n.imask |= 1 << i;
                n.child_meta[i] = (24 + i as u8) | 0b0010_0000;
            }
            Child::Leaf(ni) => {
                // 1..=3 primitives (checked by `plan_top`), their count in unary in the top bits.
                let count = bvh2.nodes[ni as usize].prim_count as u8;
                n.child_meta[i] = leaf_prims | (((1u8 << count) - 1) << 5);
                leaf_prims += count;
            }
        }
        let ni = top.child_nodes[i];
        let cb = bvh2.nodes[ni as usize].aabb();
        let q = |v: f32, lo: f32, s: f32, up: bool| -> u8 {
            let mut k = ((v - lo) / s).floor();
            if up {
                k = ((v - lo) / s).ceil();
                while k < 255.0 && lo + k * s < v {
                    k += 1.0;
                }
            } else {
                while k > 0.0 && lo + k * s > v {
                    k -= 1.0;
                }
            }
            k.clamp(0.0, 255.0) as u8
        };
        n.child_min_x[i] = q(cb.min.x, p.x, scale.x, false);
        n.child_min_y[i] = q(cb.min.y, p.y, scale.y, false);
        n.child_min_z[i] = q(cb.min.z, p.z, scale.z, false);
        n.child_max_x[i] = q(cb.max.x, p.x, scale.x, true);
        n.child_max_y[i] = q(cb.max.y, p.y, scale.y, true);
        n.child_max_z[i] = q(cb.max.z, p.z, scale.z, true);
    }
    n
}

/// obvhs's `build_cwbvh` (PLOC, reinsertion, conversion) with the conversion split as above;
/// adds the time spent to `core_time`.
pub(super) fn build_cwbvh_split(boxes: &[Aabb], params: obvhs::BvhBuildParams, split: SplitParams, core_time: &mut std::time::Duration) -> CwBvh {
    let t = web_time::Instant::now();
    let indices: Vec<u32> = (0..boxes.len() as u32).into_par_iter().collect();
    let mut bvh2 = obvhs::ploc::PlocBuilder::with_capacity(boxes.len()).build(
        params.ploc_search_distance,
        boxes,
        indices,
        params.sort_precision,
        params.search_depth_threshold,
    );
    obvhs::bvh2::reinsertion::ReinsertionOptimizer::default().run(&mut bvh2, params.reinsertion_batch_ratio, None);
    let cw = bvh2_to_cwbvh_split(&bvh2, params.max_prims_per_leaf, split);
    *core_time += t.elapsed();
    cw
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3A;
    use obvhs::ray::{Ray, RayHit};

    fn lcg(seed: &mut u64) -> f32 {
        *seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (*seed >> 40) as f32 / (1u64 << 24) as f32
    }

    /// Random small boxes, a cluster of 16 coincident ones (more make PLOC trees deeper than
    /// obvhs's validation accepts) and a few long thin ones.
    fn boxes(n: usize, seed: u64) -> Vec<Aabb> {
        let mut s = seed;
        (0..n)
            .map(|i| {
                let c = Vec3A::new(lcg(&mut s), lcg(&mut s), lcg(&mut s)) * 100.0;
                match i % 10 {
                    0 if i < 160 => Aabb::new(Vec3A::splat(50.0), Vec3A::splat(51.0)),
                    1 if i % 100 == 1 => Aabb::new(c - Vec3A::new(30.0, 0.5, 0.5), c + Vec3A::new(30.0, 0.5, 0.5)),
                    _ => Aabb::new(c - 0.7, c + 0.7),
                }
            })
            .collect()
    }

    fn ploc(b: &[Aabb]) -> Bvh2 {
        let p = obvhs::BvhBuildParams::fast_build();
        let mut bvh2 = obvhs::ploc::PlocBuilder::with_capacity(b.len()).build(
            p.ploc_search_distance,
            b,
            (0..b.len() as u32).collect(),
            p.sort_precision,
            p.search_depth_threshold,
        );
        obvhs::bvh2::reinsertion::ReinsertionOptimizer::default().run(&mut bvh2, p.reinsertion_batch_ratio, None);
        bvh2
    }

    /// SAH cost over the quantised child boxes, relative to the root box (1 per node test,
    /// 1 per primitive).
    fn sah(cw: &CwBvh) -> f64 {
        let root = cw.total_aabb.half_area() as f64;
        let mut cost = 1.0;
        for n in &cw.nodes {
            for i in 0..8 {
                if n.is_child_empty(i) {
                    continue;
                }
                let a = n.child_aabb(i).half_area() as f64 / root;
                cost += if n.is_leaf(i) { a * n.child_primitives(i).1 as f64 } else { a };
            }
        }
        cost
    }

    #[test]
    fn split_conversion_finds_every_box_a_ray_crosses() {
        for (n, cut_depth) in [(3usize, 2u32), (200, 1), (5000, 3), (5000, 6), (20_000, 6)] {
            let b = boxes(n, n as u64);
            let bvh2 = ploc(&b);
            let cw = bvh2_to_cwbvh_split(&bvh2, 3, SplitParams { min_prims: 0, cut_depth });
            let plain = bvh2_to_cwbvh(&bvh2, 3, true, false);
            // obvhs's own checks (child ranges, conservative quantised boxes, each primitive once).
            cw.validate(&b, false);
            let mut prims = cw.primitive_indices.clone();
            prims.sort_unstable();
            assert_eq!(prims, (0..n as u32).collect::<Vec<_>>(), "n = {n}: every primitive once");
            if n >= 5000 {
                let (s, p) = (sah(&cw), sah(&plain));
                assert!(s <= p * 1.03, "n = {n}, cut {cut_depth}: SAH {s:.1} against obvhs's {p:.1}");
                assert!(cw.nodes.len() as f64 <= plain.nodes.len() as f64 * 1.03 + 8.0, "node count {} against {}", cw.nodes.len(), plain.nodes.len());
            }
            // Every box a ray crosses is reached by the traversal (no hit shortens the ray).
            let mut s = 7u64;
            for _ in 0..300 {
                let o = Vec3A::new(lcg(&mut s), lcg(&mut s), lcg(&mut s)) * 160.0 - 30.0;
                let target = Vec3A::new(lcg(&mut s), lcg(&mut s), lcg(&mut s)) * 100.0;
                let ray = Ray::new(o, (target - o).normalize(), 0.0, f32::INFINITY);
                let mut reached = vec![false; n];
                cw.ray_traverse(ray, &mut RayHit::none(), |_, slot| {
                    reached[cw.primitive_indices[slot] as usize] = true;
                    f32::INFINITY
                });
                for (i, bx) in b.iter().enumerate() {
                    if bx.intersect_ray(&ray) < f32::INFINITY {
                        assert!(reached[i], "n = {n}, cut {cut_depth}: box {i} crossed but not reached");
                    }
                }
            }
        }
    }

    #[test]
    fn small_trees_are_converted_in_one_piece() {
        let b = boxes(1000, 3);
        let bvh2 = ploc(&b);
        let cw = bvh2_to_cwbvh_split(&bvh2, 3, SplitParams::default());
        let plain = bvh2_to_cwbvh(&bvh2, 3, true, false);
        assert_eq!(cw.nodes, plain.nodes);
        assert_eq!(cw.primitive_indices, plain.primitive_indices);
    }

    #[test]
    fn scale_exponent_covers_the_extent() {
        for extent in [0.0f32, 1e-30, 1e-3, 1.0, 255.0, 256.0, 1000.0, 3.4e38] {
            let s = f32::from_bits((scale_exponent(extent) as u32) << 23);
            assert!(255.0 * s >= extent.min(1e38), "extent {extent}: scale {s}");
            assert!(s <= (extent.max(1e-20) / 255.0) * 2.0 || s == f32::MIN_POSITIVE, "extent {extent}: scale {s} not the smallest");
        }
    }
}
