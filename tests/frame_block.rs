//! The frame blocks (the scene block `frame` and the per-view block `view`, `vrt_gpu::layout`)
//! bound as uniform buffers (every GPU) and as read-only storage buffers (CPU adapters, where
//! lavapipe would otherwise compile the megakernel again for each scene's frame values:
//! `vrt_gpu::FrameBlock`) render the same picture, bit for bit. (Their layouts against naga:
//! crates/vrt-gpu/tests/gpu_layout.rs.)
//!
//! So does the primary pass with another workgroup shape (`VRT_WORKGROUP`, an experiment knob of
//! `vrt bench`).
//!
//! One test in its own binary: it switches the block with `VRT_FRAME_BLOCK` and the shape with
//! `VRT_WORKGROUP`, which `Renderer::new` reads, so no other test may create a renderer meanwhile.

mod common;

use common::*;
use vrt::FrameBlock;

#[test]
fn frame_blocks_and_workgroup_shapes_render_the_same_picture() {
    let g = gpu();
    assert!(std::env::var_os("VRT_FRAME_BLOCK").is_none(), "run without VRT_FRAME_BLOCK set");
    let cpu = g.info().device_type == wgpu::DeviceType::Cpu;
    let auto = FrameBlock::for_device(&g.device);
    assert_eq!(auto, if cpu { FrameBlock::StorageBuffer } else { FrameBlock::UniformBuffer });

    // The default scene: a mesh inside a volume, lit, shadowed, with AO.
    let mut scene = vrt::default_scene();
    scene.settings.width = 64;
    scene.settings.height = 48;
    let mut images = Vec::new();
    for (value, block) in [("uniform", FrameBlock::UniformBuffer), ("storage", FrameBlock::StorageBuffer)] {
        std::env::set_var("VRT_FRAME_BLOCK", value);
        assert_eq!(FrameBlock::for_device(&g.device), block);
        let r = renderer();
        images.push(render_color(&r, &scene));
    }
    std::env::remove_var("VRT_FRAME_BLOCK");
    let bg = scene.settings.background;
    let covered = images[0].iter().filter(|c| (0..3).any(|k| (c[k] - bg[k]).abs() > 2.0 / 255.0)).count();
    assert!(covered > images[0].len() / 10, "the default scene covers only {covered} of {} pixels", images[0].len());
    let differ = images[0].iter().zip(&images[1]).filter(|(a, b)| a != b).count();
    assert_eq!(differ, 0, "{differ} of {} pixels differ between the uniform and the storage frame block", images[0].len());

    // Workgroup shapes: a volume with structure (a bump), at a size no shape divides.
    let mut s = analytic_scene(37);
    s.add_volume(
        field("bump", 24, |x, y, z| (-((x as f32 - 11.0).powi(2) + (y as f32 - 12.5).powi(2) + (z as f32 - 9.0).powi(2)) / 30.0).exp()),
        scale(1.0),
        constant_tf(0.2, [1.0, 0.6, 0.3]),
    );
    s.volume_instances[0].transfer = vrt::TransferFunction::grey(0.0, 1.0, 0.3);
    let mut shapes = Vec::new();
    for wg in ["8x8", "16x4", "32x1"] {
        std::env::set_var("VRT_WORKGROUP", wg);
        let r = renderer();
        shapes.push(render_color(&r, &s));
    }
    std::env::remove_var("VRT_WORKGROUP");
    assert!(shapes[0].iter().filter(|c| c[3] > 0.05).count() > 50, "the bump is visible");
    for (k, wg) in ["16x4", "32x1"].iter().enumerate() {
        let differ = shapes[0].iter().zip(&shapes[k + 1]).filter(|(a, b)| a != b).count();
        assert_eq!(differ, 0, "{differ} pixels differ between workgroups of 8x8 and {wg}");
    }
    std::env::set_var("VRT_WORKGROUP", "64x32");
    let e = vrt::Renderer::new(&g.device, &g.queue).err().expect("64x32 = 2048 invocations is refused").to_string();
    std::env::remove_var("VRT_WORKGROUP");
    assert!(e.contains("VRT_WORKGROUP"), "{e}");
}
