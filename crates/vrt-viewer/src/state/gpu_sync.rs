//! The GPU side of the state: the uploaded scene kept in step with the CPU scene, the render
//! targets, the render loop's decision to render, and recovery from a lost device (the device
//! and the way frames reach the view are in `present`).

use std::sync::atomic::Ordering;
use std::time::Instant;

use vrt_core::RenderSettings;
use vrt_gpu::AoMode;

pub use super::present::Gpu;
use super::ViewerApp;
use crate::refine;

/// What a failed upload was tried for (the scene's structure and the viewer's load count): the
/// upload is not retried every frame until one of them changes.
pub(crate) type FailedUpload = (vrt_gpu::SceneSnapshot, u64);

impl ViewerApp {
    /// After a device loss (issue 14): drops every GPU resource made from the scene (the
    /// prepared scene, both targets) but keeps the CPU `Scene`, then restarts the renderer on a
    /// new device of its own; the next frame uploads the scene again. If no device can be
    /// opened, nothing renders until "Restart renderer" (viewport) succeeds; the scene can still
    /// be saved.
    pub(crate) fn handle_device_loss(&mut self) {
        if self.device_lost {
            return;
        }
        let Some(why) = self.gpu.as_ref().and_then(|g| g.take_loss()) else { return };
        self.device_lost = true;
        // A device lost again right after a restart (a frame that hangs the GPU every time)
        // must not restart in a loop: then only the button restarts.
        let now = Instant::now();
        let recent = self.last_auto_restart.is_some_and(|t| now.duration_since(t).as_secs_f64() < AUTO_RESTART_MIN_S);
        if recent {
            let msg = format!("the GPU device was lost again ({why}) within {AUTO_RESTART_MIN_S} s of a restart. The scene is kept in memory (Save scene works); press \"Restart renderer\" to try again");
            self.gpu_error = Some(msg.clone());
            self.render_error(msg);
            return;
        }
        self.last_auto_restart = Some(now);
        self.error(format!("the GPU device was lost ({why}); restarting the renderer on a new device"));
        self.restart_renderer();
    }

    /// Replaces the renderer by one on a new device (after a loss, or the "Restart renderer"
    /// button) and schedules the upload of the scene it still holds.
    pub fn restart_renderer(&mut self) {
        let Some(g) = self.gpu.as_mut() else { return };
        self.prepared = None;
        self.stream.clear();
        self.prepare_failed = None;
        self.last_settings = None;
        self.last_camera = None;
        self.fast_camera = None;
        self.force_render = true;
        let t0 = Instant::now();
        match g.restart() {
            Ok(()) => {
                let adapter = g.adapter.clone();
                self.device_lost = false;
                self.gpu_error = None;
                self.last_render_error = None;
                self.device_restarts += 1;
                self.toast(format!("renderer restarted on {adapter} in {:.0} ms; uploading the scene again", t0.elapsed().as_secs_f64() * 1e3));
            }
            Err(e) => {
                let msg = format!("the renderer could not be restarted: {e}. The scene is kept in memory (Save scene works); try \"Restart renderer\"");
                self.gpu_error = Some(msg.clone());
                self.render_error(msg);
            }
        }
    }

    /// Uploads the scene now. Returns the time taken in ms.
    pub(crate) fn prepare_now(&mut self) -> Result<f64, String> {
        if self.frame_out() {
            return Err("a frame is out on the render thread".into());
        }
        if self.device_lost {
            return Err("the GPU device was lost; restart the viewer".into());
        }
        if self.gpu.is_none() {
            return Err("no GPU".into());
        }
        let t0 = Instant::now();
        self.scene.settings.width = self.viewport_px[0].max(1);
        self.scene.settings.height = self.viewport_px[1].max(1);
        // Uploaded with the head light, as every update sees the lights (`sync_gpu_scene`).
        let pushed = !self.head_light_pushed && self.head_light;
        self.push_head_light();
        let attached = !self.derived.is_attached() && self.attach_derived();
        let gpu = self.gpu.as_ref().expect("checked");
        let r = gpu.renderer.prepare_with(&self.scene, &self.storage);
        if attached {
            self.derived.detach(&mut self.scene);
        }
        if pushed {
            self.pop_head_light();
        }
        match r {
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

    /// Keeps the GPU copy of the scene in step with `self.scene`, with the head light (see
    /// [`head_light`]) added to the scene's lights for the upload while it is on.
    pub(crate) fn sync_gpu_scene(&mut self, pointer_down: bool) {
        // Cartoons and molecular surfaces in the scene for the upload or update (rebuilt only
        // when a molecule's representations changed), out again after it.
        let attached = !self.frame_out() && self.attach_derived();
        self.sync_gpu_scene_head_light(pointer_down);
        if attached {
            self.derived.detach(&mut self.scene);
        }
    }

    /// Attaches the derived molecule geometry to the scene (see `derived`), logging what a
    /// rebuild made and reporting a failed build once. Returns whether it attached.
    fn attach_derived(&mut self) -> bool {
        if self.scene.molecule_instances.is_empty() {
            return false;
        }
        match self.derived.attach(&mut self.scene) {
            Ok(true) => eprintln!("vrt-viewer: molecule geometry: {}", self.derived.stats().summary()),
            Ok(false) => {}
            Err(e) => self.error(format!("molecule geometry: {e}")),
        }
        true
    }

    fn sync_gpu_scene_head_light(&mut self, pointer_down: bool) {
        if !self.head_light {
            return self.sync_gpu_scene_lights(pointer_down);
        }
        // The head light turns with the camera once a drag ends (not during it: a light change
        // rebuilds the light volume of self-shadowed volumes).
        if !pointer_down || self.head_light_dir.is_none() {
            let b = self.controller.camera.basis(1.0);
            self.head_light_dir = Some(head_light(b.w, b.u, b.v));
        }
        self.push_head_light();
        self.sync_gpu_scene_lights(pointer_down);
        self.pop_head_light();
    }

    /// Adds the head light to the scene's lights (for an upload or update), once.
    fn push_head_light(&mut self) {
        if !self.head_light || self.head_light_pushed {
            return;
        }
        let b = self.controller.camera.basis(1.0);
        let dir = *self.head_light_dir.get_or_insert_with(|| head_light(b.w, b.u, b.v));
        self.scene.lights.push(vrt_core::Light::Directional { direction: dir, color: [1.0; 3], intensity: HEAD_LIGHT_INTENSITY });
        self.head_light_pushed = true;
    }

    fn pop_head_light(&mut self) {
        if self.head_light_pushed {
            self.scene.lights.pop();
            self.head_light_pushed = false;
        }
    }

    fn sync_gpu_scene_lights(&mut self, pointer_down: bool) {
        self.handle_device_loss();
        // While a frame is out, its uploaded scene is lent: changes wait in the CPU scene.
        if self.gpu.is_none() || self.device_lost || self.frame_out() {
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
            let failed_before = self.prepare_failed.as_ref().is_some_and(|(s, g)| *g == self.generation && s.matches(&self.scene));
            // Slow uploads wait for the end of a slider drag.
            let wait_for_drag = pointer_down && self.stats.last_prepare_ms > 60.0;
            if !(failed_before || wait_for_drag) {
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

    /// A frame is out on the render thread (its scene and target are lent).
    pub fn frame_out(&self) -> bool {
        self.gpu.as_ref().is_some_and(|g| g.in_flight.is_some())
    }

    /// Makes sure the full-resolution target matches the viewport size (in physical pixels).
    pub(crate) fn ensure_target(&mut self, w: u32, h: u32) {
        if self.device_lost || self.frame_out() {
            return;
        }
        let Some(gpu) = self.gpu.as_mut() else { return };
        if gpu.target.as_ref().is_some_and(|t| t.width == w && t.height == h) {
            return;
        }
        match gpu.make_target(w, h, gpu.texture, true) {
            Ok((t, id)) => {
                gpu.target = Some(t);
                gpu.texture = Some(id);
                self.force_render = true;
            }
            Err(e) => self.render_error(format!("cannot create a {w}x{h} render target: {e}")),
        }
    }

    fn render_error(&mut self, msg: String) {
        if let Some(h) = self.script.as_mut().filter(|h| h.runner.is_some() && h.failure.is_none()) {
            h.failure = Some(msg.clone());
        }
        if self.last_render_error.as_deref() != Some(msg.as_str()) {
            self.last_render_error = Some(msg.clone());
            self.error(msg);
        }
    }

    /// The resolution of the next frame (`crate::refine`): the moving step while the camera
    /// moves, else the next step up the ladder for this camera (1 once full resolution is done).
    fn next_scale(&self, moving: bool, camera: &vrt_core::Camera) -> f32 {
        // A recording takes only full-resolution pictures.
        if !self.interactive_reduction || self.recording.is_some() {
            return 1.0;
        }
        let m = self.gpu.as_ref().and_then(|g| g.done.lock().ok().map(|d| d.measured)).unwrap_or_default();
        if moving {
            return refine::moving_scale(&m);
        }
        let rendered = if self.last_camera.as_ref() == Some(camera) {
            Some(1.0)
        } else if self.fast_camera.as_ref() == Some(camera) {
            Some(self.fast_scale)
        } else {
            None
        };
        refine::rest_scale(rendered, &m).unwrap_or(1.0)
    }

    /// Renders a frame when something changed, while progressive AO accumulates, or always in
    /// continuous mode. While the camera moves (and for `REST_MS` after), frames go to a
    /// reduced-resolution target that the view scales up; once it rests, the picture climbs
    /// the resolution ladder (`crate::refine`) to the full-resolution target, which then
    /// accumulates. At most one frame is out at a time: while it runs (on the render thread of
    /// an own device, see `worker`), this frame skips rendering and egui keeps handling input;
    /// when it is back, the newest state is rendered.
    pub(crate) fn render_if_needed(&mut self) {
        let now = Instant::now();
        let camera = self.controller.camera;
        if self.last_seen_camera != Some(camera) {
            self.last_seen_camera = Some(camera);
            self.camera_moved_at = Some(now);
        }
        let moving = self.pointer_dragging_view || self.camera_moved_at.is_some_and(|t| now.duration_since(t).as_secs_f64() * 1e3 < REST_MS);
        let scale = self.next_scale(moving, &camera);
        if self.device_lost {
            return;
        }
        self.take_finished_frame();
        self.apply_pending_focus();
        self.sync_environment();
        self.step_streaming();
        if self.script.as_ref().is_some_and(|h| h.holds_frames || h.no_render) {
            return;
        }
        let Some(gpu) = self.gpu.as_mut() else { return };
        if gpu.busy.load(Ordering::Acquire) {
            self.gpu_busy_skips += 1;
            return;
        }
        if self.prepared.is_none() {
            return;
        }
        let Some(full) = gpu.target.as_ref() else { return };
        let fast = scale < 1.0;
        let mut resized = false;
        if fast {
            let (w, h) = (((full.width as f32 * scale).round() as u32).max(1), ((full.height as f32 * scale).round() as u32).max(1));
            if !gpu.fast.as_ref().is_some_and(|t| t.width == w && t.height == h) {
                let reuse = gpu.fast_texture;
                match gpu.make_target(w, h, reuse, false) {
                    Ok((t, id)) => {
                        gpu.fast = Some(t);
                        gpu.fast_texture = Some(id);
                        resized = true;
                    }
                    Err(e) => {
                        let msg = format!("cannot create a {w}x{h} render target: {e}");
                        self.render_error(msg);
                        return;
                    }
                }
            }
        }
        let showing_fast = gpu.showing_fast();
        let target = if fast { gpu.fast.as_mut().expect("just made") } else { gpu.target.as_mut().expect("checked") };
        let s = &mut self.scene.settings;
        s.width = target.width;
        s.height = target.height;
        let ao_mode = if self.progressive { AoMode::Progressive { directions_per_frame: self.directions_per_frame.max(1) } } else { AoMode::Full };
        // Timestamps make `render` wait for the GPU: only at rest and only on a shared device
        // (the old behaviour); on an own device the frame time is the submit-to-display wall
        // time (`FrameDone`).
        let timing = self.gpu_timing && gpu.has_timestamps && !fast && gpu.own.is_none();
        // Settings other than the resolution (which differs between the two targets).
        let key = RenderSettings { width: 0, height: 0, ..*s };
        let mut changed = self.force_render || self.last_ao_mode != Some(ao_mode) || showing_fast != fast || resized;
        if self.last_settings != Some(key) {
            changed = true;
        }
        // Each target remembers the camera it accumulated for.
        let target_camera = if fast { &mut self.fast_camera } else { &mut self.last_camera };
        changed |= *target_camera != Some(camera);
        if changed {
            target.reset_accumulation();
        }
        // A loaded file waiting to be merged stops accumulation (the merge needs the scene home).
        let accumulating = !fast && s.ao.enabled && self.progressive && target.accumulated < self.max_accumulation && !self.loader.has_loaded_waiting();
        // The path integrator accumulates samples until its spp are in (restarted on any change).
        let accumulating =
            accumulating || (s.integrator == vrt_core::Integrator::Path && target.path_samples() < s.path.spp && !self.loader.has_loaded_waiting());
        if !(changed || accumulating || self.continuous || self.script.as_ref().is_some_and(|h| h.wants_frames)) {
            return;
        }
        let settings = *s;
        *target_camera = Some(camera);
        self.last_settings = Some(key);
        self.last_ao_mode = Some(ao_mode);
        self.force_render = false;
        if let Some(r) = gpu.renderer_mut() {
            r.ao_mode = ao_mode;
            r.timing = timing;
        }
        if fast {
            self.fast_scale = scale;
        }
        let t0 = Instant::now();
        if gpu.threaded() {
            let job = super::worker::Job {
                renderer: gpu.renderer.clone(),
                prepared: self.prepared.take().expect("checked"),
                target: if fast { gpu.fast.take() } else { gpu.target.take() }.expect("checked"),
                camera,
                settings,
                full: !fast,
                scale,
                submitted: t0,
                extra_ms: self.script.as_ref().map_or(0, |h| h.slow_render_ms),
                save: None,
            };
            if let Err(e) = gpu.send(job) {
                self.render_error(e);
            }
            return;
        }
        let prepared = self.prepared.as_ref().expect("checked");
        let target = if fast { gpu.fast.as_mut() } else { gpu.target.as_mut() }.expect("checked");
        match gpu.renderer.render(prepared, target, &camera, &settings) {
            Ok(info) => {
                let submit_ms = t0.elapsed().as_secs_f64() * 1e3;
                gpu.frame_submitted(t0, !fast, scale);
                self.stats.rendered(submit_ms, info.gpu_ms, !fast);
                self.last_render_error = None;
            }
            Err(e) => self.render_error(format!("render failed: {e}")),
        }
    }

    /// Own device: takes a finished frame back from the render thread (its uploaded scene comes
    /// home; an error is reported).
    pub(crate) fn take_finished_frame(&mut self) {
        let Some(gpu) = self.gpu.as_mut() else { return };
        let Some((prepared, outcome)) = gpu.poll() else { return };
        self.prepared = Some(prepared);
        match outcome {
            super::present::Outcome::Shown { full, gpu_ms, pixels } => {
                let ms = gpu.done.lock().ok().and_then(|d| if full { d.measured.full_ms } else { d.measured.reduced.map(|r| r.0) }).unwrap_or(0.0);
                self.stats.rendered(ms, gpu_ms, full);
                self.last_render_error = None;
                if let (true, Some((w, h, px))) = (full, pixels) {
                    self.record_frame(w, h, &px);
                }
            }
            super::present::Outcome::Saved(Ok(msg)) => self.toast(msg),
            super::present::Outcome::Saved(Err(e)) => self.error(format!("Save PNG: {e}")),
            super::present::Outcome::Failed(e) => self.render_error(e),
        }
    }

    /// Own device: renders one frame of `size` on the render thread into a target of its own and
    /// writes it to `path` (Save PNG at a chosen size); the view keeps its picture. Waits (returns
    /// false) while another frame is out or the scene is not uploaded yet.
    pub(crate) fn start_save(&mut self, path: &std::path::Path, size: [u32; 2]) -> Result<bool, String> {
        let Some(gpu) = self.gpu.as_mut() else { return Err("no GPU".into()) };
        if !gpu.threaded() {
            return Err("Save PNG at a chosen size needs --render-device own (the default)".into());
        }
        if gpu.busy.load(Ordering::Acquire) || self.prepared.is_none() {
            return Ok(false);
        }
        let target = gpu.renderer.create_target(size[0].max(1), size[1].max(1)).map_err(|e| format!("cannot create a {}x{} target: {e}", size[0], size[1]))?;
        let mut settings = self.scene.settings;
        settings.width = target.width;
        settings.height = target.height;
        let job = super::worker::Job {
            renderer: gpu.renderer.clone(),
            prepared: self.prepared.take().expect("checked"),
            target,
            camera: self.controller.camera,
            settings,
            full: false,
            scale: 1.0,
            submitted: Instant::now(),
            extra_ms: 0,
            save: Some(path.to_path_buf()),
        };
        gpu.send(job)?;
        Ok(true)
    }

    /// Whether another frame should be scheduled right away, or after how long.
    pub(crate) fn repaint_after(&self) -> Option<std::time::Duration> {
        let gpu = self.gpu.as_ref();
        let accumulating =
            self.scene.settings.ao.enabled && self.progressive && gpu.and_then(|g| g.target.as_ref()).is_some_and(|t| t.accumulated < self.max_accumulation);
        let busy = gpu.is_some_and(|g| g.busy.load(Ordering::Acquire));
        let refine = gpu.is_some_and(|g| g.showing_fast());
        if busy && self.script.as_ref().is_none_or(|h| h.input_queue.is_empty()) {
            // While a frame is out the UI still redraws 20 times a second (the status bar's
            // elapsed time, and input that needs no frame), and at once when the frame lands (the
            // render thread asks for it). On lavapipe each redraw of the window competes with the
            // compute frame for the rasteriser threads, which is why it is not more often.
            return Some(std::time::Duration::from_millis(BUSY_POLL_MS));
        }
        if self.stream.indicator().is_some_and(|i| i.loading()) && !busy {
            // Bricks are loading: look for finished ones a few times a frame-time.
            return Some(std::time::Duration::from_millis(STREAM_POLL_MS));
        }
        if self.continuous || accumulating || self.loader.busy() || self.scripted() {
            return Some(std::time::Duration::ZERO);
        }
        if refine {
            // The full-resolution frame follows once the camera has rested for REST_MS.
            let since = self.camera_moved_at.map(|t| t.elapsed().as_secs_f64() * 1e3).unwrap_or(REST_MS);
            return Some(std::time::Duration::from_secs_f64(((REST_MS - since).max(0.0) + 1.0) / 1e3));
        }
        None
    }
}

/// A device lost again within this many seconds of an automatic restart is not restarted
/// automatically.
const AUTO_RESTART_MIN_S: f64 = 10.0;

/// While streamed bricks are missing, the UI looks for loaded ones this often (ms).
const STREAM_POLL_MS: u64 = 20;

/// While a frame is out, the UI redraws this often (ms): 20 times a second.
const BUSY_POLL_MS: u64 = 50;

/// The head light's intensity (the scene's own key light keeps its own).
pub const HEAD_LIGHT_INTENSITY: f32 = 0.6;

/// The head light's direction (from the light into the scene) for a camera looking along `w`
/// with right `u` and up `v`: from just above and left of the eye, so that every surface the
/// camera sees is lit from the front and none shows black (issue 29: betaGal opened half black
/// under the single key light), while the slight offset keeps some modelling.
pub fn head_light(w: glam::Vec3, u: glam::Vec3, v: glam::Vec3) -> glam::Vec3 {
    (w.normalize_or_zero() + 0.25 * u.normalize_or_zero() - 0.35 * v.normalize_or_zero()).normalize_or(w)
}

/// The camera counts as resting this long (ms) after its last change.
pub const REST_MS: f64 = 250.0;

impl ViewerApp {
    /// Streamed volumes: with the uploaded scene home, makes the streamers for this upload and
    /// steps them (feedback of the frames shown since, loads finished by the loader threads,
    /// uploads; never waiting for a load). New bricks restart the picture (render again).
    fn step_streaming(&mut self) {
        if self.frame_out() || self.device_lost {
            return;
        }
        let (Some(gpu), Some(prepared)) = (self.gpu.as_ref(), self.prepared.as_ref()) else {
            self.stream.clear();
            return;
        };
        let r = self.stream.ensure(&gpu.renderer, prepared, &self.scene, self.stats.prepares).and_then(|active| {
            if !active {
                return Ok(false);
            }
            let size = (self.viewport_px[0].max(1), self.viewport_px[1].max(1));
            self.stream.step(&gpu.renderer, prepared, &self.scene, &self.controller.camera, size, self.stats.frames)
        });
        for w in std::mem::take(&mut self.stream.warnings) {
            self.info(format!("warning: {w}"));
        }
        match r {
            Ok(true) => self.force_render = true,
            Ok(false) => {}
            Err(e) => {
                // Reported once (render_error keeps repeats out); the coarse levels stay shown.
                self.render_error(format!("streaming bricks: {e}"));
            }
        }
    }
}
