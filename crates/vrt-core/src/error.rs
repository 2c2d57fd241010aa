//! Typed errors of vrt-core. Every loader error names the file it came from.

use std::path::PathBuf;

/// What was wrong with an input file.
#[derive(Debug, thiserror::Error)]
pub enum LoadErrorKind {
    #[error("I/O error: {0}")]
    Io(#[from] std::io::Error),
    #[error("file is truncated: {0}")]
    Truncated(String),
    #[error("malformed header: {0}")]
    BadHeader(String),
    #[error("malformed data: {0}")]
    BadData(String),
    #[error("unsupported: {0}")]
    Unsupported(String),
    #[error("too large: {0}")]
    TooLarge(String),
    #[error("unknown file format (extension {0:?}); supported: .mrc .map .ccp4 .mrcs (.gz), .dx (.gz), .cube .cub, .nrrd .nhdr, .raw (with dims), .zarr (OME-Zarr), .obj")]
    UnknownFormat(String),
}

/// A loader error: the file and what was wrong with it.
#[derive(Debug, thiserror::Error)]
#[error("{}: {kind}", path.display())]
pub struct LoadError {
    pub path: PathBuf,
    pub kind: LoadErrorKind,
}

impl LoadError {
    pub fn new(path: impl Into<PathBuf>, kind: LoadErrorKind) -> Self {
        Self { path: path.into(), kind }
    }
}

/// Errors from building or validating a scene.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    #[error(transparent)]
    Load(#[from] LoadError),
    #[error("scene file {}: {msg}", path.display())]
    SceneFile { path: PathBuf, msg: String },
    #[error("invalid setting: {0}")]
    InvalidSetting(#[from] crate::settings::SettingsError),
    #[error("{0}")]
    Camera(#[from] crate::camera::CameraError),
    #[error("light {index}: {source}")]
    Light { index: usize, source: crate::settings::LightError },
    #[error("volume instance {instance} ({volume}): {source}")]
    Transfer { instance: usize, volume: String, source: crate::transfer::TransferError },
    #[error("mesh {mesh}: {source}")]
    Mesh { mesh: String, source: crate::mesh::MeshError },
    #[error("mesh instance {instance}: material override: {source}")]
    Material { instance: usize, source: crate::mesh::MaterialError },
    /// A volume instance placed where 32-bit float coordinates no longer resolve its voxels.
    #[error("volume instance {instance} ({volume}{}): {msg}", source_file.as_ref().map(|p| format!(", {}", p.display())).unwrap_or_default())]
    Placement { instance: usize, volume: String, source_file: Option<PathBuf>, msg: String },
    #[error("invalid scene: {0}")]
    Invalid(String),
}
