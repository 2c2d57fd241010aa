//! A build without the `zarr` feature (the web build: zarrs' zstd is C code that does not
//! build for wasm32): an OME-Zarr image is recognised, and loading or describing it is an
//! error that says so; the URL tests the scene files use stay.

use std::path::Path;

use super::err;
use crate::io::LoadOptions;
use crate::{LoadError, LoadErrorKind, Volume};

/// The URL test of the HTTP store.
pub mod http {
    pub use super::super::url::is_url;
}

/// The URL test of the store.
pub mod store {
    pub use super::super::url::is_url_path;
}

fn lacking(path: &Path) -> LoadError {
    err(path, LoadErrorKind::Unsupported("an OME-Zarr image, but this build of vrt reads no OME-Zarr (built without vrt-core's `zarr` feature)".into()))
}

/// Always an error: this build reads no OME-Zarr.
pub fn load_zarr(path: &Path, _: &LoadOptions) -> Result<Volume, LoadError> {
    Err(lacking(path))
}

/// Always an error: this build reads no OME-Zarr.
pub fn describe_pyramid(path: &Path, _: &LoadOptions) -> Result<String, LoadError> {
    Err(lacking(path))
}
