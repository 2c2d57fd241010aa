//! Budgets from counts alone: before a molecule's geometry or any BVH is built, the exact
//! sphere, cylinder, reference and instance counts of every visible molecule instance (the
//! same rules as [`crate::molecule::build_geometry`], without building anything), the GPU
//! buffers they fill and the host memory of the build, checked against the GPU's limits.
//!
//! A scene that cannot fit is refused in well under a second instead of after minutes of
//! building (5 M atoms over a 128 MiB binding, 10,000 copies of a 12k-atom molecule, 1,000
//! representations). vrt-core knows no wgpu: callers pass the two limits as [`BufferLimits`].

use crate::molecule::{Molecule, Representation, Style};
use crate::Scene;

use super::{GpuCylinder, GpuInstance, GpuSphere, GpuTriangle};

/// The GPU limits the budget is checked against (`wgpu::Limits` fields of the same names).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BufferLimits {
    pub max_storage_buffer_binding_size: u64,
    pub max_buffer_size: u64,
}

impl Default for BufferLimits {
    /// The WebGPU defaults (128 MiB per binding, 256 MiB per buffer), also what lavapipe gives
    /// for bindings.
    fn default() -> Self {
        BufferLimits { max_storage_buffer_binding_size: 128 << 20, max_buffer_size: 256 << 20 }
    }
}

impl BufferLimits {
    /// The largest storage buffer that can be bound.
    pub fn max_binding(&self) -> u64 {
        self.max_storage_buffer_binding_size.min(self.max_buffer_size)
    }
}

/// Most host memory a molecule build may need (its buffers plus the largest BLAS build in
/// flight): 8 GiB.
pub const MAX_MOLECULE_BUILD_BYTES: u64 = 8 << 30;

/// Host bytes one primitive costs while its BLAS is built: the geometry record (about 64), its
/// box (32), obvhs's build arrays (about 150, measured as the RSS growth of a 1M-sphere build)
/// and the flattened copy (about 50).
const BUILD_BYTES_PER_PRIMITIVE: u64 = 300;

/// What the molecule group of a scene will hold, from counts.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct MoleculeBudget {
    /// Spheres and cylinders over all molecule BLASes (`SceneAccel::spheres`, `cylinders`).
    pub spheres: u64,
    pub cylinders: u64,
    /// Molecule BLASes (one per visible instance and assembly part with primitives).
    pub blas_count: u64,
    /// Primitives of the largest BLAS.
    pub largest_blas: u64,
    /// Molecule TLAS entries (instances times assembly copies).
    pub copies: u64,
    /// Fewest BVH nodes the molecule trees can have (a node reaches at most 8 children of 3
    /// primitives: `ceil(n / 24)` per tree).
    pub min_nodes: u64,
}

impl MoleculeBudget {
    /// `prim_refs` entries.
    pub fn prim_refs(&self) -> u64 {
        self.spheres + self.cylinders
    }
    /// Host bytes of the build: every buffer, plus the transient arrays of the largest BLAS.
    pub fn host_bytes(&self) -> u64 {
        self.spheres * GpuSphere::SIZE
            + self.cylinders * GpuCylinder::SIZE
            + 4 * self.prim_refs()
            + self.copies * GpuInstance::SIZE
            + 80 * self.min_nodes
            + BUILD_BYTES_PER_PRIMITIVE * self.largest_blas
    }
}

trait Sized32 {
    const SIZE: u64;
}
impl Sized32 for GpuSphere {
    const SIZE: u64 = std::mem::size_of::<GpuSphere>() as u64;
}
impl Sized32 for GpuCylinder {
    const SIZE: u64 = std::mem::size_of::<GpuCylinder>() as u64;
}
impl Sized32 for GpuInstance {
    const SIZE: u64 = std::mem::size_of::<GpuInstance>() as u64;
}
impl Sized32 for GpuTriangle {
    const SIZE: u64 = std::mem::size_of::<GpuTriangle>() as u64;
}

/// Why a scene does not fit.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum BudgetError {
    #[error("{what} need a storage buffer of {} but this GPU binds at most {} per storage buffer ({counts}); {hint}", crate::io::human_bytes(*bytes), crate::io::human_bytes(*max))]
    Binding { what: &'static str, bytes: u64, max: u64, counts: String, hint: &'static str },
    #[error("building the molecules would need about {} of memory, more than the limit of {} ({counts}); use fewer instances, representations or a smaller selection", crate::io::human_bytes(*bytes), crate::io::human_bytes(*max))]
    Host { bytes: u64, max: u64, counts: String },
    #[error("molecule instance {instance}: {reason}")]
    Molecule { instance: usize, reason: String },
    #[error("{0} primitives are too many for 32-bit indices")]
    Indices(&'static str),
}

/// Spheres and cylinders one representation of a molecule draws, per chain (in the order of
/// `Molecule::chains`): the counting twin of `build_geometry`.
fn rep_counts(m: &Molecule, rep: &Representation, chain_rank: &std::collections::HashMap<&str, usize>, out: &mut [(u64, u64)]) {
    let has_spheres = !(rep.style == Style::BallAndStick && rep.atom_scale == 0.0);
    let has_bonds = matches!(rep.style, Style::BallAndStick | Style::Licorice);
    let mut selected = vec![false; m.atoms.len()];
    let mask = rep.selection.mask(m);
    for (i, a) in m.atoms.iter().enumerate() {
        if !(a.position.is_finite() && mask[i]) {
            continue;
        }
        selected[i] = true;
        // Cartoons and surfaces are drawn as meshes and volumes derived before the build
        // (`molecule::derived`), not as spheres: they count nothing here.
        let radius = match rep.style {
            Style::SpaceFilling | Style::BallAndStick => a.element.vdw_radius() * rep.atom_scale,
            Style::Licorice => rep.bond_radius,
            Style::Cartoon | Style::Surface => 0.0,
        };
        if has_spheres && radius > 0.0 {
            out[chain_rank.get(a.chain.as_str()).copied().unwrap_or(0)].0 += 1;
        }
    }
    if has_bonds {
        for &[a, b] in &m.bonds {
            let (a, b) = (a as usize, b as usize);
            if a < m.atoms.len() && b < m.atoms.len() && selected[a] && selected[b] && m.atoms[a].position.distance_squared(m.atoms[b].position) > 0.0 {
                out[chain_rank.get(m.atoms[a].chain.as_str()).copied().unwrap_or(0)].1 += 1;
            }
        }
    }
}

/// The key under which instances share one BLAS (`accel::build` uses the same): the
/// molecule, its representations (their exact debug text: equal representations, equal key)
/// and the chains of the assembly part.
pub(super) fn blas_key(molecule: usize, reps: &[Representation], chains: &[String]) -> (usize, String, Vec<String>) {
    (molecule, format!("{reps:?}"), chains.to_vec())
}

/// The molecule group's counts (module docs). Instances of one molecule with equal
/// representations share their trees (as the build does); the selection counts of a
/// representation are computed once per molecule.
pub fn molecule_budget(scene: &Scene) -> Result<MoleculeBudget, BudgetError> {
    use std::collections::{HashMap, HashSet};
    let mut b = MoleculeBudget::default();
    let mut ranks: HashMap<usize, HashMap<&str, usize>> = HashMap::new();
    let mut counts: HashMap<(usize, String), Vec<(u64, u64)>> = HashMap::new();
    let mut seen: HashSet<(usize, String, Vec<String>)> = HashSet::new();
    for (i, mi) in scene.molecule_instances.iter().enumerate() {
        if !mi.visible {
            continue;
        }
        let mol = scene
            .molecules
            .get(mi.molecule)
            .ok_or_else(|| BudgetError::Molecule { instance: i, reason: format!("names molecule {} of {}", mi.molecule, scene.molecules.len()) })?;
        let parts = mol.assembly_parts(mi.assembly.as_deref()).map_err(|reason| BudgetError::Molecule { instance: i, reason })?;
        let rank = ranks.entry(mi.molecule).or_insert_with(|| mol.chains().into_iter().enumerate().map(|(k, c)| (c, k)).collect());
        let mut per_chain = vec![(0u64, 0u64); rank.len().max(1)];
        for rep in &mi.representations {
            // What decides the counts: the style, the selection and whether the radii are zero.
            let key = (mi.molecule, format!("{:?}|{:?}|{}|{}", rep.style, rep.selection, rep.atom_scale > 0.0, rep.bond_radius > 0.0));
            let c = counts.entry(key).or_insert_with(|| {
                let mut c = vec![(0u64, 0u64); rank.len().max(1)];
                rep_counts(mol, rep, rank, &mut c);
                c
            });
            for (acc, x) in per_chain.iter_mut().zip(c.iter()) {
                acc.0 += x.0;
                acc.1 += x.1;
            }
        }
        let all = per_chain.iter().fold((0, 0), |(s, c), &(a, b)| (s + a, c + b));
        for (names, ops) in &parts {
            let (s, c) = if names.is_empty() {
                all
            } else {
                names.iter().filter_map(|n| rank.get(n.as_str())).fold((0, 0), |(s, c), &k| (s + per_chain[k].0, c + per_chain[k].1))
            };
            if s + c == 0 {
                continue;
            }
            b.copies += ops.len() as u64;
            if seen.insert(blas_key(mi.molecule, &mi.representations, names)) {
                b.spheres += s;
                b.cylinders += c;
                b.blas_count += 1;
                b.largest_blas = b.largest_blas.max(s + c);
                b.min_nodes += (s + c).div_ceil(24);
            }
        }
    }
    if b.copies > 0 {
        b.min_nodes += b.copies.div_ceil(24);
    }
    Ok(b)
}

/// Checks the molecule group's buffers (and the triangles and instances beside them) against
/// `limits` and the build's host memory against [`MAX_MOLECULE_BUILD_BYTES`], from counts
/// alone; returns the counts.
pub fn check_scene_budget(scene: &Scene, limits: &BufferLimits) -> Result<MoleculeBudget, BudgetError> {
    let b = molecule_budget(scene)?;
    let max = limits.max_binding();
    let counts = format!("{} spheres, {} cylinders in {} trees, {} molecule copies", b.spheres, b.cylinders, b.blas_count, b.copies);
    let triangles: u64 = scene.meshes.iter().map(|m| m.indices.len() as u64).sum();
    let mesh_instances = scene.mesh_instances.iter().filter(|m| m.visible).count() as u64;
    let buffers: [(&'static str, u64, &'static str); 6] = [
        ("the molecule spheres", b.spheres * GpuSphere::SIZE, "use a smaller molecule, fewer representations or a smaller selection"),
        ("the molecule cylinders", b.cylinders * GpuCylinder::SIZE, "use fewer bonds (space-filling draws none), fewer representations or a smaller selection"),
        ("the molecule primitive references", b.prim_refs() * 4, "use a smaller molecule or selection"),
        ("the surface instances", (b.copies + mesh_instances) * GpuInstance::SIZE, "use fewer molecule or mesh instances, or a smaller assembly"),
        ("the triangles", triangles * GpuTriangle::SIZE, "use a smaller mesh"),
        ("the BVH nodes", (b.min_nodes + triangles.div_ceil(24)) * 80, "use fewer instances or smaller molecules and meshes"),
    ];
    for (what, bytes, hint) in buffers {
        if bytes > max {
            return Err(BudgetError::Binding { what, bytes, max, counts, hint });
        }
    }
    check_host(&b, counts)?;
    Ok(b)
}

/// The host-memory and index checks alone (what `SceneAccel::build` runs, having no GPU limits).
pub(super) fn check_host(b: &MoleculeBudget, counts: String) -> Result<(), BudgetError> {
    if b.prim_refs() >= super::PRIM_CYLINDER as u64 {
        return Err(BudgetError::Indices("molecule"));
    }
    if b.copies >= u32::MAX as u64 {
        return Err(BudgetError::Indices("molecule copy"));
    }
    let host = b.host_bytes();
    if host > MAX_MOLECULE_BUILD_BYTES {
        return Err(BudgetError::Host { bytes: host, max: MAX_MOLECULE_BUILD_BYTES, counts });
    }
    Ok(())
}
