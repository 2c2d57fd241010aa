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
