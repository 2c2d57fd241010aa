//! Click-to-focus for the path tracer's thin lens: Ctrl+click on the view (or "pick focus",
//! then a click) sets `settings.path.focus_distance` to the view-axis depth of what lies under
//! the pointer, read from the path pass's first-hit guide (`PathBuffers::normal_depth`: the
//! first sample's first vertex, a surface hit or a delta-tracked volume collision, its depth
//! along the camera's view axis, w < 0 where nothing was hit).
//!
//! The depth is the median of the valid guide depths in a (2 x [`FOCUS_RADIUS`] + 1)² window
//! around the pixel: on a surface they agree, and in a volume each pixel's first collision lies
//! at distance t with probability 1 - T(t) before it, so their median estimates the depth where
//! the transmittance first falls below one half (the denoiser's guide depth, issue 25).

use vrt_gpu::RenderTarget;

use super::ViewerApp;

/// Half the side of the window of guide pixels whose median depth is taken.
pub const FOCUS_RADIUS: u32 = 3;

/// The click-to-focus state.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FocusPick {
    /// "Pick focus" was pressed: the next plain click on the view picks.
    pub armed: bool,
    /// A pick waiting for a path-traced frame of the current camera: the position as fractions
    /// of the view's width and height (0 = left, top).
    pub pending: Option<[f32; 2]>,
    /// The last pick's outcome, shown in the panel.
    pub last: Option<Result<f32, String>>,
}

/// The median of the valid depths (w >= 0, finite) in the window of radius `radius` around
/// pixel (x, y) of a `width`-wide guide image of which `rows` holds the rows from `first_row`
/// on. `None` where no pixel there was hit.
pub fn median_depth(rows: &[[f32; 4]], width: u32, first_row: u32, x: u32, y: u32, radius: u32) -> Option<f32> {
    let height = first_row + (rows.len() / width.max(1) as usize) as u32;
    let mut depths: Vec<f32> = Vec::new();
    for yy in y.saturating_sub(radius).max(first_row)..(y + radius + 1).min(height) {
        for xx in x.saturating_sub(radius)..(x + radius + 1).min(width) {
            let d = rows[((yy - first_row) * width + xx) as usize][3];
            if d >= 0.0 && d.is_finite() {
                depths.push(d);
            }
        }
    }
    if depths.is_empty() {
        return None;
    }
    depths.sort_by(f32::total_cmp);
    let n = depths.len();
    Some(if n % 2 == 1 { depths[n / 2] } else { 0.5 * (depths[n / 2 - 1] + depths[n / 2]) })
}

/// The focus depth at `at` (fractions of the target's width and height) from `target`'s path
/// guides (it must have rendered at least one path-traced frame): reads back only the rows of
/// the window. `Ok(None)`: nothing was hit there.
pub fn focus_at(device: &wgpu::Device, queue: &wgpu::Queue, target: &RenderTarget, at: [f32; 2]) -> Result<Option<f32>, String> {
    let Some(pb) = target.path.as_ref().filter(|p| p.samples > 0) else {
        return Err("no path-traced frame to pick from yet".into());
    };
    let (w, h) = (target.width, target.height);
    let x = ((at[0] * w as f32) as u32).min(w - 1);
    let y = ((at[1] * h as f32) as u32).min(h - 1);
    let (y0, y1) = (y.saturating_sub(FOCUS_RADIUS), (y + FOCUS_RADIUS + 1).min(h));
    let row_bytes = w as u64 * 16;
    let bytes = vrt_gpu::util::read_buffer_range(
        device,
        queue,
        &pb.normal_depth.buffer,
        pb.normal_depth.offset + y0 as u64 * row_bytes,
        (y1 - y0) as u64 * row_bytes,
        false,
    )
    .map_err(|e| format!("reading the depth guide: {e}"))?;
    let rows: &[[f32; 4]] = bytemuck::cast_slice(&bytes);
    Ok(median_depth(rows, w, y0, x, y, FOCUS_RADIUS))
}

impl ViewerApp {
    /// A click on the view at `at` (fractions of its size) with `ctrl` held: in path mode with
    /// Ctrl (or after "pick focus") it becomes a pending focus pick. Returns whether it did.
    pub(crate) fn focus_click(&mut self, at: [f32; 2], ctrl: bool) -> bool {
        if self.scene.settings.integrator != vrt_core::Integrator::Path || !(ctrl || self.focus.armed) {
            return false;
        }
        self.focus.armed = false;
        self.focus.pending = Some(at);
        true
    }

    /// Applies a pending pick once a target that rendered the current camera is home: sets the
    /// focus distance (a settings change, so the accumulation restarts).
    pub(crate) fn apply_pending_focus(&mut self) {
        let Some(at) = self.focus.pending else { return };
        if self.frame_out() {
            return;
        }
        let Some(gpu) = self.gpu.as_ref() else { return };
        let camera = Some(self.controller.camera);
        let has_path = |t: &Option<RenderTarget>| t.as_ref().is_some_and(|t| t.path_samples() > 0);
        let target = if self.last_camera == camera && has_path(&gpu.target) {
            gpu.target.as_ref()
        } else if self.fast_camera == camera && has_path(&gpu.fast) {
            gpu.fast.as_ref()
        } else {
            return; // Wait for a frame of this camera.
        };
        let Some(target) = target else { return };
        let r = focus_at(gpu.device(), gpu.queue(), target, at);
        self.focus.pending = None;
        match r {
            Ok(Some(d)) => {
                self.scene.settings.path.focus_distance = d;
                self.focus.last = Some(Ok(d));
                self.toast(format!("focus distance {d:.4} (the depth under the pointer)"));
            }
            Ok(None) => self.focus.last = Some(Err("nothing under the pointer: focus unchanged".into())),
            Err(e) => self.focus.last = Some(Err(e)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn guide(depths: &[f32], width: u32) -> Vec<[f32; 4]> {
        assert_eq!(depths.len() % width as usize, 0);
        depths.iter().map(|&d| [0.0, 0.0, 1.0, d]).collect()
    }

    #[test]
    fn the_median_ignores_misses_and_clips_to_the_rows_it_has() {
        // 4 x 3, rows 5..8 of a larger image; -1 = no hit.
        let g = guide(&[1.0, 2.0, -1.0, 9.0, 3.0, -1.0, 4.0, 9.0, 5.0, f32::NAN, 6.0, 9.0], 4);
        // Radius 1 around (1, 6): columns 0..=2, rows 5..=7: 1 2 3 4 5 6 (misses and NaN out).
        assert_eq!(median_depth(&g, 4, 5, 1, 6, 1), Some(3.5));
        // Around (0, 5): columns 0..=1, rows 5..=6 (row 4 is not there): 1 2 3.
        assert_eq!(median_depth(&g, 4, 5, 0, 5, 1), Some(2.0));
        assert_eq!(median_depth(&guide(&[-1.0; 4], 2), 2, 0, 0, 0, 3), None);
    }

    /// The GPU end of it, in the pipeline variant of the root `tests/path_trace.rs` (a volume
    /// and a mesh, dense storage): a perspective camera at z = 8 looking down -z; a square at
    /// z = 5 over the left half of the view (depth 3) and a constant box [-1, 1]^3 of extinction
    /// sigma on the right. The pick on the square is 3 within 1e-3; the pick on the box is the
    /// depth where the transmittance falls to one half of the hit paths, 7 + t with
    /// (1 - exp(-sigma t)) / (1 - exp(-2 sigma)) = 1/2, within 4 standard deviations of the
    /// median of 49 collisions (1 / (f(t) sqrt(49)), f the collision density there).
    #[test]
    fn a_pick_reads_the_depth_of_a_square_and_the_half_transmittance_depth_of_a_box() {
        use glam::{Mat3, Mat4, Vec3};
        use vrt_core::{Camera, Integrator, Material, Mesh, Projection, Scene, TransferFunction, Volume, VoxelData};
        let ctx = vrt_gpu::GpuContext::new(None).expect("a GPU adapter (lavapipe)");
        let r = vrt_gpu::Renderer::new(&ctx.device, &ctx.queue).expect("renderer");
        let mut s = Scene::default();
        s.settings.width = 48;
        s.settings.height = 48;
        s.settings.integrator = Integrator::Path;
        s.settings.path.spp = 1;
        s.settings.path.samples_per_frame = 1;
        s.settings.path.jitter = false;
        s.settings.background = [0.5, 0.5, 0.5, 1.0];
        s.lights.clear();
        s.camera = Camera { eye: Vec3::new(0.0, 0.0, 8.0), target: Vec3::ZERO, up: Vec3::Y, projection: Projection::Perspective { fov_y_deg: 30.0 } };
        let p = vec![Vec3::new(-1.0, -1.0, 0.0), Vec3::new(1.0, -1.0, 0.0), Vec3::new(1.0, 1.0, 0.0), Vec3::new(-1.0, 1.0, 0.0)];
        let m = Material { diffuse: [0.5; 3], specular: [0.0; 3], shininess: 1.0, opacity: 1.0, ..Default::default() };
        s.add_mesh(Mesh::from_triangles("quad", p, vec![[0, 1, 2], [0, 2, 3]], m), Mat4::from_translation(Vec3::new(-1.2, 0.0, 5.0)));
        let voxel = 1.0 / 8.0;
        let v = Volume::new("box", [8, 8, 8], VoxelData::F32(vec![1.0; 512]), Vec3::splat(-0.5 + 0.5 * voxel), Mat3::from_diagonal(Vec3::splat(voxel)), "test");
        let alpha = 0.3f32;
        s.add_volume(v, Mat4::from_scale(Vec3::splat(2.0)), TransferFunction::constant(0.0, 2.0, [1.0, 1.0, 1.0, alpha]));
        let reference = vrt_gpu::renderer::instance_reference_length(&s, 0);
        let sigma = -(1.0 - alpha).ln() / reference;
        let prepared = r.prepare(&s).expect("prepare");
        let mut t = r.create_target(48, 48).expect("target");
        r.render_still(&prepared, &mut t, &s.camera, &s.settings).expect("render");
        let square = focus_at(&ctx.device, &ctx.queue, &t, [0.25, 0.5]).expect("pick").expect("the square is hit");
        assert!((square - 3.0).abs() < 1e-3, "focus on the square {square}, not 3");
        let half = -(1.0 - 0.5 * (1.0 - (-2.0 * sigma).exp())).ln() / sigma;
        let density = sigma * (-sigma * half).exp() / (1.0 - (-2.0 * sigma).exp());
        let bound = 4.0 / (density * 7.0);
        let volume = focus_at(&ctx.device, &ctx.queue, &t, [0.5 + 0.5 * 0.2, 0.5]).expect("pick").expect("the box is hit");
        eprintln!("pick: square {square}, box {volume} (expected {} +- {bound}, sigma {sigma})", 7.0 + half);
        assert!((volume - (7.0 + half)).abs() < bound, "focus in the box {volume}, expected {} +- {bound}", 7.0 + half);
        assert_eq!(focus_at(&ctx.device, &ctx.queue, &t, [0.98, 0.02]).expect("pick"), None, "the corner sees only background");
    }
}
