//! The primary-ray megakernel pass (`shaders/primary.wgsl`): `@group(1)` = colour buffer, image,
//! statistics counter.

use std::sync::OnceLock;

use crate::layout::NONE;
use crate::scene_gpu::PreparedScene;
use crate::shader::Shader;
use crate::target::RenderTarget;
use crate::util::*;
use crate::GpuError;

/// The pass's pipelines, specialised through WGSL override constants on what the scene holds:
/// index `has_surfaces | has_volumes << 1 | has_iso << 2 | shadow_rays << 3 | iso_levels << 4 |
/// preint << 5 | bricks << 6`
/// (surfaces: triangles or molecule primitives; iso: some volume instance has isosurfaces, lit
/// DVR, self-shadowing or colour by a second volume; shadow rays: self-shadowing by a shadow ray
/// per sample, [`crate::ShadowMode::Rays`]; iso levels: some instance has isosurfaces, without
/// which the crossing code is compiled out; preint: pre-integrated transfer functions,
/// `shaders/lib/preintegration.wgsl`, instead of midpoint samples; bricks: some volume is
/// bricked, without which the page-table path is compiled out). Each is compiled on first use.
pub struct PrimaryPass {
    pub layout: wgpu::BindGroupLayout,
    pipeline_layout: wgpu::PipelineLayout,
    module: wgpu::ShaderModule,
    pipelines: [OnceLock<wgpu::ComputePipeline>; 128],
    pub workgroup: [u32; 3],
}

/// The primary pass's workgroup shape in pixels: `VRT_WORKGROUP=WxH` (e.g. `16x8`; at most 1024
/// invocations, the adapter's limits checked by wgpu), else 8 x 8. An experiment knob for
/// `vrt bench` (BENCHMARKS.md), read when the renderer is made.
pub fn workgroup_shape() -> Result<[u32; 3], GpuError> {
    let Ok(s) = std::env::var("VRT_WORKGROUP") else { return Ok([8, 8, 1]) };
    let bad = || GpuError::Other(format!("VRT_WORKGROUP={s:?}: expected WxH with W, H >= 1 and W * H <= 1024, e.g. 16x8"));
    let (w, h) = s.split_once('x').ok_or_else(bad)?;
    let (w, h): (u32, u32) = (w.trim().parse().map_err(|_| bad())?, h.trim().parse().map_err(|_| bad())?);
    if w == 0 || h == 0 || w * h > 1024 {
        return Err(bad());
    }
    Ok([w, h, 1])
}

impl PrimaryPass {
    pub fn new(device: &wgpu::Device, scene_layout: &wgpu::BindGroupLayout) -> Result<Self, GpuError> {
        let shader = Shader::load(device, "primary.wgsl")?;
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("primary outputs"),
            entries: &[
                entry_storage(0, false),
                entry_storage_texture(1, wgpu::TextureFormat::Rgba8Unorm, wgpu::TextureViewDimension::D2),
                entry_storage(2, false),
            ],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("primary"),
            bind_group_layouts: &[Some(scene_layout), Some(&layout)],
            immediate_size: 0,
        });
        let workgroup = workgroup_shape()?;
        Ok(Self { layout, pipeline_layout, module: shader.module, pipelines: std::array::from_fn(|_| OnceLock::new()), workgroup })
    }

    /// Values of the shader's override constants for a scene with / without surfaces (triangles
    /// or molecule primitives), volumes, isosurfaces or lit / self-shadowed volumes, and per-sample
    /// shadow rays for self-shadowing, isosurface levels, pre-integration and bricked volumes.
    #[allow(clippy::too_many_arguments)]
    pub fn constants(
        has_surfaces: bool,
        has_volumes: bool,
        has_iso: bool,
        shadow_rays: bool,
        iso_levels: bool,
        preint: bool,
        bricks: bool,
    ) -> [(&'static str, f64); 7] {
        let f = |b: bool| f64::from(u8::from(b));
        [
            ("HAS_SURFACES", f(has_surfaces)),
            ("HAS_VOLUMES", f(has_volumes)),
            ("HAS_ISO", f(has_iso)),
            ("SHADOW_RAYS", f(shadow_rays)),
            ("HAS_ISO_LEVELS", f(iso_levels)),
            ("PREINT", f(preint)),
            ("HAS_BRICKS", f(bricks)),
        ]
    }

    /// The pipeline specialised for this scene (compiled on first use); `preint`: pre-integrated
    /// transfer functions (the scene's tables must be built).
    pub fn pipeline(&self, device: &wgpu::Device, scene: &PreparedScene, shadow_rays: bool, preint: bool) -> &wgpu::ComputePipeline {
        let tris = scene.accel.has_surfaces();
        let vols = scene.accel.volume_tlas_root != NONE;
        let iso = vols && scene.has_iso();
        let rays = iso && shadow_rays && scene.has_self_shadows();
        let levels = iso && scene.has_iso_levels();
        let preint = vols && preint;
        let bricks = vols && scene.has_bricks();
        let index = usize::from(tris)
            | usize::from(vols) << 1
            | usize::from(iso) << 2
            | usize::from(rays) << 3
            | usize::from(levels) << 4
            | usize::from(preint) << 5
            | usize::from(bricks) << 6;
        self.pipelines[index].get_or_init(|| {
            device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some("primary"),
                layout: Some(&self.pipeline_layout),
                module: &self.module,
                entry_point: Some("main"),
                compilation_options: wgpu::PipelineCompilationOptions {
                    constants: &[
                        &Self::constants(tris, vols, iso, rays, levels, preint, bricks)[..],
                        &[("WG_X", f64::from(self.workgroup[0])), ("WG_Y", f64::from(self.workgroup[1]))],
                    ]
                    .concat(),
                    ..Default::default()
                },
                cache: None,
            })
        })
    }

    pub fn bind_group(&self, device: &wgpu::Device, target: &RenderTarget) -> wgpu::BindGroup {
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("primary outputs"),
            layout: &self.layout,
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: target.color.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::TextureView(&target.image_view) },
                wgpu::BindGroupEntry { binding: 2, resource: target.stats.as_entire_binding() },
            ],
        })
    }

    /// Records the frame's dispatch (`shadow_rays`: self-shadowing by per-sample shadow rays;
    /// `preint`: pre-integrated transfer functions).
    #[allow(clippy::too_many_arguments)]
    pub fn dispatch(
        &self,
        device: &wgpu::Device,
        pass: &mut wgpu::ComputePass<'_>,
        scene: &PreparedScene,
        outputs: &wgpu::BindGroup,
        size: [u32; 2],
        shadow_rays: bool,
        preint: bool,
    ) {
        let [width, height] = size;
        pass.set_pipeline(self.pipeline(device, scene, shadow_rays, preint));
        pass.set_bind_group(0, &scene.bind_group, &[]);
        pass.set_bind_group(1, outputs, &[]);
        pass.dispatch_workgroups(width.div_ceil(self.workgroup[0]), height.div_ceil(self.workgroup[1]), 1);
    }
}
