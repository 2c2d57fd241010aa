//! How an isosurface is drawn: solid, or as a mesh of lines (ChimeraX's `volume style mesh`).
//!
//! Mesh style draws the curves where the isosurface crosses the planes of the voxel grid (the
//! planes through voxel centres, x = i, y = j, z = k in voxel coordinates), `line_width` pixels
//! wide on screen; between the lines the ray passes through the surface as if it were not there
//! (`shaders/lib/iso_mesh.wgsl`). Shadow rays still see the whole surface.

use serde::{Deserialize, Serialize};

/// Widest mesh line accepted, in pixels.
pub const MAX_LINE_WIDTH: f32 = 64.0;

/// Solid surface or grid-crossing lines.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum IsoStyle {
    #[default]
    Solid,
    Mesh,
}

impl IsoStyle {
    pub fn is_solid(&self) -> bool {
        *self == IsoStyle::Solid
    }

    /// The GPU code (`GpuIsoLevel::style`): 0 solid, 1 mesh.
    pub fn code(self) -> u32 {
        match self {
            IsoStyle::Solid => 0,
            IsoStyle::Mesh => 1,
        }
    }

    /// Parses "solid" or "mesh" (CLI and viewer).
    pub fn parse(s: &str) -> Result<Self, String> {
        match s.trim().to_ascii_lowercase().as_str() {
            "solid" | "surface" => Ok(IsoStyle::Solid),
            "mesh" | "wire" | "wireframe" => Ok(IsoStyle::Mesh),
            other => Err(format!("unknown isosurface style {other:?} (expected solid or mesh)")),
        }
    }
}

/// The default mesh line width: 1.5 pixels.
pub fn default_line_width() -> f32 {
    1.5
}

pub fn is_default_line_width(w: &f32) -> bool {
    *w == default_line_width()
}
