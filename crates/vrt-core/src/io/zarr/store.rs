//! Where a Zarr group lives: a local directory or an `http(s)://` URL, opened from one
//! path-or-URL string as a `zarrs` readable store, so that the metadata reader, the level
//! reader and the brick streamer never ask which it is.
//!
//! A URL travels through vrt as a `Path` (the loaders take `&Path`): its text is kept as
//! given, and [`is_url_path`] tells it apart.

use std::path::Path;
use std::sync::Arc;
use std::time::Duration;

use zarrs::array::Array;
use zarrs::filesystem::FilesystemStore;
use zarrs::storage::{ReadableStorageTraits, StoreKey};

use super::http::{self, HttpStore};
use crate::LoadErrorKind;

/// A store of either kind, as `zarrs` reads it.
pub type ZarrStore = Arc<dyn ReadableStorageTraits>;

/// An opened level array over either store.
pub type LevelArray = Array<dyn ReadableStorageTraits>;

pub use super::url::is_url_path;

/// The location of `key` inside the group, for messages: `root/key` (a file or a URL).
pub fn key_location(root: &Path, key: &str) -> String {
    match root.to_str() {
        Some(s) if http::is_url(s) => format!("{}/{key}", s.trim_end_matches('/')),
        _ => root.join(key).display().to_string(),
    }
}

/// Opens the store of the group at `root` (a directory or a URL); `timeout` is the HTTP
/// connect and read timeout (default: [`http::HTTP_TIMEOUT_ENV`], else 10 s).
pub fn open_store(root: &Path, timeout: Option<Duration>) -> Result<ZarrStore, LoadErrorKind> {
    if let Some(url) = root.to_str().filter(|s| http::is_url(s)) {
        let t = http::http_timeout(timeout).map_err(LoadErrorKind::Unsupported)?;
        let s = HttpStore::new(url, t).map_err(LoadErrorKind::Unsupported)?;
        return Ok(Arc::new(s));
    }
    let store = FilesystemStore::new(root).map_err(|e| LoadErrorKind::Io(std::io::Error::other(format!("{}: {e}", root.display()))))?;
    Ok(Arc::new(store))
}

/// The bytes of `key` (a metadata document); `None` where it does not exist.
pub fn get_key(store: &ZarrStore, root: &Path, key: &str) -> Result<Option<Vec<u8>>, LoadErrorKind> {
    let k = StoreKey::new(key).map_err(|e| LoadErrorKind::BadHeader(format!("{}: not a store key: {e}", key_location(root, key))))?;
    match store.get(&k) {
        Ok(b) => Ok(b.map(|b| b.to_vec())),
        // The HTTP store's messages name the URL already.
        Err(e) if is_url_path(root) => Err(LoadErrorKind::Io(std::io::Error::other(e.to_string()))),
        Err(e) => Err(LoadErrorKind::Io(std::io::Error::other(format!("{}: {e}", key_location(root, key))))),
    }
}
