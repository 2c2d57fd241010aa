//! Walking the flattened CWBVH nodes: a node's inner children and the depth below a root (the
//! build, the bounded builder and the layout check all use them).

use super::CwBvhNode;

/// Absolute node index of inner child slot `i`.
#[inline]
pub(super) fn child_node(n: &CwBvhNode, i: u32) -> u32 {
    n.child_base_idx + (n.imask as u32 & ((1u32 << i) - 1)).count_ones()
}

/// Depth of the deepest inner node below `root` (root = 0), over the flattened nodes.
pub(super) fn tree_depth(nodes: &[CwBvhNode], root: u32) -> u32 {
    let mut stack = vec![(root, 0u32)];
    let mut max = 0;
    while let Some((ni, d)) = stack.pop() {
        max = max.max(d);
        let n = &nodes[ni as usize];
        for i in 0..8 {
            if n.imask & (1 << i) != 0 {
                stack.push((child_node(n, i), d + 1));
            }
        }
    }
    max
}
