//! Surfaces and lights on the GPU: the BVH nodes, triangles and their attributes, the surface and
//! volume instance tables, molecule primitives, the materials and the lights.

use vrt_core::accel::SceneAccel;
use vrt_core::Scene;

use super::GpuWrite;
use crate::layout::oct_encode;
use crate::plan::{Change, ScenePlan};
use crate::util::storage_buffer;

pub struct SurfaceData {
    pub nodes: wgpu::Buffer,
    pub triangles: wgpu::Buffer,
    pub tri_attrs: wgpu::Buffer,
    pub instances: wgpu::Buffer,
    pub volume_instances: wgpu::Buffer,
    pub spheres: wgpu::Buffer,
    pub cylinders: wgpu::Buffer,
    pub prim_refs: wgpu::Buffer,
    /// [`ScenePlan::materials`].
    pub material_buffer: wgpu::Buffer,
}

impl SurfaceData {
    pub fn new(device: &wgpu::Device, scene: &Scene, accel: &SceneAccel, plan: &ScenePlan) -> Self {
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
        Self {
            nodes: storage_buffer(device, "bvh nodes", &accel.nodes),
            triangles: storage_buffer(device, "triangles", &accel.triangles),
            tri_attrs: storage_buffer(device, "triangle attributes", &tri_attrs),
            instances: storage_buffer(device, "surface instances", &instances),
            volume_instances: storage_buffer(device, "volume instances", &accel.volume_instances),
            spheres: storage_buffer(device, "molecule spheres", &accel.spheres),
            cylinders: storage_buffer(device, "molecule cylinders", &accel.cylinders),
            prim_refs: storage_buffer(device, "molecule primitive references", &accel.prim_refs),
            material_buffer: storage_buffer(device, "materials", &plan.materials),
        }
    }

    /// Isosurface materials follow the levels.
    pub fn apply(&self, queue: &wgpu::Queue, plan: &ScenePlan, change: &Change) -> Vec<GpuWrite> {
        match change {
            Change::Isosurfaces { .. } => {
                queue.write_buffer(&self.material_buffer, 0, bytemuck::cast_slice(&plan.materials));
                vec![GpuWrite::Materials]
            }
            _ => Vec::new(),
        }
    }

    pub fn buffers(&self) -> [&wgpu::Buffer; 9] {
        [
            &self.nodes,
            &self.triangles,
            &self.tri_attrs,
            &self.instances,
            &self.volume_instances,
            &self.spheres,
            &self.cylinders,
            &self.prim_refs,
            &self.material_buffer,
        ]
    }
}

/// The scene's lights (room for [`ScenePlan::light_capacity`]).
pub struct LightBuffer {
    pub buffer: wgpu::Buffer,
}

impl LightBuffer {
    pub fn new(device: &wgpu::Device, plan: &ScenePlan) -> Self {
        Self { buffer: storage_buffer(device, "lights", &plan.lights) }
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
            queue.write_buffer(&self.buffer, 0, bytemuck::cast_slice(&plan.lights));
        }
    }
}
