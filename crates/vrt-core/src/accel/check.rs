//! The flattened layout's self-check (`SceneAccel::check_layout`, for tests): every tree's
//! indices stay inside it and reach each of its primitives exactly once.

use super::depth::{child_node, tree_depth};
use super::molecules::{MOLECULE_INSTANCE_FLAG, PRIM_CYLINDER};
use super::{SceneAccel, INVALID};

/// Walks one tree, checking index ranges; returns how often each primitive (relative to
/// `prim_range.start`) was reached.
fn walk_tree(acc: &SceneAccel, root: u32, node_range: std::ops::Range<u32>, prim_range: std::ops::Range<u32>, what: &str) -> Result<Vec<u32>, String> {
    let mut seen = vec![0u32; (prim_range.end - prim_range.start) as usize];
    let mut nodes_seen = 0u32;
    let mut stack = vec![root];
    while let Some(ni) = stack.pop() {
        if !node_range.contains(&ni) {
            return Err(format!("{what}: node {ni} outside {node_range:?}"));
        }
        nodes_seen += 1;
        let n = &acc.nodes[ni as usize];
        for i in 0..8u32 {
            let meta = n.child_meta[i as usize];
            if meta == 0 {
                if n.imask & (1 << i) != 0 {
                    return Err(format!("{what}: node {ni} slot {i} is empty but marked inner"));
                }
                continue;
            }
            if n.imask & (1 << i) != 0 {
                if meta & 31 != 24 + i as u8 {
                    return Err(format!("{what}: node {ni} slot {i}: inner meta {meta:#010b}"));
                }
                stack.push(child_node(n, i));
            } else {
                let first = n.primitive_base_idx + (meta & 31) as u32;
                let count = (meta >> 5).count_ones();
                if !matches!(meta >> 5, 0b001 | 0b011 | 0b111) {
                    return Err(format!("{what}: node {ni} slot {i}: leaf meta {meta:#010b}"));
                }
                for p in first..first + count {
                    if !prim_range.contains(&p) {
                        return Err(format!("{what}: node {ni} primitive {p} outside {prim_range:?}"));
                    }
                    seen[(p - prim_range.start) as usize] += 1;
                }
            }
        }
    }
    if nodes_seen != node_range.end - node_range.start {
        return Err(format!("{what}: reached {nodes_seen} of {} nodes", node_range.end - node_range.start));
    }
    Ok(seen)
}

pub(super) fn check_layout(acc: &SceneAccel) -> Result<(), String> {
    let s = &acc.stats;
    let mut next_node = 0u32;
    for b in &s.blas {
        if b.root != next_node || acc.blas_roots.get(b.mesh) != Some(&b.root) {
            return Err(format!("BLAS of mesh {} starts at {} (expected {next_node})", b.mesh, b.root));
        }
        let what = format!("BLAS of mesh {}", b.mesh);
        let seen = walk_tree(acc, b.root, b.root..b.root + b.node_count, b.first_triangle..b.first_triangle + b.triangle_count, &what)?;
        if let Some(p) = seen.iter().position(|&c| c != 1) {
            return Err(format!("{what}: triangle slot {p} reached {} times", seen[p]));
        }
        let tris = &acc.triangles[b.first_triangle as usize..(b.first_triangle + b.triangle_count) as usize];
        if tris.iter().any(|t| t.mesh as usize != b.mesh) {
            return Err(format!("{what}: triangle with another mesh index"));
        }
        // Every triangle of the mesh appears (more than once only with spatial splits).
        let mut prims: Vec<u32> = tris.iter().map(|t| t.prim).collect();
        prims.sort_unstable();
        prims.dedup();
        if prims.iter().enumerate().any(|(i, &p)| p != i as u32) {
            return Err(format!("{what}: triangle prims do not cover 0..n"));
        }
        if tree_depth(&acc.nodes, b.root) != b.depth {
            return Err(format!("{what}: depth mismatch"));
        }
        next_node += b.node_count;
    }
    if next_node != s.blas_node_count {
        return Err("BLAS node count mismatch".into());
    }
    let trees = [
        (acc.mesh_tlas_root, s.mesh_tlas_node_count, acc.mesh_instances.len(), s.mesh_tlas_depth, "mesh TLAS"),
        (acc.volume_tlas_root, s.volume_tlas_node_count, acc.volume_instances.len(), s.volume_tlas_depth, "volume TLAS"),
    ];
    for (root, count, n_inst, depth, what) in trees {
        if root == INVALID {
            if count != 0 || n_inst != 0 {
                return Err(format!("{what}: absent but has nodes or instances"));
            }
            continue;
        }
        if root != next_node {
            return Err(format!("{what}: root {root}, expected {next_node}"));
        }
        let seen = walk_tree(acc, root, root..root + count, 0..n_inst as u32, what)?;
        if let Some(p) = seen.iter().position(|&c| c != 1) {
            return Err(format!("{what}: instance slot {p} reached {} times", seen[p]));
        }
        if tree_depth(&acc.nodes, root) != depth {
            return Err(format!("{what}: depth mismatch"));
        }
        next_node += count;
    }
    for b in &acc.molecule_blas {
        if b.root != next_node {
            return Err(format!("molecule BLAS of instance {} starts at {} (expected {next_node})", b.instance, b.root));
        }
        let what = format!("molecule BLAS of instance {}", b.instance);
        let n = b.sphere_count + b.cylinder_count;
        let seen = walk_tree(acc, b.root, b.root..b.root + b.node_count, b.first_ref..b.first_ref + n, &what)?;
        if let Some(p) = seen.iter().position(|&c| c != 1) {
            return Err(format!("{what}: primitive slot {p} reached {} times", seen[p]));
        }
        if tree_depth(&acc.nodes, b.root) != b.depth {
            return Err(format!("{what}: depth mismatch"));
        }
        next_node += b.node_count;
    }
    if next_node - s.blas_node_count - s.mesh_tlas_node_count - s.volume_tlas_node_count != s.molecule_blas_node_count {
        return Err("molecule BLAS node count mismatch".into());
    }
    let refs_ok = acc.prim_refs.iter().all(|&r| {
        let i = (r & super::PRIM_INDEX) as usize;
        if r & PRIM_CYLINDER != 0 {
            i < acc.cylinders.len()
        } else {
            i < acc.spheres.len()
        }
    });
    if !refs_ok || acc.prim_refs.len() != acc.spheres.len() + acc.cylinders.len() {
        return Err("molecule primitive references do not cover the spheres and cylinders".into());
    }
    if acc.molecule_tlas_root != INVALID {
        if acc.molecule_tlas_root != next_node {
            return Err(format!("molecule TLAS: root {}, expected {next_node}", acc.molecule_tlas_root));
        }
        let base = acc.mesh_instances.len() as u32;
        let range = base..base + acc.molecule_instances.len() as u32;
        let seen = walk_tree(acc, acc.molecule_tlas_root, next_node..next_node + s.molecule_tlas_node_count, range, "molecule TLAS")?;
        if let Some(p) = seen.iter().position(|&c| c != 1) {
            return Err(format!("molecule TLAS: instance slot {p} reached {} times", seen[p]));
        }
        if tree_depth(&acc.nodes, acc.molecule_tlas_root) != s.molecule_tlas_depth {
            return Err("molecule TLAS: depth mismatch".into());
        }
        next_node += s.molecule_tlas_node_count;
    } else if !acc.molecule_instances.is_empty() {
        return Err("molecule TLAS absent but has instances".into());
    }
    if acc.molecule_instances.iter().any(|i| i.flags & MOLECULE_INSTANCE_FLAG == 0) || acc.mesh_instances.iter().any(|i| i.flags & MOLECULE_INSTANCE_FLAG != 0)
    {
        return Err("instance kind flags are wrong".into());
    }
    if next_node as usize != acc.nodes.len() {
        return Err(format!("{} nodes, trees cover {next_node}", acc.nodes.len()));
    }
    for inst in &acc.mesh_instances {
        let mesh = inst.kind_data as usize;
        if acc.blas_roots.get(mesh) != Some(&inst.blas_root) || inst.blas_root == INVALID {
            return Err(format!("mesh instance {}: blas_root {} does not match mesh {mesh}", inst.index, inst.blas_root));
        }
    }
    if acc.volume_instances.iter().any(|i| i.blas_root != INVALID) {
        return Err("volume instance with a BLAS root".into());
    }
    Ok(())
}
