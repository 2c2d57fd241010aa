//! Surfaces and lights on the GPU: the BVH nodes, triangles and their attributes, the surface and
//! volume instance tables, molecule primitives, the materials and the lights.

use vrt_core::accel::SceneAccel;
use vrt_core::Scene;

use super::pack::{Part, ScenePack, Slot};
use super::GpuWrite;
use crate::layout::oct_encode;
use crate::plan::{Change, ScenePlan};

/// Each table's part of the packed scene buffers ([`super::pack`]).
pub struct SurfaceData {
    pub nodes: Slot,
    pub triangles: Slot,
    pub tri_attrs: Slot,
    pub instances: Slot,
    pub volume_instances: Slot,
    pub spheres: Slot,
    pub cylinders: Slot,
    pub prim_refs: Slot,
    /// [`ScenePlan::materials`].
    pub material_buffer: Slot,
}

/// The element counts of the surface tables (for [`super::pack::PackLayout`]).
pub fn part_counts(accel: &SceneAccel, plan: &ScenePlan) -> Vec<(Part, usize)> {
    vec![
        (Part::Nodes, accel.nodes.len() * 5),
        (Part::TriAttrs, accel.triangles.len()),
        (Part::Triangles, accel.triangles.len()),
        (Part::Spheres, accel.spheres.len()),
        (Part::Cylinders, accel.cylinders.len()),
        (Part::PrimRefs, accel.prim_refs.len()),
        (Part::SurfaceInstances, accel.mesh_instances.len() + accel.molecule_instances.len()),
        (Part::VolumeInstances, accel.volume_instances.len()),
        (Part::Materials, plan.materials.len()),
        (Part::Lights, plan.lights.len()),
    ]
}

impl SurfaceData {
    /// Writes the tables into their parts of `pack`.
    pub fn new(queue: &wgpu::Queue, scene: &Scene, accel: &SceneAccel, plan: &ScenePlan, pack: &ScenePack) -> Self {
        // The surface instance array (mesh instances, then molecule instances) with their flags.
        let flags = &plan.surfaces.instance_flags;
        let instances: Vec<_> =
            accel.mesh_instances.iter().chain(&accel.molecule_instances).zip(flags).map(|(gi, &f)| vrt_core::accel::GpuInstance { flags: f, ..*gi }).collect();
        // Per triangle: its vertex normals (octahedral) and its material.
        let tri_attrs: Vec<[u32; 4]> = accel
            .triangles
            .iter()
            .map(|t| {
                let mesh = &scene.meshes[t.mesh as usize];
                let idx = mesh.indices[t.prim as usize];
                let n = idx.map(|i| oct_encode(mesh.normals[i as usize]));
                [n[0], n[1], n[2], plan.surfaces.mat_base[t.mesh as usize] + mesh.material_ids[t.prim as usize]]
            })
            .collect();
        let put = |part: Part, bytes: &[u8]| {
            let slot = pack.slot(part);
            slot.write(queue, 0, bytes);
            slot
        };
        use bytemuck::cast_slice as b;
        Self {
            nodes: put(Part::Nodes, b(&accel.nodes)),
            triangles: put(Part::Triangles, b(&accel.triangles)),
            tri_attrs: put(Part::TriAttrs, b(&tri_attrs)),
            instances: put(Part::SurfaceInstances, b(&instances)),
            volume_instances: put(Part::VolumeInstances, b(&accel.volume_instances)),
            spheres: put(Part::Spheres, b(&accel.spheres)),
            cylinders: put(Part::Cylinders, b(&accel.cylinders)),
            prim_refs: put(Part::PrimRefs, b(&accel.prim_refs)),
            material_buffer: put(Part::Materials, b(&plan.materials)),
        }
    }

    /// Isosurface materials follow the levels.
    pub fn apply(&self, queue: &wgpu::Queue, plan: &ScenePlan, change: &Change) -> Vec<GpuWrite> {
        match change {
            Change::Isosurfaces { .. } => {
                self.material_buffer.write(queue, 0, bytemuck::cast_slice(&plan.materials));
                vec![GpuWrite::Materials]
            }
            _ => Vec::new(),
        }
    }
}

/// The scene's lights (room for [`ScenePlan::light_capacity`]).
pub struct LightBuffer {
    pub buffer: Slot,
}

impl LightBuffer {
    pub fn new(queue: &wgpu::Queue, plan: &ScenePlan, pack: &ScenePack) -> Self {
        let lights = Self { buffer: pack.slot(Part::Lights) };
        lights.write(queue, plan);
        lights
    }

    pub fn apply(&self, queue: &wgpu::Queue, plan: &ScenePlan, change: &Change) -> Vec<GpuWrite> {
        match change {
            Change::Lights => {
                self.write(queue, plan);
                vec![GpuWrite::Lights]
            }
            _ => Vec::new(),
        }
    }

    /// Writes the plan's lights.
    pub fn write(&self, queue: &wgpu::Queue, plan: &ScenePlan) {
        if !plan.lights.is_empty() {
            self.buffer.write(queue, 0, bytemuck::cast_slice(&plan.lights));
        }
    }
}
