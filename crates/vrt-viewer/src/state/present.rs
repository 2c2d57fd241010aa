//! Where the renderer runs and how its image reaches the view.
//!
//! * **Own device** (the default, `--render-device own`): the renderer has a device of its own
//!   (`vrt_gpu::GpuContext`, the same adapter choice as the window's). Each finished frame is
//!   copied into a mappable buffer on that device and, once the map completes (polled, never
//!   waited for), into an egui texture. egui's own painting is then never queued behind a long
//!   compute frame on the same queue, so a slow full-resolution frame does not hold the window
//!   (measured on lavapipe, see the README's viewer section), and a lost device can be replaced:
//!   a new context, a new renderer, and the CPU scene uploaded again.
//! * **Shared** (`--render-device shared`): the renderer uses eframe's device and the view samples
//!   the render target's image directly (no copy). eframe 0.37 creates its device once
//!   (`egui_wgpu::winit::Painter` keeps one `RenderState` for the window's life and `eframe::Frame`
//!   only lends it) and has no way to replace it, so a loss of that device cannot be recovered
//!   in place; the viewer then moves the renderer to an own device (which helps only where the
//!   window's device survived, e.g. a loss reported by vrt's own checks).

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use eframe::egui_wgpu;
use vrt_gpu::RenderTarget;

use super::gpu_sync::FrameDone;

/// Everything the render loop needs on the GPU side.
pub struct Gpu {
    /// eframe's device and egui's renderer (textures shown in the view live there).
    pub render_state: egui_wgpu::RenderState,
    pub egui_ctx: egui::Context,
    pub renderer: vrt_gpu::Renderer,
    /// The renderer's own device (`None`: it renders on eframe's).
    pub own: Option<vrt_gpu::GpuContext>,
    /// The full-resolution target (the view's pixels times the render scale) and its texture.
    pub target: Option<RenderTarget>,
    pub texture: Option<egui::TextureId>,
    /// The reduced-resolution target rendered while the camera moves, and its texture.
    pub fast: Option<(RenderTarget, egui::TextureId)>,
    /// The view shows `fast` (the last frame shown was rendered while moving).
    pub showing_fast: bool,
    /// A submitted frame has not completed yet (own device: its copy has not landed in egui).
    pub busy: Arc<AtomicBool>,
    pub done: Arc<Mutex<FrameDone>>,
    /// Shared device: set by the device-lost callback (why the device was lost).
    pub lost: Arc<Mutex<Option<String>>>,
    pub adapter: String,
    /// Shared device: wgpu errors raised outside any error scope (shown as messages).
    pub uncaptured: Arc<Mutex<Vec<String>>>,
    /// Own device: the thread that copies finished frames back for display.
    copier: Option<Copier>,
    /// Own device: the egui textures the copies land in, full resolution and reduced.
    copy_textures: [Option<egui::TextureHandle>; 2],
}

/// A finished frame to copy back (own device).
struct CopyJob {
    image: wgpu::Texture,
    full: bool,
    scale: f32,
    size: [u32; 2],
    submitted: Instant,
}

/// A frame's pixels, read back (premultiplied RGBA8, rows top to bottom, no padding).
struct CopyDone {
    full: bool,
    scale: f32,
    size: [u32; 2],
    submitted: Instant,
    pixels: Result<Vec<u8>, String>,
}

/// The copy-back thread of an own device. The copy runs off the UI thread because a software
/// rasteriser executes it inside `Queue::submit`, after waiting for the compute frame that wrote
/// the image (lavapipe: measured 1.8-1.9 s per submit for a 420x224 betaGal frame, i.e. the whole
/// frame), and wgpu's device locks are held meanwhile: the UI thread leaves the renderer's device
/// alone while a copy is on its way (`Gpu::poll`).
struct Copier {
    jobs: std::sync::mpsc::Sender<CopyJob>,
    done: std::sync::mpsc::Receiver<CopyDone>,
}

impl Copier {
    fn spawn(device: wgpu::Device, queue: wgpu::Queue, repaint: egui::Context) -> Result<Self, String> {
        let (jobs, job_rx) = std::sync::mpsc::channel::<CopyJob>();
        let (done_tx, done) = std::sync::mpsc::channel();
        std::thread::Builder::new()
            .name("vrt-frame-copy".into())
            .spawn(move || {
                // Ends when the Gpu (the job sender) goes, e.g. after a device loss.
                for job in job_rx {
                    let pixels = read_back(&device, &queue, &job.image, job.size);
                    let d = CopyDone { full: job.full, scale: job.scale, size: job.size, submitted: job.submitted, pixels };
                    if done_tx.send(d).is_err() {
                        return;
                    }
                    repaint.request_repaint();
                }
            })
            .map_err(|e| format!("cannot start the frame-copy thread: {e}"))?;
        Ok(Self { jobs, done })
    }
}

/// Copies `image` into a mappable buffer and reads it (blocking: runs on the copy thread).
fn read_back(device: &wgpu::Device, queue: &wgpu::Queue, image: &wgpu::Texture, [w, h]: [u32; 2]) -> Result<Vec<u8>, String> {
    let bytes_per_row = (w * 4).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    let buffer = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("vrt-viewer frame copy"),
        size: bytes_per_row as u64 * h as u64,
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let mut enc = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("vrt-viewer frame copy") });
    enc.copy_texture_to_buffer(
        wgpu::TexelCopyTextureInfo { texture: image, mip_level: 0, origin: wgpu::Origin3d::ZERO, aspect: wgpu::TextureAspect::All },
        wgpu::TexelCopyBufferInfo {
            buffer: &buffer,
            layout: wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(bytes_per_row), rows_per_image: Some(h) },
        },
        wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
    );
    queue.submit([enc.finish()]);
    let (tx, rx) = std::sync::mpsc::channel();
    buffer.slice(..).map_async(wgpu::MapMode::Read, move |r| {
        let _ = tx.send(r);
    });
    device.poll(wgpu::PollType::wait_indefinitely()).map_err(|e| format!("waiting for the frame copy: {e}"))?;
    rx.recv().map_err(|e| e.to_string())?.map_err(|e| format!("the frame could not be read back for display: {e}"))?;
    let pixels = {
        let view = buffer.slice(..).get_mapped_range().map_err(|e| format!("the frame copy could not be read: {e:?}"))?;
        let row = w as usize * 4;
        let mut px = Vec::with_capacity(row * h as usize);
        for y in 0..h as usize {
            let start = y * bytes_per_row as usize;
            px.extend_from_slice(&view[start..start + row]);
        }
        px
    };
    buffer.unmap();
    Ok(pixels)
}

/// Builds a renderer on `device`; a shader the driver's compiler rejects must not take the
/// window down with it.
fn new_renderer(device: &wgpu::Device, queue: &wgpu::Queue) -> Result<vrt_gpu::Renderer, String> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| vrt_gpu::Renderer::new(device, queue)))
        .unwrap_or_else(|p| Err(vrt_gpu::GpuError::Other(format!("panic while building the pipelines: {}", crate::loader::panic_text(&p)))))
        .map_err(|e| format!("cannot build the vrt renderer on this device: {e}"))
}

/// Opens a device of the renderer's own (`$VRT_ADAPTER` or the best ranked adapter).
fn open_own() -> Result<(vrt_gpu::GpuContext, vrt_gpu::Renderer, String), String> {
    let ctx = vrt_gpu::GpuContext::new(None).map_err(|e| format!("cannot open a device for the renderer: {e}"))?;
    let renderer = new_renderer(&ctx.device, &ctx.queue)?;
    let adapter = vrt_gpu::describe_adapter(&ctx.info());
    Ok((ctx, renderer, adapter))
}

impl Gpu {
    /// The renderer on its own device (`own`) or on eframe's.
    pub fn new(render_state: egui_wgpu::RenderState, egui_ctx: egui::Context, own: bool) -> Result<Self, String> {
        let uncaptured = Arc::new(Mutex::new(Vec::new()));
        let lost = Arc::new(Mutex::new(None));
        let (renderer, ctx, adapter, copier) = if own {
            let (ctx, renderer, adapter) = open_own()?;
            let copier = Copier::spawn(ctx.device.clone(), ctx.queue.clone(), egui_ctx.clone())?;
            (renderer, Some(ctx), format!("{adapter} (own device)"), Some(copier))
        } else {
            let renderer = new_renderer(&render_state.device, &render_state.queue)?;
            (renderer, None, vrt_gpu::describe_adapter(&render_state.adapter.get_info()), None)
        };
        // eframe's device: errors outside scopes become messages instead of panics, and a loss
        // is recorded (these replace the renderer's own record on a shared device).
        let sink = uncaptured.clone();
        render_state.device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
            eprintln!("vrt-viewer: wgpu error: {e}");
            if let Ok(mut v) = sink.lock() {
                v.push(e.to_string());
            }
        }));
        let l = lost.clone();
        render_state.device.set_device_lost_callback(move |reason, msg| {
            eprintln!("vrt-viewer: GPU device lost ({reason:?}): {msg}");
            if let Ok(mut l) = l.lock() {
                *l = Some(format!("{reason:?}: {msg}"));
            }
        });
        Ok(Self {
            render_state,
            egui_ctx,
            renderer,
            own: ctx,
            target: None,
            texture: None,
            fast: None,
            showing_fast: false,
            busy: Arc::new(AtomicBool::new(false)),
            done: Arc::new(Mutex::new(FrameDone::default())),
            lost,
            adapter,
            uncaptured,
            copier,
            copy_textures: [None, None],
        })
    }

    pub fn device(&self) -> &wgpu::Device {
        self.renderer.device()
    }
    pub fn queue(&self) -> &wgpu::Queue {
        self.renderer.queue()
    }

    /// Why the renderer's device was lost, if it was (eframe's callback on a shared device, the
    /// renderer's record on either).
    pub fn take_loss(&self) -> Option<String> {
        let shared = if self.own.is_none() { self.lost.lock().ok().and_then(|mut l| l.take()) } else { None };
        shared.or_else(|| self.renderer.check_device().err().map(|e| e.to_string()))
    }

    /// Errors no scope caught since the last call (eframe's device, and the renderer's own).
    pub fn take_uncaptured(&self) -> Vec<String> {
        let mut v: Vec<String> = self.uncaptured.lock().ok().map(|mut v| std::mem::take(&mut *v)).unwrap_or_default();
        if self.own.is_some() {
            v.extend(self.renderer.health().take_uncaptured());
        }
        v
    }

    /// Replaces the renderer with a new one on a new device of its own, dropping every GPU
    /// resource of the old one (targets, pending copy). The view keeps its last image until the
    /// first frame of the new renderer lands. The caller uploads the scene again.
    pub fn restart(&mut self) -> Result<(), String> {
        let (ctx, renderer, adapter) = open_own()?;
        let copier = Copier::spawn(ctx.device.clone(), ctx.queue.clone(), self.egui_ctx.clone())?;
        if self.own.is_none() {
            // The view sampled the old targets' images directly: those textures go.
            let mut r = self.render_state.renderer.write();
            for id in self.texture.take().into_iter().chain(self.fast.as_ref().map(|f| f.1)) {
                r.free_texture(&id);
            }
        }
        // The old copy thread ends with its channel; a copy still on its way is dropped.
        self.copier = Some(copier);
        self.target = None;
        self.fast = None;
        self.texture = None;
        self.showing_fast = false;
        self.busy.store(false, Ordering::Release);
        self.renderer = renderer;
        self.own = Some(ctx);
        self.adapter = format!("{adapter} (own device)");
        Ok(())
    }

    /// A render target of `w x h` shown through egui texture `reuse` (or a new one); `full` says
    /// which of the two (full resolution or reduced) it is.
    pub fn make_target(&mut self, w: u32, h: u32, reuse: Option<egui::TextureId>, full: bool) -> Result<(RenderTarget, egui::TextureId), vrt_gpu::GpuError> {
        let t = self.renderer.create_target(w, h)?;
        if self.own.is_some() {
            let slot = &mut self.copy_textures[usize::from(!full)];
            let handle = slot.get_or_insert_with(|| {
                let bg = egui::ColorImage::filled([1, 1], egui::Color32::TRANSPARENT);
                self.egui_ctx.load_texture(if full { "vrt-full" } else { "vrt-reduced" }, bg, egui::TextureOptions::LINEAR)
            });
            return Ok((t, handle.id()));
        }
        let rs = &self.render_state;
        let mut r = rs.renderer.write();
        let id = match reuse {
            Some(id) => {
                r.update_egui_texture_from_wgpu_texture(&rs.device, &t.image_view, wgpu::FilterMode::Linear, id);
                id
            }
            None => r.register_native_texture(&rs.device, &t.image_view, wgpu::FilterMode::Linear),
        };
        Ok((t, id))
    }

    /// After a frame was submitted to the target `full` (or the reduced one): marks the GPU busy
    /// until it is shown, and records how long it took.
    pub fn frame_submitted(&mut self, submitted: Instant, full: bool, scale: f32) -> Result<(), String> {
        if self.own.is_some() {
            return self.start_copy(submitted, full, scale);
        }
        self.showing_fast = !full;
        self.busy.store(true, Ordering::Release);
        let (busy, done) = (self.busy.clone(), self.done.clone());
        self.render_state.queue.on_submitted_work_done(move || {
            if let Ok(mut d) = done.lock() {
                d.record(scale, submitted.elapsed().as_secs_f64() * 1e3);
            }
            busy.store(false, Ordering::Release);
        });
        Ok(())
    }

    /// Own device: hands the target's image to the copy thread.
    fn start_copy(&mut self, submitted: Instant, full: bool, scale: f32) -> Result<(), String> {
        let t = if full { self.target.as_ref() } else { self.fast.as_ref().map(|f| &f.0) }.ok_or("no target to copy")?;
        let job = CopyJob { image: t.image.clone(), full, scale, size: [t.width, t.height], submitted };
        self.copier.as_ref().ok_or("no frame-copy thread")?.jobs.send(job).map_err(|_| "the frame-copy thread has ended".to_string())?;
        self.busy.store(true, Ordering::Release);
        Ok(())
    }

    /// Shared device: runs the queue's completion callbacks without blocking. Own device: moves
    /// a copy that has landed into its egui texture (the view shows it from then on); while a
    /// copy is on its way the renderer's device is left alone (see `Copier`).
    pub fn poll(&mut self) -> Result<(), String> {
        let Some(copier) = &self.copier else {
            let _ = self.renderer.device().poll(wgpu::PollType::Poll);
            return Ok(());
        };
        let Ok(c) = copier.done.try_recv() else { return Ok(()) };
        self.busy.store(false, Ordering::Release);
        let pixels = c.pixels?;
        let [w, h] = c.size;
        // The image holds what the view sampled on a shared device: premultiplied 8-bit RGBA.
        let image = egui::ColorImage::from_rgba_premultiplied([w as usize, h as usize], &pixels);
        if let Some(t) = &mut self.copy_textures[usize::from(!c.full)] {
            t.set(image, egui::TextureOptions::LINEAR);
        }
        self.showing_fast = !c.full;
        if let Ok(mut d) = self.done.lock() {
            d.record(c.scale, c.submitted.elapsed().as_secs_f64() * 1e3);
        }
        Ok(())
    }

    /// The texture the view shows and its target.
    /// The texture shown and the texture coordinates of the frame's far corner in it: the copy
    /// (own device) holds the frame alone; the target's image may be larger than the frame
    /// ([`RenderTarget::image_uv`]).
    pub fn shown_uv(&self) -> Option<([f32; 2], egui::TextureId)> {
        let (t, id) = self.shown()?;
        Some((if self.own.is_some() { [1.0, 1.0] } else { t.image_uv() }, id))
    }

    pub fn shown(&self) -> Option<(&RenderTarget, egui::TextureId)> {
        if self.showing_fast {
            self.fast.as_ref().map(|(t, id)| (t, *id))
        } else {
            self.target.as_ref().zip(self.texture)
        }
    }
}
