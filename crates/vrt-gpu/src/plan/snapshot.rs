//! A scene's structure, compared by identity: what needs a new upload when it changes.

use glam::{Mat3, Mat4, Vec3};
use vrt_core::{Scene, Volume, VoxelData};

/// A scene's structure: what needs a new upload when it changes (volumes, meshes, molecules,
/// instances, transforms, visibility, the number of isosurfaces of each volume instance,
/// which volume colours it, if any, and whether its transfer function gives albedos; not clipping, whose buffer has room for every plane). Data arrays are compared by identity (address and length), not content:
/// after editing voxels, vertices or atoms in place, prepare again.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneSnapshot {
    volumes: Vec<(usize, usize, [u32; 3], Vec3, Mat3)>,
    meshes: Vec<(usize, usize, usize, usize, Vec<vrt_core::Material>)>,
    molecules: Vec<(usize, usize, usize, usize)>,
    volume_instances: Vec<VolumeInstanceKey>,
    mesh_instances: Vec<(usize, bool, Mat4, Option<vrt_core::Material>)>,
    molecule_instances: Vec<vrt_core::MoleculeInstance>,
    /// The planes, with the transfer function of their volume instance where it colours them.
    planes: Vec<PlanesKey>,
}

type PlanesKey = (vrt_core::planes::VolumePlanes, Option<vrt_core::TransferFunction>);
fn planes_key(scene: &Scene, p: &vrt_core::planes::VolumePlanes) -> PlanesKey {
    let tf =
        (p.planes.color == vrt_core::planes::PlaneColor::Transfer).then(|| scene.volume_instances.get(p.volume_instance).map(|v| v.transfer.clone())).flatten();
    (p.clone(), tf)
}

fn data_identity(d: &VoxelData) -> (usize, usize) {
    match d {
        VoxelData::U8(v) => (v.as_ptr() as usize, v.len()),
        VoxelData::I8(v) => (v.as_ptr() as usize, v.len()),
        VoxelData::U16(v) => (v.as_ptr() as usize, v.len()),
        VoxelData::I16(v) => (v.as_ptr() as usize, v.len()),
        VoxelData::F32(v) => (v.as_ptr() as usize, v.len()),
    }
}

type VolumeKey = (usize, usize, [u32; 3], Vec3, Mat3);
type MeshKey = (usize, usize, usize, usize);

fn volume_key(v: &Volume) -> VolumeKey {
    let (p, n) = data_identity(&v.data);
    (p, n, v.dims, v.origin, v.axes)
}
fn mesh_key(m: &vrt_core::Mesh) -> MeshKey {
    (m.positions.as_ptr() as usize, m.positions.len(), m.indices.as_ptr() as usize, m.indices.len())
}
fn molecule_key(m: &vrt_core::Molecule) -> (usize, usize, usize, usize) {
    (m.atoms.as_ptr() as usize, m.atoms.len(), m.bonds.as_ptr() as usize, m.bonds.len())
}
/// (volume, visible, transform, isosurface count, colouring volume, whether its transfer
/// function has an albedo LUT: gaining or losing one moves the LUT buffer's layout).
type VolumeInstanceKey = (usize, bool, Mat4, usize, Option<usize>, bool);
fn volume_instance_key(v: &vrt_core::VolumeInstance) -> VolumeInstanceKey {
    (v.volume, v.visible, v.transform, v.display.isosurfaces.len(), v.display.color_by.map(|c| c.volume), v.transfer.has_albedo())
}
fn mesh_instance_key(m: &vrt_core::MeshInstance) -> (usize, bool, Mat4, Option<vrt_core::Material>) {
    (m.mesh, m.visible, m.transform, m.material_override)
}

/// Element-wise equality of a snapshot's list with the keys of a scene's list.
fn same<T, K: PartialEq>(snap: &[K], items: &[T], key: impl Fn(&T) -> K) -> bool {
    snap.len() == items.len() && snap.iter().zip(items).all(|(k, t)| *k == key(t))
}

impl SceneSnapshot {
    pub fn of(scene: &Scene) -> Self {
        Self {
            volumes: scene.volumes.iter().map(volume_key).collect(),
            meshes: scene
                .meshes
                .iter()
                .map(|m| (m.positions.as_ptr() as usize, m.positions.len(), m.indices.as_ptr() as usize, m.indices.len(), m.materials.clone()))
                .collect(),
            molecules: scene.molecules.iter().map(molecule_key).collect(),
            volume_instances: scene.volume_instances.iter().map(volume_instance_key).collect(),
            mesh_instances: scene.mesh_instances.iter().map(mesh_instance_key).collect(),
            molecule_instances: scene.molecule_instances.clone(),
            planes: scene.planes.iter().map(|p| planes_key(scene, p)).collect(),
        }
    }

    /// Whether `scene` has this structure (the same as `*self == SceneSnapshot::of(scene)`,
    /// without building a snapshot: the viewer asks every frame).
    pub fn matches(&self, scene: &Scene) -> bool {
        same(&self.volumes, &scene.volumes, volume_key)
            && self.meshes.len() == scene.meshes.len()
            && self.meshes.iter().zip(&scene.meshes).all(|(k, m)| (k.0, k.1, k.2, k.3) == mesh_key(m) && k.4 == m.materials)
            && same(&self.molecules, &scene.molecules, molecule_key)
            && same(&self.volume_instances, &scene.volume_instances, volume_instance_key)
            && same(&self.mesh_instances, &scene.mesh_instances, mesh_instance_key)
            && self.molecule_instances == scene.molecule_instances
            && self.planes.len() == scene.planes.len()
            && self.planes.iter().zip(&scene.planes).all(|(k, p)| *k == planes_key(scene, p))
    }
}
