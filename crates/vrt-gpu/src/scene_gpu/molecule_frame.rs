//! A new frame of a molecule's trajectory on the GPU (`Change::MoleculeFrames`): the scene's
//! acceleration structure is rebuilt on the CPU from the moved atoms and written over the old
//! buffers in place; the atoms, bonds and representations are the same, so the primitive
//! counts are. Rebuilt, not refitted: a refit of the CWBVH would have to requantise every node
//! over the moved boxes and keeps the first frame's tree, whose quality decays as the atoms
//! diffuse; the rebuild measured (tests/trajectory_bench.rs) is what the trajectory playback
//! pays. When the rebuilt tree has another node count (a rebuild's tree shape may change with
//! the positions) the buffers do not fit, and the scene is prepared again ([`GpuWrite::Full`]).

use vrt_core::accel::SceneAccel;
use vrt_core::Scene;

use super::{GpuWrite, PreparedScene};

impl PreparedScene {
    /// Rebuilds the BVH for the scene's molecule frames and writes it; `[GpuWrite::Full]` asks
    /// the caller to prepare the scene again (the sizes changed or the build failed).
    pub(crate) fn molecule_frame(&mut self, queue: &wgpu::Queue, scene: &Scene) -> Vec<GpuWrite> {
        let Ok(accel) = SceneAccel::build(scene) else { return vec![GpuWrite::Full] };
        let old = &self.accel;
        let fits = accel.nodes.len() == old.nodes.len()
            && accel.spheres.len() == old.spheres.len()
            && accel.cylinders.len() == old.cylinders.len()
            && accel.prim_refs.len() == old.prim_refs.len()
            && accel.mesh_instances.len() == old.mesh_instances.len()
            && accel.molecule_instances.len() == old.molecule_instances.len()
            && accel.volume_instances.len() == old.volume_instances.len()
            // Meshes did not move: their triangles (and so their attributes) are the same.
            && accel.triangles.len() == old.triangles.len();
        if !fits {
            return vec![GpuWrite::Full];
        }
        let s = &self.surfaces;
        s.nodes.write(queue, 0, bytemuck::cast_slice(&accel.nodes));
        s.spheres.write(queue, 0, bytemuck::cast_slice(&accel.spheres));
        s.cylinders.write(queue, 0, bytemuck::cast_slice(&accel.cylinders));
        s.prim_refs.write(queue, 0, bytemuck::cast_slice(&accel.prim_refs));
        s.triangles.write(queue, 0, bytemuck::cast_slice(&accel.triangles));
        s.volume_instances.write(queue, 0, bytemuck::cast_slice(&accel.volume_instances));
        // The surface instance table as `SurfaceData::new` writes it: mesh, then molecule
        // instances, with the plan's flags.
        let flags = &self.plan.surfaces.instance_flags;
        let instances: Vec<vrt_core::accel::GpuInstance> =
            accel.mesh_instances.iter().chain(&accel.molecule_instances).zip(flags).map(|(gi, &f)| vrt_core::accel::GpuInstance { flags: f, ..*gi }).collect();
        s.instances.write(queue, 0, bytemuck::cast_slice(&instances));
        self.accel = accel;
        vec![GpuWrite::MoleculeFrame]
    }
}
