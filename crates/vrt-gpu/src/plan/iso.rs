//! Isosurfaces on the GPU: per volume instance, its levels in texel units and their materials
//! (`GpuIsoLevel`, the `isos` buffer at `@group(0) @binding(17)`), and the macrocell rule that
//! keeps every cell holding a level from being skipped or coarsely stepped.

pub use super::slots::texel_of;
pub use super::state::job_levels;
use super::state::VolumeInstanceState;
use crate::layout::GpuIsoLevel;

/// Extinction bound the classification stores for a cell whose value range holds an isosurface
/// level (`ISO_CELL_SIGMA` in `shaders/macrocells.wgsl`): such a cell is never skipped, and the
/// adaptive step keeps the base step in it, so skipping never changes the surface.
pub const ISO_CELL_SIGMA: f32 = 1.0e20;

/// Appends every uploaded instance's isosurface materials to `materials` (through `material`)
/// and returns the `isos` buffer, filling each instance's `iso_first` and `iso_count`.
pub fn levels<M>(states: &mut [VolumeInstanceState], materials: &mut Vec<M>, material: impl Fn(&vrt_core::Material) -> M) -> Vec<GpuIsoLevel> {
    let mut out = Vec::new();
    for st in states.iter_mut() {
        let Some(slot) = st.slot else { continue };
        st.iso_first = out.len() as u32;
        st.iso_count = st.display.isosurfaces.len() as u32;
        for s in &st.display.isosurfaces {
            out.push(GpuIsoLevel { texel: texel_of(&slot, s.level), material: materials.len() as u32, style: s.style.code(), line_width: s.line_width });
            materials.push(material(&s.material()));
        }
    }
    if out.is_empty() {
        out.push(GpuIsoLevel::default()); // a storage buffer may not be empty
    }
    out
}

/// CPU twin of the classification's isosurface rule (data units): the cells whose value range
/// holds one of `levels` are stored as dense (`ISO_CELL_SIGMA`).
pub fn mark_iso_cells(ranges: &super::luts::MacrocellRanges, cells: &mut [u32], levels: &[f32]) {
    for (c, &[lo, hi]) in cells.iter_mut().zip(&ranges.min_max) {
        if levels.iter().any(|&l| lo <= l && l <= hi) {
            *c = ISO_CELL_SIGMA.to_bits();
        }
    }
}
