//! Telling a URL from a path (plain Rust, in every build: scene files keep a URL as given
//! even where this build reads no OME-Zarr).

use std::path::Path;

/// Whether a path-or-URL string names an HTTP(S) location.
pub fn is_url(s: &str) -> bool {
    let l = s.get(..8).unwrap_or(s).to_ascii_lowercase();
    l.starts_with("http://") || l.starts_with("https://")
}

/// Whether a path is an `http://` or `https://` URL.
pub fn is_url_path(p: &Path) -> bool {
    p.to_str().is_some_and(is_url)
}
