//! Clipping on the GPU: the scene-wide clipping planes and each volume instance's planes and box
//! as world-space half-spaces `n . x + d >= 0` (the `clips` buffer at `@group(0) @binding(18)`).
//!
//! The buffer has a fixed layout, so that moving, adding or removing a plane only rewrites it
//! (and the instance's record when its count changes), never re-prepares the scene:
//! - entries `[0, MAX_SCENE_CLIP_PLANES)`: the scene planes, those with `surfaces` first
//!   (`Frame.surface_clip_count` of them, then the rest up to `Frame.scene_clip_count`);
//! - then `INSTANCE_CLIP_CAPACITY` entries per volume instance (`VolumeInfo.clip_first`,
//!   `clip_count`): its planes, then its box's six faces.
//!
//! `clip_interval` (`shaders/lib/bvh_functions.wgsl`) intersects a ray's box interval with the
//! scene planes and the instance's own, so the march, isosurfaces and shadow rays all see the
//! clipped volume; `surface_clipped` drops surface hits outside the surface planes.

use glam::{Mat4, Vec4};
use vrt_core::{Scene, MAX_CLIP_PLANES, MAX_SCENE_CLIP_PLANES};

use super::state::VolumeInstanceState;

/// Half-spaces reserved per volume instance: its planes and the six faces of its box.
pub const INSTANCE_CLIP_CAPACITY: usize = MAX_CLIP_PLANES + 6;

/// World-space half-spaces (n, d) of an instance: its planes, then its box's six faces.
pub fn instance_half_spaces(scene: &Scene, instance: usize) -> Vec<[f32; 4]> {
    let vi = &scene.volume_instances[instance];
    let mut out: Vec<[f32; 4]> = vi.display.clip_planes.iter().map(|p| p.half_space()).collect();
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

/// The `clips` buffer's contents and the scene block's counts (for `Frame`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ClipData {
    pub half_spaces: Vec<[f32; 4]>,
    /// Scene planes (all clip volumes).
    pub scene_count: u32,
    /// Scene planes that also clip surfaces (the first ones of the block).
    pub surface_count: u32,
}

/// Fills the `clips` buffer and each instance's `clip_first` and `clip_count`. Planes beyond
/// the capacities are dropped (the scene's validation rejects them first).
pub fn half_spaces(scene: &Scene, states: &mut [VolumeInstanceState]) -> ClipData {
    let mut out = vec![[0.0f32; 4]; MAX_SCENE_CLIP_PLANES + INSTANCE_CLIP_CAPACITY * states.len()];
    let scene_planes = scene.clip_planes.iter().take(MAX_SCENE_CLIP_PLANES);
    let ordered = scene_planes.clone().filter(|p| p.surfaces).chain(scene_planes.clone().filter(|p| !p.surfaces));
    let mut scene_count = 0;
    for (slot, p) in out.iter_mut().zip(ordered) {
        *slot = p.plane().half_space();
        scene_count += 1;
    }
    let surface_count = scene_planes.filter(|p| p.surfaces).count() as u32;
    for (k, st) in states.iter_mut().enumerate() {
        let mut hs = instance_half_spaces(scene, k);
        hs.truncate(INSTANCE_CLIP_CAPACITY);
        let first = MAX_SCENE_CLIP_PLANES + k * INSTANCE_CLIP_CAPACITY;
        out[first..first + hs.len()].copy_from_slice(&hs);
        st.clip_first = first as u32;
        st.clip_count = hs.len() as u32;
    }
    ClipData { half_spaces: out, scene_count, surface_count }
}
