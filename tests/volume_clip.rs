//! Clipping (`VolumeDisplay::clip_planes`, `clip_box`): a clipping plane through a constant box
//! gives the analytic shortened path length, exp(-sigma L'), and so does a clipping box.

mod common;

use common::*;
use vrt::{ClipBox, ClipPlane};

#[test]
fn a_clipping_plane_shortens_the_path_through_a_constant_box() {
    let r = shared_renderer();
    let mut s = analytic_scene(16);
    let alpha = 0.2f32;
    // 8^3 voxels scaled to [-1, 1]^3: a voxel is 0.25, sigma = -ln(1 - alpha) / 0.25.
    s.add_volume(constant_volume(8, 1.0), scale(2.0), constant_tf(alpha, [1.0; 3]));
    let sigma = -(1.0 - alpha).ln() / 0.25;
    // Keep z <= 0.3 (the normal points to -z): the orthographic rays along -z cross 1.3, not 2.
    s.volume_instances[0].display.clip_planes = vec![ClipPlane { point: [0.0, 0.0, 0.3], normal: [0.0, 0.0, -1.0] }];
    let img = render_color(r, &s);
    let got = 1.0 - img[8 * 16 + 8][3];
    let expect = (-sigma * 1.3f32).exp();
    assert!((got - expect).abs() < 1e-3, "plane: transmittance {got}, expected {expect}");
    // A tilted plane through the centre: keep x + z >= 0, the ray at x = xp crosses z in [-xp, 1].
    s.volume_instances[0].display.clip_planes = vec![ClipPlane { point: [0.0, 0.0, 0.0], normal: [1.0, 0.0, 1.0] }];
    let img = render_color(r, &s);
    let basis = s.camera.basis(1.0);
    let mut worst = 0.0f32;
    for x in 2..14 {
        let (o, _) = basis.ray(x as f32, 8.0, 16, 16);
        // Outside the box (|x| > 1) the ray misses it.
        let l = if o.x.abs() > 1.0 { 0.0 } else { (1.0 + o.x.min(1.0)).clamp(0.0, 2.0) };
        let got = 1.0 - img[8 * 16 + x as usize][3];
        worst = worst.max((got - (-sigma * l).exp()).abs());
    }
    assert!(worst < 1e-3, "tilted plane: worst transmittance error {worst}");
    // A box of voxel indices k in [0, 3] (z in [-0.875, -0.125]): L = 0.75.
    s.volume_instances[0].display.clip_planes.clear();
    s.volume_instances[0].display.clip_box = Some(ClipBox { min: [0.0, 0.0, 0.0], max: [7.0, 7.0, 3.0] });
    let img = render_color(r, &s);
    let got = 1.0 - img[8 * 16 + 8][3];
    let expect = (-sigma * 0.75f32).exp();
    assert!((got - expect).abs() < 1e-3, "box: transmittance {got}, expected {expect}");
    // Outside the box's x range (x index > 7, world x > 0.875) nothing is drawn.
    let (o, _) = basis.ray(15.0, 8.0, 16, 16);
    assert!(o.x > 0.875);
    assert_eq!(img[8 * 16 + 15][3], 0.0, "a pixel outside the clipping box shows the background");
}
