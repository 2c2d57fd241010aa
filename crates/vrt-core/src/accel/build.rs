//! Building the trees with obvhs and flattening them into the `SceneAccel` buffers.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Duration;
use web_time::Instant;

use super::cwbvh_build::build_cwbvh;
use bytemuck::Zeroable;
use glam::{Vec3, Vec3A};
use obvhs::aabb::Aabb;
use obvhs::cwbvh::CwBvh;
use obvhs::triangle::Triangle;
use rayon::prelude::*;

use super::depth::tree_depth;
use super::molecules::{cylinder_bounds, sphere_bounds, MOLECULE_INSTANCE_FLAG, PRIM_CYLINDER};
use super::{
    instance_matrices, AccelError, AccelParams, AccelStats, BlasStats, CwBvhNode, GpuCylinder, GpuInstance, GpuSphere, GpuTriangle, InstanceKind,
    MoleculeBlasStats, SceneAccel, INVALID, TLAS_BOX_PAD,
};
use crate::molecule::{Cylinder, MoleculeGeometry, Sphere};
use crate::{Mesh, Scene};

/// A finished BLAS before it is appended to the shared buffers.
struct Blas {
    bvh: CwBvh,
    build_time: Duration,
}

/// Checks a mesh and builds its BLAS (`None` for a mesh without triangles).
fn build_blas(mi: usize, mesh: &Mesh, params: &AccelParams) -> Result<Option<Blas>, AccelError> {
    if let Some(v) = mesh.positions.iter().position(|p| !p.is_finite()) {
        return Err(AccelError::NonFiniteVertex { mesh: mi, name: mesh.name.clone(), vertex: v });
    }
    if mesh.indices.is_empty() {
        return Ok(None);
    }
    let nv = mesh.positions.len();
    let mut tris = Vec::with_capacity(mesh.indices.len());
    for (ti, t) in mesh.indices.iter().enumerate() {
        if let Some(&bad) = t.iter().find(|&&i| i as usize >= nv) {
            return Err(AccelError::IndexOutOfRange { mesh: mi, name: mesh.name.clone(), triangle: ti, index: bad, vertex_count: nv });
        }
        let [a, b, c] = t.map(|i| Vec3A::from(mesh.positions[i as usize]));
        tris.push(Triangle { v0: a, v1: b, v2: c });
    }
    let mut build_time = Duration::ZERO;
    // No spatial pre-splits: a triangle must sit in exactly one leaf, because shadow and AO rays
    // multiply (1 - opacity) over every triangle they reach (a duplicate would count twice).
    let blas_params = obvhs::BvhBuildParams { pre_split: false, ..params.blas };
    let bvh = if super::bounded::mostly_identical(&tris) {
        super::bounded::build_bounded_cwbvh(&tris, blas_params.max_prims_per_leaf)
    } else {
        let t = Instant::now();
        let bvh = build_cwbvh(&tris, blas_params);
        build_time += t.elapsed();
        bvh
    };
    let bvh = super::bounded::shallow_enough(bvh, &tris, super::bounded::depth_budget(params.stack_size), blas_params.max_prims_per_leaf);
    Ok(Some(Blas { bvh, build_time }))
}

/// Builds every mesh's BLAS, on several threads when allowed and useful.
fn build_all_blas(scene: &Scene, params: &AccelParams) -> Result<Vec<Option<Blas>>, AccelError> {
    let n = scene.meshes.len();
    let threads = if params.parallel {
        let work = scene.meshes.iter().filter(|m| !m.indices.is_empty()).count();
        std::thread::available_parallelism().map(|p| p.get()).unwrap_or(1).min(work)
    } else {
        1
    };
    if threads <= 1 {
        return scene.meshes.iter().enumerate().map(|(i, m)| build_blas(i, m, params)).collect();
    }
    // Largest meshes first, so that one big mesh does not start last.
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by_key(|&i| std::cmp::Reverse(scene.meshes[i].indices.len()));
    let next = AtomicUsize::new(0);
    type Slot = Option<Result<Option<Blas>, AccelError>>;
    let results: Mutex<Vec<Slot>> = Mutex::new((0..n).map(|_| None).collect());
    std::thread::scope(|s| {
        for _ in 0..threads {
            s.spawn(|| loop {
                let k = next.fetch_add(1, Ordering::Relaxed);
                if k >= n {
                    break;
                }
                let i = order[k];
                let r = build_blas(i, &scene.meshes[i], params);
                results.lock().unwrap_or_else(|e| e.into_inner())[i] = Some(r);
            });
        }
    });
    results.into_inner().unwrap_or_else(|e| e.into_inner()).into_iter().map(|r| r.expect("every mesh was built")).collect()
}

/// Appends a tree's nodes with rebased indices; returns its root.
fn append_tree(nodes: &mut Vec<CwBvhNode>, tree: &[CwBvhNode], primitive_offset: u32) -> Result<u32, AccelError> {
    let base = u32::try_from(nodes.len()).map_err(|_| AccelError::TooLarge("BVH nodes"))?;
    if nodes.len() + tree.len() >= INVALID as usize {
        return Err(AccelError::TooLarge("BVH nodes"));
    }
    nodes.extend(tree.iter().map(|n| {
        let mut n = *n;
        n.child_base_idx = n.child_base_idx.wrapping_add(base);
        n.primitive_base_idx = n.primitive_base_idx.wrapping_add(primitive_offset);
        n
    }));
    Ok(base)
}

/// World box of the 8 corners of `lo..hi` under `rows`, grown by `TLAS_BOX_PAD`.
fn world_box(rows: &[[f32; 4]; 3], lo: Vec3, hi: Vec3) -> Aabb {
    let mut b = Aabb::empty();
    for i in 0..8 {
        let c = Vec3::new(if i & 1 == 0 { lo.x } else { hi.x }, if i & 2 == 0 { lo.y } else { hi.y }, if i & 4 == 0 { lo.z } else { hi.z });
        b.extend(super::xform_point(rows, c).into());
    }
    let size = (b.max - b.min).max_element();
    let dist = b.min.abs().max(b.max.abs()).max_element();
    let pad = TLAS_BOX_PAD * size.max(dist) + f32::MIN_POSITIVE;
    Aabb::new(b.min - pad, b.max + pad)
}

/// Builds a TLAS over `boxes`, appends it, and returns (root, depth, node count, primitive order).
fn build_tlas(nodes: &mut Vec<CwBvhNode>, boxes: &[Aabb], params: &AccelParams) -> Result<(u32, u32, u32, Vec<u32>), AccelError> {
    if boxes.is_empty() {
        return Ok((INVALID, 0, 0, Vec::new()));
    }
    let bvh = if super::bounded::mostly_identical(boxes) {
        super::bounded::build_bounded_cwbvh(boxes, params.tlas.max_prims_per_leaf)
    } else {
        build_cwbvh(boxes, params.tlas)
    };
    let bvh = super::bounded::shallow_enough(bvh, boxes, super::bounded::depth_budget(params.stack_size), params.tlas.max_prims_per_leaf);
    debug_assert_eq!(bvh.primitive_indices.len(), boxes.len());
    let root = append_tree(nodes, &bvh.nodes, 0)?;
    let depth = tree_depth(nodes, root);
    Ok((root, depth, bvh.nodes.len() as u32, bvh.primitive_indices))
}

pub(super) fn build(scene: &Scene, params: &AccelParams) -> Result<SceneAccel, AccelError> {
    let t_start = Instant::now();
    // Reference and transform checks first: they are cheap.
    for (i, mi) in scene.mesh_instances.iter().enumerate() {
        if mi.mesh >= scene.meshes.len() {
            return Err(AccelError::BadReference { kind: InstanceKind::Mesh, instance: i, target: mi.mesh, count: scene.meshes.len() });
        }
    }
    for (i, vi) in scene.volume_instances.iter().enumerate() {
        if vi.volume >= scene.volumes.len() {
            return Err(AccelError::BadReference { kind: InstanceKind::Volume, instance: i, target: vi.volume, count: scene.volumes.len() });
        }
    }
    if scene.meshes.len() >= INVALID as usize || scene.mesh_instances.len() >= INVALID as usize || scene.volume_instances.len() >= INVALID as usize {
        return Err(AccelError::TooLarge("meshes or instances"));
    }

    for (i, mi) in scene.molecule_instances.iter().enumerate() {
        if mi.molecule >= scene.molecules.len() {
            return Err(AccelError::BadReference { kind: InstanceKind::Molecule, instance: i, target: mi.molecule, count: scene.molecules.len() });
        }
    }

    // The molecule group's counts, before any tree is built (see `budget`).
    let budget = super::budget::molecule_budget(scene).map_err(|e| match e {
        super::budget::BudgetError::Molecule { instance, reason } => AccelError::BadMolecule { instance, reason },
        e => AccelError::Budget(e),
    })?;
    super::budget::check_host(&budget, format!("{} spheres, {} cylinders, {} molecule copies", budget.spheres, budget.cylinders, budget.copies))?;

    let mut acc = SceneAccel { mesh_tlas_root: INVALID, volume_tlas_root: INVALID, molecule_tlas_root: INVALID, ..Default::default() };
    let mut stats = AccelStats::default();

    // BLASes.
    let t_blas = Instant::now();
    let blases = build_all_blas(scene, params)?;
    stats.blas_build_time = t_blas.elapsed();
    let mut blas_bounds = vec![None; scene.meshes.len()];
    let mut blas_depth = vec![0u32; scene.meshes.len()];
    for (mi, blas) in blases.into_iter().enumerate() {
        let Some(blas) = blas else {
            acc.blas_roots.push(INVALID);
            continue;
        };
        let mesh = &scene.meshes[mi];
        let first = acc.triangles.len();
        if first + blas.bvh.primitive_indices.len() >= INVALID as usize {
            return Err(AccelError::TooLarge("triangles"));
        }
        let root = append_tree(&mut acc.nodes, &blas.bvh.nodes, first as u32)?;
        acc.triangles.extend(blas.bvh.primitive_indices.iter().map(|&pi| {
            let [a, b, c] = mesh.indices[pi as usize].map(|i| mesh.positions[i as usize]);
            GpuTriangle { v0: a.to_array(), prim: pi, e1: (b - a).to_array(), mesh: mi as u32, e2: (c - a).to_array(), _pad: 0 }
        }));
        let depth = tree_depth(&acc.nodes, root);
        blas_depth[mi] = depth;
        blas_bounds[mi] = Some((Vec3::from(blas.bvh.total_aabb.min), Vec3::from(blas.bvh.total_aabb.max)));
        acc.blas_roots.push(root);
        stats.blas.push(BlasStats {
            mesh: mi,
            root,
            node_count: blas.bvh.nodes.len() as u32,
            first_triangle: first as u32,
            triangle_count: blas.bvh.primitive_indices.len() as u32,
            depth,
            build_time: blas.build_time,
        });
        stats.max_blas_depth = stats.max_blas_depth.max(depth);
    }
    stats.blas_node_count = acc.nodes.len() as u32;

    // Instances.
    let mut mesh_insts = Vec::new();
    let mut mesh_boxes = Vec::new();
    let mut instanced_blas_depth = 0;
    for (i, mi) in scene.mesh_instances.iter().enumerate() {
        if !mi.visible {
            continue;
        }
        let Some((lo, hi)) = blas_bounds[mi.mesh] else { continue };
        let (o2w, w2o) =
            instance_matrices(mi.transform.as_dmat4()).map_err(|reason| AccelError::BadTransform { kind: InstanceKind::Mesh, instance: i, reason })?;
        mesh_boxes.push(world_box(&o2w, lo, hi));
        mesh_insts.push(GpuInstance {
            world_to_object: w2o,
            object_to_world: o2w,
            blas_root: acc.blas_roots[mi.mesh],
            index: i as u32,
            kind_data: mi.mesh as u32,
            flags: 0,
        });
        instanced_blas_depth = instanced_blas_depth.max(blas_depth[mi.mesh]);
    }
    let mut vol_insts = Vec::new();
    let mut vol_boxes = Vec::new();
    for (i, vi) in scene.volume_instances.iter().enumerate() {
        if !vi.visible {
            continue;
        }
        let vol = &scene.volumes[vi.volume];
        let m = vi.transform.as_dmat4() * vol.unit_to_world().as_dmat4();
        let (o2w, w2o) = instance_matrices(m).map_err(|reason| AccelError::BadTransform { kind: InstanceKind::Volume, instance: i, reason })?;
        vol_boxes.push(world_box(&o2w, Vec3::ZERO, Vec3::ONE));
        vol_insts.push(GpuInstance { world_to_object: w2o, object_to_world: o2w, blas_root: INVALID, index: i as u32, kind_data: vi.volume as u32, flags: 0 });
    }

    // TLASes.
    let t_tlas = Instant::now();
    let (root, depth, count, order) = build_tlas(&mut acc.nodes, &mesh_boxes, params)?;
    acc.mesh_tlas_root = root;
    stats.mesh_tlas_depth = depth;
    stats.mesh_tlas_node_count = count;
    acc.mesh_instances = order.iter().map(|&k| mesh_insts[k as usize]).collect();
    let (root, depth, count, order) = build_tlas(&mut acc.nodes, &vol_boxes, params)?;
    acc.volume_tlas_root = root;
    stats.volume_tlas_depth = depth;
    stats.volume_tlas_node_count = count;
    acc.volume_instances = order.iter().map(|&k| vol_insts[k as usize]).collect();
    stats.tlas_build_time = t_tlas.elapsed();

    build_molecule_group(scene, params, &mut acc, &mut stats)?;

    // Stack bounds.
    if stats.molecule_stack_needed as usize > params.stack_size {
        return Err(AccelError::TooDeep {
            what: format!("molecule TLAS (depth {}) + BLAS (depth {})", stats.molecule_tlas_depth, stats.max_molecule_blas_depth),
            needed: stats.molecule_stack_needed as usize,
            stack_size: params.stack_size,
        });
    }
    if acc.mesh_tlas_root != INVALID {
        stats.mesh_stack_needed = stats.mesh_tlas_depth + 2 + instanced_blas_depth;
    }
    if acc.volume_tlas_root != INVALID {
        stats.volume_stack_needed = stats.volume_tlas_depth;
    }
    if stats.mesh_stack_needed as usize > params.stack_size {
        return Err(AccelError::TooDeep {
            what: format!("mesh TLAS (depth {}) + BLAS (depth {})", stats.mesh_tlas_depth, instanced_blas_depth),
            needed: stats.mesh_stack_needed as usize,
            stack_size: params.stack_size,
        });
    }
    if stats.volume_stack_needed as usize > params.stack_size {
        return Err(AccelError::TooDeep {
            what: format!("volume TLAS (depth {})", stats.volume_tlas_depth),
            needed: stats.volume_stack_needed as usize,
            stack_size: params.stack_size,
        });
    }

    stats.build_time = t_start.elapsed();
    acc.stats = stats;
    Ok(acc)
}

/// The molecule group: per visible molecule instance, its representations' spheres and
/// cylinders in one BLAS (appended after the volume TLAS), one TLAS entry per assembly copy, and
/// the molecule TLAS (its leaves rebased past the mesh instances; see `accel::molecules`).
fn build_molecule_group(scene: &Scene, params: &AccelParams, acc: &mut SceneAccel, stats: &mut AccelStats) -> Result<(), AccelError> {
    let t0 = Instant::now();
    let first_node = acc.nodes.len();
    let mut insts = Vec::new();
    let mut boxes = Vec::new();
    // Instances of one molecule with equal representations share a BLAS per assembly part
    // (10,000 copies of a molecule are one tree and 10,000 TLAS entries).
    type BlasKey = (usize, String, Vec<String>);
    let mut shared: std::collections::HashMap<BlasKey, (u32, Vec3, Vec3)> = std::collections::HashMap::new();
    for (i, mi) in scene.molecule_instances.iter().enumerate() {
        if !mi.visible {
            continue;
        }
        let mol = &scene.molecules[mi.molecule];
        let parts = mol.assembly_parts(mi.assembly.as_deref()).map_err(|reason| AccelError::BadMolecule { instance: i, reason })?;
        let mut full: Option<MoleculeGeometry> = None;
        let mut copy = 0u32;
        for (chains, ops) in parts {
            let key = super::budget::blas_key(mi.molecule, &mi.representations, &chains);
            let (root, lo, hi) = match shared.get(&key) {
                Some(&found) => found,
                None => {
                    if full.is_none() {
                        let tg = Instant::now();
                        let g = crate::molecule::build_geometry(mol, &mi.representations);
                        stats.molecule_geometry_time += tg.elapsed();
                        let tc = Instant::now();
                        if g.spheres.par_iter().any(|s| !s.center.is_finite() || !s.radius.is_finite())
                            || g.cylinders.par_iter().any(|c| !c.p0.is_finite() || !c.p1.is_finite() || !c.radius.is_finite())
                        {
                            return Err(AccelError::BadMolecule {
                                instance: i,
                                reason: format!("molecule {} has a non-finite atom position or radius", mol.name),
                            });
                        }
                        stats.molecule_boxes_time += tc.elapsed();
                        full = Some(g);
                    }
                    let full = full.as_ref().expect("built above");
                    match build_part_blas(mol, &chains, full, i, params, acc, stats)? {
                        None => {
                            copy += ops.len() as u32;
                            continue;
                        }
                        Some(found) => {
                            shared.insert(key, found);
                            found
                        }
                    }
                }
            };
            for op in &ops {
                let m = (mi.transform * *op).as_dmat4();
                let (o2w, w2o) = instance_matrices(m).map_err(|reason| AccelError::BadTransform { kind: InstanceKind::Molecule, instance: i, reason })?;
                boxes.push(world_box(&o2w, lo, hi));
                insts.push(GpuInstance {
                    world_to_object: w2o,
                    object_to_world: o2w,
                    blas_root: root,
                    index: i as u32,
                    kind_data: copy,
                    flags: MOLECULE_INSTANCE_FLAG,
                });
                copy += 1;
            }
        }
    }
    stats.molecule_blas_node_count = (acc.nodes.len() - first_node) as u32;
    let (root, depth, count, order) = build_tlas(&mut acc.nodes, &boxes, params)?;
    if root != INVALID {
        // Leaves index the GPU's one instance array: mesh instances first, then these.
        let base = acc.mesh_instances.len() as u32;
        for n in &mut acc.nodes[root as usize..] {
            n.primitive_base_idx = n.primitive_base_idx.wrapping_add(base);
        }
    }
    acc.molecule_tlas_root = root;
    stats.molecule_tlas_depth = depth;
    stats.molecule_tlas_node_count = count;
    acc.molecule_instances = order.iter().map(|&k| insts[k as usize]).collect();
    if root != INVALID {
        stats.molecule_stack_needed = depth + 2 + stats.max_molecule_blas_depth;
    }
    stats.molecule_build_time = t0.elapsed();
    Ok(())
}

/// Builds the BLAS of one assembly part (the primitives of its chains, all when `chains` is
/// empty), appends it, and returns its (root, bounds); `None` when the part draws nothing.
fn build_part_blas(
    mol: &crate::Molecule,
    chains: &[String],
    full: &MoleculeGeometry,
    i: usize,
    params: &AccelParams,
    acc: &mut SceneAccel,
    stats: &mut AccelStats,
) -> Result<Option<(u32, Vec3, Vec3)>, AccelError> {
    let tc = Instant::now();
    // A part that names chains gets its own BLAS of those chains' primitives (indices into
    // `full`, so that nothing is copied for the common part without chains).
    let part = if chains.is_empty() {
        PartPrims::All
    } else {
        let keep = |atom: u32| chains.iter().any(|c| *c == mol.atoms[atom as usize].chain);
        PartPrims::Subset {
            spheres: full.spheres.par_iter().enumerate().filter(|(_, s)| keep(s.atom)).map(|(k, _)| k as u32).collect(),
            cylinders: full.cylinders.par_iter().enumerate().filter(|(_, c)| keep(c.atoms[0])).map(|(k, _)| k as u32).collect(),
        }
    };
    let (ns, nc) = part.counts(full);
    if ns + nc == 0 {
        return Ok(None);
    }
    let (n_s, n_c) = (acc.spheres.len(), acc.cylinders.len());
    let total = acc.prim_refs.len() + ns + nc;
    if total >= (PRIM_CYLINDER as usize) || n_s + ns >= PRIM_CYLINDER as usize || n_c + nc >= PRIM_CYLINDER as usize {
        return Err(AccelError::TooLarge("molecule primitives"));
    }
    // Build primitive k: sphere k for k < ns, else cylinder k - ns (of the part).
    let pboxes: Vec<Aabb> = (0..ns + nc)
        .into_par_iter()
        .map(|k| {
            let (lo, hi) = if k < ns { sphere_bounds(part.sphere(full, k)) } else { cylinder_bounds(part.cylinder(full, k - ns)) };
            Aabb::new(lo.into(), hi.into())
        })
        .collect();
    stats.molecule_boxes_time += tc.elapsed();
    let tb = Instant::now();
    let mut core_time = Duration::ZERO;
    let bvh = if super::bounded::mostly_identical(&pboxes) {
        super::bounded::build_bounded_cwbvh(&pboxes, params.molecule_blas.max_prims_per_leaf)
    } else {
        super::split_convert::build_cwbvh_split(&pboxes, params.molecule_blas, super::split_convert::SplitParams::default(), &mut core_time)
    };
    // Coincident atoms make obvhs trees too deep for the traversal stack.
    let bvh = super::bounded::shallow_enough(bvh, &pboxes, super::bounded::depth_budget(params.stack_size), params.molecule_blas.max_prims_per_leaf);
    drop(pboxes);
    stats.molecule_blas_time += tb.elapsed();
    let tf = Instant::now();
    let first_ref = acc.prim_refs.len() as u32;
    let root = append_tree(&mut acc.nodes, &bvh.nodes, first_ref)?;
    // Primitives in BLAS order, each kind in its own array.
    push_part_primitives(acc, &bvh.primitive_indices, ns as u32, &part, full);
    let depth = tree_depth(&acc.nodes, root);
    stats.max_molecule_blas_depth = stats.max_molecule_blas_depth.max(depth);
    acc.molecule_blas.push(MoleculeBlasStats {
        instance: i,
        root,
        node_count: bvh.nodes.len() as u32,
        first_ref,
        sphere_count: (acc.spheres.len() - n_s) as u32,
        cylinder_count: (acc.cylinders.len() - n_c) as u32,
        depth,
    });
    stats.molecule_flatten_time += tf.elapsed();
    Ok(Some((root, Vec3::from(bvh.total_aabb.min), Vec3::from(bvh.total_aabb.max))))
}

/// Which primitives of a molecule instance's geometry one assembly part draws.
enum PartPrims {
    /// All of them.
    All,
    /// Those of the part's chains (indices into the geometry's spheres and cylinders).
    Subset { spheres: Vec<u32>, cylinders: Vec<u32> },
}

impl PartPrims {
    fn counts(&self, g: &MoleculeGeometry) -> (usize, usize) {
        match self {
            PartPrims::All => (g.spheres.len(), g.cylinders.len()),
            PartPrims::Subset { spheres, cylinders } => (spheres.len(), cylinders.len()),
        }
    }
    #[inline]
    fn sphere<'g>(&self, g: &'g MoleculeGeometry, k: usize) -> &'g Sphere {
        match self {
            PartPrims::All => &g.spheres[k],
            PartPrims::Subset { spheres, .. } => &g.spheres[spheres[k] as usize],
        }
    }
    #[inline]
    fn cylinder<'g>(&self, g: &'g MoleculeGeometry, k: usize) -> &'g Cylinder {
        match self {
            PartPrims::All => &g.cylinders[k],
            PartPrims::Subset { cylinders, .. } => &g.cylinders[cylinders[k] as usize],
        }
    }
}

/// Appends a BLAS's primitives in its primitive order `order` (build primitive `k` is sphere
/// `k` of the part for `k < ns`, else cylinder `k - ns`): the `j`-th sphere met goes to
/// `spheres[first_sphere + j]` with `prim_refs` entry `first_sphere + j`, the `j`-th cylinder to
/// `cylinders[first_cylinder + j]` with entry `PRIM_CYLINDER | (first_cylinder + j)`. In parallel
/// over chunks of `order`, each writing its own ranges of the three arrays.
fn push_part_primitives(acc: &mut SceneAccel, order: &[u32], ns: u32, part: &PartPrims, full: &MoleculeGeometry) {
    const CHUNK: usize = 1 << 15;
    let spheres_in: Vec<usize> = order.par_chunks(CHUNK).map(|c| c.iter().filter(|&&pi| pi < ns).count()).collect();
    let nc = order.len() - spheres_in.iter().sum::<usize>();
    let (s0, c0, r0) = (acc.spheres.len(), acc.cylinders.len(), acc.prim_refs.len());
    acc.spheres.resize(s0 + (order.len() - nc), GpuSphere::zeroed());
    acc.cylinders.resize(c0 + nc, GpuCylinder::zeroed());
    acc.prim_refs.resize(r0 + order.len(), 0);
    // Split the new ranges into one piece per chunk.
    let (mut s_rest, mut c_rest) = (&mut acc.spheres[s0..], &mut acc.cylinders[c0..]);
    let (mut s_at, mut c_at) = (s0 as u32, c0 as u32);
    let mut jobs = Vec::with_capacity(spheres_in.len());
    for ((refs, src), &k) in acc.prim_refs[r0..].chunks_mut(CHUNK).zip(order.chunks(CHUNK)).zip(&spheres_in) {
        let (sa, sb) = std::mem::take(&mut s_rest).split_at_mut(k);
        let (ca, cb) = std::mem::take(&mut c_rest).split_at_mut(src.len() - k);
        (s_rest, c_rest) = (sb, cb);
        jobs.push((refs, src, sa, ca, s_at, c_at));
        s_at += k as u32;
        c_at += (src.len() - k) as u32;
    }
    jobs.into_par_iter().for_each(|(refs, src, sa, ca, s_at, c_at)| {
        let (mut si, mut ci) = (0usize, 0usize);
        for (r, &pi) in refs.iter_mut().zip(src) {
            if pi < ns {
                sa[si] = GpuSphere::from(part.sphere(full, pi as usize));
                *r = s_at + si as u32;
                si += 1;
            } else {
                ca[ci] = GpuCylinder::from(part.cylinder(full, (pi - ns) as usize));
                *r = PRIM_CYLINDER | (c_at + ci as u32);
                ci += 1;
            }
        }
    });
}
