//! The path-tracing pass (`shaders/path_trace.wgsl`, `RenderSettings::integrator = Path`):
//! `@group(1)` = the target's [`PathBuffers`] (running means, guides, counters, parameters) and
//! its colour buffer, image and work counters; pipelines specialised on whether the scene has surfaces and
//! volumes (and bricks), each compiled on first use; a small `resolve` entry that writes a
//! colour buffer (the denoiser's output) into the target.

use std::sync::OnceLock;

pub use super::path_trace_buffers::*;
use crate::shader::ShaderIr;
use crate::target::RenderTarget;
use crate::util::*;
use crate::GpuError;

/// Which code a path pipeline carries: `HAS_SURFACES`, `HAS_VOLUMES`, `HAS_BRICKS`,
/// `HAS_ISO_LEVELS` (the isosurface search of `shaders/lib/pt_iso.wgsl`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PathSpec {
    pub surfaces: bool,
    pub volumes: bool,
    pub bricks: bool,
    pub isos: bool,
}

impl PathSpec {
    fn index(self) -> usize {
        usize::from(self.surfaces) | usize::from(self.volumes) << 1 | usize::from(self.bricks) << 2 | usize::from(self.isos) << 3
    }
    fn constants(self) -> Vec<(&'static str, f64)> {
        let b = |x: bool| f64::from(u8::from(x));
        vec![("HAS_SURFACES", b(self.surfaces)), ("HAS_VOLUMES", b(self.volumes)), ("HAS_BRICKS", b(self.bricks)), ("HAS_ISO_LEVELS", b(self.isos))]
    }
}

pub struct PathTracePass {
    pub layout: wgpu::BindGroupLayout,
    /// `@group(2)`: the environment light (`passes::environment`).
    pub env_layout: wgpu::BindGroupLayout,
    /// The environment the frames light with ([`crate::Renderer::set_environment`]; black at first).
    pub env: std::sync::Mutex<super::environment::EnvironmentGpu>,
    /// The denoiser, made on the first denoised frame (its pipelines cost compile time).
    pub denoiser: OnceLock<Result<super::denoise::Denoiser, GpuError>>,
    resolve_layout: wgpu::BindGroupLayout,
    pipeline_layout: wgpu::PipelineLayout,
    resolve_pipeline_layout: wgpu::PipelineLayout,
    shader: ShaderIr,
    pipelines: [OnceLock<wgpu::ComputePipeline>; 16],
    resolve: OnceLock<wgpu::ComputePipeline>,
    pub workgroup: [u32; 3],
}

/// `@group(1)` of the path pass: the running means (three planes, `PathBuffers::means`), the
/// moments, the target's colour buffer and image, the counters, the parameters.
/// The path pass's bindings and its resolve entry's (the binding budget: `scene_gpu::budget`).
pub const BINDINGS: crate::scene_gpu::budget::PipelineBindings = crate::scene_gpu::budget::p("path trace", "path_trace.wgsl", |b| {
    vec![crate::scene_gpu::bindings::layout_entries(b), layout_entries(), super::environment::EnvironmentGpu::layout_entries()]
});
pub const RESOLVE_BINDINGS: crate::scene_gpu::budget::PipelineBindings = crate::scene_gpu::budget::p("path resolve", "path_trace.wgsl", |b| {
    vec![crate::scene_gpu::bindings::layout_entries(b), resolve_layout_entries(), super::environment::EnvironmentGpu::layout_entries()]
});

pub fn layout_entries() -> Vec<wgpu::BindGroupLayoutEntry> {
    vec![
        entry_storage(0, false),
        entry_storage(1, false),
        entry_storage(4, false),
        entry_storage_texture(5, wgpu::TextureFormat::Rgba8Unorm, wgpu::TextureViewDimension::D2),
        entry_uniform(7),
        entry_storage(9, false),
    ]
}

/// `@group(1)` of the resolve entry: the target's colour buffer and image, the source colours.
pub fn resolve_layout_entries() -> Vec<wgpu::BindGroupLayoutEntry> {
    vec![entry_storage(4, false), entry_storage_texture(5, wgpu::TextureFormat::Rgba8Unorm, wgpu::TextureViewDimension::D2), entry_storage(8, true)]
}

impl PathTracePass {
    pub fn new(device: &wgpu::Device, queue: &wgpu::Queue, scene_layout: &wgpu::BindGroupLayout) -> Result<Self, GpuError> {
        let shader = ShaderIr::load(device, "path_trace.wgsl")?;
        let env_layout = super::environment::EnvironmentGpu::layout(device);
        let env = super::environment::EnvironmentGpu::new(device, queue, &env_layout, None)?;
        crate::scene_gpu::budget::check(device, &BINDINGS)?;
        crate::scene_gpu::budget::check(device, &RESOLVE_BINDINGS)?;
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor { label: Some("path outputs"), entries: &layout_entries() });
        let resolve_layout =
            device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor { label: Some("path resolve"), entries: &resolve_layout_entries() });
        let pl = |label, l: &wgpu::BindGroupLayout| {
            device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some(label),
                bind_group_layouts: &[Some(scene_layout), Some(l), Some(&env_layout)],
                immediate_size: 0,
            })
        };
        let pipeline_layout = pl("path trace", &layout);
        let resolve_pipeline_layout = pl("path resolve", &resolve_layout);
        let workgroup = super::primary::workgroup_shape()?;
        Ok(Self {
            layout,
            env_layout,
            env: std::sync::Mutex::new(env),
            denoiser: OnceLock::new(),
            resolve_layout,
            pipeline_layout,
            resolve_pipeline_layout,
            shader,
            pipelines: std::array::from_fn(|_| OnceLock::new()),
            resolve: OnceLock::new(),
            workgroup,
        })
    }

    fn pipeline(&self, device: &wgpu::Device, spec: PathSpec) -> &wgpu::ComputePipeline {
        self.pipelines[spec.index()].get_or_init(|| {
            let mut constants = spec.constants();
            constants.extend([("WG_X", f64::from(self.workgroup[0])), ("WG_Y", f64::from(self.workgroup[1]))]);
            device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some("path trace"),
                layout: Some(&self.pipeline_layout),
                module: &self.shader.module(device, "path trace", &constants),
                entry_point: Some("main"),
                compilation_options: wgpu::PipelineCompilationOptions { constants: &constants, ..Default::default() },
                cache: None,
            })
        })
    }

    /// The target's path buffers, made on first use.
    pub fn buffers<'t>(&self, device: &wgpu::Device, target: &'t mut RenderTarget) -> &'t mut PathBuffers {
        let (w, h) = (target.width, target.height);
        if target.path.is_none() {
            target.path = Some(PathBuffers::new(device, w, h, &target.stats));
        }
        let (color, image_view, stats) = (&target.color, &target.image_view, &target.stats);
        let pb = target.path.as_mut().expect("just made");
        if pb.bind_group.is_none() {
            pb.bind_group = Some(device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("path outputs"),
                layout: &self.layout,
                entries: &[
                    e(0, &pb.means),
                    e(1, &pb.moments),
                    e(4, color),
                    wgpu::BindGroupEntry { binding: 5, resource: wgpu::BindingResource::TextureView(image_view) },
                    e(7, &pb.params),
                    // The target's work counters (`RenderTarget::read_counters`), as primary.wgsl feeds them.
                    e(9, stats),
                ],
            }));
        }
        pb
    }

    /// Records one dispatch of `size` pixels (the parameters already written to the buffers).
    pub fn dispatch(
        &self,
        device: &wgpu::Device,
        pass: &mut wgpu::ComputePass<'_>,
        scene_group: &wgpu::BindGroup,
        buffers: &PathBuffers,
        size: [u32; 2],
        spec: PathSpec,
    ) {
        pass.set_pipeline(self.pipeline(device, spec));
        pass.set_bind_group(0, scene_group, &[]);
        pass.set_bind_group(1, buffers.bind_group.as_ref().expect("made by PathTracePass::buffers"), &[]);
        let env = self.env.lock().unwrap_or_else(|e| e.into_inner());
        pass.set_bind_group(2, &env.bind_group, &[]);
        pass.dispatch_workgroups(size[0].div_ceil(self.workgroup[0]), size[1].div_ceil(self.workgroup[1]), 1);
    }

    /// Encodes the copy of `src` (premultiplied linear RGBA per pixel, e.g. the denoiser's
    /// output) into the target's colour buffer and image.
    pub fn encode_resolve(
        &self,
        device: &wgpu::Device,
        enc: &mut wgpu::CommandEncoder,
        scene_group: &wgpu::BindGroup,
        target: &RenderTarget,
        src: &wgpu::Buffer,
    ) {
        let pipeline = self.resolve.get_or_init(|| {
            device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some("path resolve"),
                layout: Some(&self.resolve_pipeline_layout),
                module: &self.shader.module(device, "path resolve", &[]),
                entry_point: Some("resolve"),
                compilation_options: Default::default(),
                cache: None,
            })
        });
        let bg = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("path resolve"),
            layout: &self.resolve_layout,
            entries: &[
                wgpu::BindGroupEntry { binding: 4, resource: target.color.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 5, resource: wgpu::BindingResource::TextureView(&target.image_view) },
                wgpu::BindGroupEntry { binding: 8, resource: src.as_entire_binding() },
            ],
        });
        let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("path resolve"), timestamp_writes: None });
        pass.set_pipeline(pipeline);
        pass.set_bind_group(0, scene_group, &[]);
        pass.set_bind_group(1, &bg, &[]);
        let env = self.env.lock().unwrap_or_else(|e| e.into_inner());
        pass.set_bind_group(2, &env.bind_group, &[]);
        pass.dispatch_workgroups(target.width.div_ceil(8), target.height.div_ceil(8), 1);
    }
}

fn e(binding: u32, b: &wgpu::Buffer) -> wgpu::BindGroupEntry<'_> {
    wgpu::BindGroupEntry { binding, resource: b.as_entire_binding() }
}

/// Options of the path pass that are not render settings (tests).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum PathDebug {
    /// Render paths.
    #[default]
    Off,
    /// Per pixel, the camera ray's ratio-tracking transmittance (r) and the t of its first
    /// delta-tracking collision (g; -1 for none) in the colour buffer, one estimate per frame.
    Media,
}
