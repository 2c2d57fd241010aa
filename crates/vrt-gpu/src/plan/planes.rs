//! The planes' materials (`vrt_core::planes`): each plane's triangles get a material textured
//! from its volume instance (`GpuMaterial::tex_*`, `shaders/lib/plane_shading.wgsl`) and a
//! colour-map LUT of `COLOR_LUT_SIZE` entries, placed after the other LUTs.

use vrt_core::planes::PlaneColor;
use vrt_core::{Scene, COLOR_LUT_SIZE};

use super::state::VolumeInstanceState;
use crate::layout::{GpuMaterial, NONE};

/// (plane set, plane in the set) of mesh instance `mi`, if it draws a plane.
pub fn plane_of(scene: &Scene, mi: usize) -> Option<(usize, usize)> {
    scene.planes.iter().enumerate().find_map(|(s, p)| p.mesh_instances.iter().position(|&m| m == mi).map(|i| (s, i)))
}

/// Fills the plane materials of `plane_materials` (material, set, plane) and returns the LUT
/// entries they use, the first at `lut_first`.
pub fn plane_luts(
    scene: &Scene,
    states: &[VolumeInstanceState],
    plane_materials: &[(usize, usize, usize)],
    materials: &mut [GpuMaterial],
    lut_first: u32,
) -> Vec<[f32; 4]> {
    let mut luts = Vec::new();
    for &(m, set, plane) in plane_materials {
        let vp = &scene.planes[set];
        let k = vp.volume_instance;
        let mat = &mut materials[m];
        mat.tex_volume = NONE;
        let (Some(st), Some(vi)) = (states.get(k), scene.volume_instances.get(k)) else { continue };
        let Some(slot) = st.slot else { continue };
        let p = &vp.planes;
        let (lo, hi, lut): (f32, f32, Vec<[f32; 3]>) = match p.color {
            PlaneColor::Map => {
                let [lo, hi] = p.value_range(&scene.volumes[vi.volume]);
                (lo, hi, p.colormap.lut(COLOR_LUT_SIZE))
            }
            PlaneColor::Transfer => {
                let (lo, hi) = vi.transfer.domain();
                let d = (COLOR_LUT_SIZE - 1) as f32;
                let lut = (0..COLOR_LUT_SIZE).map(|i| vi.transfer.eval(lo + (hi - lo) * i as f32 / d)).map(|c| [c[0], c[1], c[2]]).collect();
                (lo, hi, lut)
            }
        };
        let span = hi - lo;
        mat.tex_volume = k as u32;
        mat.tex_lut_first = lut_first + luts.len() as u32;
        mat.tex_lut_scale = slot.value_range / span;
        mat.tex_lut_offset = (slot.value_min - lo) / span;
        mat.tex_slab_step = vp.slab_steps.get(plane).map_or([0.0; 3], |s| s.to_array());
        mat.tex_slab = p.slab.clamp(1, 0xffff) | if p.slab_mode == vrt_core::slice::SlabMode::Max { 1 << 16 } else { 0 };
        luts.extend(lut.into_iter().map(|c| [c[0], c[1], c[2], 0.0]));
    }
    luts
}
