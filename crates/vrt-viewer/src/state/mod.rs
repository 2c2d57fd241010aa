//! The viewer's state: the CPU scene, its GPU copy on eframe's device, the camera, messages and
//! UI settings. The methods live in the child modules, one concern each:
//! [`loading`] (files in, scene edits, saving), [`gpu_sync`] (upload, targets, rendering),
//! [`input`] (camera input and synthetic events) and [`script_runner`] (the scripted test mode).
//! The panels (`crate::panels`) draw from and edit this state; `crate::app` composes them.
//!
//! The camera has one owner, the controller (`controller.camera`): the renderer reads it for
//! every frame, input changes it. `Scene::camera` is only the hand-over at the edges: a loaded
//! scene file's camera becomes the controller's, and saving writes the controller's camera.

pub mod environment;
pub mod focus;
pub mod gpu_sync;
pub mod input;
pub mod loading;
pub mod present;
pub mod recording;
pub mod script_harness;
pub mod script_runner;
pub mod undo_ops;
pub mod worker;
pub mod zarr_pick;

use std::collections::VecDeque;
use std::path::PathBuf;
use std::sync::atomic::{AtomicI32, Ordering};
use std::sync::Arc;
use std::time::Instant;

use vrt_core::{Camera, RenderSettings, Scene};
use vrt_gpu::{AoMode, PreparedScene};

use crate::loader::{Histogram, Loader, Source};
use crate::script::Step;
use gpu_sync::{FailedUpload, Gpu};
use script_harness::ScriptHarness;
use vrt_core::camera_controller::CameraController;

/// When the process started (set first thing in `main`; the log says when the first frame was
/// drawn after it).
/// Set at window close when a background thread may still be inside the GPU driver (a pipeline
/// build, or a frame that did not finish in time): the process then exits without the C exit
/// handlers, which on lavapipe crashed (SIGSEGV) when they tore down LLVM under such a thread.
pub static THREADS_IN_DRIVER: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

pub static PROCESS_START: std::sync::OnceLock<Instant> = std::sync::OnceLock::new();

/// Options from the command line.
pub struct Options {
    pub inputs: Vec<PathBuf>,
    pub script: Vec<Step>,
    pub hide_panels: bool,
    pub gpu_timing: bool,
    /// The renderer gets a device of its own (else it shares eframe's; see `present`).
    pub own_device: bool,
    /// Volume storage (`--bricks`, `--gpu-memory`, `--host-cache`).
    pub storage: vrt_gpu::StorageOptions,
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
    /// egui frame number now (set at the start of each frame).
    pub frame_nr: u64,
    /// Wall-clock time of the last frame: the render call on a shared device, submit to
    /// display on an own one (ms).
    pub submit_ms: f64,
    pub gpu_ms: Option<f64>,
    /// Pictures shown so far.
    pub frames: u64,
    /// Frames rendered at full resolution and shown (the script's `frames N` counts these).
    pub full_frames: u64,
    pub last_prepare_ms: f64,
    /// Scene uploads so far (camera moves must not add any).
    pub prepares: u64,
    /// When the last pictures were shown and the last UI frames drawn (the last [`RATE_WINDOW_S`]).
    pictures: VecDeque<Instant>,
    ui_frames: VecDeque<Instant>,
    /// UI frames drawn so far.
    pub ui_frames_total: u64,
}

/// Rates are counted over this window (s).
pub const RATE_WINDOW_S: f64 = 2.0;

fn rate(times: &VecDeque<Instant>) -> f64 {
    match (times.front(), times.back()) {
        (Some(a), Some(b)) if times.len() > 1 => {
            let span = b.duration_since(*a).as_secs_f64().max(times.back().map_or(0.0, |t| t.elapsed().as_secs_f64()));
            (times.len() - 1) as f64 / span.max(1e-6)
        }
        _ => 0.0,
    }
}

fn push_recent(times: &mut VecDeque<Instant>, now: Instant) {
    times.push_back(now);
    while times.front().is_some_and(|t| now.duration_since(*t).as_secs_f64() > RATE_WINDOW_S) {
        times.pop_front();
    }
}

impl FrameStats {
    /// A picture reached the view (`full`: at full resolution).
    pub(crate) fn rendered(&mut self, ms: f64, gpu_ms: Option<f64>, full: bool) {
        push_recent(&mut self.pictures, Instant::now());
        self.submit_ms = ms;
        if gpu_ms.is_some() {
            self.gpu_ms = gpu_ms;
        }
        self.frames += 1;
        if full {
            self.full_frames += 1;
        }
    }

    /// An egui frame began.
    pub(crate) fn ui_frame(&mut self) {
        self.ui_frames_total += 1;
        push_recent(&mut self.ui_frames, Instant::now());
    }

    /// Pictures shown per second over the last two seconds (0 when idle).
    pub fn pictures_per_second(&self) -> f64 {
        let recent = self.pictures.back().is_some_and(|t| t.elapsed().as_secs_f64() < RATE_WINDOW_S);
        if recent {
            rate(&self.pictures)
        } else {
            0.0
        }
    }

    /// UI frames drawn per second over the last two seconds.
    pub fn ui_fps(&self) -> f64 {
        rate(&self.ui_frames)
    }
}

pub struct ViewerApp {
    pub gpu: Option<Gpu>,
    /// The renderer being built (pipelines compiling) and the window's render state it will
    /// join; `gpu` is `None` meanwhile.
    pub(crate) renderer_build: Option<(present::RendererBuild, eframe::egui_wgpu::RenderState)>,
    pub(crate) egui_ctx: egui::Context,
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
    /// The scripted test mode (`None` unscripted): its steps, queued input and test hooks.
    pub(crate) script: Option<ScriptHarness>,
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
    /// A light from the camera (over the viewer's shoulder) is added to the scene's lights.
    pub head_light: bool,
    pub(crate) head_light_dir: Option<glam::Vec3>,
    /// The head light is in `scene.lights` now (only around uploads and updates).
    pub(crate) head_light_pushed: bool,
    /// Cartoons and molecular surfaces, in `scene` only around uploads and updates (as the
    /// head light), so panels and saved scene files never see them.
    pub(crate) derived: vrt_core::molecule::derived::DerivedGeometry,
    /// The Save PNG dialog is open, with the size it shows.
    pub save_dialog: Option<[u32; 2]>,
    /// The OME-Zarr picker (level, channel, time) of a `.zarr` being opened.
    pub zarr_pick: Option<zarr_pick::ZarrPick>,
    /// A Save PNG waiting for the render thread: the file and the size.
    pub pending_save: Option<(PathBuf, [u32; 2])>,
    /// The help window (keyboard shortcuts) shows.
    pub show_help: bool,
    /// The 2D slice view.
    pub slice_view: crate::slice_state::SliceView,
    /// Undo and redo of representation, level and camera changes.
    pub(crate) history: crate::undo::History,
    /// Volumes masked by a zone (`panels::zone`): their index and unmasked voxels.
    pub(crate) zone_originals: Vec<(usize, vrt_core::Volume)>,
    /// The left and right side panels' widths (`panels::fit`).
    pub panel_fit: [crate::panels::fit::PanelFit; 2],
    /// A movie recording in progress (`crate::movie`), and a stopped one still being written.
    pub recording: Option<crate::movie::Recorder>,
    pub(crate) finishing: Option<crate::movie::Finishing>,
    /// Folder the next recording goes to (a numbered one beside it when it holds files).
    pub record_dir: String,
    /// The camera path being built ("Add keyframe"), and frames between its keyframes.
    pub keyframes: Vec<vrt_core::movie::Keyframe>,
    pub keyframe_spacing: u32,
    /// Click-to-focus for the path tracer's thin lens (`focus`).
    pub focus: focus::FocusPick,
    /// The path tracer's environment light as last set on the renderer (`environment`).
    pub(crate) environment: environment::EnvironmentState,
    /// Volume storage of every upload (`Options::storage`).
    pub storage: vrt_gpu::StorageOptions,
    /// The streamed volumes' streamers and the loading indicator (`crate::stream_view`).
    pub stream: crate::stream_view::StreamView,
}

impl ViewerApp {
    pub fn new(cc: &eframe::CreationContext<'_>, opts: Options) -> Self {
        let mut gpu_error = None;
        // The pipelines compile on a background thread (seconds on lavapipe): the window draws
        // meanwhile, with a "compiling shaders" state.
        let renderer_build = match &cc.wgpu_render_state {
            Some(rs) => Some((present::RendererBuild::start(rs, opts.own_device, cc.egui_ctx.clone()), rs.clone())),
            None => {
                gpu_error = Some("eframe did not provide a wgpu render state (the viewer needs the wgpu backend)".into());
                None
            }
        };
        let mut loader = Loader::new(Some(cc.egui_ctx.clone()));
        let sources: Vec<Source> = if opts.inputs.is_empty() { vec![Source::DefaultScene] } else { opts.inputs.iter().cloned().map(Source::File).collect() };
        loader.spawn(sources);
        let scene = Scene::default();
        let controller = CameraController::new(scene.camera);
        let mut app = Self {
            gpu: None,
            renderer_build,
            egui_ctx: cc.egui_ctx.clone(),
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
            script: ScriptHarness::new(opts.script, opts.exit_code),
            last_seen_camera: None,
            camera_moved_at: None,
            pointer_dragging_view: false,
            interactive_reduction: true,
            fast_camera: None,
            fast_scale: 1.0,
            gpu_busy_skips: 0,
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
            show_help: false,
            save_dialog: None,
            zarr_pick: None,
            pending_save: None,
            head_light: true,
            head_light_dir: None,
            head_light_pushed: false,
            derived: Default::default(),
            slice_view: Default::default(),
            history: Default::default(),
            zone_originals: Vec::new(),
            panel_fit: Default::default(),
            recording: None,
            finishing: None,
            record_dir: "vrt-recording".into(),
            keyframes: Vec::new(),
            keyframe_spacing: crate::movie::DEFAULT_KEYFRAME_SPACING,
            focus: Default::default(),
            environment: Default::default(),
            storage: opts.storage,
            stream: Default::default(),
        };
        if app.gpu.is_none() && app.renderer_build.is_none() {
            let e = app.gpu_error.clone().unwrap_or_default();
            app.error(e);
            if let Some(h) = &app.script {
                h.exit_code.store(2, Ordering::SeqCst);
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

    /// Takes the renderer once its background build has finished.
    pub(crate) fn poll_renderer_build(&mut self) {
        let Some(r) = self.renderer_build.as_ref().and_then(|(b, _)| b.poll()) else { return };
        let (build, rs) = self.renderer_build.take().expect("checked");
        let secs = build.since.elapsed().as_secs_f64();
        let window = vrt_gpu::describe_adapter(&rs.adapter.get_info());
        let ctx = self.egui_ctx.clone();
        match r.and_then(|parts| Gpu::new(rs, ctx, parts)) {
            Ok(g) => {
                eprintln!(
                    "vrt-viewer: renderer on {}; window on {window}; timestamps {}; pipelines built in {secs:.1} s",
                    g.adapter,
                    if g.has_timestamps { "available" } else { "unavailable" }
                );
                // Molecular surface densities on the renderer's device from now on (on the CPU
                // when that is a CPU adapter: faster there).
                match vrt_gpu::density_provider_for(&g.adapter_info(), g.device(), g.queue()) {
                    Ok(d) => self.derived.density = d,
                    Err(e) => self.error(format!("molecular surfaces: {e}; computing them on the CPU")),
                }
                self.gpu = Some(g);
                self.force_render = true;
            }
            Err(e) => {
                self.gpu_error = Some(e.clone());
                self.error(e);
                if let Some(h) = self.script.as_ref().filter(|h| h.runner.is_some()) {
                    h.exit_code.store(2, Ordering::SeqCst);
                }
            }
        }
    }

    /// The renderer's pipelines are still compiling.
    pub fn compiling(&self) -> bool {
        self.renderer_build.is_some()
    }

    pub fn scene_is_empty(&self) -> bool {
        self.scene.volume_instances.is_empty() && self.scene.mesh_instances.is_empty() && self.scene.molecule_instances.is_empty()
    }
}
