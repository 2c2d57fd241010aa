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
    #[error("unknown file format (extension {0:?}); supported: .mrc .map .ccp4 .mrcs (.gz), .dx (.gz), .cube .cub, .nrrd .nhdr, .raw (with dims), .obj")]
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
    InvalidSetting(String),
    #[error("invalid scene: {0}")]
    Invalid(String),
}
