//! The slice view's state (drawn by `panels::slice_view`): which volume and plane, the slice
//! per plane, the slab and the shading, and the cached image.

use vrt_core::slice::{SlabMode, View};

/// How the slice's values become colours.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SliceShading {
    Colours,
    Grey { level: f32, width: f32 },
}

/// The slice view's settings and its cached image.
pub struct SliceView {
    pub open: bool,
    /// Volume instance shown.
    pub instance: usize,
    pub view: View,
    /// Slice index per plane (axial, coronal, sagittal).
    pub index: [u32; 3],
    pub thickness: u32,
    pub mode: SlabMode,
    pub shading: SliceShading,
    /// Also draw the three planes in 3D with the other objects (`vrt_core::planes`), at the
    /// sliders' slices, with the slab and shading above.
    pub in_3d: bool,
    pub(crate) texture: Option<egui::TextureHandle>,
    /// What the texture shows (to redo it only on change).
    pub(crate) key: Option<Key>,
    pub(crate) aspect: f32,
    pub(crate) labels: [&'static str; 4],
    pub(crate) error: Option<String>,
}

#[derive(Clone, PartialEq)]
pub(crate) struct Key {
    pub(crate) instance: usize,
    pub(crate) generation: u64,
    pub(crate) spec: [u32; 3],
    pub(crate) view: View,
    pub(crate) mode: SlabMode,
    pub(crate) shading: SliceShading,
    pub(crate) transfer: vrt_core::TransferFunction,
}

impl Default for SliceView {
    fn default() -> Self {
        Self {
            open: false,
            instance: 0,
            view: View::Axial,
            index: [u32::MAX; 3],
            thickness: 1,
            mode: SlabMode::Max,
            shading: SliceShading::Colours,
            in_3d: false,
            texture: None,
            key: None,
            aspect: 1.0,
            labels: [""; 4],
            error: None,
        }
    }
}

pub(crate) fn plane(view: View) -> usize {
    match view {
        View::Axial => 0,
        View::Coronal => 1,
        View::Sagittal => 2,
    }
}

/// The 3D planes that show the slice view's state for volume `vol`: the three grid planes at
/// the sliders' slices, the slab, and the transfer function's colours or the grey window.
pub(crate) fn planes_of(sv: &SliceView, vol: &vrt_core::Volume) -> vrt_core::planes::Planes {
    use vrt_core::planes::{PlaneColor, Planes, MAX_SLAB};
    let mut pos = [0f32; 3];
    for v in View::ALL {
        let normal = vrt_core::slice::frame(vol, v).normal;
        pos[normal] = sv.index[plane(v)].min(vol.dims[normal].saturating_sub(1)) as f32;
    }
    let (color, range) = match sv.shading {
        SliceShading::Colours => (PlaneColor::Transfer, None),
        SliceShading::Grey { level, width } => (PlaneColor::Map, Some([level - 0.5 * width, level + 0.5 * width.max(1e-6)])),
    };
    Planes {
        axes: "xyz".into(),
        position: Some(pos),
        color,
        colormap: vrt_core::ColorMap::Grey,
        range,
        slab: sv.thickness.clamp(1, MAX_SLAB),
        slab_mode: sv.mode,
        ..Planes::default()
    }
}
