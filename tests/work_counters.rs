//! `Renderer::work_counters`: the uncounted kernel (the default, what the viewer, the page and
//! `vrt render` run: no workgroup memory, atomics or barriers) draws exactly what the counting
//! kernel the other tests use draws, counts nothing but the lost boxes, and counts those the same.

mod common;

use common::*;
use glam::{Mat4, Vec3};

/// Renders `scene` once with counting on or off: (colour buffer, counters, lost-box pixels).
fn render(counting: bool, scene: &vrt::Scene) -> (Vec<[f32; 4]>, vrt::gpu::WorkCounters, u32) {
    let g = gpu();
    let mut r = vrt::Renderer::new(&g.device, &g.queue).expect("renderer");
    r.work_counters = counting;
    let p = r.prepare(scene).expect("prepare");
    let mut t = r.create_target(scene.settings.width, scene.settings.height).expect("target");
    t.clear_stats(&g.queue);
    r.render(&p, &mut t, &scene.camera, &scene.settings).expect("render");
    let c = t.read_color(&g.device, &g.queue).expect("colour");
    let n = t.read_counters(&g.device, &g.queue).expect("counters");
    let lost = t.read_lost_box_pixels(&g.device, &g.queue).expect("lost boxes");
    (c, n, lost)
}

#[test]
fn the_uncounted_kernel_draws_the_default_scene_bit_for_bit_and_counts_nothing() {
    let mut s = vrt::default_scene();
    s.settings.width = 64;
    s.settings.height = 48;
    let (on, counted, _) = render(true, &s);
    let (off, uncounted, _) = render(false, &s);
    assert!(counted.samples > 0 && counted.bvh_nodes > 0 && counted.prims_tested > 0, "the counting kernel counted {counted:?}");
    assert_eq!(uncounted, vrt::gpu::WorkCounters::default(), "the uncounted kernel wrote counters");
    let differ = on.iter().zip(&off).filter(|(a, b)| a.iter().zip(b.iter()).any(|(x, y)| x.to_bits() != y.to_bits())).count();
    assert_eq!(differ, 0, "{differ} of {} pixels differ between the counted and the uncounted kernel", on.len());
}

#[test]
fn the_uncounted_kernel_still_reports_lost_boxes() {
    // Ten boxes overlapping at one point: more than one interval list holds (8).
    let mut s = analytic_scene(16);
    s.camera.eye = Vec3::new(0.0, 0.0, 60.0);
    for _ in 0..10 {
        s.add_volume(constant_volume(4, 1.0), Mat4::IDENTITY, constant_tf(0.08, [1.0, 0.5, 0.2]));
    }
    let (on, _, lost_on) = render(true, &s);
    let (off, _, lost_off) = render(false, &s);
    assert!(lost_on >= 16, "{lost_on} pixels lost boxes with counting on; the centre 4x4 meets all ten");
    assert_eq!(lost_off, lost_on, "lost-box pixels without counting against with");
    assert!(on.iter().zip(&off).all(|(a, b)| a == b), "the pictures differ");
}
