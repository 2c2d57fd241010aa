//! Figures: an image of any size rendered in tiles (each an off-centre window of the camera's
//! image plane, [`RenderTarget::set_window`], with a margin for the outline kernel), finished
//! by the figure post pass (depth cue, outlines), supersampled (N x N samples per pixel,
//! box-filtered) and delivered in rows of tiles, so that a 16000 x 12000 PNG never needs the
//! whole image in GPU memory nor in host memory. The plan lives in [`vrt_core::figure`].
//!
//! With the path integrator every tile accumulates all `settings.path.spp` samples
//! ([`Renderer::render_still`] per tile; the random numbers are keyed by the whole image's
//! pixel index, so a tile's pixels get the samples the untiled render gives them). With
//! `settings.path.denoise` each tile is denoised on its own, rendered with a margin of the
//! filter's reach ([`DenoiseParams::reach`], 65 pixels at 5 passes) so that its core sees every
//! neighbour the untiled filter would: tiled and untiled figures agree bit for bit.

use std::io::Write;
use std::path::Path;

use vrt_core::figure::{box_filter, plan_tiles, scene_depth_range, straight_rgba16, FigureError, FigureSettings, TargetLimits, MAX_IMAGE_SIDE};
use vrt_core::{Camera, Integrator, RenderSettings};

use crate::jobs::FigureJob;
use crate::passes::denoise::DenoiseParams;
use crate::passes::figure::FigurePass;
use crate::{GpuError, PreparedScene, RenderTarget, Renderer};

/// What to render: the output size is `settings.width x settings.height`.
#[derive(Clone, Copy, Debug)]
pub struct FigureRequest<'a> {
    pub camera: &'a Camera,
    pub settings: &'a RenderSettings,
    pub figure: &'a FigureSettings,
    /// The scene's world bounds (`Scene::bounds`): the depth range of the depth cue and of the
    /// outline's depth jump.
    pub bounds: Option<(glam::Vec3, glam::Vec3)>,
}

/// What a figure render did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FigureStats {
    /// Tiles rendered.
    pub tiles: usize,
    /// The rendered (supersampled) size.
    pub rendered: [u32; 2],
}

/// An image in host memory: premultiplied linear RGBA, rows top to bottom.
#[derive(Clone, Debug, PartialEq)]
pub struct FigureImage {
    pub width: u32,
    pub height: u32,
    pub pixels: Vec<[f32; 4]>,
}

/// Receives a figure's rows in order: `(first_row, whole rows of premultiplied RGBA)`.
pub type RowSink<'a> = dyn FnMut(u32, &[[f32; 4]]) -> Result<(), GpuError> + 'a;

/// Renders figures with a renderer's device (one post-pass pipeline, made once).
pub struct FigureRenderer {
    pass: FigurePass,
}

impl FigureRenderer {
    pub fn new(renderer: &Renderer) -> Result<Self, GpuError> {
        Ok(Self { pass: FigurePass::new(renderer.device())? })
    }

    /// Renders `req` and hands its output rows to `sink` in order, a row of tiles at a time:
    /// `sink(first_row, pixels)` with `pixels` whole rows of `settings.width` premultiplied
    /// RGBA. The background is transparent (alpha 0) with `figure.transparent`.
    pub fn render(&self, renderer: &Renderer, prepared: &PreparedScene, req: &FigureRequest, sink: &mut RowSink<'_>) -> Result<FigureStats, GpuError> {
        let fig = req.figure;
        fig.validate()?;
        let n = fig.supersample;
        let (ow, oh) = (req.settings.width, req.settings.height);
        let (fw, fh) = (ow as u64 * n as u64, oh as u64 * n as u64);
        if ow == 0 || oh == 0 || fw > MAX_IMAGE_SIDE as u64 || fh > MAX_IMAGE_SIDE as u64 {
            return Err(FigureError::ImageSize { width: fw, height: fh }.into());
        }
        let (fw, fh) = (fw as u32, fh as u32);
        let mut settings = *req.settings;
        settings.width = fw;
        settings.height = fh;
        if fig.transparent {
            settings.background = [0.0; 4];
        }
        let l = renderer.device().limits();
        let limits = TargetLimits { max_texture_2d: l.max_texture_dimension_2d, max_binding: l.max_storage_buffer_binding_size };
        let tiles = plan_tiles(fw, fh, fig.tile, tile_margin(fig, &settings), n, &limits)?;
        let job = figure_job(req, &settings, fw, fh);
        let post = job.outline_width > 0 || job.depth_cue != 0;
        let (device, queue) = (renderer.device(), renderer.queue());
        let mut target: Option<RenderTarget> = None;
        let mut strip: Vec<[f32; 4]> = Vec::new();
        let mut strip_y: Option<u32> = None;
        for t in &tiles {
            if strip_y != Some(t.core.y) {
                if let Some(y) = strip_y {
                    sink(y / n, &strip)?;
                }
                strip = vec![[0.0; 4]; (ow * (t.core.h / n)) as usize];
                strip_y = Some(t.core.y);
            }
            let r = t.render;
            if target.as_ref().map(|x| (x.width, x.height)) != Some((r.w, r.h)) {
                target = Some(renderer.create_target(r.w, r.h)?);
            }
            let tg = target.as_mut().expect("just made");
            tg.set_window(r.x, r.y, fw, fh);
            // The settings' size is the target's (their check bounds one target, not the image).
            let tile_settings = RenderSettings { width: r.w, height: r.h, ..settings };
            if settings.integrator == Integrator::Path {
                renderer.render_still(prepared, tg, req.camera, &tile_settings)?;
            } else {
                renderer.render(prepared, tg, req.camera, &tile_settings)?;
            }
            let px = if post { self.pass.run(device, queue, tg, &FigureJob { size: [r.w, r.h], ..job })? } else { tg.read_color(device, queue)? };
            let (cx, cy) = (t.core.x - r.x, t.core.y - r.y);
            let mut core = Vec::with_capacity((t.core.w * t.core.h) as usize);
            for y in 0..t.core.h {
                let row = ((cy + y) * r.w + cx) as usize;
                core.extend_from_slice(&px[row..row + t.core.w as usize]);
            }
            let small = box_filter(&core, t.core.w, t.core.h, n);
            let (sw, sx) = ((t.core.w / n) as usize, (t.core.x / n) as usize);
            for y in 0..(t.core.h / n) as usize {
                strip[y * ow as usize + sx..][..sw].copy_from_slice(&small[y * sw..][..sw]);
            }
        }
        if let Some(y) = strip_y {
            sink(y / n, &strip)?;
        }
        Ok(FigureStats { tiles: tiles.len(), rendered: [fw, fh] })
    }

    /// [`FigureRenderer::render`] into host memory.
    pub fn render_image(&self, renderer: &Renderer, prepared: &PreparedScene, req: &FigureRequest) -> Result<(FigureImage, FigureStats), GpuError> {
        let (w, h) = (req.settings.width, req.settings.height);
        let mut pixels = Vec::with_capacity(w as usize * h as usize);
        let stats = self.render(renderer, prepared, req, &mut |_, rows| {
            pixels.extend_from_slice(rows);
            Ok(())
        })?;
        Ok((FigureImage { width: w, height: h, pixels }, stats))
    }

    /// Renders `req` straight into a PNG (RGBA with straight alpha, 8 or 16 bits a channel as
    /// `figure.png16` says), a row of tiles at a time.
    pub fn save_png(&self, renderer: &Renderer, prepared: &PreparedScene, req: &FigureRequest, path: &Path) -> Result<FigureStats, GpuError> {
        let mut png = PngRows::create(path, req.settings.width, req.settings.height, req.figure.png16)?;
        let stats = self.render(renderer, prepared, req, &mut |_, rows| png.write(rows))?;
        png.finish()?;
        Ok(stats)
    }
}

/// Pixels each tile renders past its core: the post pass's kernel, and with the path
/// integrator's denoiser the filter's reach (the viewer's and `render_path_frame`'s defaults).
fn tile_margin(fig: &FigureSettings, settings: &RenderSettings) -> u32 {
    let denoise = settings.integrator == Integrator::Path && settings.path.denoise;
    fig.margin().max(if denoise { DenoiseParams::default().reach() } else { 0 })
}

/// The post pass's constants for a `fw x fh` rendered image.
fn figure_job(req: &FigureRequest, settings: &RenderSettings, fw: u32, fh: u32) -> FigureJob {
    let fig = req.figure;
    let b = req.camera.basis(fw as f32 / fh as f32);
    let depth = scene_depth_range(req.camera, req.bounds);
    let (near, far) = depth.unwrap_or((0.0, 1.0));
    let cue_color = match fig.depth_cue_color {
        Some([r, g, b]) => [r, g, b, 1.0],
        None => settings.background,
    };
    let [r, g, bl] = fig.outline_color;
    FigureJob {
        size: [fw, fh],
        outline_width: fig.render_outline_width(),
        ortho: u32::from(b.orthographic),
        outline_color: [r, g, bl, 1.0],
        cue_color,
        cam_right: b.u.normalize().into(),
        pixel_x: 2.0 * b.u.length() / fw as f32,
        cam_up: b.v.normalize().into(),
        pixel_y: 2.0 * b.v.length() / fh as f32,
        cam_w: b.w.into(),
        depth_jump: fig.outline_depth_jump * (far - near),
        near,
        far,
        cue_start: fig.depth_cue_start,
        cue_end: fig.depth_cue_end,
        depth_cue: u32::from(fig.depth_cue && depth.is_some()),
        creases: u32::from(fig.outline_crease_deg > 0.0),
        crease_cos: fig.outline_crease_deg.to_radians().cos(),
        pad0: 0,
    }
}

/// A PNG written a band of rows at a time (RGBA, straight alpha, 8 or 16 bits).
pub struct PngRows {
    path: std::path::PathBuf,
    writer: png::StreamWriter<'static, std::io::BufWriter<std::fs::File>>,
    sixteen: bool,
}

impl PngRows {
    pub fn create(path: &Path, width: u32, height: u32, sixteen: bool) -> Result<Self, GpuError> {
        let fail = |e: &dyn std::fmt::Display| GpuError::Write { path: path.to_path_buf(), msg: e.to_string() };
        let file = std::fs::File::create(path).map_err(|e| fail(&e))?;
        let mut enc = png::Encoder::new(std::io::BufWriter::new(file), width, height);
        enc.set_color(png::ColorType::Rgba);
        enc.set_depth(if sixteen { png::BitDepth::Sixteen } else { png::BitDepth::Eight });
        let writer = enc.write_header().map_err(|e| fail(&e))?.into_stream_writer().map_err(|e| fail(&e))?;
        Ok(Self { path: path.to_path_buf(), writer, sixteen })
    }

    /// Appends whole rows of premultiplied RGBA.
    pub fn write(&mut self, rows: &[[f32; 4]]) -> Result<(), GpuError> {
        let bytes: Vec<u8> =
            if self.sixteen { straight_rgba16(rows).iter().flat_map(|v| v.to_be_bytes()).collect() } else { crate::target::straight_rgba8(rows) };
        self.writer.write_all(&bytes).map_err(|e| GpuError::Write { path: self.path.clone(), msg: e.to_string() })
    }

    pub fn finish(self) -> Result<(), GpuError> {
        let path = self.path.clone();
        self.writer.finish().map_err(|e| GpuError::Write { path, msg: e.to_string() })
    }
}
