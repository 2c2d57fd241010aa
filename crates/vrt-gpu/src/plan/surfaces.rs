//! The surfaces as planned: every material (each mesh's, instance overrides, molecule
//! representations) and the flags of each surface instance, and the surface buffers' sizes
//! against the binding limit.

use vrt_core::accel::SceneAccel;
use vrt_core::Scene;

use super::luts::material_gpu;
use super::Limits;
use crate::error::GpuError;
use crate::layout::GpuMaterial;

/// Materials and instance flags of the surfaces.
#[derive(Clone, Debug, Default)]
pub struct SurfacePlan {
    /// Mesh, override and molecule materials (isosurface materials follow them in
    /// [`super::ScenePlan::materials`]).
    pub materials: Vec<GpuMaterial>,
    /// Per mesh: its first material.
    pub mat_base: Vec<u32>,
    /// Per surface instance (the accel's mesh instances, then its molecule instances): its flags
    /// (override material index + 1, or `MOLECULE_INSTANCE_FLAG` | first representation material).
    pub instance_flags: Vec<u32>,
    /// The planes' materials (`super::planes`): (material index, plane set, plane in the set).
    pub plane_materials: Vec<(usize, usize, usize)>,
}

impl SurfacePlan {
    pub fn new(scene: &Scene, accel: &SceneAccel) -> Result<Self, GpuError> {
        let mut materials = Vec::new();
        let mut mat_base = Vec::new();
        for m in &scene.meshes {
            mat_base.push(materials.len() as u32);
            materials.extend(m.materials.iter().map(material_gpu));
        }
        let mut instance_flags = Vec::with_capacity(accel.mesh_instances.len() + accel.molecule_instances.len());
        let mut plane_materials = Vec::new();
        for gi in &accel.mesh_instances {
            let mut flags = 0;
            let mi = gi.index as usize;
            if let Some(mo) = &scene.mesh_instances[mi].material_override {
                materials.push(material_gpu(mo));
                flags = materials.len() as u32; // override index + 1
            } else if let Some((set, plane)) = super::planes::plane_of(scene, mi) {
                // Textured from its volume: the fields are filled once the LUTs are placed.
                plane_materials.push((materials.len(), set, plane));
                materials.push(material_gpu(&scene.meshes[scene.mesh_instances[mi].mesh].materials[0]));
                flags = materials.len() as u32;
            }
            instance_flags.push(flags);
        }
        // Molecule instances: their representations' materials (the colour comes from each
        // primitive), and the first one's index in the instance flags.
        let mut molecule_material_base = vec![0u32; scene.molecule_instances.len()];
        for (i, mi) in scene.molecule_instances.iter().enumerate() {
            molecule_material_base[i] = materials.len() as u32;
            materials.extend(mi.representations.iter().map(|r| material_gpu(&r.material)));
        }
        if materials.len() as u64 >= vrt_core::accel::MOLECULE_INSTANCE_FLAG as u64 {
            return Err(GpuError::Limits(format!("{} materials do not fit the 31-bit material index", materials.len())));
        }
        // The molecule TLAS's leaves are rebased past the mesh instances.
        for gi in &accel.molecule_instances {
            instance_flags.push(vrt_core::accel::MOLECULE_INSTANCE_FLAG | molecule_material_base[gi.index as usize]);
        }
        Ok(Self { materials, mat_base, instance_flags, plane_materials })
    }

    /// The surface buffers against the binding limit, before anything large is allocated.
    pub fn check_sizes(&self, limits: &Limits, accel: &SceneAccel) -> Result<(), GpuError> {
        use std::mem::size_of;
        let instances = self.instance_flags.len();
        limits.check_buffer_sizes(&[
            ("BVH nodes", (accel.nodes.len() * 80) as u64, "use a smaller mesh or molecule, or fewer instances"),
            ("triangles", (accel.triangles.len() * size_of::<vrt_core::accel::GpuTriangle>()) as u64, "use a smaller mesh"),
            ("triangle attributes", (accel.triangles.len() * 16) as u64, "use a smaller mesh"),
            ("molecule spheres", (accel.spheres.len() * size_of::<vrt_core::accel::GpuSphere>()) as u64, "use a smaller molecule or representation"),
            ("molecule cylinders", (accel.cylinders.len() * size_of::<vrt_core::accel::GpuCylinder>()) as u64, "use a smaller molecule or representation"),
            ("molecule primitive references", (accel.prim_refs.len() * 4) as u64, "use a smaller molecule"),
            ("surface instances", (instances * size_of::<vrt_core::accel::GpuInstance>()) as u64, "use fewer mesh or molecule instances"),
        ])
    }
}
