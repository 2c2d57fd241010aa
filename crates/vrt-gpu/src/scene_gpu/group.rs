//! The scene's `@group(0)` bind group from its resources, every binding by its name in
//! [`super::bindings::SCENE_BINDINGS`].

use super::atlas::VolumeAtlas;
use super::bindings::bind_group;
use super::derived::{AoAtlas, PreintTables};
use super::instances::VolumeInstances;
use super::macrocells::MacrocellGrid;
use super::surfaces::{LightBuffer, SurfaceData};
use crate::error::GpuError;

/// The resources the scene group binds (the light atlas by its view: it is made before the
/// group).
pub struct SceneParts<'a> {
    pub surfaces: &'a SurfaceData,
    pub lights: &'a LightBuffer,
    pub atlas: &'a VolumeAtlas,
    pub volumes: &'a VolumeInstances,
    pub macrocells: &'a MacrocellGrid,
    pub ao: &'a AoAtlas,
    pub shadow: &'a wgpu::TextureView,
    pub preint: &'a PreintTables,
}

impl SceneParts<'_> {
    /// The scene group with `frame` as its scene block and `view` as its per-view block.
    pub fn bind_group(
        &self,
        device: &wgpu::Device,
        layout: &wgpu::BindGroupLayout,
        (frame, view): (&wgpu::Buffer, &wgpu::Buffer),
        sampler: &wgpu::Sampler,
    ) -> Result<wgpu::BindGroup, GpuError> {
        use wgpu::BindingResource::{Sampler, TextureView};
        let (s, v, a) = (self.surfaces, self.volumes, self.atlas);
        bind_group(
            device,
            layout,
            vec![
                ("frame", frame.as_entire_binding()),
                ("nodes", s.nodes.as_entire_binding()),
                ("triangles", s.triangles.as_entire_binding()),
                ("tri_attrs", s.tri_attrs.as_entire_binding()),
                ("surface_instances", s.instances.as_entire_binding()),
                ("volume_instances", s.volume_instances.as_entire_binding()),
                ("materials", s.material_buffer.as_entire_binding()),
                ("lights", self.lights.buffer.as_entire_binding()),
                ("volumes", v.info_buffer.as_entire_binding()),
                ("luts", v.lut_buffer.as_entire_binding()),
                ("atlas", TextureView(&a.view)),
                ("atlas16", TextureView(&a.view16)),
                ("linear_clamp", Sampler(sampler)),
                ("macrocells", self.macrocells.cells.as_entire_binding()),
                ("ao_atlas", TextureView(&self.ao.view)),
                ("spheres", s.spheres.as_entire_binding()),
                ("cylinders", s.cylinders.as_entire_binding()),
                ("prim_refs", s.prim_refs.as_entire_binding()),
                ("isos", v.iso_buffer.as_entire_binding()),
                ("clips", v.clip_buffer.as_entire_binding()),
                ("shadow_atlas", TextureView(self.shadow)),
                ("bricks", TextureView(&a.pool_views[0])),
                ("bricks16", TextureView(&a.pool_views[1])),
                ("bricks32", TextureView(&a.pool_views[2])),
                ("pages", a.pages.as_entire_binding()),
                ("preint_sums", self.preint.sums.as_entire_binding()),
                ("preint_table", TextureView(&self.preint.view)),
                ("view", view.as_entire_binding()),
                ("stream_feedback", a.feedback.as_entire_binding()),
            ],
        )
    }
}
