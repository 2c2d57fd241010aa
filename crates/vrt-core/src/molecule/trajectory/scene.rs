//! A molecule's periodic box in a scene: its edges as a mesh placed by each instance of the
//! molecule (the `periodic_box` key of `[[molecules]]`, `vrt render --periodic-box`).

use crate::{Mesh, MeshInstance, Scene};

/// Name prefix of the box meshes (scene files save them as the `periodic_box` key, not a mesh).
pub const BOX_MESH_PREFIX: &str = "periodic box of ";

/// The box mesh's name for molecule `name`.
pub fn box_mesh_name(name: &str) -> String {
    format!("{BOX_MESH_PREFIX}{name}")
}

/// Half-width of the box edges: 0.2% of the longest edge, at least 0.1 Å.
pub fn edge_radius(b: &super::PeriodicBox) -> f32 {
    (0.002 * b.lengths().max_element()).max(0.1)
}

/// Adds molecule `k`'s periodic box (of its current frame) as a light grey edge mesh, one mesh
/// instance per molecule instance in `instances` (with its transform and visibility). An error
/// when the molecule has no box.
pub fn add_periodic_box(scene: &mut Scene, k: usize, instances: std::ops::Range<usize>) -> Result<usize, String> {
    let m = &scene.molecules[k];
    let b = m.periodic_box.ok_or_else(|| format!("{} has no periodic box (GRO box line, XTC/DCD unit cell) to draw", m.display_name()))?;
    let mut mesh: Mesh = b.edge_mesh(edge_radius(&b), [0.75, 0.75, 0.78]);
    mesh.name = box_mesh_name(&m.name);
    scene.meshes.push(mesh);
    let mi = scene.meshes.len() - 1;
    for i in instances {
        let inst = &scene.molecule_instances[i];
        scene.mesh_instances.push(MeshInstance { mesh: mi, transform: inst.transform, material_override: None, visible: inst.visible });
    }
    Ok(mi)
}
