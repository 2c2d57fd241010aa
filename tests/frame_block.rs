//! The frame block bound as a uniform buffer (every GPU) and as a read-only storage buffer (CPU
//! adapters, where lavapipe would otherwise compile the megakernel again for each scene's frame
//! values: `vrt_gpu::FrameBlock`) renders the same picture, bit for bit.
//!
//! One test in its own binary: it switches the block with `VRT_FRAME_BLOCK`, which
//! `Renderer::new` reads, so no other test may create a renderer meanwhile.

mod common;

use common::*;
use vrt::FrameBlock;

#[test]
fn uniform_and_storage_frame_blocks_render_the_same_picture() {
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
}
