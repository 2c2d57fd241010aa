//! The GPU side of the state: the device objects, the uploaded scene kept in step with the CPU
//! scene, the render target shown in the view, and the render loop's decision to render.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use eframe::egui_wgpu;
use vrt_core::RenderSettings;
use vrt_gpu::{AoMode, RenderTarget};

use super::ViewerApp;

/// Everything that lives on eframe's wgpu device.
pub struct Gpu {
    pub render_state: egui_wgpu::RenderState,
    pub renderer: vrt_gpu::Renderer,
    /// The full-resolution target (the view's pixels times the render scale) and its texture.
    pub target: Option<RenderTarget>,
    pub texture: Option<egui::TextureId>,
    /// The reduced-resolution target rendered while the camera moves, and its texture.
    pub fast: Option<(RenderTarget, egui::TextureId)>,
    /// The view shows `fast` (the last frame was rendered while moving).
    pub showing_fast: bool,
    /// A submitted frame has not completed yet (cleared by the queue's work-done callback).
    pub busy: Arc<AtomicBool>,
    pub done: Arc<Mutex<FrameDone>>,
    /// Set by the device-lost callback: why the device was lost.
    pub lost: Arc<Mutex<Option<String>>>,
    pub adapter: String,
    /// wgpu errors raised outside any error scope (shown as messages instead of panicking).
    pub uncaptured: Arc<Mutex<Vec<String>>>,
}

/// What a failed upload was tried for (the scene's structure and the viewer's load count): the
/// upload is not retried every frame until one of them changes.
pub(crate) type FailedUpload = (vrt_gpu::SceneSnapshot, u64);

impl ViewerApp {
    /// After a device loss: drops every GPU resource made from the scene (the prepared scene,
    /// both targets) but keeps the CPU `Scene`, so it can still be saved, and stops rendering.
    /// eframe 0.37 owns the wgpu device and surface and cannot create them again, so the view
    /// stays dark until the viewer is restarted; the message says so.
    pub(crate) fn handle_device_loss(&mut self) {
        let Some(why) = self.gpu.as_ref().and_then(|g| g.lost.lock().ok().and_then(|mut l| l.take())) else { return };
        self.prepared = None;
        if let Some(g) = self.gpu.as_mut() {
            g.target = None;
            g.fast = None;
            g.busy.store(false, Ordering::Release);
        }
        self.device_lost = true;
        let msg = format!(
            "the GPU device was lost ({why}). The scene is kept in memory: Save scene still works, and reopening the saved file after restarting the viewer restores it (eframe cannot create its device again)"
        );
        self.gpu_error = Some(msg.clone());
        self.render_error(msg);
    }

    /// Uploads the scene now. Returns the time taken in ms.
    pub(crate) fn prepare_now(&mut self) -> Result<f64, String> {
        if self.device_lost {
            return Err("the GPU device was lost; restart the viewer".into());
        }
        let Some(gpu) = &self.gpu else { return Err("no GPU".into()) };
        let t0 = Instant::now();
        self.scene.settings.width = self.viewport_px[0].max(1);
        self.scene.settings.height = self.viewport_px[1].max(1);
        match gpu.renderer.prepare(&self.scene) {
            Ok(p) => {
                self.prepared = Some(p);
                self.prepare_failed = None;
                self.force_render = true;
                let ms = t0.elapsed().as_secs_f64() * 1e3;
                self.stats.last_prepare_ms = ms;
                self.stats.prepares += 1;
                if self.frame_log {
                    eprintln!("vrt-viewer: scene upload (prepare) {ms:.0} ms");
                }
                Ok(ms)
            }
            Err(e) => {
                self.prepare_failed = Some((vrt_gpu::SceneSnapshot::of(&self.scene), self.generation));
                Err(e.to_string())
            }
        }
    }

    /// Keeps the GPU copy of the scene in step with `self.scene` (re-upload, transfer functions).
    pub(crate) fn sync_gpu_scene(&mut self, pointer_down: bool) {
        self.handle_device_loss();
        if self.gpu.is_none() || self.device_lost {
            return;
        }
        if self.scene_is_empty() {
            // Nothing to upload (or show) until something is loaded.
            self.prepared = None;
            return;
        }
        let gpu = self.gpu.as_ref().expect("gpu");
        let needs_prepare = self.prepared.as_ref().is_none_or(|p| p.needs_prepare(&self.scene));
        if needs_prepare {
            let failed_before = self.prepare_failed.as_ref().is_some_and(|(s, g)| *g == self.generation && *s == vrt_gpu::SceneSnapshot::of(&self.scene));
            // Slow uploads wait for the end of a slider drag.
            if !failed_before && !(pointer_down && self.stats.last_prepare_ms > 60.0) {
                if let Err(e) = self.prepare_now() {
                    self.error(format!("cannot upload the scene: {e}"));
                }
            }
            return;
        }
        // Everything else (transfer functions, isosurface levels, display toggles, clipping,
        // lights) is rewritten in place, only for what changed.
        let Some(prepared) = self.prepared.as_mut() else { return };
        match gpu.renderer.update(prepared, &self.scene) {
            Ok(u) if u.is_empty() => {}
            Ok(_) => self.force_render = true,
            Err(e) => self.render_error(format!("cannot update the scene on the GPU: {e}")),
        }
    }

    /// Makes sure the full-resolution target matches the viewport size (in physical pixels).
    pub(crate) fn ensure_target(&mut self, w: u32, h: u32) {
        if self.device_lost {
            return;
        }
        let Some(gpu) = self.gpu.as_mut() else { return };
        if gpu.target.as_ref().is_some_and(|t| t.width == w && t.height == h) {
            return;
        }
        match gpu.make_target(w, h, gpu.texture) {
            Ok((t, id)) => {
                gpu.target = Some(t);
                gpu.texture = Some(id);
                self.force_render = true;
            }
            Err(e) => self.render_error(format!("cannot create a {w}x{h} render target: {e}")),
        }
    }

    fn render_error(&mut self, msg: String) {
        if self.script.is_some() && self.script_failure.is_none() {
            self.script_failure = Some(msg.clone());
        }
        if self.last_render_error.as_deref() != Some(msg.as_str()) {
            self.last_render_error = Some(msg.clone());
            self.error(msg);
        }
    }

    /// The fraction of the full resolution to render at while the camera moves: 1 when a full
    /// frame fits the budget, else 1/2 or 1/4 (whichever fits, by the measured full-frame time).
    fn moving_scale(&self) -> f32 {
        if !self.interactive_reduction {
            return 1.0;
        }
        match self.gpu.as_ref().and_then(|g| g.done.lock().ok().and_then(|d| d.full_ms)) {
            Some(ms) if ms <= MOVING_BUDGET_MS => 1.0,
            Some(ms) if ms * 0.25 <= MOVING_BUDGET_MS => 0.5,
            // Unknown yet (first frames) or slow: the smallest.
            _ => 0.25,
        }
    }

    /// Renders a frame when something changed, while progressive AO accumulates, or always in
    /// continuous mode. While the camera moves (and for `REST_MS` after), frames go to a
    /// reduced-resolution target that the view scales up; once it rests, the full-resolution
    /// target is rendered and accumulates. At most one frame is on the GPU at a time: while
    /// the last one runs, this frame skips rendering and egui keeps handling input.
    pub(crate) fn render_if_needed(&mut self) {
        let now = Instant::now();
        let camera = self.controller.camera;
        if self.last_seen_camera != Some(camera) {
            self.last_seen_camera = Some(camera);
            self.camera_moved_at = Some(now);
        }
        let moving = self.pointer_dragging_view || self.camera_moved_at.is_some_and(|t| now.duration_since(t).as_secs_f64() * 1e3 < REST_MS);
        let scale = if moving { self.moving_scale() } else { 1.0 };
        if self.device_lost {
            return;
        }
        let Some(gpu) = self.gpu.as_mut() else { return };
        // Runs the queue's completion callbacks (non-blocking).
        let _ = gpu.render_state.device.poll(wgpu::PollType::Poll);
        if gpu.busy.load(Ordering::Acquire) {
            self.gpu_busy_skips += 1;
            return;
        }
        let Some(prepared) = self.prepared.as_mut() else { return };
        let Some(full) = gpu.target.as_ref() else { return };
        let fast = scale < 1.0;
        if fast {
            let (w, h) = (((full.width as f32 * scale).round() as u32).max(1), ((full.height as f32 * scale).round() as u32).max(1));
            if !gpu.fast.as_ref().is_some_and(|(t, _)| t.width == w && t.height == h) {
                match gpu.make_target(w, h, gpu.fast.as_ref().map(|f| f.1)) {
                    Ok(f) => gpu.fast = Some(f),
                    Err(e) => {
                        let msg = format!("cannot create a {w}x{h} render target: {e}");
                        self.render_error(msg);
                        return;
                    }
                }
            }
        }
        let target = if fast { &mut gpu.fast.as_mut().expect("just made").0 } else { gpu.target.as_mut().expect("checked") };
        let s = &mut self.scene.settings;
        s.width = target.width;
        s.height = target.height;
        let ao_mode = if self.progressive { AoMode::Progressive { directions_per_frame: self.directions_per_frame.max(1) } } else { AoMode::Full };
        gpu.renderer.ao_mode = ao_mode;
        // Timestamps make `render` wait for the GPU: only at rest, never while the camera moves.
        gpu.renderer.timing = self.gpu_timing && gpu.renderer.has_timestamps() && !fast;
        // Settings other than the resolution (which differs between the two targets).
        let key = RenderSettings { width: 0, height: 0, ..*s };
        let mut changed = self.force_render || self.last_ao_mode != Some(ao_mode) || gpu.showing_fast != fast;
        if self.last_settings != Some(key) {
            changed = true;
        }
        // Each target remembers the camera it accumulated for.
        let target_camera = if fast { &mut self.fast_camera } else { &mut self.last_camera };
        changed |= *target_camera != Some(camera);
        if changed {
            target.reset_accumulation();
        }
        let accumulating = !fast && s.ao.enabled && self.progressive && target.accumulated < self.max_accumulation;
        if !(changed || accumulating || self.continuous || self.script_wants_frames) {
            return;
        }
        *target_camera = Some(camera);
        self.last_settings = Some(key);
        self.last_ao_mode = Some(ao_mode);
        self.force_render = false;
        let t0 = Instant::now();
        match gpu.renderer.render(prepared, target, &camera, s) {
            Ok(info) => {
                gpu.showing_fast = fast;
                gpu.watch_completion(t0, !fast);
                self.stats.rendered(t0.elapsed().as_secs_f64() * 1e3, info.gpu_ms);
                if !fast {
                    self.stats.full_frames += 1;
                }
                self.last_render_error = None;
            }
            Err(e) => self.render_error(format!("render failed: {e}")),
        }
        self.scene.camera = camera;
    }

    /// Whether another frame should be scheduled right away, or after how long.
    pub(crate) fn repaint_after(&self) -> Option<std::time::Duration> {
        let gpu = self.gpu.as_ref();
        let accumulating =
            self.scene.settings.ao.enabled && self.progressive && gpu.and_then(|g| g.target.as_ref()).is_some_and(|t| t.accumulated < self.max_accumulation);
        let busy = gpu.is_some_and(|g| g.busy.load(Ordering::Acquire));
        let refine = gpu.is_some_and(|g| g.showing_fast);
        if self.continuous || accumulating || self.loader.busy() || self.script.is_some() {
            return Some(std::time::Duration::ZERO);
        }
        if busy {
            // Poll for the end of the GPU frame without spinning (the UI still redraws meanwhile).
            return Some(std::time::Duration::from_millis(15));
        }
        if refine {
            // The full-resolution frame follows once the camera has rested for REST_MS.
            let since = self.camera_moved_at.map(|t| t.elapsed().as_secs_f64() * 1e3).unwrap_or(REST_MS);
            return Some(std::time::Duration::from_secs_f64(((REST_MS - since).max(0.0) + 1.0) / 1e3));
        }
        None
    }
}

/// While the camera moves, frames should take at most this long (ms).
pub const MOVING_BUDGET_MS: f64 = 50.0;
/// The camera counts as resting this long (ms) after its last change.
pub const REST_MS: f64 = 250.0;

/// Completion times reported by the queue's submitted-work-done callback.
#[derive(Default)]
pub struct FrameDone {
    /// Submit-to-done wall time of the last full-resolution frame (ms): the GPU time when the
    /// queue was idle before.
    pub full_ms: Option<f64>,
    /// Same for the last reduced-resolution frame.
    pub fast_ms: Option<f64>,
}

impl Gpu {
    pub fn new(render_state: egui_wgpu::RenderState, renderer: vrt_gpu::Renderer, adapter: String, uncaptured: Arc<Mutex<Vec<String>>>) -> Self {
        Self {
            render_state,
            renderer,
            target: None,
            texture: None,
            fast: None,
            showing_fast: false,
            busy: Arc::new(AtomicBool::new(false)),
            done: Arc::new(Mutex::new(FrameDone::default())),
            lost: Arc::new(Mutex::new(None)),
            adapter,
            uncaptured,
        }
        .watching_device_loss()
    }

    fn watching_device_loss(self) -> Self {
        let lost = self.lost.clone();
        self.render_state.device.set_device_lost_callback(move |reason, msg| {
            eprintln!("vrt-viewer: GPU device lost ({reason:?}): {msg}");
            if let Ok(mut l) = lost.lock() {
                *l = Some(format!("{reason:?}: {msg}"));
            }
        });
        self
    }

    /// A render target of `w x h` shown through egui texture `reuse` (or a new one).
    fn make_target(&self, w: u32, h: u32, reuse: Option<egui::TextureId>) -> Result<(RenderTarget, egui::TextureId), vrt_gpu::GpuError> {
        let t = self.renderer.create_target(w, h)?;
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

    /// Marks the GPU busy until the frame just submitted completes, and records how long it took.
    fn watch_completion(&self, submitted: Instant, full: bool) {
        self.busy.store(true, Ordering::Release);
        let (busy, done) = (self.busy.clone(), self.done.clone());
        self.render_state.queue.on_submitted_work_done(move || {
            let ms = submitted.elapsed().as_secs_f64() * 1e3;
            if let Ok(mut d) = done.lock() {
                if full {
                    d.full_ms = Some(ms);
                } else {
                    d.fast_ms = Some(ms);
                }
            }
            busy.store(false, Ordering::Release);
        });
    }

    /// The texture the view shows and its target.
    pub fn shown(&self) -> Option<(&RenderTarget, egui::TextureId)> {
        if self.showing_fast {
            self.fast.as_ref().map(|(t, id)| (t, *id))
        } else {
            self.target.as_ref().zip(self.texture)
        }
    }
}
