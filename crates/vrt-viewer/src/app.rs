//! The viewer application: scene state, GPU state on eframe's wgpu device, the render loop
//! (render into a vrt `RenderTarget`, show its texture in the central panel), input, background
//! loading and the scripted test mode.

use std::collections::VecDeque;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicI32, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use eframe::egui_wgpu;
use egui::{Color32, Sense};
use glam::{Mat4, Vec3};
use vrt_core::{Camera, Light, Material, RenderSettings, Scene};
use vrt_gpu::{AoMode, PreparedScene, RenderTarget};

use crate::camera_controller::CameraController;
use crate::loader::{Histogram, Item, Loader, Msg, Source};
use crate::panels;
use crate::script::{Button, Step};

/// Options from the command line.
pub struct Options {
    pub inputs: Vec<PathBuf>,
    pub script: Vec<Step>,
    pub hide_panels: bool,
    pub gpu_timing: bool,
    /// Exit status of the process, set by the script (0 ok, 1 a step failed, 2 no GPU).
    pub exit_code: Arc<AtomicI32>,
}

/// A message shown in the Messages window.
pub struct Message {
    pub error: bool,
    pub text: String,
}

/// Everything that lives on eframe's wgpu device.
pub struct Gpu {
    pub render_state: egui_wgpu::RenderState,
    pub renderer: vrt_gpu::Renderer,
    pub target: Option<RenderTarget>,
    pub texture: Option<egui::TextureId>,
    pub adapter: String,
    /// wgpu errors raised outside any error scope (shown as messages instead of panicking).
    pub uncaptured: Arc<Mutex<Vec<String>>>,
}

/// What the uploaded `PreparedScene` was built from; a difference triggers `prepare`.
#[derive(Clone, PartialEq)]
struct SceneSignature {
    generation: u64,
    volumes: Vec<(usize, bool, Mat4)>,
    meshes: Vec<(usize, bool, Mat4, Option<Material>)>,
    lights: Vec<Light>,
}

impl SceneSignature {
    fn of(scene: &Scene, generation: u64) -> Self {
        Self {
            generation,
            volumes: scene.volume_instances.iter().map(|v| (v.volume, v.visible, v.transform)).collect(),
            meshes: scene.mesh_instances.iter().map(|m| (m.mesh, m.visible, m.transform, m.material_override)).collect(),
            lights: scene.lights.clone(),
        }
    }
}

/// Render-rate statistics.
#[derive(Default)]
pub struct FrameStats {
    last_render: Option<Instant>,
    /// egui frame number of the last render.
    last_render_frame: Option<u64>,
    /// egui frame number now (set at the start of each frame).
    pub frame_nr: u64,
    /// Exponential moving average of the interval between renders in consecutive egui frames (ms).
    pub interval_ms: Option<f64>,
    /// Wall-clock time of the last `render` call (includes waiting for timestamps when timing is on).
    pub submit_ms: f64,
    pub gpu_ms: Option<f64>,
    pub frames: u64,
    pub last_prepare_ms: f64,
}

impl FrameStats {
    fn rendered(&mut self, submit_ms: f64, gpu_ms: Option<f64>) {
        let now = Instant::now();
        let consecutive = self.last_render_frame.is_some_and(|f| f + 1 == self.frame_nr);
        if let (true, Some(t)) = (consecutive, self.last_render) {
            let dt = now.duration_since(t).as_secs_f64() * 1e3;
            self.interval_ms = Some(match self.interval_ms {
                Some(m) => m * 0.8 + dt * 0.2,
                None => dt,
            });
        } else {
            self.interval_ms = None;
        }
        self.last_render = Some(now);
        self.last_render_frame = Some(self.frame_nr);
        self.submit_ms = submit_ms;
        if gpu_ms.is_some() {
            self.gpu_ms = gpu_ms;
        }
        self.frames += 1;
    }

    /// Frames per second while frames are rendered back to back; `None` when idle.
    pub fn fps(&self) -> Option<f64> {
        let recent = self.last_render_frame.is_some_and(|f| f + 1 >= self.frame_nr);
        self.interval_ms.filter(|_| recent).map(|ms| 1e3 / ms.max(1e-6))
    }
}

/// Where a whole-window screenshot callback leaves its result.
type ShotSlot = Arc<Mutex<Option<Result<(), String>>>>;

/// The scripted test mode's progress.
struct ScriptRunner {
    steps: VecDeque<Step>,
    /// Frame counter when the current `Frames` step began.
    frames_at_start: Option<u64>,
    /// Errors counted at the last `expect-error`.
    errors_seen: usize,
    exit_when_done: bool,
    started: Instant,
    /// Result of a pending whole-window screenshot.
    window_shot: Option<ShotSlot>,
    /// The current input step has queued its events.
    input_started: bool,
}

pub struct ViewerApp {
    pub gpu: Option<Gpu>,
    pub gpu_error: Option<String>,
    pub scene: Scene,
    /// Histogram per `scene.volumes` entry.
    pub histograms: Vec<Histogram>,
    /// Bumped whenever `scene.volumes` or `scene.meshes` change.
    pub generation: u64,
    prepared: Option<PreparedScene>,
    prepared_sig: Option<SceneSignature>,
    prepare_failed_sig: Option<SceneSignature>,
    pub controller: CameraController,
    pub loader: Loader,
    pub messages: Vec<Message>,
    pub error_count: usize,
    pub show_messages: bool,
    seen_gpu_errors: std::collections::HashSet<String>,
    pub repeated_gpu_errors: u64,
    // Render bookkeeping.
    last_camera: Option<Camera>,
    last_settings: Option<RenderSettings>,
    last_ao_mode: Option<AoMode>,
    force_render: bool,
    last_render_error: Option<String>,
    pub stats: FrameStats,
    // UI state.
    pub open_path: String,
    pub screenshot_path: String,
    pub scene_path: String,
    pub show_panels: bool,
    pub continuous: bool,
    pub progressive: bool,
    pub directions_per_frame: u32,
    pub max_accumulation: u32,
    pub gpu_timing: bool,
    /// Render resolution relative to the view's pixels (1 = native).
    pub render_scale: f32,
    pub viewport_px: [u32; 2],
    script: Option<ScriptRunner>,
    /// The script waits for rendered frames: render every frame.
    script_wants_frames: bool,
    /// Synthetic input events of the script, one batch per frame (fed by `raw_input_hook`).
    input_queue: VecDeque<Vec<egui::Event>>,
    /// Files the script drops on the window (fed by `raw_input_hook`).
    pending_drops: Vec<PathBuf>,
    /// A render or GPU error while a script runs: the script fails.
    script_failure: Option<String>,
    exit_code: Arc<AtomicI32>,
}

impl ViewerApp {
    pub fn new(cc: &eframe::CreationContext<'_>, opts: Options) -> Self {
        let mut gpu_error = None;
        let gpu = match &cc.wgpu_render_state {
            // A shader the driver's compiler rejects must not take the window down with it.
            Some(rs) => match std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| vrt_gpu::Renderer::new(&rs.device, &rs.queue)))
                .unwrap_or_else(|p| Err(vrt_gpu::GpuError::Other(format!("panic while building the pipelines: {}", crate::loader::panic_text(&p)))))
            {
                Ok(renderer) => {
                    let info = rs.adapter.get_info();
                    let adapter = vrt_gpu::describe_adapter(&info);
                    eprintln!("vrt-viewer: adapter {adapter}; timestamps {}", if renderer.has_timestamps() { "available" } else { "unavailable" });
                    let uncaptured = Arc::new(Mutex::new(Vec::new()));
                    let sink = uncaptured.clone();
                    rs.device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
                        eprintln!("vrt-viewer: wgpu error: {e}");
                        if let Ok(mut v) = sink.lock() {
                            v.push(e.to_string());
                        }
                    }));
                    Some(Gpu { render_state: rs.clone(), renderer, target: None, texture: None, adapter, uncaptured })
                }
                Err(e) => {
                    gpu_error = Some(format!("cannot build the vrt renderer on this device: {e}"));
                    None
                }
            },
            None => {
                gpu_error = Some("eframe did not provide a wgpu render state (the viewer needs the wgpu backend)".into());
                None
            }
        };
        if let Some(e) = &gpu_error {
            eprintln!("vrt-viewer: {e}");
        }
        let mut loader = Loader::new(Some(cc.egui_ctx.clone()));
        let sources: Vec<Source> = if opts.inputs.is_empty() { vec![Source::DefaultScene] } else { opts.inputs.iter().cloned().map(Source::File).collect() };
        loader.spawn(sources);
        let scripted = !opts.script.is_empty();
        let exit_when_done = opts.script.last() == Some(&Step::Exit);
        let scene = Scene::default();
        let controller = CameraController::new(scene.camera);
        let mut app = Self {
            gpu,
            gpu_error,
            scene,
            histograms: Vec::new(),
            generation: 0,
            prepared: None,
            prepared_sig: None,
            prepare_failed_sig: None,
            controller,
            loader,
            messages: Vec::new(),
            error_count: 0,
            show_messages: false,
            seen_gpu_errors: Default::default(),
            repeated_gpu_errors: 0,
            last_camera: None,
            last_settings: None,
            last_ao_mode: None,
            force_render: true,
            last_render_error: None,
            stats: FrameStats::default(),
            open_path: String::new(),
            screenshot_path: "vrt-screenshot.png".into(),
            scene_path: "vrt-scene.toml".into(),
            show_panels: !opts.hide_panels,
            continuous: false,
            progressive: true,
            directions_per_frame: 2,
            max_accumulation: 256,
            gpu_timing: opts.gpu_timing,
            render_scale: 1.0,
            viewport_px: [0, 0],
            script: scripted.then(|| ScriptRunner { steps: opts.script.into(), frames_at_start: None, errors_seen: 0, exit_when_done, started: Instant::now(), window_shot: None, input_started: false }),
            script_failure: None,
            script_wants_frames: false,
            input_queue: VecDeque::new(),
            pending_drops: Vec::new(),
            exit_code: opts.exit_code,
        };
        if app.gpu.is_none() {
            let e = app.gpu_error.clone().unwrap_or_default();
            app.error(e);
            if app.script.is_some() {
                app.exit_code.store(2, Ordering::SeqCst);
            }
        }
        app
    }

    // ----------------------------------------------------------------------------------------
    // Messages

    pub fn error(&mut self, text: impl Into<String>) {
        let text = text.into();
        eprintln!("vrt-viewer: error: {text}");
        self.messages.push(Message { error: true, text });
        self.error_count += 1;
        self.show_messages = true;
    }

    pub fn info(&mut self, text: impl Into<String>) {
        let text = text.into();
        eprintln!("vrt-viewer: {text}");
        self.messages.push(Message { error: false, text });
        if self.messages.len() > 200 {
            self.messages.drain(..100);
        }
    }

    // ----------------------------------------------------------------------------------------
    // Scene changes

    /// Starts loading files in the background.
    pub fn open_paths(&mut self, paths: Vec<PathBuf>) {
        if paths.is_empty() {
            return;
        }
        self.loader.spawn(paths.into_iter().map(Source::File).collect());
    }

    fn scene_is_empty(&self) -> bool {
        self.scene.volume_instances.is_empty() && self.scene.mesh_instances.is_empty()
    }

    /// Merges a loaded item. Whole scenes replace the current one; volumes and meshes are added.
    /// If the result cannot be uploaded, the previous scene is kept.
    fn merge(&mut self, label: String, item: Item, ms: f64) {
        /// How to take a merge back if the GPU upload fails (no copy of the scene's voxels).
        enum Undo {
            Replace(Box<Scene>, Vec<Histogram>),
            PopVolume,
            PopMesh,
        }
        let fit = self.scene_is_empty() && !matches!(item, Item::Scene(..));
        let old_controller = self.controller.clone();
        let old_lights = self.scene.lights.clone();
        let undo = match item {
            Item::Scene(s, h) => {
                let old = std::mem::replace(&mut self.scene, *s);
                let old_h = std::mem::replace(&mut self.histograms, h);
                self.controller = CameraController::new(self.scene.camera);
                if let Some((lo, hi)) = self.scene.bounds() {
                    self.controller.set_scale_from_distance((hi - lo).length() * 0.5);
                }
                Undo::Replace(Box::new(old), old_h)
            }
            Item::Volume(v, tf, h) => {
                self.scene.add_volume(*v, Mat4::IDENTITY, tf);
                self.histograms.push(h);
                Undo::PopVolume
            }
            Item::Mesh(m) => {
                self.scene.add_mesh(*m, Mat4::IDENTITY);
                Undo::PopMesh
            }
        };
        if self.scene.lights.is_empty() {
            self.scene.lights.push(Light::Directional { direction: Vec3::new(-0.4, -0.8, -0.5).normalize(), color: [1.0; 3], intensity: 1.0 });
        }
        if fit {
            // Files added to an empty scene: look at them.
            self.controller.fit(self.scene.bounds());
            self.controller.home = self.controller.camera;
        }
        self.generation += 1;
        match self.prepare_now() {
            Ok(prep_ms) => self.info(format!("loaded {label} in {ms:.0} ms (GPU upload {prep_ms:.0} ms)")),
            Err(e) => {
                // Keep everything that was loaded before.
                match undo {
                    Undo::Replace(old, old_h) => {
                        self.scene = *old;
                        self.histograms = old_h;
                    }
                    Undo::PopVolume => {
                        self.scene.volume_instances.pop();
                        self.scene.volumes.pop();
                        self.histograms.pop();
                    }
                    Undo::PopMesh => {
                        self.scene.mesh_instances.pop();
                        self.scene.meshes.pop();
                    }
                }
                self.scene.lights = old_lights;
                self.controller = old_controller;
                self.generation += 1;
                self.error(format!("{label}: {e}"));
                if !self.scene_is_empty() {
                    if let Err(e) = self.prepare_now() {
                        self.error(format!("cannot upload the previous scene again: {e}"));
                    }
                }
            }
        }
    }

    /// Uploads the scene now. Returns the time taken in ms.
    fn prepare_now(&mut self) -> Result<f64, String> {
        let Some(gpu) = &self.gpu else { return Err("no GPU".into()) };
        let sig = SceneSignature::of(&self.scene, self.generation);
        let t0 = Instant::now();
        self.scene.settings.width = self.viewport_px[0].max(1);
        self.scene.settings.height = self.viewport_px[1].max(1);
        match gpu.renderer.prepare(&self.scene) {
            Ok(mut p) => {
                gpu.renderer.apply_settings(&mut p, &self.scene.settings);
                self.prepared = Some(p);
                self.prepared_sig = Some(sig);
                self.prepare_failed_sig = None;
                self.force_render = true;
                let ms = t0.elapsed().as_secs_f64() * 1e3;
                self.stats.last_prepare_ms = ms;
                Ok(ms)
            }
            Err(e) => {
                self.prepare_failed_sig = Some(sig);
                Err(e.to_string())
            }
        }
    }

    /// Removes a volume instance (and its volume when no other instance uses it).
    pub fn remove_volume_instance(&mut self, i: usize) {
        if i >= self.scene.volume_instances.len() {
            return;
        }
        let v = self.scene.volume_instances.remove(i).volume;
        if !self.scene.volume_instances.iter().any(|vi| vi.volume == v) {
            self.scene.volumes.remove(v);
            if v < self.histograms.len() {
                self.histograms.remove(v);
            }
            for vi in &mut self.scene.volume_instances {
                if vi.volume > v {
                    vi.volume -= 1;
                }
            }
        }
        self.generation += 1;
    }

    /// Removes a mesh instance (and its mesh when no other instance uses it).
    pub fn remove_mesh_instance(&mut self, i: usize) {
        if i >= self.scene.mesh_instances.len() {
            return;
        }
        let m = self.scene.mesh_instances.remove(i).mesh;
        if !self.scene.mesh_instances.iter().any(|mi| mi.mesh == m) {
            self.scene.meshes.remove(m);
            for mi in &mut self.scene.mesh_instances {
                if mi.mesh > m {
                    mi.mesh -= 1;
                }
            }
        }
        self.generation += 1;
    }

    pub fn fit_view(&mut self) {
        self.controller.fit(self.scene.bounds());
    }

    pub fn reset_view(&mut self) {
        self.controller.reset();
    }

    // ----------------------------------------------------------------------------------------
    // Saving

    pub fn save_screenshot(&mut self, path: &Path) -> Result<(), String> {
        let gpu = self.gpu.as_ref().ok_or("no GPU")?;
        let t = gpu.target.as_ref().ok_or("nothing rendered yet")?;
        let rs = &gpu.render_state;
        let rgba = t.read_rgba8(&rs.device, &rs.queue).map_err(|e| e.to_string())?;
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        }
        image::save_buffer_with_format(path, &rgba, t.width, t.height, image::ExtendedColorType::Rgba8, image::ImageFormat::Png)
            .map_err(|e| format!("{}: {e}", path.display()))?;
        self.info(format!("saved screenshot {} ({}x{}, {} accumulated frames)", path.display(), t.width, t.height, t.accumulated));
        Ok(())
    }

    pub fn save_scene(&mut self, path: &Path) -> Result<(), String> {
        self.scene.camera = self.controller.camera;
        vrt_core::scene_file::save_scene(&self.scene, path).map_err(|e| e.to_string())?;
        self.info(format!("saved scene {}", path.display()));
        Ok(())
    }

    // ----------------------------------------------------------------------------------------
    // Per frame

    fn poll_background(&mut self, ctx: &egui::Context) {
        for m in self.loader.poll() {
            match m {
                Msg::Started(_) => {}
                Msg::Loaded { label, item, ms } => self.merge(label, item, ms),
                Msg::Failed { label, error } => {
                    let text = if error.contains(&label) { error } else { format!("{label}: {error}") };
                    self.error(text);
                }
            }
        }
        let wgpu_errors: Vec<String> = self.gpu.as_ref().and_then(|g| g.uncaptured.lock().ok().map(|mut v| std::mem::take(&mut *v))).unwrap_or_default();
        for e in wgpu_errors {
            // The same validation error tends to come back every frame: report it once.
            if self.script.is_some() && self.script_failure.is_none() {
                self.script_failure = Some(format!("GPU error: {e}"));
            }
            if self.seen_gpu_errors.insert(e.clone()) {
                self.error(format!("GPU: {e}"));
            } else {
                self.repeated_gpu_errors += 1;
            }
        }
        // Drag and drop.
        let dropped: Vec<PathBuf> = ctx.input(|i| i.raw.dropped_files.iter().map(|f| f.path().to_path_buf()).collect());
        if !dropped.is_empty() {
            self.open_paths(dropped);
        }
    }

    /// Keeps the GPU copy of the scene in step with `self.scene` (re-upload, transfer functions).
    fn sync_gpu_scene(&mut self, pointer_down: bool) {
        if self.gpu.is_none() {
            return;
        }
        let sig = SceneSignature::of(&self.scene, self.generation);
        if self.scene_is_empty() {
            // Nothing to upload (or show) until something is loaded.
            self.prepared = None;
            self.prepared_sig = Some(sig);
            return;
        }
        // Only the lights changed: rewrite the light buffer instead of uploading the scene again
        // (a full upload of a large volume would stall every step of a light drag).
        if let (Some(old), Some(prepared), Some(gpu)) = (self.prepared_sig.as_mut(), self.prepared.as_mut(), self.gpu.as_ref()) {
            if old.lights != sig.lights && (SceneSignature { lights: sig.lights.clone(), ..old.clone() }) == sig && gpu.renderer.set_lights(prepared, &self.scene.lights).is_ok() {
                old.lights = sig.lights.clone();
                self.force_render = true;
            }
        }
        if self.prepared_sig.as_ref() != Some(&sig) && self.prepare_failed_sig.as_ref() != Some(&sig) {
            // Slow uploads wait for the end of a slider drag.
            if !(pointer_down && self.stats.last_prepare_ms > 60.0) {
                if let Err(e) = self.prepare_now() {
                    self.error(format!("cannot upload the scene: {e}"));
                }
            }
        }
        // Transfer functions: rewrite only the changed instances' LUTs.
        let Some(prepared) = self.prepared.as_mut() else { return };
        let gpu = self.gpu.as_ref().expect("gpu");
        let mut reprepare = false;
        let mut errors = Vec::new();
        for (i, vi) in self.scene.volume_instances.iter().enumerate() {
            if prepared.transfers.get(i) == Some(&vi.transfer) {
                continue;
            }
            if i >= prepared.transfers.len() {
                reprepare = true;
                break;
            }
            if !vi.visible {
                prepared.transfers[i] = vi.transfer.clone();
                continue;
            }
            // `Renderer::set_transfer` finds the volume by its dimensions; with two visible
            // volumes of the same dimensions that is ambiguous, so upload everything instead.
            let dims = self.scene.volumes[vi.volume].dims;
            let same_dims = self
                .scene
                .volumes
                .iter()
                .enumerate()
                .filter(|(k, v)| v.dims == dims && self.scene.volume_instances.iter().any(|o| o.visible && o.volume == *k))
                .count();
            if same_dims > 1 {
                reprepare = true;
                continue;
            }
            match gpu.renderer.set_transfer(prepared, i, &vi.transfer) {
                Ok(()) => self.force_render = true,
                Err(e) => {
                    prepared.transfers[i] = vi.transfer.clone();
                    errors.push(format!("transfer function of volume instance {i}: {e}"));
                }
            }
        }
        for e in errors {
            self.error(e);
        }
        if reprepare {
            if let Err(e) = self.prepare_now() {
                self.error(format!("cannot upload the scene: {e}"));
            }
        }
    }

    /// Makes sure the target matches the viewport size (in physical pixels).
    fn ensure_target(&mut self, w: u32, h: u32) {
        let Some(gpu) = self.gpu.as_mut() else { return };
        if gpu.target.as_ref().is_some_and(|t| t.width == w && t.height == h) {
            return;
        }
        match gpu.renderer.create_target(w, h) {
            Ok(t) => {
                let rs = &gpu.render_state;
                let mut r = rs.renderer.write();
                match gpu.texture {
                    Some(id) => r.update_egui_texture_from_wgpu_texture(&rs.device, &t.image_view, wgpu::FilterMode::Linear, id),
                    None => gpu.texture = Some(r.register_native_texture(&rs.device, &t.image_view, wgpu::FilterMode::Linear)),
                }
                gpu.target = Some(t);
                self.force_render = true;
            }
            Err(e) => {
                let msg = format!("cannot create a {w}x{h} render target: {e}");
                if self.last_render_error.as_deref() != Some(msg.as_str()) {
                    self.last_render_error = Some(msg.clone());
                    self.error(msg);
                }
            }
        }
    }

    /// Renders a frame when something changed, while progressive AO accumulates, or always in
    /// continuous mode.
    fn render_if_needed(&mut self) {
        let Some(gpu) = self.gpu.as_mut() else { return };
        let (Some(prepared), Some(target)) = (self.prepared.as_mut(), gpu.target.as_mut()) else { return };
        let s = &mut self.scene.settings;
        s.width = target.width;
        s.height = target.height;
        let ao_mode = if self.progressive { AoMode::Progressive { directions_per_frame: self.directions_per_frame.max(1) } } else { AoMode::Full };
        gpu.renderer.ao_mode = ao_mode;
        gpu.renderer.timing = self.gpu_timing && gpu.renderer.has_timestamps();
        let camera = self.controller.camera;
        let mut changed = self.force_render || self.last_camera != Some(camera) || self.last_ao_mode != Some(ao_mode);
        if self.last_settings != Some(*s) {
            if self.last_settings.is_none_or(|l| l.step_size != s.step_size) {
                gpu.renderer.apply_settings(prepared, s);
            }
            changed = true;
        }
        if changed {
            target.reset_accumulation();
        }
        let accumulating = s.ao.enabled && self.progressive && target.accumulated < self.max_accumulation;
        if !(changed || accumulating || self.continuous || self.script_wants_frames) {
            return;
        }
        self.last_camera = Some(camera);
        self.last_settings = Some(*s);
        self.last_ao_mode = Some(ao_mode);
        self.force_render = false;
        let t0 = Instant::now();
        match gpu.renderer.render(prepared, target, &camera, s) {
            Ok(info) => {
                self.stats.rendered(t0.elapsed().as_secs_f64() * 1e3, info.gpu_ms);
                self.last_render_error = None;
            }
            Err(e) => {
                let msg = format!("render failed: {e}");
                if self.script.is_some() && self.script_failure.is_none() {
                    self.script_failure = Some(msg.clone());
                }
                if self.last_render_error.as_deref() != Some(msg.as_str()) {
                    self.last_render_error = Some(msg.clone());
                    self.error(msg);
                }
            }
        }
        self.scene.camera = camera;
    }

    /// Whether another frame should be scheduled right away.
    fn wants_repaint(&self) -> bool {
        let accumulating = self.scene.settings.ao.enabled
            && self.progressive
            && self.gpu.as_ref().and_then(|g| g.target.as_ref()).is_some_and(|t| t.accumulated < self.max_accumulation);
        self.continuous || accumulating || self.loader.busy() || self.script.is_some()
    }

    /// The central panel: the render texture, sized to the panel, with camera input.
    fn viewport(&mut self, ui: &mut egui::Ui) {
        let rect = ui.available_rect_before_wrap();
        let ppp = ui.ctx().pixels_per_point();
        let full_h = (rect.height() * ppp).max(1.0);
        // The render target can be smaller than the panel (render scale); egui scales it up.
        let scale = self.render_scale.clamp(0.1, 1.0);
        let w = ((rect.width() * ppp * scale).round() as u32).max(1);
        let h = ((rect.height() * ppp * scale).round() as u32).max(1);
        self.viewport_px = [w, h];
        let resp = ui.allocate_rect(rect, Sense::click_and_drag());

        // Camera input.
        if resp.dragged_by(egui::PointerButton::Primary) {
            let d = resp.drag_delta() * ppp;
            self.controller.orbit(d.x, d.y);
        }
        if resp.dragged_by(egui::PointerButton::Secondary) || resp.dragged_by(egui::PointerButton::Middle) {
            let d = resp.drag_delta() * ppp;
            self.controller.pan(d.x, d.y, full_h);
        }
        if resp.hovered() {
            // Raw wheel events (not egui's smoothed scroll): one zoom step, and one render, per
            // wheel notch.
            let delta: f32 = ui.input(|i| {
                i.events
                    .iter()
                    .map(|e| match e {
                        egui::Event::MouseWheel { unit, delta, .. } => {
                            delta.y
                                * match unit {
                                    egui::MouseWheelUnit::Point => 1.0,
                                    egui::MouseWheelUnit::Line => 50.0,
                                    egui::MouseWheelUnit::Page => 500.0,
                                }
                        }
                        _ => 0.0,
                    })
                    .sum()
            });
            if delta != 0.0 {
                self.controller.zoom(delta);
            }
        }
        if resp.double_clicked() {
            self.fit_view();
        }

        self.ensure_target(w, h);
        let pointer_down = ui.input(|i| i.pointer.any_down());
        self.sync_gpu_scene(pointer_down);
        self.render_if_needed();

        let painter = ui.painter_at(rect);
        let bg = self.scene.settings.background;
        painter.rect_filled(rect, 0.0, crate::tf_editor::to_color32([bg[0], bg[1], bg[2]], 1.0));
        if let Some(id) = self.gpu.as_ref().and_then(|g| g.texture) {
            if self.prepared.is_some() {
                painter.image(id, rect, egui::Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(1.0, 1.0)), Color32::WHITE);
            }
        }
        // Overlays: loading spinner, drop hint, GPU error.
        if self.loader.busy() {
            let text = format!("loading {}…", self.loader.current.clone().unwrap_or_default());
            let c = rect.center();
            egui::Area::new(egui::Id::unique("loading-overlay")).fixed_pos(c - egui::vec2(120.0, 14.0)).show(ui.ctx(), |ui| {
                egui::Frame::popup(ui.style()).show(ui, |ui| {
                    ui.horizontal(|ui| {
                        ui.spinner();
                        ui.label(text);
                    });
                });
            });
        }
        let hovering = ui.input(|i| !i.raw.hovered_files.is_empty());
        if hovering {
            painter.rect_filled(rect, 0.0, Color32::from_black_alpha(120));
            painter.text(rect.center(), egui::Align2::CENTER_CENTER, "Drop volumes, OBJ meshes or .toml scenes to open", egui::FontId::proportional(18.0), Color32::WHITE);
        }
        if let Some(e) = &self.gpu_error {
            painter.text(rect.center(), egui::Align2::CENTER_CENTER, e, egui::FontId::proportional(14.0), Color32::LIGHT_RED);
        } else if self.scene_is_empty() && !self.loader.busy() {
            painter.text(rect.center(), egui::Align2::CENTER_CENTER, "Empty scene: open a file (path field above) or drop one here", egui::FontId::proportional(14.0), Color32::GRAY);
        }
        resp.on_hover_text_at_pointer("left drag: orbit   right drag: pan   wheel: zoom   double-click: fit");
    }

    fn messages_window(&mut self, ctx: &egui::Context) {
        if !self.show_messages || self.messages.is_empty() {
            return;
        }
        let mut open = true;
        let mut clear = false;
        let screen = ctx.content_rect();
        let width = (screen.width() * 0.6).clamp(120.0, 480.0);
        let height = (screen.height() * 0.3).clamp(40.0, 200.0);
        egui::Window::new("Messages").open(&mut open).default_width(width).max_width(width).anchor(egui::Align2::RIGHT_BOTTOM, egui::vec2(-8.0, -40.0)).show(ctx, |ui| {
            egui::ScrollArea::vertical().max_height(height).stick_to_bottom(true).show(ui, |ui| {
                for m in &self.messages {
                    if m.error {
                        ui.colored_label(Color32::from_rgb(255, 110, 100), &m.text);
                    } else {
                        ui.label(&m.text);
                    }
                }
            });
            if ui.button("Clear").clicked() {
                clear = true;
            }
        });
        if clear {
            self.messages.clear();
        }
        if !open || clear {
            self.show_messages = false;
        }
    }

    /// `set KEY VALUE` of the test script.
    fn apply_setting(&mut self, key: &str, value: &str) -> Result<(), String> {
        let on = || match value.to_ascii_lowercase().as_str() {
            "on" | "true" | "1" | "yes" => Ok(true),
            "off" | "false" | "0" | "no" => Ok(false),
            _ => Err(format!("expected on or off, got {value:?}")),
        };
        let num = || value.parse::<f32>().map_err(|_| format!("expected a number, got {value:?}"));
        let s = &mut self.scene.settings;
        match key {
            "ao" => s.ao.enabled = on()?,
            "shadows" => s.shadows = on()?,
            "volume-shadows" => s.volume_shadows = on()?,
            "transparency" => s.transparency = on()?,
            "ess" | "empty-space-skipping" => s.empty_space_skipping = on()?,
            "progressive" => self.progressive = on()?,
            "panels" => self.show_panels = on()?,
            "step" => s.step_size = num()?,
            "adaptive-step" => s.adaptive_step = num()?,
            "light-intensity" => {
                let v = num()?;
                for l in &mut self.scene.lights {
                    match l {
                        Light::Directional { intensity, .. } | Light::Point { intensity, .. } => *intensity = v,
                    }
                }
            }
            "ao-radius" => s.ao.radius_voxels = num()?,
            "ao-directions" => s.ao.directions = num()? as u32,
            "ao-steps" => s.ao.steps = num()? as u32,
            "ao-strength" => s.ao.strength = num()?,
            "scale" | "render-scale" => self.render_scale = num()?.clamp(0.1, 1.0),
            _ => return Err(format!("unknown setting {key:?}")),
        }
        Ok(())
    }

    // ----------------------------------------------------------------------------------------
    // Script

    fn run_script(&mut self, ctx: &egui::Context) {
        let Some(mut sc) = self.script.take() else { return };
        let mut fail: Option<String> = self.script_failure.take();
        let mut exit = false;
        while let Some(step) = sc.steps.front().cloned().filter(|_| fail.is_none()) {
            let done = match &step {
                Step::WaitLoaded => {
                    !self.loader.busy()
                        && (self.prepared.is_some() || self.scene_is_empty())
                        && self.gpu.as_ref().is_some_and(|g| g.target.is_some())
                        && !self.force_render
                }
                Step::Frames(n) => {
                    let start = *sc.frames_at_start.get_or_insert(self.stats.frames);
                    self.stats.frames >= start + *n as u64
                }
                Step::Screenshot(p) => {
                    if let Err(e) = self.save_screenshot(p) {
                        fail = Some(format!("screenshot: {e}"));
                    }
                    true
                }
                Step::WindowScreenshot(p) => match &sc.window_shot {
                    None => {
                        let slot = Arc::new(Mutex::new(None));
                        sc.window_shot = Some(slot.clone());
                        let path = p.clone();
                        let repaint = ctx.clone();
                        ctx.request_screenshot(move |img| {
                            let bytes: Vec<u8> = img.pixels.iter().flat_map(|c| c.to_array()).collect();
                            let r = image::save_buffer_with_format(&path, &bytes, img.size[0] as u32, img.size[1] as u32, image::ExtendedColorType::Rgba8, image::ImageFormat::Png)
                                .map_err(|e| format!("{}: {e}", path.display()));
                            if let Ok(mut s) = slot.lock() {
                                *s = Some(r);
                            }
                            repaint.request_repaint();
                        });
                        false
                    }
                    Some(slot) => {
                        let taken = slot.lock().ok().and_then(|mut s| s.take());
                        match taken {
                            Some(r) => {
                                if let Err(e) = r {
                                    fail = Some(format!("window-screenshot: {e}"));
                                }
                                sc.window_shot = None;
                                true
                            }
                            None => false,
                        }
                    }
                },
                Step::MouseDrag { .. } | Step::Click { .. } | Step::Scroll { .. } => {
                    if !sc.input_started {
                        sc.input_started = true;
                        self.input_queue.extend(input_batches(&step));
                        false
                    } else if self.input_queue.is_empty() {
                        sc.input_started = false;
                        true
                    } else {
                        false
                    }
                }
                Step::Set(k, v) => {
                    if let Err(e) = self.apply_setting(k, v) {
                        fail = Some(format!("set {k} {v}: {e}"));
                    }
                    true
                }
                Step::Orbit(dx, dy) => {
                    self.controller.orbit(*dx, *dy);
                    true
                }
                Step::Pan(dx, dy) => {
                    self.controller.pan(*dx, *dy, self.viewport_px[1] as f32);
                    true
                }
                Step::Zoom(d) => {
                    self.controller.zoom(*d);
                    true
                }
                Step::Open(p) => {
                    self.open_paths(vec![p.clone()]);
                    true
                }
                Step::Drop(p) => {
                    self.pending_drops.push(p.clone());
                    true
                }
                Step::ExpectError => {
                    if self.error_count > sc.errors_seen {
                        sc.errors_seen = self.error_count;
                    } else {
                        fail = Some("expect-error: no error was reported".into());
                    }
                    true
                }
                Step::SaveScene(p) => {
                    if let Err(e) = self.save_scene(p) {
                        fail = Some(format!("save-scene: {e}"));
                    }
                    true
                }
                Step::Exit => {
                    exit = true;
                    true
                }
            };
            if !done {
                break;
            }
            eprintln!(
                "vrt-viewer: script: {step:?} done at {:.1} s (last frame {:.0} ms{})",
                sc.started.elapsed().as_secs_f64(),
                self.stats.submit_ms,
                self.stats.gpu_ms.map(|g| format!(", GPU {g:.0} ms")).unwrap_or_default()
            );
            sc.steps.pop_front();
            sc.frames_at_start = None;
            if fail.is_some() || exit {
                break;
            }
            if matches!(step, Step::Orbit(..) | Step::Pan(..) | Step::Zoom(..) | Step::Open(_) | Step::Drop(_) | Step::Set(..) | Step::MouseDrag { .. } | Step::Click { .. } | Step::Scroll { .. }) {
                break; // let the next frame see the change
            }
        }
        if self.gpu.is_none() {
            fail = Some(self.gpu_error.clone().unwrap_or_else(|| "no GPU".into()));
            self.exit_code.store(2, Ordering::SeqCst);
            exit = true;
        }
        if let Some(f) = fail {
            eprintln!("vrt-viewer: script failed: {f}");
            if self.exit_code.load(Ordering::SeqCst) == 0 {
                self.exit_code.store(1, Ordering::SeqCst);
            }
            exit = exit || sc.exit_when_done;
        }
        if exit {
            ctx.send_viewport_cmd(egui::ViewportCommand::Close);
            return;
        }
        self.script_wants_frames = matches!(sc.steps.front(), Some(Step::Frames(_)));
        if !sc.steps.is_empty() {
            self.script = Some(sc);
        }
    }
}

/// A file "dropped" by the test script.
#[derive(Debug)]
struct ScriptDroppedFile(PathBuf);

impl egui::DroppedFile for ScriptDroppedFile {
    fn path(&self) -> &Path {
        &self.0
    }
    fn bytes(&self) -> Result<Vec<u8>, String> {
        std::fs::read(&self.0).map_err(|e| e.to_string())
    }
}

/// The egui events of a synthetic input step, one batch per frame: egui needs the press, the
/// moves and the release in separate frames to see a drag.
fn input_batches(step: &Step) -> Vec<Vec<egui::Event>> {
    let btn = |b: &Button| match b {
        Button::Left => egui::PointerButton::Primary,
        Button::Right => egui::PointerButton::Secondary,
        Button::Middle => egui::PointerButton::Middle,
    };
    let m = egui::Modifiers::NONE;
    match step {
        Step::MouseDrag { from, to, button } => {
            let (p0, p1) = (egui::pos2(from.0, from.1), egui::pos2(to.0, to.1));
            let b = btn(button);
            let mut v = vec![vec![egui::Event::PointerMoved(p0)], vec![egui::Event::PointerButton { pos: p0, button: b, pressed: true, modifiers: m }]];
            let n = 2;
            for i in 1..=n {
                v.push(vec![egui::Event::PointerMoved(p0 + (p1 - p0) * (i as f32 / n as f32))]);
            }
            v.push(vec![egui::Event::PointerButton { pos: p1, button: b, pressed: false, modifiers: m }]);
            v
        }
        Step::Click { at, button } => {
            let p = egui::pos2(at.0, at.1);
            let b = btn(button);
            // Press and release in one frame: egui only counts a click shorter than 0.8 s, and a
            // frame on a software rasteriser can take longer than that.
            vec![
                vec![egui::Event::PointerMoved(p)],
                vec![egui::Event::PointerButton { pos: p, button: b, pressed: true, modifiers: m }, egui::Event::PointerButton { pos: p, button: b, pressed: false, modifiers: m }],
                vec![],
            ]
        }
        Step::Scroll { at, dy } => vec![
            vec![egui::Event::PointerMoved(egui::pos2(at.0, at.1))],
            vec![egui::Event::MouseWheel {
                unit: egui::MouseWheelUnit::Point,
                delta: egui::vec2(0.0, *dy),
                phase: egui::TouchPhase::Move,
                source: egui::MouseWheelSource::Wheel,
                modifiers: m,
            }],
            vec![],
        ],
        _ => Vec::new(),
    }
}

impl eframe::App for ViewerApp {
    fn raw_input_hook(&mut self, _ctx: &egui::Context, raw_input: &mut egui::RawInput) {
        if let Some(batch) = self.input_queue.pop_front() {
            raw_input.events.extend(batch);
        }
        for p in self.pending_drops.drain(..) {
            raw_input.dropped_files.push(Arc::new(ScriptDroppedFile(p)));
        }
    }

    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        let ctx = ui.ctx().clone();
        self.stats.frame_nr = ctx.cumulative_pass_nr();
        self.poll_background(&ctx);
        if ctx.input(|i| i.key_pressed(egui::Key::F1) || (i.key_pressed(egui::Key::Tab) && i.modifiers.ctrl)) {
            self.show_panels = !self.show_panels;
        }

        egui::Panel::top("toolbar").show(ui, |ui| panels::files::toolbar(self, ui));
        egui::Panel::bottom("status").show(ui, |ui| panels::status::status_bar(self, ui));
        if self.show_panels {
            egui::Panel::left("scene-panel").resizable(true).default_size(320.0).show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| {
                    panels::objects::objects_panel(self, ui);
                    ui.separator();
                    panels::transfer::transfer_panel(self, ui);
                });
            });
            egui::Panel::right("render-panel").resizable(true).default_size(260.0).show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| {
                    panels::effects::effects_panel(self, ui);
                    ui.separator();
                    panels::light::light_panel(self, ui);
                });
            });
        }
        egui::CentralPanel::no_frame().show(ui, |ui| self.viewport(ui));
        self.messages_window(&ctx);
        self.run_script(&ctx);
        if self.wants_repaint() {
            ctx.request_repaint();
        }
    }
}
