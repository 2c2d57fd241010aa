//! The texture-rate ceiling (`shaders/ceiling.wgsl`): a dense trilinear march of one volume
//! texture along the camera rays of one frame, with no transfer function, compositing, early
//! termination or skipping. `vrt bench --ceiling` reports every configuration's samples/s as a
//! share of this rate, measured on the same device in the same run with the same texture format,
//! box, camera and step.

use std::time::Instant;

use glam::{Mat4, Vec3};
use vrt_core::{Camera, Volume};

pub use crate::jobs::CeilingJob;
use crate::shader::Shader;
use crate::timing::GpuTimer;
use crate::util::*;
use crate::GpuError;

/// The texture formats the renderer's atlases use.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CeilingFormat {
    /// The 8-bit atlas (u8 and i8 volumes).
    R8Unorm,
    /// The 16-bit atlas (u16, i16 and f32 volumes, as half floats).
    R16Float,
}

impl CeilingFormat {
    pub fn texture_format(self) -> wgpu::TextureFormat {
        match self {
            CeilingFormat::R8Unorm => wgpu::TextureFormat::R8Unorm,
            CeilingFormat::R16Float => wgpu::TextureFormat::R16Float,
        }
    }

    /// The format of the atlas a volume is uploaded into.
    pub fn of(v: &Volume) -> Self {
        if vrt_core::precision::is_wide(v) {
            CeilingFormat::R16Float
        } else {
            CeilingFormat::R8Unorm
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            CeilingFormat::R8Unorm => "r8unorm",
            CeilingFormat::R16Float => "r16float",
        }
    }

    /// The renderer's texels of this format.
    fn texels(self) -> vrt_core::precision::Texels {
        match self {
            CeilingFormat::R8Unorm => vrt_core::precision::Texels::Byte,
            CeilingFormat::R16Float => vrt_core::precision::Texels::Half,
        }
    }
}

/// What to march: a volume's voxels in `format` (normalised to its value range as the atlas
/// holds them), placed in the world by `transform`, seen by `camera` at `width` x `height`, at
/// world step `step` (the renderer's `step_size` times the instance's reference length).
pub struct CeilingSetup<'a> {
    pub volume: &'a Volume,
    pub transform: Mat4,
    pub format: CeilingFormat,
    pub camera: &'a Camera,
    pub width: u32,
    pub height: u32,
    pub step: f32,
    /// Timed frames (after `warmup` untimed ones).
    pub frames: u32,
    pub warmup: u32,
}

/// A measured ceiling.
#[derive(Clone, Debug)]
pub struct CeilingResult {
    pub format: CeilingFormat,
    pub dims: [u32; 3],
    pub width: u32,
    pub height: u32,
    pub frames: u32,
    pub samples_per_frame: u64,
    /// Median GPU time of a frame (timestamps), when the device has them.
    pub gpu_ms_median: Option<f64>,
    pub wall_ms_median: f64,
    /// Samples per second over the GPU time (the wall time without timestamps).
    pub samples_per_s: f64,
}

/// The volume's voxels as `format` texels (x fastest), normalised as the atlas holds them:
/// `(value - value_min) / value_range`, u8-rounded or f16.
pub fn texels(v: &Volume, format: CeilingFormat) -> Vec<u8> {
    crate::bricks::TexelMap::stored(v, format.texels()).texel_bytes(&v.data, 0..v.voxel_count() as usize)
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

/// Uploads the texture, runs `warmup` + `frames` frames of the dense march and returns the rate.
/// The volume texture and its sampler, the output, the timings, the job.
/// This pass's bindings (the binding budget: `scene_gpu::budget`).
pub const BINDINGS: crate::scene_gpu::budget::PipelineBindings = crate::scene_gpu::budget::p("ceiling", "ceiling.wgsl", |_| vec![layout_entries()]);

pub fn layout_entries() -> Vec<wgpu::BindGroupLayoutEntry> {
    vec![entry_texture_3d(0), entry_sampler(1), entry_storage(2, false), entry_storage(3, false), entry_uniform(4)]
}

pub fn measure(device: &wgpu::Device, queue: &wgpu::Queue, s: &CeilingSetup<'_>) -> Result<CeilingResult, GpuError> {
    let dims = s.volume.dims;
    let max3d = device.limits().max_texture_dimension_3d;
    if dims.iter().any(|&d| d == 0 || d > max3d) {
        return Err(GpuError::Limits(format!("ceiling volume {dims:?} is outside 1..={max3d} on a side for this GPU")));
    }
    if s.width == 0 || s.height == 0 || !(s.step.is_finite() && s.step > 0.0) {
        return Err(GpuError::Other(format!("ceiling: resolution {}x{} and step {} must be positive", s.width, s.height, s.step)));
    }
    let shader = Shader::load(device, "ceiling.wgsl")?;
    crate::scene_gpu::budget::check(device, &BINDINGS)?;
    let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor { label: Some("ceiling"), entries: &layout_entries() });
    let pl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor { label: Some("ceiling"), bind_group_layouts: &[Some(&layout)], immediate_size: 0 });
    let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some("ceiling"),
        layout: Some(&pl),
        module: &shader.module,
        entry_point: Some("main"),
        compilation_options: Default::default(),
        cache: None,
    });
    let wg = shader.workgroup_size("main");

    let size = wgpu::Extent3d { width: dims[0], height: dims[1], depth_or_array_layers: dims[2] };
    let texture = texture_3d(device, "ceiling volume", dims, s.format.texture_format(), wgpu::TextureUsages::empty());
    let data = texels(s.volume, s.format);
    queue.write_texture(
        wgpu::TexelCopyTextureInfo { texture: &texture, mip_level: 0, origin: wgpu::Origin3d::ZERO, aspect: wgpu::TextureAspect::All },
        &data,
        wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(dims[0] * s.format.texels().bytes() as u32), rows_per_image: Some(dims[1]) },
        size,
    );
    drop(data);
    let view = texture.create_view(&Default::default());
    let sampler = linear_clamp_sampler(device, "ceiling");
    let pixels = s.width as u64 * s.height as u64;
    let out = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("ceiling sums"),
        size: pixels * 4,
        usage: wgpu::BufferUsages::STORAGE,
        mapped_at_creation: false,
    });
    if out.size() > device.limits().max_storage_buffer_binding_size {
        return Err(GpuError::Limits(format!("ceiling: {}x{} needs a larger storage buffer than this GPU binds", s.width, s.height)));
    }
    let stats = storage_buffer(device, "ceiling stats", &[0u32; 4]);

    let b = s.camera.basis(s.width as f32 / s.height as f32);
    let w2u = (s.transform * s.volume.unit_to_world()).inverse();
    let row = |i: usize| [w2u.row(i).x, w2u.row(i).y, w2u.row(i).z, w2u.row(i).w];
    let half = Vec3::new(0.5 / dims[0] as f32, 0.5 / dims[1] as f32, 0.5 / dims[2] as f32);
    let job = CeilingJob {
        eye: b.eye.into(),
        width: s.width,
        cam_u: b.u.into(),
        height: s.height,
        cam_v: b.v.into(),
        orthographic: u32::from(b.orthographic),
        cam_w: b.w.into(),
        dt: s.step,
        world_to_unit: [row(0), row(1), row(2)],
        clamp_lo: half.into(),
        max_steps: 1 << 16,
        clamp_hi: (Vec3::ONE - half).into(),
        pad: 0,
    };
    let uniform = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("ceiling job"),
        size: std::mem::size_of::<CeilingJob>() as u64,
        usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    queue.write_buffer(&uniform, 0, bytemuck::bytes_of(&job));
    let bg = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("ceiling"),
        layout: &layout,
        entries: &[
            wgpu::BindGroupEntry { binding: 0, resource: wgpu::BindingResource::TextureView(&view) },
            wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::Sampler(&sampler) },
            wgpu::BindGroupEntry { binding: 2, resource: out.as_entire_binding() },
            wgpu::BindGroupEntry { binding: 3, resource: stats.as_entire_binding() },
            wgpu::BindGroupEntry { binding: 4, resource: uniform.as_entire_binding() },
        ],
    });

    let timer = GpuTimer::new(device, queue);
    let wait = || device.poll(wgpu::PollType::wait_indefinitely()).map(|_| ()).map_err(|e| GpuError::Other(e.to_string()));
    let frame = |timed: bool| {
        let mut enc = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("ceiling") });
        {
            let t = timer.as_ref().filter(|_| timed);
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("ceiling"), timestamp_writes: t.map(|t| t.writes()) });
            pass.set_pipeline(&pipeline);
            pass.set_bind_group(0, &bg, &[]);
            pass.dispatch_workgroups(s.width.div_ceil(wg[0]), s.height.div_ceil(wg[1]), 1);
        }
        if let Some(t) = timer.as_ref().filter(|_| timed) {
            t.resolve(&mut enc);
        }
        queue.submit([enc.finish()]);
    };
    for _ in 0..s.warmup {
        frame(false);
    }
    wait()?;
    // Samples of one frame, counted on the GPU.
    queue.write_buffer(&stats, 0, &[0u8; 16]);
    frame(false);
    let counted = read_buffer(device, queue, &stats, 16)?;
    let samples = bytemuck::cast_slice::<u8, u32>(&counted)[0] as u64;
    let frames = s.frames.max(1);
    let (mut wall, mut gpu) = (Vec::new(), Vec::new());
    for _ in 0..frames {
        let t = Instant::now();
        frame(true);
        wait()?;
        wall.push(t.elapsed().as_secs_f64() * 1e3);
        if let Some(t) = &timer {
            gpu.push(t.read_ms(device, queue)?);
        }
    }
    let wall_ms = median(&mut wall);
    let gpu_ms = if gpu.is_empty() { None } else { Some(median(&mut gpu)) };
    let ms = gpu_ms.unwrap_or(wall_ms).max(1e-6);
    Ok(CeilingResult {
        format: s.format,
        dims,
        width: s.width,
        height: s.height,
        frames,
        samples_per_frame: samples,
        gpu_ms_median: gpu_ms,
        wall_ms_median: wall_ms,
        samples_per_s: samples as f64 / (ms * 1e-3),
    })
}
