//! The viewer's state: the CPU scene, its GPU copy on eframe's device, the camera, messages and
//! UI settings. The methods live in the child modules, one concern each:
//! [`loading`] (files in, scene edits, saving), [`gpu_sync`] (upload, targets, rendering),
//! [`input`] (camera input and synthetic events) and [`script_runner`] (the scripted test mode).
//! The panels (`crate::panels`) draw from and edit this state; `crate::app` composes them.

pub mod gpu_sync;
pub mod input;
pub mod loading;
pub mod present;
pub mod script_runner;

use std::collections::VecDeque;
use std::path::PathBuf;
use std::sync::atomic::{AtomicI32, Ordering};
use std::sync::Arc;
use std::time::Instant;

use vrt_core::{Camera, RenderSettings, Scene};
use vrt_gpu::{AoMode, PreparedScene};

use crate::camera_controller::CameraController;
use crate::loader::{Histogram, Loader, Source};
use crate::script::Step;
use gpu_sync::{FailedUpload, Gpu};
use script_runner::ScriptRunner;

/// Options from the command line.
pub struct Options {
    pub inputs: Vec<PathBuf>,
    pub script: Vec<Step>,
    pub hide_panels: bool,
    pub gpu_timing: bool,
    /// The renderer gets a device of its own (else it shares eframe's; see `present`).
    pub own_device: bool,
    /// Exit status of the process, set by the script (0 ok, 1 a step failed, 2 no GPU).
    pub exit_code: Arc<AtomicI32>,
}

/// A message shown in the Messages window.
pub struct Message {
    pub error: bool,
    pub text: String,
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
    /// Frames rendered at full resolution (the script's `frames N` counts these).
    pub full_frames: u64,
    pub last_prepare_ms: f64,
    /// Scene uploads so far (camera moves must not add any).
    pub prepares: u64,
}

impl FrameStats {
    pub(crate) fn rendered(&mut self, submit_ms: f64, gpu_ms: Option<f64>) {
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

pub struct ViewerApp {
    pub gpu: Option<Gpu>,
    pub gpu_error: Option<String>,
    pub scene: Scene,
    /// Histogram per `scene.volumes` entry.
    pub histograms: Vec<Histogram>,
    /// Bumped whenever `scene.volumes` or `scene.meshes` change.
    pub generation: u64,
    pub(crate) prepared: Option<PreparedScene>,
    /// The last upload that failed (not retried until the scene changes).
    pub(crate) prepare_failed: Option<FailedUpload>,
    pub controller: CameraController,
    pub loader: Loader,
    pub messages: Vec<Message>,
    pub error_count: usize,
    pub show_messages: bool,
    pub(crate) seen_gpu_errors: std::collections::HashSet<String>,
    pub repeated_gpu_errors: u64,
    // Render bookkeeping.
    pub(crate) last_camera: Option<Camera>,
    pub(crate) last_settings: Option<RenderSettings>,
    pub(crate) last_ao_mode: Option<AoMode>,
    pub(crate) force_render: bool,
    pub(crate) last_render_error: Option<String>,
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
    pub(crate) script: Option<ScriptRunner>,
    /// The script waits for rendered frames: render every frame.
    pub(crate) script_wants_frames: bool,
    /// Synthetic input events of the script, one batch per frame (fed by `raw_input_hook`), each
    /// with the milliseconds its frame should be made longer by (test hook, usually 0).
    pub(crate) input_queue: VecDeque<(Vec<egui::Event>, u64)>,
    /// Files the script drops on the window (fed by `raw_input_hook`).
    pub(crate) pending_drops: Vec<PathBuf>,
    /// A render or GPU error while a script runs: the script fails.
    pub(crate) script_failure: Option<String>,
    pub(crate) exit_code: Arc<AtomicI32>,
    // Interaction.
    /// The camera as last seen by the render loop, and when it last changed.
    pub(crate) last_seen_camera: Option<Camera>,
    pub(crate) camera_moved_at: Option<Instant>,
    /// A camera drag on the view is in progress.
    pub(crate) pointer_dragging_view: bool,
    /// Render at reduced resolution while the camera moves.
    pub interactive_reduction: bool,
    /// Camera the reduced-resolution target was last rendered with.
    pub(crate) fast_camera: Option<Camera>,
    /// The scale of the reduced-resolution frame last rendered (for `fast_camera`).
    pub(crate) fast_scale: f32,
    /// Frames that skipped rendering because the GPU was still busy with the last one.
    pub gpu_busy_skips: u64,
    /// Test hook: the current frame takes this much longer (ms), as a slow render would.
    pub(crate) debug_long_frame_ms: Option<u64>,
    /// When the previous egui frame started, and how long it took (s).
    pub(crate) last_ui_start: Option<Instant>,
    pub last_ui_frame_s: f64,
    /// Let egui's click limit grow with the frame time (off only to show what it prevents).
    pub tolerant_clicks: bool,
    /// Log each frame's timing to stderr (`VRT_VIEWER_FRAME_LOG=1`).
    pub frame_log: bool,
    /// The device was lost and no new one could be opened yet: nothing renders until
    /// "Restart renderer" succeeds (see `handle_device_loss`).
    pub device_lost: bool,
    /// Renderer restarts after a device loss (or by the button), and when the last automatic
    /// one was.
    pub device_restarts: u64,
    pub(crate) last_auto_restart: Option<Instant>,
    /// Why the last opened volume shows as it does (`AutoRepresentation::reason`; status bar).
    pub first_picture_note: Option<String>,
    /// Short confirmations shown over the view (text, shown until).
    pub toasts: Vec<(String, Instant)>,
    /// Screen rectangles of named widgets (the script's `click-on NAME`).
    pub widget_rects: std::collections::HashMap<&'static str, egui::Rect>,
    /// The pair the "objects differ in size" warning was last logged for.
    pub(crate) size_warning_logged: Option<(crate::scene_util::ObjectRef, crate::scene_util::ObjectRef)>,
    /// Which side panels show.
    pub show_left: bool,
    pub show_right: bool,
}

impl ViewerApp {
    pub fn new(cc: &eframe::CreationContext<'_>, opts: Options) -> Self {
        let mut gpu_error = None;
        let gpu = match &cc.wgpu_render_state {
            Some(rs) => match Gpu::new(rs.clone(), cc.egui_ctx.clone(), opts.own_device) {
                Ok(g) => {
                    eprintln!(
                        "vrt-viewer: renderer on {}; window on {}; timestamps {}",
                        g.adapter,
                        vrt_gpu::describe_adapter(&rs.adapter.get_info()),
                        if g.renderer.has_timestamps() { "available" } else { "unavailable" }
                    );
                    Some(g)
                }
                Err(e) => {
                    gpu_error = Some(e);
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
            prepare_failed: None,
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
            script: scripted.then(|| ScriptRunner {
                steps: opts.script.into(),
                frames_at_start: None,
                errors_seen: 0,
                exit_when_done,
                started: Instant::now(),
                window_shot: None,
                input_started: false,
            }),
            script_failure: None,
            script_wants_frames: false,
            input_queue: VecDeque::new(),
            pending_drops: Vec::new(),
            exit_code: opts.exit_code,
            last_seen_camera: None,
            camera_moved_at: None,
            pointer_dragging_view: false,
            interactive_reduction: true,
            fast_camera: None,
            fast_scale: 1.0,
            gpu_busy_skips: 0,
            debug_long_frame_ms: None,
            last_ui_start: None,
            last_ui_frame_s: 0.0,
            tolerant_clicks: true,
            device_lost: false,
            device_restarts: 0,
            last_auto_restart: None,
            frame_log: std::env::var_os("VRT_VIEWER_FRAME_LOG").is_some_and(|v| !v.is_empty() && v != "0"),
            first_picture_note: None,
            toasts: Vec::new(),
            widget_rects: Default::default(),
            size_warning_logged: None,
            show_left: true,
            show_right: true,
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

    /// A confirmation shown over the view for a few seconds (and logged).
    pub fn toast(&mut self, text: impl Into<String>) {
        let text = text.into();
        self.info(text.clone());
        self.toasts.push((text, Instant::now() + std::time::Duration::from_secs(4)));
    }

    pub fn info(&mut self, text: impl Into<String>) {
        let text = text.into();
        eprintln!("vrt-viewer: {text}");
        self.messages.push(Message { error: false, text });
        if self.messages.len() > 200 {
            self.messages.drain(..100);
        }
    }

    pub fn scene_is_empty(&self) -> bool {
        self.scene.volume_instances.is_empty() && self.scene.mesh_instances.is_empty() && self.scene.molecule_instances.is_empty()
    }
}
