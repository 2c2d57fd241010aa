//! Empty-space skipping: the GPU macrocell classification against the CPU reference, and the
//! image with and without skipping the same within 1/255 per channel. The adaptive step: close
//! to the fixed-step image (stated metric below) with fewer samples.

mod common;

use common::*;
use glam::{Mat4, Vec3};
use vrt::{Camera, ControlPoint, Light, TransferFunction};

fn scene(n: u32) -> vrt::Scene {
    let mut s = vrt::Scene::default();
    let v = vrt::synthetic::gaussian_atoms(n, 150, 3);
    let tf = TransferFunction::new(vec![
        ControlPoint { value: 0.0, rgba: [0.0; 4], albedo: None },
        ControlPoint { value: 0.3, rgba: [0.3, 0.5, 1.0, 0.0], albedo: None },
        ControlPoint { value: 0.6, rgba: [0.9, 0.7, 0.4, 0.3], albedo: None },
        ControlPoint { value: 1.2, rgba: [1.0, 0.9, 0.8, 0.9], albedo: None },
    ]);
    s.add_volume(v, Mat4::from_scale(Vec3::splat(2.0)), tf);
    s.add_mesh(vrt::synthetic::torus(0.5, 0.1, 48, 16, flat([0.3, 0.8, 0.4], 0.5)), Mat4::from_rotation_x(0.4));
    s.lights.push(Light::Directional { direction: Vec3::new(-0.3, -1.0, -0.4).normalize(), color: [1.0; 3], intensity: 1.0 });
    s.camera = Camera::look_at(Vec3::new(0.5, 0.6, 3.4), Vec3::ZERO, Vec3::Y, 40.0);
    s.settings.width = 64;
    s.settings.height = 48;
    s.settings.background = [0.0; 4];
    s
}

/// Low-opacity haze over most of the value range, dense only at the top: a transfer function
/// like those used for cryo-EM maps with a faint envelope around the high-density core.
fn haze_transfer() -> TransferFunction {
    TransferFunction::new(vec![
        ControlPoint { value: 0.0, rgba: [0.0; 4], albedo: None },
        ControlPoint { value: 0.15, rgba: [0.3, 0.5, 1.0, 0.02], albedo: None },
        ControlPoint { value: 0.7, rgba: [0.4, 0.6, 1.0, 0.03], albedo: None },
        ControlPoint { value: 0.9, rgba: [0.9, 0.7, 0.4, 0.5], albedo: None },
        ControlPoint { value: 1.2, rgba: [1.0, 0.9, 0.8, 0.9], albedo: None },
    ])
}

#[test]
fn skipping_does_not_change_the_image() {
    let r = shared_renderer();
    let mut s = scene(48);
    s.settings.adaptive_step = 0.0;
    s.settings.empty_space_skipping = false;
    let a = render_color(r, &s);
    s.settings.empty_space_skipping = true;
    let b = render_color(r, &s);
    let worst = a.iter().zip(&b).flat_map(|(x, y)| (0..4).map(move |k| (x[k] - y[k]).abs())).fold(0.0f32, f32::max);
    assert!(worst <= 1.0 / 255.0, "skipping changed a channel by {worst} (> 1/255)");
    // ...and the scene really has both empty and occupied space on screen.
    let lit = a.iter().filter(|c| c[3] > 0.05).count();
    assert!(lit > 100 && lit < a.len(), "{lit} of {} pixels show the volume", a.len());
}

#[test]
fn gpu_macrocells_match_cpu_reference_and_follow_transfer_changes() {
    let g = gpu();
    let r = shared_renderer();
    let s = scene(40);
    let mut p = r.prepare(&s).unwrap();
    let read = |p: &vrt::PreparedScene| -> Vec<u32> {
        let b = p.macrocell_buffer().read(&g.device, &g.queue).unwrap();
        bytemuck::cast_slice(&b).to_vec()
    };
    let v = &s.volumes[0];
    let ranges = vrt::gpu::scene_gpu::macrocell_ranges(v);
    let check = |gpu_cells: &[u32], tf: &TransferFunction| {
        let cpu = vrt::gpu::scene_gpu::classify(&ranges, &vrt::gpu::scene_gpu::lut_entries(tf), tf);
        let n = cpu.len();
        // Cells hold the largest extinction in their range as f32 bits, > 0 when occupied; the
        // GPU's empty cells hold minus their distance to an occupied cell (tests/skip_walk.rs),
        // the CPU reference's 0.
        let sigma = |c: u32| f32::from_bits(c).max(0.0);
        let differ = cpu.iter().zip(&gpu_cells[..n]).filter(|(&a, &b)| (sigma(a) > 0.0) != (sigma(b) > 0.0)).count();
        // The GPU works on f16 texels; only cells at a threshold may differ.
        assert!(differ * 100 <= n, "{differ} of {n} cells differ from the CPU classification");
        let off = cpu.iter().zip(&gpu_cells[..n]).filter(|(&a, &b)| (sigma(a) - sigma(b)).abs() > 0.02 * sigma(a).max(sigma(b)) + 1e-4).count();
        assert!(off * 100 <= n, "{off} of {n} cells have a maximum extinction off the CPU's by more than 2%");
        let occ = gpu_cells[..n].iter().filter(|&&c| sigma(c) > 0.0).count();
        (occ, n)
    };
    let (occ, n) = check(&read(&p), &s.volume_instances[0].transfer);
    assert!(occ > 0 && occ < n, "{occ} of {n} cells occupied: the test needs both kinds");
    // A transfer function opaque only at the very top leaves fewer cells occupied.
    let tf2 = TransferFunction::new(vec![
        ControlPoint { value: 0.0, rgba: [0.0; 4], albedo: None },
        ControlPoint { value: 1.0, rgba: [0.0; 4], albedo: None },
        ControlPoint { value: 1.3, rgba: [1.0, 1.0, 1.0, 1.0], albedo: None },
    ]);
    r.set_transfer(&mut p, 0, &tf2).unwrap();
    let (occ2, _) = check(&read(&p), &tf2);
    assert!(occ2 < occ, "higher threshold should occupy fewer cells: {occ2} vs {occ}");
}

/// The adaptive step marches low-extinction macrocells coarser. Metric, on a volume whose
/// transfer function has a faint haze below a dense core: against the fixed-step image, mean
/// absolute error per channel <= 0.25/255 and worst channel <= 4/255, with at least 5% fewer
/// samples (the haze-only cells are marched in longer steps).
#[test]
fn adaptive_step_stays_close_to_the_fixed_step_image_with_fewer_samples() {
    let r = shared_renderer();
    let mut s = scene(48);
    s.volume_instances[0].transfer = haze_transfer();
    s.settings.adaptive_step = 0.0;
    let (a, na) = render_color_and_samples(r, &s);
    s.settings.adaptive_step = vrt::settings::DEFAULT_ADAPTIVE_STEP;
    let (b, nb) = render_color_and_samples(r, &s);
    let diffs: Vec<f32> = a.iter().zip(&b).flat_map(|(x, y)| (0..4).map(move |k| (x[k] - y[k]).abs())).collect();
    let mean = diffs.iter().sum::<f32>() / diffs.len() as f32;
    let worst = diffs.iter().cloned().fold(0.0f32, f32::max);
    assert!(mean <= 0.25 / 255.0 && worst <= 4.0 / 255.0, "adaptive step: mean error {:.3}/255, worst {:.3}/255", mean * 255.0, worst * 255.0);
    assert!((nb as f64) < 0.95 * na as f64, "adaptive step took {nb} samples against {na} fixed");
    // Without skipping there are no macrocells to size steps by: the fixed-step image exactly.
    s.settings.empty_space_skipping = false;
    let (c, _) = render_color_and_samples(r, &s);
    let worst_noskip = a.iter().zip(&c).flat_map(|(x, y)| (0..4).map(move |k| (x[k] - y[k]).abs())).fold(0.0f32, f32::max);
    assert!(worst_noskip <= 1.0 / 255.0, "adaptive step without skipping changed a channel by {worst_noskip}");
}
