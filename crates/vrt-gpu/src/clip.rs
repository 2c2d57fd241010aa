//! Clipping on the GPU: each volume instance's clipping planes and box as world-space
//! half-spaces `n . x + d >= 0` (the `clips` buffer at `@group(0) @binding(18)`), intersected
//! with the ray's box interval in `volume_intervals` (`shaders/lib/bvh_functions.wgsl`), so the
//! march, isosurfaces and shadow rays all see the clipped volume.

use glam::{Mat4, Vec4};
use vrt_core::Scene;

use crate::scene_gpu::VolumeInstanceState;

/// World-space half-spaces (n, d) of an instance: its planes, then its box's six faces.
pub fn instance_half_spaces(scene: &Scene, instance: usize) -> Vec<[f32; 4]> {
    let vi = &scene.volume_instances[instance];
    let mut out: Vec<[f32; 4]> = vi
        .display
        .clip_planes
        .iter()
        .map(|p| {
            let n = glam::Vec3::from(p.normal).normalize();
            [n.x, n.y, n.z, -n.dot(glam::Vec3::from(p.point))]
        })
        .collect();
    if let (Some(b), Some(v)) = (vi.display.clip_box, scene.volumes.get(vi.volume)) {
        // World -> voxel index coordinates: idx = (T * A)^-1 x, A = the grid's own placement.
        let grid = Mat4::from_cols(v.axes.x_axis.extend(0.0), v.axes.y_axis.extend(0.0), v.axes.z_axis.extend(0.0), v.origin.extend(1.0));
        let m = (vi.transform * grid).inverse();
        for a in 0..3 {
            let row: Vec4 = m.row(a);
            // idx_a >= min_a and idx_a <= max_a.
            out.push([row.x, row.y, row.z, row.w - b.min[a]]);
            out.push([-row.x, -row.y, -row.z, b.max[a] - row.w]);
        }
    }
    out
}

/// Number of half-spaces of a display's clipping (planes, and six for a box).
pub fn half_space_count(d: &vrt_core::VolumeDisplay) -> usize {
    d.clip_planes.len() + if d.clip_box.is_some() { 6 } else { 0 }
}

/// The `clips` buffer, filling each instance's `clip_first` and `clip_count`.
pub fn half_spaces(scene: &Scene, states: &mut [VolumeInstanceState]) -> Vec<[f32; 4]> {
    let mut out = Vec::new();
    for (k, st) in states.iter_mut().enumerate() {
        let hs = instance_half_spaces(scene, k);
        st.clip_first = out.len() as u32;
        st.clip_count = hs.len() as u32;
        out.extend(hs);
    }
    if out.is_empty() {
        out.push([0.0; 4]); // a storage buffer may not be empty
    }
    out
}
