//! The viewer's panels, one module each.

pub mod clipping;
pub mod effects;
pub mod files;
pub mod fit;
pub mod light;
pub mod molecules;
pub mod movie;
pub mod objects;
pub mod overlays;
pub mod representation;
pub mod slice_view;
pub mod status;
pub mod trajectory;
pub mod transfer;
pub mod viewport;
pub mod zarr_pick;
pub mod zone;
