//! What the path-tracing pass keeps per render target: the running means it accumulates
//! (colour, luminance moments, first-vertex guides), its work counters and its parameter block.

use crate::scene_gpu::pack::{Range, Slot};
use crate::util::*;

/// `PathParams::mode`: render paths (`PT_MODE_PATHS` in `shaders/path_trace.wgsl`).
pub const PT_MODE_PATHS: u32 = 0;
/// `PathParams::mode`: per pixel, the camera ray's ratio-tracking transmittance and first
/// delta-tracking collision t instead of colour (tests; `PT_MODE_MEDIA`).
pub const PT_MODE_MEDIA: u32 = 1;
/// `PathParams::flags`: jitter samples inside their pixel (`PT_FLAG_JITTER`).
pub const PT_FLAG_JITTER: u32 = 1;
/// `PathParams::flags`: no next-event estimation (`PT_FLAG_NO_NEE`; tests of the MIS weights).
pub const PT_FLAG_NO_NEE: u32 = 2;

pub use crate::jobs::PathParams;

/// Words of the path pass's own counters ([`PathCounters`]).
pub const PATH_STATS_WORDS: usize = 4;
/// Where they start in the target's statistics buffer (`RenderTarget::stats`, after the frame's
/// statistics words; `PT_STATS_BASE` in path_trace.wgsl): one buffer for both keeps the pass
/// within the storage-buffer budget (`scene_gpu::budget`).
pub const PATH_STATS_FIRST_WORD: usize = 8;

/// What the path pass counted since the counters were last cleared: the same on every adapter
/// for the same scene, camera, settings and seed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct PathCounters {
    /// Paths traced (samples over pixels).
    pub paths: u64,
    /// Scattering vertices (medium collisions and surface bounces) of those paths.
    pub bounces: u64,
    /// Majorant cells walked by delta and ratio tracking.
    pub majorant_cells: u64,
    /// Tentative collisions (real and null) of delta and ratio tracking.
    pub collisions: u64,
}

/// The per-target buffers of the path pass (made on the first path-traced frame of a target).
pub struct PathBuffers {
    /// The three running-mean planes (`path_means` in `shaders/path_trace.wgsl`), one buffer so
    /// that the pass fits WebGPU's storage-buffer budget (`scene_gpu::budget`); `color`,
    /// `albedo` and `normal_depth` are its planes.
    pub means: wgpu::Buffer,
    /// Running mean of the samples: premultiplied linear RGBA (`array<vec4<f32>>`).
    pub color: Slot,
    /// Running mean of the samples' luminance and squared luminance (`array<vec2<f32>>`).
    pub moments: wgpu::Buffer,
    /// Mean first-vertex albedo (rgb; `array<vec4<f32>>`).
    pub albedo: Slot,
    /// First sample's first-vertex world normal (xyz) and view depth (w; < 0: no hit).
    pub normal_depth: Slot,
    /// The denoiser's output (like `color`).
    pub denoised: wgpu::Buffer,
    /// The target's statistics buffer, whose words from [`PATH_STATS_FIRST_WORD`] are the path
    /// pass's work counters ([`PathCounters`]).
    pub stats: wgpu::Buffer,
    pub params: wgpu::Buffer,
    /// Samples per pixel accumulated.
    pub samples: u32,
    pub(crate) bind_group: Option<wgpu::BindGroup>,
}

/// Pixels per plane of [`PathBuffers::means`]: `px` rounded up to 16, so that each plane
/// starts on a 256-byte boundary (WebGPU's largest storage-offset alignment) and binds alone.
pub fn mean_plane_stride(px: u64) -> u64 {
    px.div_ceil(16) * 16
}

impl PathBuffers {
    pub fn new(device: &wgpu::Device, width: u32, height: u32, target_stats: &wgpu::Buffer) -> Self {
        let px = width as u64 * height as u64;
        let buf = |label: &str, bytes: u64| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: bytes.max(16),
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            })
        };
        let params = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("path params"),
            size: std::mem::size_of::<PathParams>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let plane = mean_plane_stride(px) * 16;
        let means = buf("path means (colour, albedo, normal-depth)", 3 * plane);
        let slot = |k: u64| Slot::new(&means, Range { offset: k * plane, size: plane });
        Self {
            color: slot(0),
            albedo: slot(1),
            normal_depth: slot(2),
            means,
            moments: buf("path luminance moments", px * 8),
            denoised: buf("path denoised", px * 16),
            stats: target_stats.clone(),
            params,
            samples: 0,
            bind_group: None,
        }
    }

    /// Bytes of GPU memory held.
    pub fn gpu_bytes(&self) -> u64 {
        self.means.size() + self.moments.size() + self.denoised.size() + self.params.size()
    }

    /// Zeroes the counters (queued).
    pub fn clear_stats(&self, queue: &wgpu::Queue) {
        queue.write_buffer(&self.stats, PATH_STATS_FIRST_WORD as u64 * 4, &[0u8; PATH_STATS_WORDS * 4]);
    }

    pub fn read_counters(&self, device: &wgpu::Device, queue: &wgpu::Queue) -> Result<PathCounters, crate::GpuError> {
        let b = read_buffer_range(device, queue, &self.stats, PATH_STATS_FIRST_WORD as u64 * 4, PATH_STATS_WORDS as u64 * 4, false)?;
        let w: &[u32] = bytemuck::cast_slice(&b);
        Ok(PathCounters { paths: w[0] as u64, bounces: w[1] as u64, majorant_cells: w[2] as u64, collisions: w[3] as u64 })
    }

    /// A plane of this set read back (colour, albedo, normal-depth: `array<vec4<f32>>`), its
    /// pixels only.
    pub fn read_vec4(&self, device: &wgpu::Device, queue: &wgpu::Queue, plane: &Slot, pixels: usize) -> Result<Vec<[f32; 4]>, crate::GpuError> {
        let b = plane.read(device, queue)?;
        Ok(bytemuck::cast_slice(&b)[..pixels].to_vec())
    }
}
