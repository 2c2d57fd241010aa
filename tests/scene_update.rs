//! `Renderer::update` rewrites only what changed, and what it leaves is what a fresh `prepare`
//! would have made: the picture after an update equals a fresh upload's exactly (0 of 255 per
//! channel), and the GPU buffers it did not name are byte-identical to before.

mod common;

use common::*;
use glam::{Mat4, Vec3};
use vrt::gpu::scene_gpu::lut_entries;
use vrt::gpu::GpuWrite;
use vrt::{ControlPoint, Isosurface, Light, Scene, TransferFunction};

/// Two volumes of equal dimensions (the case the viewer's old lookup by dimensions got wrong),
/// side by side, each with its own transfer function.
fn two_volumes() -> Scene {
    let mut s = analytic_scene(48);
    let ramp = |name: &str, k: f32| {
        let n = 12u32;
        let data: Vec<f32> = (0..n * n * n).map(|i| k * ((i % n) as f32 / (n - 1) as f32)).collect();
        let mut v = constant_volume(n, 0.0);
        v.name = name.into();
        v.data = vrt::VoxelData::F32(data);
        v.stats = vrt::VolumeStats::compute(&v.data);
        v
    };
    let tf = |rgb: [f32; 3]| {
        TransferFunction::new(vec![
            ControlPoint { value: 0.0, rgba: [rgb[0], rgb[1], rgb[2], 0.0], albedo: None },
            ControlPoint { value: 1.0, rgba: [rgb[0], rgb[1], rgb[2], 0.6], albedo: None },
        ])
    };
    s.add_volume(ramp("a", 1.0), Mat4::from_translation(Vec3::new(-0.6, 0.0, 0.0)), tf([1.0, 0.2, 0.2]));
    s.add_volume(ramp("b", 1.0), Mat4::from_translation(Vec3::new(0.6, 0.0, 0.0)), tf([0.2, 0.2, 1.0]));
    s.lights.push(Light::Directional { direction: Vec3::new(0.0, 0.0, -1.0), color: [1.0; 3], intensity: 1.0 });
    s
}

fn render(r: &vrt::Renderer, p: &vrt::PreparedScene, s: &Scene) -> Vec<u8> {
    let g = gpu();
    let mut t = r.create_target(s.settings.width, s.settings.height).unwrap();
    r.render(p, &mut t, &s.camera, &s.settings).unwrap();
    t.read_rgba8(&g.device, &g.queue).unwrap()
}

fn luts(p: &vrt::PreparedScene) -> Vec<[f32; 4]> {
    let g = gpu();
    let b = p.lut_buffer().read(&g.device, &g.queue).unwrap();
    bytemuck::cast_slice(&b).to_vec()
}

fn cells(p: &vrt::PreparedScene) -> Vec<u32> {
    let g = gpu();
    let b = p.macrocell_buffer().read(&g.device, &g.queue).unwrap();
    bytemuck::cast_slice(&b).to_vec()
}

#[test]
fn one_transfer_function_of_two_same_sized_volumes_rewrites_only_its_lut() {
    let r = shared_renderer();
    let mut s = two_volumes();
    let mut p = r.prepare(&s).unwrap();
    let (lut0, cells0) = (luts(&p), cells(&p));
    let n = vrt::gpu::scene_gpu::LUT_SIZE;
    assert_eq!(lut0.len(), 2 * n);
    let first_cell_1 = p.states()[1].first_macrocell as usize;

    // A second instance's new function: opaque green from 0.5 up (its low half becomes empty).
    let tf = TransferFunction::new(vec![
        ControlPoint { value: 0.0, rgba: [0.0; 4], albedo: None },
        ControlPoint { value: 0.5, rgba: [0.0, 1.0, 0.0, 0.0], albedo: None },
        ControlPoint { value: 1.0, rgba: [0.0, 1.0, 0.0, 0.9], albedo: None },
    ]);
    s.volume_instances[1].transfer = tf.clone();
    let u = r.update(&mut p, &s).unwrap();
    assert_eq!(u.writes, vec![GpuWrite::Lut(1), GpuWrite::VolumeInfo(1), GpuWrite::Classify(1)]);

    let (lut1, cells1) = (luts(&p), cells(&p));
    assert_eq!(lut1[..n], lut0[..n], "the first instance's LUT was rewritten");
    assert_eq!(lut1[n..], lut_entries(&tf)[..], "the second instance's LUT is not the new function's");
    assert_eq!(cells1[..first_cell_1], cells0[..first_cell_1], "the first instance's macrocells changed");
    assert_ne!(cells1[first_cell_1..], cells0[first_cell_1..], "the second instance's macrocells were not reclassified");

    // The updated upload draws what a fresh one draws, to the byte.
    let fresh = r.prepare(&s).unwrap();
    assert_eq!(render(r, &p, &s), render(r, &fresh, &s));
    // Nothing changed: nothing written.
    assert!(r.update(&mut p, &s).unwrap().is_empty());
}

#[test]
fn display_lights_and_structure_changes() {
    let r = shared_renderer();
    let mut s = two_volumes();
    s.volume_instances[0].display.isosurfaces = vec![Isosurface::new(0.5)];
    let mut p = r.prepare(&s).unwrap();

    // A new level with the same count: levels, their materials, and that instance's cells.
    s.volume_instances[0].display.isosurfaces[0].level = 0.7;
    let u = r.update(&mut p, &s).unwrap();
    assert_eq!(u.writes, vec![GpuWrite::Isosurfaces, GpuWrite::Materials, GpuWrite::Classify(0)]);
    assert_eq!(render(r, &p, &s), render(r, &r.prepare(&s).unwrap(), &s));

    // DVR off on the second: its LUT (now zero), record and cells.
    s.volume_instances[1].display.dvr = false;
    assert_eq!(r.update(&mut p, &s).unwrap().writes, vec![GpuWrite::Lut(1), GpuWrite::VolumeInfo(1), GpuWrite::Classify(1)]);
    assert_eq!(render(r, &p, &s), render(r, &r.prepare(&s).unwrap(), &s));

    // A light's intensity: the light buffer only.
    s.lights[0] = Light::Directional { direction: Vec3::new(0.0, 0.0, -1.0), color: [1.0; 3], intensity: 0.5 };
    assert_eq!(r.update(&mut p, &s).unwrap().writes, vec![GpuWrite::Lights]);

    // A moved instance, a second isosurface, a new light: a new upload.
    s.volume_instances[1].transform = Mat4::from_translation(Vec3::new(0.5, 0.1, 0.0));
    assert!(r.update(&mut p, &s).unwrap().is_full());
    s.volume_instances[0].display.isosurfaces.push(Isosurface::new(0.9));
    assert!(r.update(&mut p, &s).unwrap().is_full());
    s.lights.push(s.lights[0]);
    assert!(r.update(&mut p, &s).unwrap().is_full());
    assert_eq!(render(r, &p, &s), render(r, &r.prepare(&s).unwrap(), &s));
}

#[test]
fn render_follows_the_step_size_without_another_call() {
    // The march step is `settings.step_size` at render time (it used to be the value at
    // prepare time unless `apply_settings` was called).
    let r = shared_renderer();
    let mut s = two_volumes();
    // A narrow opaque band of values: how many samples land in it depends on the step.
    let band = TransferFunction::new(vec![
        ControlPoint { value: 0.0, rgba: [1.0, 1.0, 1.0, 0.0], albedo: None },
        ControlPoint { value: 0.45, rgba: [1.0, 1.0, 1.0, 0.0], albedo: None },
        ControlPoint { value: 0.5, rgba: [1.0, 1.0, 1.0, 0.95], albedo: None },
        ControlPoint { value: 0.55, rgba: [1.0, 1.0, 1.0, 0.0], albedo: None },
        ControlPoint { value: 1.0, rgba: [1.0, 1.0, 1.0, 0.0], albedo: None },
    ]);
    s.volume_instances[0].transfer = band;
    // Values rising along the view direction (z), so each ray crosses the band.
    let n = 12u32;
    let v = &mut s.volumes[0];
    v.data = vrt::VoxelData::F32((0..n * n * n).map(|i| (i / (n * n)) as f32 / (n - 1) as f32).collect());
    v.stats = vrt::VolumeStats::compute(&v.data);
    s.settings.adaptive_step = 0.0;
    let p = r.prepare(&s).unwrap();
    s.settings.step_size = 2.0;
    let coarse_updated = render(r, &p, &s);
    let coarse_fresh = render(r, &r.prepare(&s).unwrap(), &s);
    assert_eq!(coarse_updated, coarse_fresh);
    s.settings.step_size = 0.25;
    assert_ne!(render(r, &p, &s), coarse_fresh, "the step size has no effect");
}
