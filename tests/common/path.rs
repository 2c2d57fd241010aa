//! Helpers of the path-tracing tests (`tests/path_trace.rs`, `tests/path_trace_albedo.rs`): one
//! scene shape for both, so that llvmpipe compiles the path kernel's variant once for both
//! binaries (the shader cache serves the second).

use glam::{Mat4, Vec3};
use vrt::{Integrator, PreparedScene, Renderer, Scene};

use super::*;

/// A path-traced analytic scene of `size`^2 pixels: orthographic camera down -z from z = 5
/// (view height 3), no lights, black background, jitter off, and a tiny mesh far outside the
/// view (so that every scene has surfaces and volumes: one pipeline variant).
pub fn pt_scene(size: u32) -> Scene {
    let mut s = analytic_scene(size);
    s.settings.integrator = Integrator::Path;
    s.settings.path.jitter = false;
    s.settings.path.max_bounces = 64;
    s.settings.path.rr_start = 64;
    s.add_mesh(quad(flat([0.0; 3], 1.0)), Mat4::from_translation(Vec3::new(1e3, 1e3, 1e3)) * scale(1e-3));
    s
}

/// Prepares `s` and renders a still of `settings.path.spp` samples.
pub fn render_still(r: &Renderer, s: &Scene) -> Vec<[f32; 4]> {
    render_prepared(r, &r.prepare(s).expect("prepare"), s)
}

/// A still of `settings.path.spp` samples of `p` (an upload of `s`).
pub fn render_prepared(r: &Renderer, p: &PreparedScene, s: &Scene) -> Vec<[f32; 4]> {
    let g = gpu();
    let mut t = r.create_target(s.settings.width, s.settings.height).expect("target");
    r.render_still(p, &mut t, &s.camera, &s.settings).expect("render");
    assert_eq!(t.path_samples(), s.settings.path.spp);
    t.read_color(&g.device, &g.queue).expect("read back")
}

/// Mean and standard error of the mean of per-pixel values (the pixels are independent
/// estimates of one expected value).
pub fn mean_se(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1.0);
    (m, (var / n).sqrt())
}
