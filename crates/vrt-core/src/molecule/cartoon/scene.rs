//! Cartoon representations of a scene's molecules turned into the scene's meshes.
//!
//! The ray tracer draws spheres and cylinders in its molecule group and triangles in its mesh
//! group; a cartoon is triangles, so [`instance_cartoons`] builds, for one molecule instance and
//! every cartoon representation of it, one mesh per assembly part with the assembly operators
//! that place its copies. [`add_cartoon_meshes`] appends them to a scene (one mesh instance per
//! copy); front ends that edit the scene use [`crate::molecule::derived::DerivedGeometry`],
//! which keeps them apart from the scene's own meshes. The molecule instances keep their
//! cartoon representations (which add no spheres), so a saved scene file keeps `style =
//! "cartoon"` and not the meshes.

use std::time::Duration;
use web_time::Instant;

use glam::Mat4;

use super::{build_cartoon_with, CartoonParams};
use crate::molecule::{backbone, secondary, Style};
use crate::{Mesh, MeshInstance, MoleculeInstance, Scene};

/// What [`add_cartoon_meshes`] added.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CartoonStats {
    pub meshes: usize,
    pub mesh_instances: usize,
    pub triangles: usize,
    /// Wall time of the residue listing, secondary structure and mesh building.
    pub build_time: Duration,
}

/// Whether any molecule instance of the scene has a cartoon representation.
pub fn has_cartoons(scene: &Scene) -> bool {
    scene.molecule_instances.iter().any(|mi| mi.representations.iter().any(|r| r.style == Style::Cartoon))
}

/// The cartoon meshes of one molecule instance (in the molecule's frame), each with the
/// assembly operators of its copies (the instance's own transform not applied). Empty for an
/// instance without cartoon representations. An unknown assembly is an error naming the
/// molecule.
pub fn instance_cartoons(scene: &Scene, mi: &MoleculeInstance, params: &CartoonParams) -> Result<Vec<(Mesh, Vec<Mat4>)>, String> {
    let reps: Vec<_> = mi.representations.iter().filter(|r| r.style == Style::Cartoon).collect();
    if reps.is_empty() {
        return Ok(Vec::new());
    }
    let m = scene.molecules.get(mi.molecule).ok_or_else(|| format!("molecule instance refers to molecule {}, which is not in the scene", mi.molecule))?;
    let parts = m.assembly_parts(mi.assembly.as_deref())?;
    let res = backbone::residues(m);
    let ss = secondary::assign(m, &res, params.secondary);
    let mut out = Vec::new();
    for rep in reps {
        for (chains, ops) in &parts {
            if let Some(mesh) = build_cartoon_with(m, &res, &ss, rep, chains, params) {
                out.push((mesh, ops.clone()));
            }
        }
    }
    Ok(out)
}

/// Appends the meshes of every cartoon representation of the visible molecule instances (see
/// the module documentation), one mesh instance per assembly copy.
pub fn add_cartoon_meshes(scene: &mut Scene, params: &CartoonParams) -> Result<CartoonStats, String> {
    let t0 = Instant::now();
    let mut stats = CartoonStats::default();
    let mut new_meshes = Vec::new();
    let mut new_instances = Vec::new();
    for mi in scene.molecule_instances.iter().filter(|mi| mi.visible) {
        for (mesh, ops) in instance_cartoons(scene, mi, params)? {
            stats.triangles += mesh.indices.len() * ops.len();
            let k = scene.meshes.len() + new_meshes.len();
            new_meshes.push(mesh);
            for op in ops {
                new_instances.push(MeshInstance { mesh: k, transform: mi.transform * op, material_override: None, visible: true });
            }
        }
    }
    stats.meshes = new_meshes.len();
    stats.mesh_instances = new_instances.len();
    scene.meshes.extend(new_meshes);
    scene.mesh_instances.extend(new_instances);
    stats.build_time = t0.elapsed();
    Ok(stats)
}
