//! A device held to WebGPU's default of 8 storage buffers per shader stage (the limit a browser
//! grants; `vrt_gpu::scene_gpu::budget`): with uniform frame blocks, as on the web, the renderer
//! makes every pass's pipeline layout (wgpu checks each against the limit), the denoiser's and
//! the figure pass's pipelines, and renders the default scene equal bit for bit to the default
//! device's picture. With storage frame blocks (what CPU adapters use natively) the path pass
//! needs 10 and the renderer is refused up front with the pipeline's name, not by a wgpu panic.
//!
//! One test in its own binary: it switches `VRT_FRAME_BLOCK`, which `Renderer::new` reads, so
//! no other test may create a renderer meanwhile. The default scene at 64 x 48 is the picture
//! tests/frame_block.rs renders with both blocks, so lavapipe's shader cache holds its pipelines.

mod common;

use common::*;

/// A device on the test adapter with `max_storage_buffers_per_shader_stage` lowered to `n`.
fn device_with_storage_limit(n: u32) -> (wgpu::Device, wgpu::Queue) {
    let g = gpu();
    let limits = wgpu::Limits { max_storage_buffers_per_shader_stage: n, ..g.adapter.limits() };
    let desc = wgpu::DeviceDescriptor {
        label: Some("vrt budget test"),
        required_features: vrt::gpu::context::wanted_features(&g.adapter),
        required_limits: limits,
        experimental_features: wgpu::ExperimentalFeatures::disabled(),
        memory_hints: wgpu::MemoryHints::Performance,
        trace: wgpu::Trace::Off,
    };
    pollster::block_on(g.adapter.request_device(&desc)).expect("a device with fewer storage buffers per stage")
}

fn render(r: &vrt::Renderer, device: &wgpu::Device, queue: &wgpu::Queue, scene: &vrt::Scene) -> Vec<[f32; 4]> {
    let p = r.prepare(scene).expect("prepare");
    let mut t = r.create_target(scene.settings.width, scene.settings.height).expect("target");
    r.render(&p, &mut t, &scene.camera, &scene.settings).expect("render");
    t.read_color(device, queue).expect("read back")
}

#[test]
fn the_web_budget_builds_every_pass_and_renders_the_same_picture() {
    assert!(std::env::var_os("VRT_FRAME_BLOCK").is_none(), "run without VRT_FRAME_BLOCK set");
    let g = gpu();
    let mut scene = vrt::default_scene();
    scene.settings.width = 64;
    scene.settings.height = 48;
    let reference = render(&renderer(), &g.device, &g.queue, &scene);

    let (device, queue) = device_with_storage_limit(8);
    assert_eq!(device.limits().max_storage_buffers_per_shader_stage, 8);
    std::env::set_var("VRT_FRAME_BLOCK", "uniform");
    let r = vrt::Renderer::new(&device, &queue).expect("every pass fits 8 storage buffers with uniform frame blocks");
    vrt::gpu::passes::denoise::Denoiser::new(&device).expect("the denoiser's pipelines");
    vrt::gpu::passes::figure::FigurePass::new(&device).expect("the figure pass's pipeline");
    let image = render(&r, &device, &queue, &scene);
    drop(r);

    std::env::set_var("VRT_FRAME_BLOCK", "storage");
    let refused = vrt::Renderer::new(&device, &queue).err().expect("the path pass needs 10 storage buffers with storage frame blocks");
    std::env::remove_var("VRT_FRAME_BLOCK");
    let msg = refused.to_string();
    assert!(msg.contains("path trace") && msg.contains("10 storage buffers") && msg.contains("limit of 8"), "{msg}");

    let bg = scene.settings.background;
    let covered = reference.iter().filter(|c| (0..3).any(|k| (c[k] - bg[k]).abs() > 2.0 / 255.0)).count();
    assert!(covered > reference.len() / 10, "the default scene covers only {covered} of {} pixels", reference.len());
    let differ = reference.iter().zip(&image).filter(|(a, b)| a != b).count();
    assert_eq!(differ, 0, "{differ} of {} pixels differ between the default device and the 8-storage-buffer one", image.len());
}
