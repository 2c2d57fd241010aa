//! vrt-viewer: interactive viewer for volumes and triangle meshes, rendered by vrt's wgpu compute
//! ray tracer on eframe's own wgpu device and shown as a texture in egui.
//!
//! ```text
//! vrt-viewer [OPTIONS] [FILE...]
//! ```
//! With no files it opens the default scene. FILEs are volumes (.mrc .map .ccp4 .dx .cube .nrrd
//! ...), atomic models (.pdb .cif), Wavefront .obj meshes and .toml scene files (a scene file
//! replaces the scene, the others are added). Files can also be dropped on the window or typed into the path field.

mod app;
mod level;
mod loader;
mod movie;
mod panels;
mod refine;
mod scene_util;
mod script;
mod shortcuts;
mod slice_state;
mod state;
mod stream_view;
mod tf_editor;
mod undo;

use std::path::PathBuf;
use std::sync::atomic::{AtomicI32, Ordering};
use std::sync::Arc;

use anyhow::{anyhow, bail, Context as _, Result};
use eframe::egui_wgpu::{WgpuSetup, WgpuSetupCreateNew};

const USAGE: &str = "\
vrt-viewer: interactive viewer for volumes and triangle meshes (vrt wgpu ray tracer)

USAGE: vrt-viewer [OPTIONS] [FILE...]

With no FILE the default scene (bucky ball and Spot the cow) opens. FILEs are volumes
(.mrc .map .ccp4 .mrcs, .dx, .cube .cub, .nrrd .nhdr, optionally .gz), atomic models (.pdb .ent
.cif .mmcif, optionally .gz), .obj meshes and .toml scene files.

KEYS: F1 panels, H help, S slice view, F fit, R reset view (the help window lists them all).

OPTIONS:
  --size WxH                 window size in points (default 1280x800)
  --hide-panels              start with the side panels hidden (F1 toggles)
  --no-gpu-timing            do not time frames with GPU timestamp queries
  --render-device own|shared own (default): the renderer opens a device of its own and each
                             frame is copied to the window, so egui never waits behind a long
                             frame and a lost device is replaced; shared: it renders on the
                             window's device (no copy; a lost device ends rendering)
  --screenshot-after N       scripted: render N frames after loading, then take the screenshot
  --screenshot PATH          scripted: save the render texture as PNG to PATH
  --synthetic-drag DX,DY     scripted: after the screenshot, orbit as if dragged by DX,DY pixels,
                             render N more frames and save PATH with suffix -after-drag.png
  --test-script SCRIPT       scripted: a script file, or inline steps separated by ';'
                             (wait-loaded, frames N, screenshot P, orbit DX DY, pan DX DY,
                             zoom D, open P, set K V, expect K V, fit, frame volume|mesh I,
                             click-on NAME [MS], expect-error, save-scene P, exit; see script.rs)
  --exit                     scripted: exit when the script is done (status 1 if a step failed)
  --bricks auto|never|always|streamed
                             volume storage (default auto); streamed: bricks stream into a GPU
                             cache of --gpu-memory while the view refines (a loading indicator
                             shows until nothing is missing)
  --gpu-memory SIZE          streamed: GPU brick cache per volume (default 2GiB; e.g. 512MiB)
  --host-cache SIZE          streamed: host cache of decoded bricks (default 1GiB)
  -h, --help                 this help

ENVIRONMENT:
  VRT_ADAPTER                pick the adapter by a substring of its name or its backend
  VRT_VIEWER_FRAME_LOG=1     log each frame's time (view, render call, GPU) to stderr
  WGPU_BACKEND               restrict wgpu backends (vulkan, gl, ...)
";

struct Args {
    app: state::Options,
    size: [f32; 2],
}

fn parse_args() -> Result<Args> {
    let mut inputs = Vec::new();
    let mut size = [1280.0f32, 800.0];
    let mut hide_panels = false;
    let mut gpu_timing = true;
    let mut own_device = true;
    let mut shot_after = None;
    let mut shot = None;
    let mut drag = None;
    let mut script_arg = None;
    let mut exit = false;
    let mut storage = vrt_gpu::StorageOptions::default();
    let mut it = std::env::args().skip(1);
    let value = |it: &mut dyn Iterator<Item = String>, flag: &str| it.next().ok_or_else(|| anyhow!("{flag} needs a value"));
    while let Some(a) = it.next() {
        let (flag, inline) = match a.split_once('=') {
            Some((f, v)) if f.starts_with("--") => (f.to_string(), Some(v.to_string())),
            _ => (a.clone(), None),
        };
        let val = |it: &mut dyn Iterator<Item = String>| -> Result<String> {
            match &inline {
                Some(v) => Ok(v.clone()),
                None => value(it, &flag),
            }
        };
        match flag.as_str() {
            "-h" | "--help" => {
                print!("{USAGE}");
                std::process::exit(0);
            }
            "--size" => {
                let v = val(&mut it)?;
                let (w, h) = v.split_once(['x', 'X', ',']).ok_or_else(|| anyhow!("--size wants WxH, got {v:?}"))?;
                size = [w.trim().parse().context("--size width")?, h.trim().parse().context("--size height")?];
                if !(size[0] >= 64.0 && size[1] >= 64.0) {
                    bail!("--size {v}: the window must be at least 64x64");
                }
            }
            "--hide-panels" => hide_panels = true,
            "--no-gpu-timing" => gpu_timing = false,
            "--render-device" => {
                own_device = match val(&mut it)?.as_str() {
                    "own" => true,
                    "shared" => false,
                    v => bail!("--render-device wants own or shared, got {v:?}"),
                }
            }
            "--screenshot-after" => shot_after = Some(val(&mut it)?.parse::<u32>().context("--screenshot-after wants a frame count")?),
            "--screenshot" => shot = Some(PathBuf::from(val(&mut it)?)),
            "--synthetic-drag" => {
                let v = val(&mut it)?;
                let (x, y) = v.split_once(',').ok_or_else(|| anyhow!("--synthetic-drag wants DX,DY, got {v:?}"))?;
                drag = Some((x.trim().parse::<f32>().context("--synthetic-drag DX")?, y.trim().parse::<f32>().context("--synthetic-drag DY")?));
            }
            "--test-script" => script_arg = Some(val(&mut it)?),
            "--exit" => exit = true,
            "--bricks" => {
                let v = val(&mut it)?;
                let Some(mode) = vrt_gpu::BrickMode::parse(&v) else { bail!("--bricks wants {}, got {v:?}", vrt_gpu::BrickMode::NAMES) };
                storage.mode = mode;
            }
            "--gpu-memory" => storage.stream.gpu_bytes = vrt_core::io::parse_bytes(&val(&mut it)?).map_err(|e| anyhow!("--gpu-memory: {e}"))?,
            "--host-cache" => storage.stream.host_bytes = vrt_core::io::parse_bytes(&val(&mut it)?).map_err(|e| anyhow!("--host-cache: {e}"))?,
            f if f.starts_with('-') && f.len() > 1 => bail!("unknown option {f}\n\n{USAGE}"),
            _ => inputs.push(PathBuf::from(a)),
        }
    }
    let mut steps = script::from_flags(shot_after, shot.as_deref(), drag);
    if let Some(s) = script_arg {
        let mut loaded = script::load(&s).map_err(|e| anyhow!("--test-script: {e}"))?;
        // A script that starts with `at-launch` runs from the first frame; others after loading.
        if loaded.first() == Some(&script::Step::AtLaunch) {
            loaded.remove(0);
        } else if steps.is_empty() {
            steps.push(script::Step::WaitLoaded);
        }
        steps.extend(loaded);
    }
    if exit {
        if steps.is_empty() {
            steps.push(script::Step::WaitLoaded);
            steps.push(script::Step::Frames(1));
        }
        if steps.last() != Some(&script::Step::Exit) {
            steps.push(script::Step::Exit);
        }
    }
    Ok(Args { app: state::Options { inputs, script: steps, hide_panels, gpu_timing, own_device, storage, exit_code: Arc::new(AtomicI32::new(0)) }, size })
}

/// Picks the adapter: `$VRT_ADAPTER` if set, else the best ranked one that can present to the
/// window (discrete GPU first, Vulkan/Metal/DX12 before GL), like `vrt_gpu::GpuContext`.
fn select_adapter(adapters: &[wgpu::Adapter], surface: Option<&wgpu::Surface<'_>>) -> Result<wgpu::Adapter, String> {
    let describe = |a: &wgpu::Adapter| vrt_gpu::describe_adapter(&a.get_info());
    let available = adapters.iter().map(describe).collect::<Vec<_>>().join("; ");
    let mut cands: Vec<wgpu::Adapter> = adapters.iter().filter(|a| surface.is_none_or(|s| a.is_surface_supported(s))).cloned().collect();
    if let Some(w) = std::env::var(vrt_gpu::context::ADAPTER_ENV).ok().filter(|s| !s.is_empty()) {
        let wl = w.to_lowercase();
        cands.retain(|a| {
            let i = a.get_info();
            i.name.to_lowercase().contains(&wl) || format!("{:?}", i.backend).to_lowercase() == wl
        });
        if cands.is_empty() {
            return Err(format!("no adapter that can draw to the window matches {}={w:?}; available: {available}", vrt_gpu::context::ADAPTER_ENV));
        }
    }
    cands.sort_by_key(|a| -vrt_gpu::context::rank(&a.get_info()));
    cands.into_iter().next().ok_or_else(|| format!("no adapter can draw to this window; available: {available}"))
}

fn main() {
    let _ = state::PROCESS_START.set(std::time::Instant::now());
    let args = match parse_args() {
        Ok(a) => a,
        Err(e) => {
            eprintln!("vrt-viewer: {e:#}");
            std::process::exit(2);
        }
    };
    let exit_code = args.app.exit_code.clone();
    let scripted = !args.app.script.is_empty();

    let mut options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_title("vrt viewer")
            .with_inner_size(args.size)
            .with_min_inner_size([64.0, 64.0])
            .with_drag_and_drop(true),
        renderer: eframe::Renderer::Wgpu,
        persist_window: false,
        ..Default::default()
    };
    // Device: the adapter's own limits (vrt binds more storage buffers than wgpu's defaults allow)
    // and timestamp queries when the adapter has them, so the viewer can show GPU time.
    let setup = WgpuSetupCreateNew {
        native_adapter_selector: Some(Arc::new(select_adapter)),
        device_descriptor: Arc::new(|adapter: &wgpu::Adapter| wgpu::DeviceDescriptor {
            label: Some("vrt-viewer"),
            required_features: vrt_gpu::context::wanted_features(adapter),
            required_limits: adapter.limits(),
            memory_hints: wgpu::MemoryHints::Performance,
            ..Default::default()
        }),
        ..WgpuSetupCreateNew::without_display_handle()
    };
    options.wgpu_options.wgpu_setup = WgpuSetup::CreateNew(setup);
    if scripted {
        // Do not wait for vsync in test runs.
        options.wgpu_options.surface.present_mode = wgpu::PresentMode::AutoNoVsync;
    }

    let app_opts = args.app;
    let r = eframe::run_native("vrt viewer", options, Box::new(move |cc| Ok(Box::new(state::ViewerApp::new(cc, app_opts)))));
    if let Err(e) = r {
        eprintln!("vrt-viewer: cannot open the window: {e}");
        std::process::exit(2);
    }
    exit(exit_code.load(Ordering::SeqCst));
}

/// Ends the process with `code`. When a background thread may still be inside the GPU driver
/// ([`state::THREADS_IN_DRIVER`]), the C exit handlers are skipped (`_exit`): the driver's
/// teardown under a running thread is what crashed. Rust's own buffers are flushed first.
fn exit(code: i32) -> ! {
    use std::io::Write;
    let _ = std::io::stdout().flush();
    let _ = std::io::stderr().flush();
    #[cfg(unix)]
    if state::THREADS_IN_DRIVER.load(Ordering::SeqCst) {
        // SAFETY: `_exit` only ends the process; nothing runs after it.
        unsafe { libc::_exit(code) }
    }
    std::process::exit(code)
}
