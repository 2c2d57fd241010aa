//! Thousands of volume instances: with one 16 KiB LUT each, 10,000 instances would need a
//! 156 MiB storage buffer (over the 128 MiB binding limit) and 100,000 instances 1.5 GiB; instances
//! of the same volume, transfer function and levels then share their LUT and macrocell
//! classification, so both render. Each box composites to the closed form, the background
//! between them stays the background, and editing one shared instance prepares the scene again.

mod common;

use common::*;
use glam::{Mat4, Vec3};
use vrt::{Projection, Scene};

const ALPHA: f32 = 0.2;

/// n unit boxes (4^3 voxels each) on a square grid in the z = 0 plane, spacing 2; the camera
/// looks down -z at the `view` x `view` boxes around the origin, one box per 8 x 8 pixels.
fn grid(n: usize, view: u32) -> Scene {
    let mut s = analytic_scene(8 * view);
    s.add_volume(constant_volume(4, 1.0), Mat4::IDENTITY, constant_tf(ALPHA, [0.9, 0.6, 0.3]));
    let side = (n as f64).sqrt().ceil() as usize;
    let half = (side / 2) as f32;
    s.volume_instances[0].transform = Mat4::from_translation(Vec3::new(-half * 2.0, -half * 2.0, 0.0));
    for k in 1..n {
        let (x, y) = ((k % side) as f32 - half, (k / side) as f32 - half);
        let mut vi = s.volume_instances[0].clone();
        vi.transform = Mat4::from_translation(Vec3::new(2.0 * x, 2.0 * y, 0.0));
        s.volume_instances.push(vi);
    }
    let h = 2.0 * view as f32;
    s.camera.projection = Projection::Orthographic { height: h };
    // Pixel centres over box centres: the view spans [-h/2, h/2] with boxes at even integers.
    s.camera.eye = Vec3::new(-1.0, -1.0, 5.0);
    s.camera.target = Vec3::new(-1.0, -1.0, 0.0);
    s
}

fn check(n: usize) {
    let view = 4u32;
    let s = grid(n, view);
    let r = shared_renderer();
    let p = r.prepare(&s).unwrap_or_else(|e| panic!("{n} instances: {e}"));
    assert!(p.states().iter().all(|st| st.shared), "{n} instances should share their LUT");
    let g = gpu();
    let mut t = r.create_target(8 * view, 8 * view).unwrap();
    r.render(&p, &mut t, &s.camera, &s.settings).unwrap();
    let img = t.read_color(&g.device, &g.queue).unwrap();
    let w = 8 * view;
    // A box is 1 deep: alpha 1 - (1 - ALPHA)^4 (four voxels of 1/4).
    let a = 1.0 - (1.0 - ALPHA).powi(4);
    for by in 0..view {
        for bx in 0..view {
            // The centre of cell (bx, by): a box centre; its corner: between boxes.
            let centre = img[((by * 8 + 4) * w + bx * 8 + 4) as usize];
            let gap = img[((by * 8) * w + bx * 8) as usize];
            assert!((centre[3] - a).abs() < 2e-3 && (centre[0] - 0.9 * a).abs() < 2e-3, "{n} instances: box pixel {centre:?}, want alpha {a}");
            assert_eq!(gap, [0.0; 4], "{n} instances: the gap between boxes is not the background");
        }
    }
}

#[test]
fn ten_thousand_instances_share_one_lut_and_render() {
    check(10_000);
}

#[test]
fn a_hundred_thousand_instances_render() {
    check(100_000);
}

#[test]
fn editing_a_shared_instance_prepares_the_scene_again() {
    let mut s = grid(10_000, 2);
    let r = shared_renderer();
    let mut p = r.prepare(&s).unwrap();
    assert!(r.set_transfer(&mut p, 3, &constant_tf(0.5, [1.0; 3])).is_err(), "set_transfer on a shared LUT must refuse");
    s.volume_instances[3].transfer = constant_tf(0.5, [1.0; 3]);
    let up = r.update(&mut p, &s).unwrap();
    assert_eq!(up.writes, vec![vrt::GpuWrite::Full]);
    assert_eq!(p.transfer(3), Some(&s.volume_instances[3].transfer));
    assert!(!p.states()[3].shared, "the edited instance has its own LUT now");
}
