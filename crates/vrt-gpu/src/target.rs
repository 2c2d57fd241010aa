//! Render targets: the float colour buffer (premultiplied, linear, accumulated for progressive
//! refinement), the RGBA8 image for display, and a counter buffer for statistics: [0] volume
//! samples, [1] pixels that lost volume boxes, [2] macrocells examined by the skipping walks,
//! [3..8] the work counters of `shaders/lib/counters.wgsl` ([`WorkCounters`]).

use crate::util::*;
use crate::GpuError;

/// u32 words of the statistics buffer (`out_stats` in primary.wgsl).
const STATS_WORDS: usize = 8;
/// The path pass's counters follow them in the same buffer.
const _: () = assert!(STATS_WORDS == crate::passes::path_trace_buffers::PATH_STATS_FIRST_WORD);
const STATS_BUFFER_WORDS: usize = STATS_WORDS + crate::passes::path_trace_buffers::PATH_STATS_WORDS;

/// What a frame (or the frames since [`RenderTarget::clear_stats`]) did, counted by the primary
/// pass itself: the same on every adapter for the same scene, camera and settings, so a change's
/// effect on the work of a frame shows without a GPU (`vrt bench --counters`, the counter gate
/// in `tests/counters_gate.rs`). Sums over pixels; divide by the pixels for per-ray figures.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct WorkCounters {
    /// Volume march samples of primary rays (the samples composited).
    pub samples: u64,
    /// Macrocells the skipping walks looked up (primary and shadow rays, the overlap loop).
    pub cells: u64,
    /// BVH nodes whose children were tested (both top levels, every BLAS, the volume boxes).
    pub bvh_nodes: u64,
    /// Surface primitives intersected (triangles, spheres, cylinders).
    pub prims_tested: u64,
    /// Trilinear volume reads (march and shadow steps, gradients, AO marches; not the texel
    /// loads of the isosurface refinement).
    pub texel_reads: u64,
    /// Transfer-function LUT lookups and pre-integration table fetches.
    pub table_reads: u64,
    /// Optical-depth steps of shadow rays through volumes.
    pub shadow_steps: u64,
}

impl WorkCounters {
    /// The counters by name, in a fixed order (JSON keys, table columns, the gate).
    pub fn named(&self) -> [(&'static str, u64); 7] {
        [
            ("samples", self.samples),
            ("cells", self.cells),
            ("bvh_nodes", self.bvh_nodes),
            ("prims_tested", self.prims_tested),
            ("texel_reads", self.texel_reads),
            ("table_reads", self.table_reads),
            ("shadow_steps", self.shadow_steps),
        ]
    }
}

pub struct RenderTarget {
    pub width: u32,
    pub height: u32,
    pub color: wgpu::Buffer,
    pub image: wgpu::Texture,
    pub image_view: wgpu::TextureView,
    pub stats: wgpu::Buffer,
    /// Per pixel the first surface's world normal and view depth (-1: none), for the figure
    /// post pass (`passes::figure`).
    pub gbuf: wgpu::Buffer,
    /// This target's place in the whole image: pixel offset x, y and the whole image's width,
    /// height ([`RenderTarget::set_window`]; `[0, 0, width, height]` unless tiled).
    pub window: [u32; 4],
    /// Frames accumulated since the last reset (progressive refinement).
    pub accumulated: u32,
    /// The primary pass's `@group(1)` over this target, made on first render.
    pub(crate) outputs: Option<wgpu::BindGroup>,
    /// The path-tracing pass's running means, guides and counters, made on the first
    /// path-traced frame (`passes::path_trace`).
    pub path: Option<crate::passes::path_trace_buffers::PathBuffers>,
}

impl RenderTarget {
    pub fn new(device: &wgpu::Device, width: u32, height: u32) -> Result<Self, GpuError> {
        let limits = device.limits();
        let max2d = limits.max_texture_dimension_2d;
        if width == 0 || height == 0 || width > max2d || height > max2d {
            return Err(GpuError::Limits(format!("resolution {width}x{height} is outside 1..={max2d} on a side for this GPU")));
        }
        let bytes = width as u64 * height as u64 * 16;
        if bytes > limits.max_storage_buffer_binding_size {
            return Err(GpuError::Limits(format!(
                "resolution {width}x{height} needs a {bytes}-byte colour buffer but this GPU binds at most {} bytes; use a smaller resolution",
                limits.max_storage_buffer_binding_size
            )));
        }
        let color = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("colour"),
            size: bytes,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        // On CPU adapters the image is a texel wider / taller where a side is a power of two
        // (`util::npot_textures`); the frame fills its top-left `width x height` ([`Self::image_uv`]).
        let (iw, ih) = if npot_textures(device) { (npot(width, max2d), npot(height, max2d)) } else { (width, height) };
        let image = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("image"),
            size: wgpu::Extent3d { width: iw, height: ih, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::Rgba8Unorm,
            usage: wgpu::TextureUsages::STORAGE_BINDING | wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        let image_view = image.create_view(&Default::default());
        let stats = storage_buffer(device, "stats", &[0u32; STATS_BUFFER_WORDS]);
        let gbuf = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("normal and depth"),
            size: bytes,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let window = [0, 0, width, height];
        Ok(Self { width, height, color, image, image_view, stats, gbuf, window, accumulated: 0, outputs: None, path: None })
    }

    /// Makes this target the `width x height` rectangle at pixel `(x, y)` of a `full_w x full_h`
    /// image: its rays are those of the same pixels of the whole image (an off-centre window of
    /// the camera's image plane), so tiles rendered this way join seamlessly.
    pub fn set_window(&mut self, x: u32, y: u32, full_w: u32, full_h: u32) {
        self.window = [x, y, full_w, full_h];
        self.accumulated = 0;
    }

    /// The texture coordinates of the frame's bottom-right corner in [`Self::image`] (1, 1 unless
    /// the image was made larger than the frame).
    pub fn image_uv(&self) -> [f32; 2] {
        [self.width as f32 / self.image.width() as f32, self.height as f32 / self.image.height() as f32]
    }

    /// Restarts progressive accumulation (call on any change of camera, scene or settings).
    pub fn reset_accumulation(&mut self) {
        self.accumulated = 0;
    }

    /// The float colour buffer: premultiplied RGBA per pixel, rows top to bottom.
    pub fn read_color(&self, device: &wgpu::Device, queue: &wgpu::Queue) -> Result<Vec<[f32; 4]>, GpuError> {
        let b = read_buffer(device, queue, &self.color, self.color.size())?;
        Ok(colors_from_bytes(&b))
    }

    /// The colour buffer as 8-bit RGBA with straight (not premultiplied) alpha, as PNG
    /// stores it and every PNG reader expects: what `vrt render` and the viewer's Save PNG write.
    /// With a background alpha of 1 this is the colour buffer itself.
    pub fn read_rgba8(&self, device: &wgpu::Device, queue: &wgpu::Queue) -> Result<Vec<u8>, GpuError> {
        Ok(straight_rgba8(&self.read_color(device, queue)?))
    }

    /// [`Self::read_rgba8`] without blocking (the web build, where nothing may wait): `color` is
    /// a target's colour buffer (a clone of [`Self::color`], so no borrow of the target is held
    /// while the read-back is awaited).
    pub async fn read_rgba8_async(device: &wgpu::Device, queue: &wgpu::Queue, color: &wgpu::Buffer) -> Result<Vec<u8>, GpuError> {
        let b = read_buffer_async(device, queue, color, color.size()).await?;
        Ok(straight_rgba8(&colors_from_bytes(&b)))
    }

    /// Zeroes the statistics counters (queued; takes effect before the next frame).
    pub fn clear_stats(&self, queue: &wgpu::Queue) {
        queue.write_buffer(&self.stats, 0, &[0u8; STATS_WORDS * 4]);
    }

    /// Bytes of GPU memory held by the target.
    pub fn gpu_bytes(&self) -> u64 {
        self.color.size()
            + self.gbuf.size()
            + self.width as u64 * self.height as u64 * 4
            + self.stats.size()
            + 16
            + self.path.as_ref().map_or(0, |p| p.gpu_bytes())
    }

    /// Samples per pixel the path integrator has accumulated since the last reset (0 before
    /// the first path-traced frame).
    pub fn path_samples(&self) -> u32 {
        if self.accumulated == 0 {
            return 0;
        }
        self.path.as_ref().map_or(0, |p| p.samples)
    }

    /// Volume samples taken since the counter was last cleared.
    pub fn read_sample_count(&self, device: &wgpu::Device, queue: &wgpu::Queue) -> Result<u32, GpuError> {
        let b = read_buffer(device, queue, &self.stats, STATS_WORDS as u64 * 4)?;
        Ok(bytemuck::cast_slice::<u8, u32>(&b)[0])
    }

    /// Macrocells examined by the skipping walks since the counter was last cleared, summed over
    /// pixels: every cell lookup of `walk_next` (primary and shadow rays) and of the overlap
    /// loop of `march_volumes`. Divided by the pixels of a frame: cells visited per ray. 0 with
    /// skipping off. (u32: at 1080p it holds about 2000 cells per pixel per frame.)
    pub fn read_cell_count(&self, device: &wgpu::Device, queue: &wgpu::Queue) -> Result<u32, GpuError> {
        let b = read_buffer(device, queue, &self.stats, STATS_WORDS as u64 * 4)?;
        Ok(bytemuck::cast_slice::<u8, u32>(&b)[2])
    }

    /// Every work counter since the counters were last cleared (u32 on the GPU: a frame of
    /// 1080p holds about 2000 of each per pixel).
    pub fn read_counters(&self, device: &wgpu::Device, queue: &wgpu::Queue) -> Result<WorkCounters, GpuError> {
        let b = read_buffer(device, queue, &self.stats, STATS_WORDS as u64 * 4)?;
        let w: &[u32] = bytemuck::cast_slice(&b);
        Ok(WorkCounters {
            samples: w[0] as u64,
            cells: w[2] as u64,
            bvh_nodes: w[3] as u64,
            prims_tested: w[4] as u64,
            texel_reads: w[5] as u64,
            table_reads: w[6] as u64,
            shadow_steps: w[7] as u64,
        })
    }

    /// Pixels (summed over frames since the counters were last cleared) whose ray met more than
    /// `MAX_INTERVALS` (8) volume boxes overlapping at one point, so that the farthest-entered of
    /// them were not marched there. Boxes in sequence are all marched (the list is queried again
    /// past the eighth); only overlap at one point beyond eight is lost.
    pub fn read_lost_box_pixels(&self, device: &wgpu::Device, queue: &wgpu::Queue) -> Result<u32, GpuError> {
        let b = read_buffer(device, queue, &self.stats, STATS_WORDS as u64 * 4)?;
        Ok(bytemuck::cast_slice::<u8, u32>(&b)[1])
    }
}

/// The colour buffer's bytes as RGBA floats (copied into f32-aligned memory: a read-back's
/// byte vector need not be aligned for a cast in place).
fn colors_from_bytes(b: &[u8]) -> Vec<[f32; 4]> {
    let n = b.len() / 16;
    let mut c = vec![[0.0f32; 4]; n];
    bytemuck::cast_slice_mut::<[f32; 4], u8>(&mut c).copy_from_slice(&b[..n * 16]);
    c
}

/// Premultiplied linear RGBA to 8-bit straight-alpha RGBA: colour divided by alpha (0 where
/// alpha rounds to 0 in 8 bits), each channel clamped to 0..1 and rounded.
pub fn straight_rgba8(premultiplied: &[[f32; 4]]) -> Vec<u8> {
    let q = |x: f32| (x.clamp(0.0, 1.0) * 255.0).round() as u8;
    premultiplied
        .iter()
        .flat_map(|&[r, g, b, a]| {
            let a8 = q(a);
            if a8 == 0 {
                return [0, 0, 0, 0];
            }
            let a = a.clamp(0.0, 1.0);
            [q(r / a), q(g / a), q(b / a), a8]
        })
        .collect()
}

#[cfg(test)]
mod tests {
    #[test]
    fn straight_alpha() {
        // 50 % grey at alpha 0.5 is stored premultiplied as 0.25; PNG wants 0.5.
        assert_eq!(super::straight_rgba8(&[[0.25, 0.1, 0.0, 0.5]]), vec![128, 51, 0, 128]);
        assert_eq!(super::straight_rgba8(&[[0.2, 0.3, 0.4, 1.0]]), vec![51, 77, 102, 255]);
        assert_eq!(super::straight_rgba8(&[[0.0, 0.0, 0.0, 0.0]]), vec![0, 0, 0, 0]);
        assert_eq!(super::straight_rgba8(&[[0.001, 0.0, 0.0, 0.001]]), vec![0, 0, 0, 0]);
    }
}
