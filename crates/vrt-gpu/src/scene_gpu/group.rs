//! The scene's `@group(0)` bind group from its resources, every binding by its name in
//! [`super::bindings::SCENE_BINDINGS`].

use super::atlas::VolumeAtlas;
use super::bindings::bind_group;
use super::derived::{AoAtlas, PreintTables};
use super::pack::{Packed, ScenePack};
use crate::error::GpuError;

/// The resources the scene group binds (the light atlas by its view: it is made before the
/// group).
pub struct SceneParts<'a> {
    /// The packed tables (every resource's slots lie in them).
    pub pack: &'a ScenePack,
    pub atlas: &'a VolumeAtlas,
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
        let (p, a) = (self.pack, self.atlas);
        bind_group(
            device,
            layout,
            vec![
                ("frame", frame.as_entire_binding()),
                ("scene_geometry", p.buffer(Packed::Geometry).as_entire_binding()),
                ("scene_tables", p.buffer(Packed::Tables).as_entire_binding()),
                ("atlas", TextureView(&a.view)),
                ("atlas16", TextureView(&a.view16)),
                ("linear_clamp", Sampler(sampler)),
                ("ao_atlas", TextureView(&self.ao.view)),
                ("shadow_atlas", TextureView(self.shadow)),
                ("bricks", TextureView(&a.pool_views[0])),
                ("bricks16", TextureView(&a.pool_views[1])),
                ("bricks32", TextureView(&a.pool_views[2])),
                ("preint_table", TextureView(&self.preint.view)),
                ("view", view.as_entire_binding()),
                ("stream_feedback", a.feedback.as_entire_binding()),
            ],
        )
    }
}
