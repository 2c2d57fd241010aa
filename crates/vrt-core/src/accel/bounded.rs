//! A bounded-depth fallback builder for trees that obvhs builds too deep.
//!
//! PLOC pairs nearest neighbours; when many primitives share one place (duplicate faces of a
//! scanned mesh, 300 coincident triangles, the fan of an 800-vertex convex polygon whose
//! triangles all touch one vertex, 1,000 volume instances at one position) the pairs chain and
//! the tree's depth grows with the primitive count (depth 34 for 300 coincident triangles),
//! past the fixed traversal stack of the GPU and CPU traversals.
//!
//! This builder sorts the primitives by the Morton code of their box centres (ties by index)
//! and splits every range at its middle, so the BVH2 has depth `ceil(log2 n)` whatever the
//! geometry, then collapses it to the 8-wide compressed layout with obvhs's `bvh2_to_cwbvh`,
//! the same conversion the normal build ends with (so the GPU reads it unchanged). Its quality
//! is below PLOC's on ordinary meshes, which is why it is only the fallback.
//!
//! Inputs where many primitives share one box exactly ([`mostly_identical`]: the coincident
//! stacks of issue 32, a pile of copies at one place) skip obvhs and go to this builder at once:
//! PLOC's nearest-neighbour merging degenerates there (millions of identical cylinders ran for
//! more than 10 minutes), while the median split is `O(n log n)` whatever the boxes.

use obvhs::aabb::Aabb;
use obvhs::bvh2::node::Bvh2Node;
use obvhs::bvh2::Bvh2;
use obvhs::cwbvh::bvh2_to_cwbvh::bvh2_to_cwbvh;
use obvhs::cwbvh::CwBvh;
use obvhs::Boundable;

use super::depth::tree_depth;

/// Largest compressed-tree depth accepted from obvhs before the fallback is tried: half of
/// what the traversal stack leaves after the 2 entries of the instance transition, so a TLAS
/// and a BLAS that both pass fit together.
pub(super) fn depth_budget(stack_size: usize) -> u32 {
    (stack_size.saturating_sub(2) / 2) as u32
}

/// Depth of a compressed tree (root = 0; 0 for an empty tree).
pub(super) fn cwbvh_depth(bvh: &CwBvh) -> u32 {
    if bvh.nodes.is_empty() {
        0
    } else {
        tree_depth(&bvh.nodes, 0)
    }
}

/// Returns `bvh` when its depth is within `budget`, else a bounded-depth rebuild over the same
/// primitives when that is shallower.
pub(super) fn shallow_enough<T: Boundable>(bvh: CwBvh, prims: &[T], budget: u32, max_prims_per_leaf: u32) -> CwBvh {
    if cwbvh_depth(&bvh) <= budget || prims.len() < 2 {
        return bvh;
    }
    let rebuilt = build_bounded_cwbvh(prims, max_prims_per_leaf);
    if cwbvh_depth(&rebuilt) < cwbvh_depth(&bvh) {
        rebuilt
    } else {
        bvh
    }
}

/// Whether at least an eighth of `prims` have the box of another primitive bit for bit (see
/// the module docs); `O(n log n)`, on several threads from 100k primitives on.
pub fn mostly_identical<T: Boundable + Sync>(prims: &[T]) -> bool {
    use rayon::prelude::*;
    if prims.len() < 64 {
        return false;
    }
    let key = |b: Aabb| -> u64 {
        // FNV-1a over the six coordinates' bits: equal boxes give equal keys.
        [b.min.x, b.min.y, b.min.z, b.max.x, b.max.y, b.max.z]
            .iter()
            .fold(0xcbf2_9ce4_8422_2325u64, |h, v| (h ^ v.to_bits() as u64).wrapping_mul(0x0100_0000_01b3))
    };
    let mut keys: Vec<u64> =
        if prims.len() >= 100_000 { prims.par_iter().map(|p| key(p.aabb())).collect() } else { prims.iter().map(|p| key(p.aabb())).collect() };
    keys.par_sort_unstable();
    let dups = keys.windows(2).filter(|w| w[0] == w[1]).count();
    dups * 8 >= prims.len()
}

/// Spreads the low 10 bits of `v` to every third bit.
fn spread_bits(v: u32) -> u32 {
    let mut x = v & 0x3ff;
    x = (x | (x << 16)) & 0x030000ff;
    x = (x | (x << 8)) & 0x0300f00f;
    x = (x | (x << 4)) & 0x030c30c3;
    x = (x | (x << 2)) & 0x09249249;
    x
}

/// 30-bit Morton code of a point in `bounds` (10 bits an axis).
fn morton(p: glam::Vec3A, bounds: &Aabb) -> u32 {
    let size = (bounds.max - bounds.min).max(glam::Vec3A::splat(f32::MIN_POSITIVE));
    let q = ((p - bounds.min) / size * 1023.0).clamp(glam::Vec3A::ZERO, glam::Vec3A::splat(1023.0));
    let q = [q.x, q.y, q.z].map(|c| if c.is_finite() { c as u32 } else { 0 });
    spread_bits(q[0]) | (spread_bits(q[1]) << 1) | (spread_bits(q[2]) << 2)
}

/// Builds a compressed BVH of depth at most `ceil(log2 n)` over `prims` (one primitive per
/// BVH2 leaf; `bvh2_to_cwbvh` may merge up to `max_prims_per_leaf` into a compressed leaf).
pub fn build_bounded_cwbvh<T: Boundable>(prims: &[T], max_prims_per_leaf: u32) -> CwBvh {
    if prims.is_empty() {
        return CwBvh::default();
    }
    let boxes: Vec<Aabb> = prims.iter().map(Boundable::aabb).collect();
    let mut centre_bounds = Aabb::empty();
    for b in &boxes {
        centre_bounds.extend(b.center());
    }
    let mut order: Vec<(u32, u32)> = boxes.iter().enumerate().map(|(i, b)| (morton(b.center(), &centre_bounds), i as u32)).collect();
    order.sort_unstable();
    let primitive_indices: Vec<u32> = order.iter().map(|&(_, i)| i).collect();
    // Root at 0; an inner node's children at first_index and first_index + 1 (obvhs's layout).
    let mut nodes = Vec::with_capacity(2 * prims.len());
    nodes.push(Bvh2Node::default());
    build_range(&mut nodes, &boxes, &primitive_indices, 0, 0, prims.len());
    let bvh2 = Bvh2 { nodes, primitive_indices, max_depth: 64, ..Default::default() };
    bvh2_to_cwbvh(&bvh2, max_prims_per_leaf.clamp(1, 3), true, false)
}

/// Fills node `ni` with the tree over sorted slots `lo..hi`; returns its box. Recursion depth
/// is `ceil(log2(hi - lo))`, at most 32.
fn build_range(nodes: &mut Vec<Bvh2Node>, boxes: &[Aabb], order: &[u32], ni: usize, lo: usize, hi: usize) -> Aabb {
    if hi - lo == 1 {
        let b = boxes[order[lo] as usize];
        nodes[ni] = Bvh2Node::new(b, 1, lo as u32);
        return b;
    }
    let first = nodes.len();
    nodes.push(Bvh2Node::default());
    nodes.push(Bvh2Node::default());
    let mid = lo + (hi - lo) / 2;
    let a = build_range(nodes, boxes, order, first, lo, mid);
    let b = build_range(nodes, boxes, order, first + 1, mid, hi);
    let bb = a.union(&b);
    nodes[ni] = Bvh2Node::new(bb, 0, first as u32);
    bb
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3A;
    use obvhs::triangle::Triangle;

    #[test]
    fn coincident_triangles_stay_shallow() {
        let t = Triangle { v0: Vec3A::ZERO, v1: Vec3A::X, v2: Vec3A::Y };
        for n in [1usize, 2, 3, 7, 300, 5000] {
            let tris = vec![t; n];
            let bvh = build_bounded_cwbvh(&tris, 3);
            let mut prims = bvh.primitive_indices.clone();
            prims.sort_unstable();
            assert_eq!(prims, (0..n as u32).collect::<Vec<_>>(), "n = {n}: every primitive once");
            let bound = (n as f64).log2().ceil() as u32;
            assert!(cwbvh_depth(&bvh) <= bound, "n = {n}: depth {} > {bound}", cwbvh_depth(&bvh));
        }
    }

    #[test]
    fn morton_orders_along_axes() {
        let b = Aabb::new(Vec3A::ZERO, Vec3A::ONE);
        assert_eq!(morton(Vec3A::ZERO, &b), 0);
        assert_eq!(morton(Vec3A::ONE, &b), (1 << 30) - 1);
        assert!(morton(Vec3A::new(0.9, 0.0, 0.0), &b) > morton(Vec3A::new(0.1, 0.0, 0.0), &b));
    }
}
