//! The render worker of an own device (issue 29: a viewer that never blocks).
//!
//! A frame's whole GPU work runs on this thread: `Renderer::render` (which compiles a pipeline
//! specialisation the first time it is used: on lavapipe that took up to a minute for a
//! lit-DVR variant, which used to freeze the window), then the copy of the finished image into a
//! mappable buffer and the wait for it. The UI thread lends the worker the uploaded scene and the
//! render target for the frame ([`Job`]) and gets them back with the pixels ([`Done`]); while a
//! frame is out, scene changes wait in the CPU scene and the newest state is rendered once the
//! frame is back (so the newest request replaces the older ones, and nothing queues up).
//!
//! egui never touches the renderer's device (the window has its own), so its painting is never
//! queued behind a long compute frame.

use std::sync::mpsc::{channel, Receiver, Sender};
use std::sync::Arc;
use std::time::{Duration, Instant};

use vrt_core::{Camera, RenderSettings};
use vrt_gpu::{PreparedScene, RenderTarget};

/// A frame to render: everything it needs, lent by the UI thread.
pub struct Job {
    pub renderer: Arc<vrt_gpu::Renderer>,
    pub prepared: PreparedScene,
    pub target: RenderTarget,
    pub camera: Camera,
    pub settings: RenderSettings,
    pub full: bool,
    pub scale: f32,
    pub submitted: Instant,
    /// Test hook (`set debug-slow-render MS`): the worker takes this much longer, as a slow
    /// frame on a software rasteriser would.
    pub extra_ms: u64,
    /// Save PNG: the frame is written to this file (straight alpha, the target's own size)
    /// instead of being shown.
    pub save: Option<std::path::PathBuf>,
}

/// A finished frame: the lent scene and target back, with the frame's pixels (premultiplied
/// RGBA8, rows top to bottom, no padding) or what went wrong.
pub struct Done {
    pub prepared: PreparedScene,
    pub target: RenderTarget,
    pub full: bool,
    pub scale: f32,
    pub submitted: Instant,
    pub result: Result<(vrt_gpu::FrameInfo, Vec<u8>), String>,
    /// A Save PNG job: the file written (or why not).
    pub saved: Option<Result<String, String>>,
}

/// The worker thread and its two channels; the thread ends when this goes (its job channel
/// closes), e.g. when the renderer is restarted on a new device. [`Worker::shutdown`] also waits
/// for it: a process that exits while the thread is inside the driver (a frame out on a
/// software rasteriser) can crash in the driver's exit handlers.
pub struct Worker {
    jobs: Option<Sender<Job>>,
    done: Receiver<Done>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl Worker {
    pub fn spawn(device: wgpu::Device, queue: wgpu::Queue, repaint: egui::Context) -> Result<Self, String> {
        let (jobs, job_rx) = channel::<Job>();
        let (done_tx, done) = channel();
        let thread = std::thread::Builder::new()
            .name("vrt-render".into())
            .spawn(move || {
                for job in job_rx {
                    let d = run(job, &device, &queue);
                    if done_tx.send(d).is_err() {
                        return;
                    }
                    repaint.request_repaint();
                }
            })
            .map_err(|e| format!("cannot start the render thread: {e}"))?;
        Ok(Self { jobs: Some(jobs), done, thread: Some(thread) })
    }

    pub fn send(&self, job: Job) -> Result<(), String> {
        self.jobs.as_ref().ok_or("the render thread was shut down")?.send(job).map_err(|_| "the render thread has ended".to_string())
    }

    /// Ends the thread: no new job goes out, the one it runs finishes (a Save PNG is written to
    /// the end). Waits up to `limit`; returns whether the thread has ended.
    pub fn shutdown(&mut self, limit: Duration) -> bool {
        self.jobs = None;
        let Some(t) = self.thread.take() else { return true };
        let t0 = Instant::now();
        let mut told = false;
        while !t.is_finished() {
            if t0.elapsed() > limit {
                eprintln!("vrt-viewer: the render thread is still busy after {:.0} s; exiting without it", limit.as_secs_f64());
                return false;
            }
            if !told && t0.elapsed() > Duration::from_secs(1) {
                eprintln!("vrt-viewer: waiting for the frame on the render thread to finish");
                told = true;
            }
            // Results the UI will not take: dropping them frees their buffers on this thread.
            while self.done.try_recv().is_ok() {}
            std::thread::sleep(Duration::from_millis(10));
        }
        let _ = t.join();
        true
    }

    pub fn try_recv(&self) -> Option<Done> {
        self.done.try_recv().ok()
    }
}

fn run(job: Job, device: &wgpu::Device, queue: &wgpu::Queue) -> Done {
    let Job { renderer, prepared, mut target, camera, settings, full, scale, submitted, extra_ms, save } = job;
    if extra_ms > 0 {
        std::thread::sleep(Duration::from_millis(extra_ms));
    }
    let rendered = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| renderer.render(&prepared, &mut target, &camera, &settings)));
    // The renderer goes back before the frame is reported, so the UI thread holds it alone again.
    drop(renderer);
    let rendered = match rendered {
        Ok(Ok(info)) => Ok(info),
        Ok(Err(e)) => Err(format!("render failed: {e}")),
        Err(p) => Err(format!("render failed: panic: {}", crate::loader::panic_text(&p))),
    };
    if let Some(path) = save {
        let saved = rendered.clone().and_then(|_| save_png(device, queue, &target, &path));
        return Done { prepared, target, full, scale, submitted, result: rendered.map(|i| (i, Vec::new())), saved: Some(saved) };
    }
    let result = rendered.and_then(|info| read_back(device, queue, &target.image, [target.width, target.height]).map(|px| (info, px)));
    Done { prepared, target, full, scale, submitted, result, saved: None }
}

/// Writes the target's frame as a PNG (straight alpha); returns the file's absolute path.
fn save_png(device: &wgpu::Device, queue: &wgpu::Queue, t: &RenderTarget, path: &std::path::Path) -> Result<String, String> {
    let rgba = t.read_rgba8(device, queue).map_err(|e| e.to_string())?;
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    }
    image::save_buffer_with_format(path, &rgba, t.width, t.height, image::ExtendedColorType::Rgba8, image::ImageFormat::Png)
        .map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf()).display().to_string())
}

/// Copies `image` into a mappable buffer and reads it (blocking: runs on the worker).
pub fn read_back(device: &wgpu::Device, queue: &wgpu::Queue, image: &wgpu::Texture, [w, h]: [u32; 2]) -> Result<Vec<u8>, String> {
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
    let (tx, rx) = channel();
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
