//! The path tracer's denoiser (`shaders/denoise.wgsl`): an SVGF-like edge-aware a-trous filter
//! of the running mean, guided by first-hit albedo, normal and depth and by the variance of
//! the estimate (from the per-pixel luminance moments, or spatially before 4 samples are in).
//!
//! Bias: the output is a weighted average of neighbouring pixels' estimates, so it is biased
//! wherever the true image varies inside the kernel without a guide edge to stop the weights:
//! shadow and caustic boundaries, glossy reflections, and detail smaller than the kernel on one
//! surface (texture in the *illumination*, not in the albedo) are blurred by up to the kernel's
//! reach (2 + 4 + ... + 2^(iterations) = 62 pixels at 5 iterations), the more the noisier the
//! estimate (the luminance weight widens with the variance). Albedo edges are kept by
//! demodulation; normal and depth edges by their weights. The bias falls with the variance:
//! as samples accumulate, the luminance weight shuts neighbours out and the output tends to
//! the unfiltered mean.

use std::sync::Mutex;

use crate::gpu_error::ErrorScope;
use crate::scene_gpu::pack::Slot;
use crate::shader::Shader;
use crate::util::*;
use crate::GpuError;

pub use crate::jobs::DenoiseJob;

/// The buffers the denoiser reads and writes (all `width * height` entries, row-major).
pub struct DenoiseInputs<'a> {
    pub width: u32,
    pub height: u32,
    /// `array<vec4<f32>>`: the linear premultiplied mean.
    pub color: &'a Slot,
    /// `array<vec2<f32>>`: per pixel the mean luminance and mean squared luminance of the samples.
    pub moments: &'a Slot,
    pub samples: u32,
    /// `array<vec4<f32>>`: first-hit albedo rgb.
    pub albedo: &'a Slot,
    /// `array<vec4<f32>>`: world normal xyz, view depth w (w < 0: no hit).
    pub normal_depth: &'a Slot,
    /// `array<vec4<f32>>`, like `color` (a different buffer).
    pub out: &'a Slot,
}

/// The filter's strengths.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DenoiseParams {
    /// A-trous passes (taps 1, 2, 4, ... pixels apart); 0 copies the colour.
    pub iterations: u32,
    /// Luminance weight: differences of this many standard deviations weigh 1/e.
    pub sigma_color: f32,
    /// Exponent of the normal weight max(0, n.n')^sigma_normal.
    pub sigma_normal: f32,
    /// Relative depth difference per pixel of tap distance that weighs 1/e.
    pub sigma_depth: f32,
}

impl DenoiseParams {
    /// The farthest pixel (in x or y) whose inputs reach a pixel's output: the 7x7 variance
    /// estimate of `prepare` (3), then each a-trous pass's taps (2 x 2^i; its 3x3 variance blur
    /// reaches less). A tile rendered with this margin around its core denoises its core as
    /// the whole image does (`figure.rs`).
    pub fn reach(&self) -> u32 {
        3 + 2 * ((1u32 << self.iterations.min(31)) - 1)
    }
}

impl Default for DenoiseParams {
    fn default() -> Self {
        Self { iterations: 5, sigma_color: 4.0, sigma_normal: 128.0, sigma_depth: 0.02 }
    }
}

struct Scratch {
    size: (u32, u32),
    ping: wgpu::Buffer,
    pong: wgpu::Buffer,
}

/// The three pipelines (prepare, a-trous, finish) of one bind-group layout.
pub struct Denoiser {
    layout: wgpu::BindGroupLayout,
    prepare: wgpu::ComputePipeline,
    atrous: wgpu::ComputePipeline,
    finish: wgpu::ComputePipeline,
    workgroup: [u32; 3],
    scratch: Mutex<Option<Scratch>>,
}

/// The job, the five inputs, the ping-pong pair's source and destination, the output.
/// This pass's bindings (the binding budget: `scene_gpu::budget`).
pub const BINDINGS: crate::scene_gpu::budget::PipelineBindings = crate::scene_gpu::budget::p("denoise", "denoise.wgsl", |_| vec![layout_entries()]);

pub fn layout_entries() -> Vec<wgpu::BindGroupLayoutEntry> {
    (0..8)
        .map(|b| match b {
            0 => entry_uniform(0),
            6 | 7 => entry_storage(b, false),
            _ => entry_storage(b, true),
        })
        .collect()
}

impl Denoiser {
    pub fn new(device: &wgpu::Device) -> Result<Self, GpuError> {
        let shader = Shader::load(device, "denoise.wgsl")?;
        let scope = ErrorScope::push(device);
        crate::scene_gpu::budget::check(device, &BINDINGS)?;
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor { label: Some("denoise"), entries: &layout_entries() });
        let pl =
            device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor { label: Some("denoise"), bind_group_layouts: &[Some(&layout)], immediate_size: 0 });
        let pipeline = |entry: &str| {
            device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some("denoise"),
                layout: Some(&pl),
                module: &shader.module,
                entry_point: Some(entry),
                compilation_options: Default::default(),
                cache: None,
            })
        };
        let (prepare, atrous, finish) = (pipeline("prepare"), pipeline("atrous"), pipeline("finish"));
        scope.pop(|| "the denoiser's pipelines".into())?;
        Ok(Self { layout, prepare, atrous, finish, workgroup: shader.workgroup_size("atrous"), scratch: Mutex::new(None) })
    }

    /// Encodes the whole filter: prepare, `params.iterations` a-trous passes, finish into `out`.
    pub fn encode(&self, device: &wgpu::Device, enc: &mut wgpu::CommandEncoder, inputs: &DenoiseInputs<'_>, params: &DenoiseParams) {
        let (w, h) = (inputs.width, inputs.height);
        let mut scratch = self.scratch.lock().unwrap_or_else(|e| e.into_inner());
        if scratch.as_ref().map(|s| s.size) != Some((w, h)) {
            let buf = |label| {
                device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some(label),
                    size: (w as u64 * h as u64 * 16).max(16),
                    usage: wgpu::BufferUsages::STORAGE,
                    mapped_at_creation: false,
                })
            };
            *scratch = Some(Scratch { size: (w, h), ping: buf("denoise ping"), pong: buf("denoise pong") });
        }
        let Some(s) = scratch.as_ref() else { return };
        let job = |step: u32| DenoiseJob {
            width: w,
            height: h,
            step,
            samples: inputs.samples,
            sigma_color: params.sigma_color,
            sigma_normal: params.sigma_normal,
            sigma_depth: params.sigma_depth,
            pad: 0,
        };
        let groups = [w.div_ceil(self.workgroup[0]), h.div_ceil(self.workgroup[1])];
        let mut dispatch = |pipeline: &wgpu::ComputePipeline, step: u32, src: &wgpu::Buffer, dst: &wgpu::Buffer| {
            let uniform = wgpu::util::DeviceExt::create_buffer_init(
                device,
                &wgpu::util::BufferInitDescriptor { label: Some("denoise job"), contents: bytemuck::bytes_of(&job(step)), usage: wgpu::BufferUsages::UNIFORM },
            );
            let resources = [
                uniform.as_entire_binding(),
                inputs.color.binding(),
                inputs.moments.binding(),
                inputs.albedo.binding(),
                inputs.normal_depth.binding(),
                src.as_entire_binding(),
                dst.as_entire_binding(),
                inputs.out.binding(),
            ];
            let entries: Vec<_> = resources.into_iter().enumerate().map(|(b, resource)| wgpu::BindGroupEntry { binding: b as u32, resource }).collect();
            let bg = device.create_bind_group(&wgpu::BindGroupDescriptor { label: Some("denoise"), layout: &self.layout, entries: &entries });
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("denoise"), timestamp_writes: None });
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, &bg, &[]);
            pass.dispatch_workgroups(groups[0], groups[1], 1);
        };
        // prepare -> ping; pass i reads one and writes the other; finish reads the last.
        dispatch(&self.prepare, 1, &s.pong, &s.ping);
        let (mut a, mut b) = (&s.ping, &s.pong);
        for i in 0..params.iterations {
            dispatch(&self.atrous, 1 << i, a, b);
            std::mem::swap(&mut a, &mut b);
        }
        dispatch(&self.finish, 1, a, b);
    }
}
