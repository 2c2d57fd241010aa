//! Where the renderer runs and how its image reaches the view.
//!
//! * **Own device** (the default, `--render-device own`): the renderer has a device of its own
//!   (`vrt_gpu::GpuContext`, the same adapter choice as the window's) and renders on the render
//!   thread ([`super::worker`]): the UI thread lends it the scene and a target per frame and
//!   gets the finished pixels back into an egui texture. The UI thread never waits for the GPU,
//!   a pipeline compile or a copy; a lost device can be replaced (a new context, a new renderer,
//!   the CPU scene uploaded again).
//! * **Shared** (`--render-device shared`): the renderer uses eframe's device on the UI thread
//!   and the view samples the render target's image directly (no copy). eframe 0.37 creates its
//!   device once (`egui_wgpu::winit::Painter` keeps one `RenderState` for the window's life) and
//!   has no way to replace it, so a loss of that device cannot be recovered in place; the viewer
//!   then moves the renderer to an own device.
//!
//! Both build their pipelines on a background thread at start ([`RendererBuild`]), so the window
//! draws (with a "compiling shaders" state) while lavapipe compiles for seconds.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::Receiver;
use std::sync::{Arc, Mutex};
use std::time::Instant;

use eframe::egui_wgpu;
use vrt_gpu::RenderTarget;

use super::worker::{Done, Job, Worker};
use crate::refine;

/// The frame the view shows: its size, the frames accumulated in it, and where it lies in its
/// texture.
#[derive(Clone, Copy, Debug)]
pub struct ShownFrame {
    pub width: u32,
    pub height: u32,
    pub accumulated: u32,
    pub full: bool,
    pub uv: [f32; 2],
    pub texture: egui::TextureId,
}

/// What became of a frame that came back from the render thread.
pub enum Outcome {
    Shown {
        full: bool,
        gpu_ms: Option<f64>,
        /// The picture's pixels (`w`, `h`, premultiplied RGBA8) when [`Gpu::keep_pixels`] is on
        /// (a recording takes them).
        pixels: Option<(u32, u32, Vec<u8>)>,
    },
    /// A Save PNG frame: the message (the file and size) or the error.
    Saved(Result<String, String>),
    Failed(String),
}

/// A frame out on the render thread.
#[derive(Clone, Copy, Debug)]
pub struct InFlight {
    pub full: bool,
    pub scale: f32,
    pub size: [u32; 2],
    pub since: Instant,
}

/// Everything the render loop needs on the GPU side.
pub struct Gpu {
    /// eframe's device and egui's renderer (textures shown in the view live there).
    pub render_state: egui_wgpu::RenderState,
    pub egui_ctx: egui::Context,
    /// Shared with the render thread while a frame is out (then only read here).
    pub renderer: Arc<vrt_gpu::Renderer>,
    /// The renderer's own device (`None`: it renders on eframe's).
    pub own: Option<vrt_gpu::GpuContext>,
    /// The full-resolution target (the view's pixels times the render scale) and its texture;
    /// `None` while lent to the render thread.
    pub target: Option<RenderTarget>,
    pub texture: Option<egui::TextureId>,
    /// The reduced-resolution target rendered while the camera moves, and its texture.
    pub fast: Option<RenderTarget>,
    pub fast_texture: Option<egui::TextureId>,
    /// The frame on screen.
    pub shown: Option<ShownFrame>,
    /// The frame out on the render thread (own device).
    pub in_flight: Option<InFlight>,
    /// A submitted frame has not completed yet (own device: it is out on the render thread).
    pub busy: Arc<AtomicBool>,
    pub done: Arc<Mutex<FrameDone>>,
    /// Shared device: set by the device-lost callback (why the device was lost).
    pub lost: Arc<Mutex<Option<String>>>,
    pub adapter: String,
    /// Shared device: wgpu errors raised outside any error scope (shown as messages).
    pub uncaptured: Arc<Mutex<Vec<String>>>,
    pub has_timestamps: bool,
    worker: Option<Worker>,
    /// Own device: the egui textures the frames land in, full resolution and reduced.
    copy_textures: [Option<egui::TextureHandle>; 2],
    /// Hand each shown frame's pixels back with its outcome (while recording).
    pub keep_pixels: bool,
}

/// Builds a renderer on `device`; a shader the driver's compiler rejects must not take the
/// window down with it.
fn new_renderer(device: &wgpu::Device, queue: &wgpu::Queue) -> Result<vrt_gpu::Renderer, String> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| vrt_gpu::Renderer::new(device, queue)))
        .unwrap_or_else(|p| Err(vrt_gpu::GpuError::Other(format!("panic while building the pipelines: {}", crate::loader::panic_text(&p)))))
        .map_err(|e| format!("cannot build the vrt renderer on this device: {e}"))
}

/// A renderer and, for an own device, its context and adapter description.
pub struct RendererParts {
    renderer: vrt_gpu::Renderer,
    own: Option<(vrt_gpu::GpuContext, String)>,
}

/// Opens a device of the renderer's own (`$VRT_ADAPTER` or the best ranked adapter).
fn open_own() -> Result<RendererParts, String> {
    let ctx = vrt_gpu::GpuContext::new(None).map_err(|e| format!("cannot open a device for the renderer: {e}"))?;
    let renderer = new_renderer(&ctx.device, &ctx.queue)?;
    let adapter = vrt_gpu::describe_adapter(&ctx.info());
    Ok(RendererParts { renderer, own: Some((ctx, adapter)) })
}

/// The renderer being built on a background thread (its pipelines compile there), and when it
/// started.
pub struct RendererBuild {
    rx: Receiver<Result<RendererParts, String>>,
    pub since: Instant,
}

impl RendererBuild {
    /// Starts building: on a device of its own, or on eframe's (`render_state`'s).
    pub fn start(render_state: &egui_wgpu::RenderState, own: bool, repaint: egui::Context) -> Self {
        let (tx, rx) = std::sync::mpsc::channel();
        let shared = (!own).then(|| (render_state.device.clone(), render_state.queue.clone()));
        let spawned = std::thread::Builder::new().name("vrt-pipelines".into()).spawn(move || {
            let r = match shared {
                None => open_own(),
                Some((d, q)) => new_renderer(&d, &q).map(|renderer| RendererParts { renderer, own: None }),
            };
            let _ = tx.send(r);
            repaint.request_repaint();
        });
        if let Err(e) = spawned {
            // No thread: report it as the build's result.
            let (tx, rx2) = std::sync::mpsc::channel();
            let _ = tx.send(Err(format!("cannot start the pipeline-build thread: {e}")));
            return Self { rx: rx2, since: Instant::now() };
        }
        Self { rx, since: Instant::now() }
    }

    /// The finished build, if it has finished.
    pub fn poll(&self) -> Option<Result<RendererParts, String>> {
        match self.rx.try_recv() {
            Ok(r) => Some(r),
            Err(std::sync::mpsc::TryRecvError::Empty) => None,
            Err(std::sync::mpsc::TryRecvError::Disconnected) => Some(Err("the pipeline-build thread ended without a result".into())),
        }
    }
}

impl Gpu {
    /// The window's GPU state around a built renderer.
    pub fn new(render_state: egui_wgpu::RenderState, egui_ctx: egui::Context, parts: RendererParts) -> Result<Self, String> {
        let uncaptured = Arc::new(Mutex::new(Vec::new()));
        let lost = Arc::new(Mutex::new(None));
        let RendererParts { renderer, own } = parts;
        let (ctx, adapter, worker) = match own {
            Some((ctx, adapter)) => {
                let worker = Worker::spawn(ctx.device.clone(), ctx.queue.clone(), egui_ctx.clone())?;
                (Some(ctx), format!("{adapter} (own device)"), Some(worker))
            }
            None => (None, vrt_gpu::describe_adapter(&render_state.adapter.get_info()), None),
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
        let has_timestamps = renderer.has_timestamps();
        Ok(Self {
            render_state,
            egui_ctx,
            renderer: Arc::new(renderer),
            own: ctx,
            target: None,
            texture: None,
            fast: None,
            fast_texture: None,
            shown: None,
            in_flight: None,
            busy: Arc::new(AtomicBool::new(false)),
            done: Arc::new(Mutex::new(FrameDone::default())),
            lost,
            adapter,
            uncaptured,
            has_timestamps,
            worker,
            copy_textures: [None, None],
            keep_pixels: false,
        })
    }

    pub fn device(&self) -> &wgpu::Device {
        self.renderer.device()
    }
    pub fn queue(&self) -> &wgpu::Queue {
        self.renderer.queue()
    }

    /// The renderer, to change its settings; `None` while a frame is out (it is shared then).
    pub fn renderer_mut(&mut self) -> Option<&mut vrt_gpu::Renderer> {
        Arc::get_mut(&mut self.renderer)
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

    /// Replaces the renderer with a new one on a new device of its own (built here: a restart
    /// after a loss may wait for the compile), dropping every GPU resource of the old one
    /// (targets, a frame still out). The view keeps its last image until the first frame of the
    /// new renderer lands. The caller uploads the scene again.
    /// Window closing: waits (up to `limit`) for the frame out on the render thread, so the
    /// process never exits while that thread is inside the driver. Returns whether it ended.
    pub fn shutdown(&mut self, limit: std::time::Duration) -> bool {
        self.worker.as_mut().is_none_or(|w| w.shutdown(limit))
    }

    pub fn restart(&mut self) -> Result<(), String> {
        let parts = open_own()?;
        let (ctx, adapter) = parts.own.expect("own device");
        let worker = Worker::spawn(ctx.device.clone(), ctx.queue.clone(), self.egui_ctx.clone())?;
        if self.own.is_none() {
            // The view sampled the old targets' images directly: those textures go.
            let mut r = self.render_state.renderer.write();
            for id in self.texture.take().into_iter().chain(self.fast_texture.take()) {
                r.free_texture(&id);
            }
            self.shown = None;
        }
        // The old render thread ends with its channel; a frame still out there is dropped.
        self.worker = Some(worker);
        self.target = None;
        self.fast = None;
        self.in_flight = None;
        self.busy.store(false, Ordering::Release);
        self.has_timestamps = parts.renderer.has_timestamps();
        self.renderer = Arc::new(parts.renderer);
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

    /// Whether frames go to the render thread (own device) rather than render here.
    /// The renderer's adapter (its own device's, or the window's).
    pub fn adapter_info(&self) -> wgpu::AdapterInfo {
        self.own.as_ref().map(|c| c.info()).unwrap_or_else(|| self.render_state.adapter.get_info())
    }

    pub fn threaded(&self) -> bool {
        self.worker.is_some()
    }

    /// Own device: lends the job to the render thread.
    pub fn send(&mut self, job: Job) -> Result<(), String> {
        let info = InFlight { full: job.full, scale: job.scale, size: [job.target.width, job.target.height], since: job.submitted };
        self.worker.as_ref().ok_or("no render thread")?.send(job)?;
        self.in_flight = Some(info);
        self.busy.store(true, Ordering::Release);
        Ok(())
    }

    /// Shared device: after a frame was submitted to the target `full` (or the reduced one),
    /// marks the GPU busy until its work is done, and shows it.
    pub fn frame_submitted(&mut self, submitted: Instant, full: bool, scale: f32) {
        let (t, id) = if full { (self.target.as_ref(), self.texture) } else { (self.fast.as_ref(), self.fast_texture) };
        if let (Some(t), Some(id)) = (t, id) {
            self.shown = Some(ShownFrame { width: t.width, height: t.height, accumulated: t.accumulated, full, uv: t.image_uv(), texture: id });
        }
        self.busy.store(true, Ordering::Release);
        let (busy, done) = (self.busy.clone(), self.done.clone());
        self.render_state.queue.on_submitted_work_done(move || {
            if let Ok(mut d) = done.lock() {
                d.record(scale, submitted.elapsed().as_secs_f64() * 1e3);
            }
            busy.store(false, Ordering::Release);
        });
    }

    /// Shared device: runs the queue's completion callbacks without blocking. Own device: takes
    /// a frame back from the render thread, if one has finished: its target goes home, its
    /// pixels to the view, and its uploaded scene is returned (for the caller to keep) with the
    /// frame's outcome.
    pub fn poll(&mut self) -> Option<(vrt_gpu::PreparedScene, Outcome)> {
        let Some(worker) = &self.worker else {
            let _ = self.renderer.device().poll(wgpu::PollType::Poll);
            return None;
        };
        let Done { prepared, target, full, scale, submitted, result, saved } = worker.try_recv()?;
        self.busy.store(false, Ordering::Release);
        self.in_flight = None;
        if let Some(s) = saved {
            // A Save PNG frame: its target goes, the view keeps what it showed.
            let size = (target.width, target.height);
            drop(target);
            return Some((prepared, Outcome::Saved(s.map(|p| format!("saved {p} ({}x{})", size.0, size.1)))));
        }
        let (w, h, accumulated) = (target.width, target.height, target.accumulated);
        if full {
            self.target = Some(target);
        } else {
            self.fast = Some(target);
        }
        let outcome = match result {
            Ok((info, pixels)) => {
                let image = egui::ColorImage::from_rgba_premultiplied([w as usize, h as usize], &pixels);
                if let Some(t) = &mut self.copy_textures[usize::from(!full)] {
                    t.set(image, egui::TextureOptions::LINEAR);
                    self.shown = Some(ShownFrame { width: w, height: h, accumulated, full, uv: [1.0, 1.0], texture: t.id() });
                }
                if let Ok(mut d) = self.done.lock() {
                    d.record(scale, submitted.elapsed().as_secs_f64() * 1e3);
                }
                Outcome::Shown { full, gpu_ms: info.gpu_ms, pixels: self.keep_pixels.then_some((w, h, pixels)) }
            }
            Err(e) => Outcome::Failed(e),
        };
        Some((prepared, outcome))
    }

    /// The view shows the reduced-resolution frame.
    pub fn showing_fast(&self) -> bool {
        self.shown.is_some_and(|s| !s.full)
    }
}

/// Completion times reported when a frame reaches the view (the queue's submitted-work-done
/// callback, or the frame's copy landing): submit-to-done wall time (ms), the GPU time when the
/// queue was idle before, of the last full-resolution frame and of the last reduced one.
#[derive(Default)]
pub struct FrameDone {
    pub measured: refine::Measured,
}

impl FrameDone {
    pub(crate) fn record(&mut self, scale: f32, ms: f64) {
        if scale >= 1.0 {
            self.measured.full_ms = Some(ms);
        } else {
            self.measured.reduced = Some((ms, scale));
        }
    }
}
