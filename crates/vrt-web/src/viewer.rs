//! The browser entry points (wasm-bindgen): a [`Viewer`] on a canvas, through wgpu's WebGPU
//! backend. The page's JS module (web/vrt.js) drives it; nothing here blocks: a frame is
//! submitted and copied to the canvas, and the next one waits until the GPU has finished it.

use std::cell::RefCell;
use std::rc::Rc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use vrt_core::camera_controller::CameraController;
use vrt_core::molecule::derived::DerivedGeometry;
use vrt_core::Scene;
use vrt_gpu::{PreparedScene, RenderTarget, Renderer};
use wasm_bindgen::prelude::*;

use crate::present;
use crate::scene::{self, InputFile};

fn js_err(e: impl std::fmt::Display) -> JsValue {
    JsValue::from_str(&e.to_string())
}

struct Inner {
    /// Kept for the viewer's life: the browser loses the device once its instance is gone
    /// ("A valid external Instance reference no longer exists").
    _instance: wgpu::Instance,
    _adapter: wgpu::Adapter,
    adapter: String,
    device: wgpu::Device,
    queue: wgpu::Queue,
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    present: present::Present,
    /// Frames go to the canvas (off: rendered only, for pixels and timing).
    show: bool,
    renderer: Renderer,
    scene: Scene,
    derived: DerivedGeometry,
    prepared: PreparedScene,
    target: RenderTarget,
    /// Orbit, pan and zoom of the scene's camera (the desktop viewer's controller); its camera is
    /// copied to the scene after each gesture.
    controller: CameraController,
    dirty: bool,
    /// A frame is on the GPU: the next waits (frames never pile up behind a slow adapter).
    busy: Arc<AtomicBool>,
}

/// A vrt view on a canvas: create it with [`create_viewer`].
#[wasm_bindgen]
pub struct Viewer {
    inner: Rc<RefCell<Inner>>,
}

/// Opens WebGPU on `canvas` (the adapter's own limits, so large maps go to bricks only where
/// the adapter needs it) and shows the default scene at the canvas's size.
#[wasm_bindgen(js_name = createViewer)]
pub async fn create_viewer(canvas: web_sys::HtmlCanvasElement) -> Result<Viewer, JsValue> {
    std::panic::set_hook(Box::new(|p| web_sys::console::error_1(&JsValue::from_str(&format!("vrt panicked: {p}")))));
    let (w, h) = (canvas.width().max(1), canvas.height().max(1));
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
    desc.backends = wgpu::Backends::BROWSER_WEBGPU;
    let instance = wgpu::Instance::new(desc);
    let surface = instance.create_surface(wgpu::SurfaceTarget::Canvas(canvas)).map_err(js_err)?;
    let adapter = instance
        .request_adapter(&wgpu::RequestAdapterOptions { compatible_surface: Some(&surface), ..Default::default() })
        .await
        .map_err(|e| js_err(format!("no WebGPU adapter ({e}): this browser has WebGPU off or no GPU for it")))?;
    let mut info = adapter.get_info();
    // WebGPU may hide the adapter's name: then its type names it.
    if info.name.is_empty() {
        info.name = format!("the browser's WebGPU adapter ({:?})", info.device_type);
    }
    let adapter_name = info.name.clone();
    let desc = wgpu::DeviceDescriptor {
        label: Some("vrt"),
        required_features: vrt_gpu::context::wanted_features(&adapter),
        required_limits: adapter.limits(),
        experimental_features: wgpu::ExperimentalFeatures::disabled(),
        memory_hints: wgpu::MemoryHints::Performance,
        trace: wgpu::Trace::Off,
    };
    let (device, queue) = adapter.request_device(&desc).await.map_err(|e| js_err(format!("WebGPU device on {adapter_name}: {e}")))?;
    let caps = surface.get_capabilities(&adapter);
    let format = caps
        .formats
        .iter()
        .copied()
        .find(|f| present::CANVAS_FORMATS.contains(f))
        .ok_or_else(|| js_err(format!("the canvas offers none of the formats {:?} (it offers {:?})", present::CANVAS_FORMATS, caps.formats)))?;
    // The frame is drawn into the canvas texture by a blit (`present`): no copy usage, which
    // headless SwiftShader's swap chain lacks.
    let config = wgpu::SurfaceConfiguration {
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
        format,
        width: w,
        height: h,
        present_mode: wgpu::PresentMode::Fifo,
        desired_maximum_frame_latency: 2,
        alpha_mode: caps.alpha_modes[0],
        view_formats: vec![],
        color_space: wgpu::SurfaceColorSpace::Auto,
    };
    surface.configure(&device, &config);
    // Over the adapter's binding limits (maxStorageBuffersPerShaderStage: 8 by default, 10 on
    // SwiftShader) the renderer refuses with GpuError::BindingBudget naming the pass.
    let renderer = Renderer::new(&device, &queue).map_err(js_err)?;
    let mut scene = scene::default_scene(w, h);
    let mut derived = DerivedGeometry::default();
    derived.attach(&mut scene).map_err(js_err)?;
    let prepared = renderer.prepare(&scene).map_err(js_err)?;
    derived.detach(&mut scene);
    let target = renderer.create_target(w, h).map_err(js_err)?;
    let present = present::Present::new(&device, format, &target.image_view);
    let controller = CameraController::new(scene.camera);
    let inner = Inner {
        _instance: instance,
        _adapter: adapter,
        adapter: vrt_gpu::describe_adapter(&info),
        device,
        queue,
        surface,
        config,
        present,
        show: true,
        renderer,
        scene,
        derived,
        prepared,
        target,
        controller,
        dirty: true,
        busy: Arc::new(AtomicBool::new(false)),
    };
    Ok(Viewer { inner: Rc::new(RefCell::new(inner)) })
}

impl Inner {
    /// Uploads the scene's edits (in place where the plan allows, else prepared again).
    fn sync(&mut self) -> Result<(), String> {
        self.derived.attach(&mut self.scene)?;
        let r = self.renderer.update(&mut self.prepared, &self.scene);
        self.derived.detach(&mut self.scene);
        r.map_err(|e| e.to_string())?;
        self.dirty = true;
        Ok(())
    }

    /// Replaces the scene with `next` and uploads it; on failure the previous scene stays.
    fn replace(&mut self, mut next: Scene) -> Result<(), String> {
        let mut derived = DerivedGeometry::default();
        derived.attach(&mut next)?;
        let prepared = self.renderer.prepare(&next).map_err(|e| e.to_string())?;
        derived.detach(&mut next);
        self.errors()?;
        self.controller = CameraController::new(next.camera);
        (self.scene, self.derived, self.prepared) = (next, derived, prepared);
        self.dirty = true;
        Ok(())
    }

    /// Errors the browser reported outside any scope since the last call (WebGPU validation,
    /// out of memory), and a lost device.
    fn errors(&self) -> Result<(), String> {
        let h = self.renderer.health();
        h.check().map_err(|e| e.to_string())?;
        let errs = h.take_uncaptured();
        if errs.is_empty() {
            Ok(())
        } else {
            Err(format!("WebGPU: {}", errs.join("; ")))
        }
    }

    /// Renders and presents one frame (submitted, not waited for).
    fn frame(&mut self) -> Result<(), String> {
        self.target.reset_accumulation();
        self.renderer.render(&self.prepared, &mut self.target, &self.scene.camera, &self.scene.settings).map_err(|e| e.to_string())?;
        if self.show {
            let out = match self.surface.get_current_texture() {
                wgpu::CurrentSurfaceTexture::Success(t) | wgpu::CurrentSurfaceTexture::Suboptimal(t) => t,
                _ => return Err("the canvas gave no texture for this frame".into()),
            };
            let mut enc = self.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("to canvas") });
            let view = out.texture.create_view(&Default::default());
            self.present.encode(&mut enc, &view);
            self.queue.submit([enc.finish()]);
            self.queue.present(out);
        }
        self.busy.store(true, Ordering::Release);
        let busy = self.busy.clone();
        self.queue.on_submitted_work_done(move || busy.store(false, Ordering::Release));
        self.dirty = false;
        self.errors()
    }
}

#[wasm_bindgen]
impl Viewer {
    /// The WebGPU adapter, as `vrt info --gpu` names adapters.
    #[wasm_bindgen(getter)]
    pub fn adapter(&self) -> String {
        self.inner.borrow().adapter.clone()
    }

    /// Opens files as a new scene (names pick the readers: .mrc .map .ccp4 .dx .cube .nrrd
    /// .obj .pdb .cif, each optionally .gz). Returns one line per file saying how it is shown;
    /// throws the loader's message on a bad file, keeping the scene shown before.
    pub fn open(&self, names: Vec<String>, contents: Vec<js_sys::Uint8Array>) -> Result<String, JsValue> {
        let files: Vec<InputFile> = names.into_iter().zip(contents).map(|(name, b)| InputFile { name, bytes: Arc::new(b.to_vec()) }).collect();
        let mut s = self.inner.borrow_mut();
        let (w, h) = (s.target.width, s.target.height);
        let built = scene::scene_from_files(&files, w, h).map_err(js_err)?;
        s.replace(built.scene).map_err(js_err)?;
        Ok(built.notes.join("\n"))
    }

    /// Shows the built-in default scene again.
    #[wasm_bindgen(js_name = openDefault)]
    pub fn open_default(&self) -> Result<(), JsValue> {
        let mut s = self.inner.borrow_mut();
        let (w, h) = (s.target.width, s.target.height);
        s.replace(scene::default_scene(w, h)).map_err(js_err)
    }

    /// Renders a frame if something changed and the GPU is free; returns whether it did.
    pub fn frame(&self) -> Result<bool, JsValue> {
        let mut s = self.inner.borrow_mut();
        if !s.dirty || s.busy.load(Ordering::Acquire) {
            return Ok(false);
        }
        s.frame().map_err(js_err)?;
        Ok(true)
    }

    /// Asks for a new frame (the next animation frame renders it, as after any change).
    pub fn redraw(&self) {
        self.inner.borrow_mut().dirty = true;
    }

    /// Whether frames are drawn on the canvas (on by default); off, they are rendered for
    /// [`Viewer::pixels`] and [`Viewer::bench`] only.
    #[wasm_bindgen(setter)]
    pub fn set_show(&self, on: bool) {
        self.inner.borrow_mut().show = on;
    }

    /// Whether frames are drawn on the canvas.
    #[wasm_bindgen(getter)]
    pub fn show(&self) -> bool {
        self.inner.borrow().show
    }

    /// Whether the GPU is still working on the last frame.
    #[wasm_bindgen(getter)]
    pub fn busy(&self) -> bool {
        self.inner.borrow().busy.load(Ordering::Acquire)
    }

    /// Orbits by a drag of `(dx, dy)` pixels (x right, y down).
    pub fn orbit(&self, dx: f32, dy: f32) {
        self.gesture(|c, _| c.orbit(dx, dy));
    }

    /// Pans by a drag of `(dx, dy)` pixels: the point under the pointer follows it.
    pub fn pan(&self, dx: f32, dy: f32) {
        self.gesture(|c, h| c.pan(dx, dy, h));
    }

    /// Zooms by `factor` of the distance (a wheel step's `exp(deltaY / 1000)`, a pinch's ratio).
    pub fn zoom(&self, factor: f32) {
        self.gesture(|c, _| c.zoom_by(factor));
    }

    /// Back to the camera the scene opened with.
    #[wasm_bindgen(js_name = resetView)]
    pub fn reset_view(&self) {
        self.gesture(|c, _| c.reset());
    }

    /// Resizes the view (the canvas's new pixel size); the camera keeps its framing height.
    pub fn resize(&self, width: u32, height: u32) -> Result<(), JsValue> {
        let mut s = self.inner.borrow_mut();
        let (width, height) = (width.max(1), height.max(1));
        let target = s.renderer.create_target(width, height).map_err(js_err)?;
        let Inner { present, device, .. } = &mut *s;
        present.bind(device, &target.image_view);
        s.target = target;
        s.config.width = width;
        s.config.height = height;
        let Inner { surface, device, config, .. } = &*s;
        surface.configure(device, config);
        s.scene.settings.width = width;
        s.scene.settings.height = height;
        s.dirty = true;
        Ok(())
    }

    /// The first isosurface's level as `{level, sigma, min, max, mean, std}`, or null when no
    /// volume is drawn as an isosurface.
    #[wasm_bindgen(js_name = levelInfo)]
    pub fn level_info(&self) -> JsValue {
        let s = self.inner.borrow();
        let Some((_, l)) = scene::level_info(&s.scene) else { return JsValue::NULL };
        let o = js_sys::Object::new();
        for (k, v) in [("level", l.level as f64), ("sigma", l.sigma()), ("min", l.min as f64), ("max", l.max as f64), ("mean", l.mean), ("std", l.std)] {
            let _ = js_sys::Reflect::set(&o, &JsValue::from_str(k), &JsValue::from_f64(v));
        }
        o.into()
    }

    /// Sets the first isosurface's level in the data's units.
    #[wasm_bindgen(js_name = setLevel)]
    pub fn set_level(&self, level: f32) -> Result<(), JsValue> {
        let mut s = self.inner.borrow_mut();
        if scene::set_level(&mut s.scene, level) {
            s.sync().map_err(js_err)?;
        }
        Ok(())
    }

    /// Molecule representation (`auto`, `cartoon`, `ball-and-stick`, `licorice`,
    /// `space-filling`, `surface`) and colour (`chain`, `element`, `residue`, `b-factor`,
    /// `secondary-structure`, `rainbow`).
    #[wasm_bindgen(js_name = setMoleculeStyle)]
    pub fn set_molecule_style(&self, style: &str, color: &str) -> Result<(), JsValue> {
        let mut s = self.inner.borrow_mut();
        scene::set_molecule_style(&mut s.scene, style, color).map_err(js_err)?;
        s.sync().map_err(js_err)
    }

    /// Turns an effect on or off: `shadows`, `ao`.
    #[wasm_bindgen(js_name = setEffect)]
    pub fn set_effect(&self, name: &str, on: bool) -> Result<(), JsValue> {
        let mut s = self.inner.borrow_mut();
        match name {
            "shadows" => s.scene.settings.shadows = on,
            "ao" => s.scene.settings.ao.enabled = on,
            _ => return Err(js_err(format!("unknown effect {name:?} (shadows, ao)"))),
        }
        s.sync().map_err(js_err)
    }

    /// Whether an effect is on.
    pub fn effect(&self, name: &str) -> bool {
        let s = self.inner.borrow();
        match name {
            "shadows" => s.scene.settings.shadows,
            "ao" => s.scene.settings.ao.enabled,
            _ => false,
        }
    }

    /// Whether the scene holds a molecule (the page shows its menus then).
    #[wasm_bindgen(js_name = hasMolecules)]
    pub fn has_molecules(&self) -> bool {
        !self.inner.borrow().scene.molecules.is_empty()
    }

    /// Renders a frame now and resolves to its pixels: RGBA8, straight alpha, rows top to
    /// bottom, exactly what `vrt render` writes to its PNG (save PNG, tests).
    pub fn pixels(&self) -> js_sys::Promise {
        let inner = self.inner.clone();
        wasm_bindgen_futures::future_to_promise(async move {
            let (device, queue, color, w, h) = {
                let mut s = inner.borrow_mut();
                s.frame().map_err(js_err)?;
                (s.device.clone(), s.queue.clone(), s.target.color.clone(), s.target.width, s.target.height)
            };
            let read = RenderTarget::read_rgba8_async(&device, &queue, &color).await;
            // A failed read-back says why where the browser told (validation, a lost device).
            let px = read.map_err(|e| js_err(format!("{e}{}", inner.borrow().errors().err().map(|w| format!(" ({w})")).unwrap_or_default())))?;
            debug_assert_eq!(px.len(), (w * h * 4) as usize);
            Ok(js_sys::Uint8Array::from(&px[..]).into())
        })
    }

    /// Times `frames` frames after one warm-up, each rendered and waited for (the GPU queue
    /// done); resolves to the median wall time in milliseconds, as `vrt render --frames N`
    /// reports it natively.
    pub fn bench(&self, frames: u32) -> js_sys::Promise {
        let inner = self.inner.clone();
        wasm_bindgen_futures::future_to_promise(async move {
            let perf = web_sys::window().and_then(|w| w.performance()).ok_or_else(|| js_err("no performance clock"))?;
            let mut times = Vec::new();
            for i in 0..=frames.max(1) {
                let t0 = perf.now();
                let queue = {
                    let mut s = inner.borrow_mut();
                    s.target.reset_accumulation();
                    let Inner { renderer, prepared, target, scene, .. } = &mut *s;
                    renderer.render(prepared, target, &scene.camera, &scene.settings).map_err(js_err)?;
                    s.queue.clone()
                };
                done(&queue).await;
                if i > 0 {
                    times.push(perf.now() - t0);
                }
            }
            times.sort_by(|a, b| a.total_cmp(b));
            Ok(JsValue::from_f64(times[times.len() / 2]))
        })
    }
}

/// Resolves when the GPU has finished the work submitted to `queue` so far.
async fn done(queue: &wgpu::Queue) {
    let finished = vrt_gpu::util::Callback::default();
    let tx = finished.clone();
    queue.on_submitted_work_done(move || tx.set(()));
    finished.await;
}

impl Viewer {
    /// Applies a camera gesture (given the view's height in pixels) and redraws.
    fn gesture(&self, f: impl FnOnce(&mut CameraController, f32)) {
        let mut s = self.inner.borrow_mut();
        let h = s.target.height as f32;
        f(&mut s.controller, h);
        s.scene.camera = s.controller.camera;
        s.dirty = true;
    }
}
