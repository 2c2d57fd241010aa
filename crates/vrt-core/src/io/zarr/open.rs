//! Opening one level's array of a pyramid: the codec check first (so an unsupported codec is
//! named as such, with the array), then `zarrs`' open over a file or HTTP store. Its own module
//! so that the level reader ([`super::read`]) and the hole refill ([`super::holes`]), which
//! opens coarser levels, both use it without importing each other.

use std::path::Path;

use zarrs::array::Array;

use super::ngff::Level;
use super::store::{key_location, open_store, LevelArray, ZarrStore};
use crate::LoadErrorKind;

/// Codecs (Zarr v3 names and v2 compressor ids) this build decodes.
#[cfg(not(feature = "blosc"))]
pub const SUPPORTED_CODECS: &[&str] = &["raw", "bytes", "gzip", "zstd", "sharding_indexed", "crc32c"];
/// Codecs (Zarr v3 names and v2 compressor ids) this build decodes.
#[cfg(feature = "blosc")]
pub const SUPPORTED_CODECS: &[&str] = &["raw", "bytes", "gzip", "zstd", "blosc", "sharding_indexed", "crc32c"];

/// The codec check: an unsupported codec is named with the array, before `zarrs` opens it.
fn check_codecs(root: &Path, level: &Level) -> Result<(), LoadErrorKind> {
    for c in &level.codecs {
        let base = c.split('[').next().unwrap_or(c);
        let inner: Vec<&str> = c.split(['[', ']', ',']).skip(1).map(str::trim).filter(|s| !s.is_empty()).collect();
        if let Some(bad) = std::iter::once(base).chain(inner).find(|n| !SUPPORTED_CODECS.contains(n)) {
            let hint = if bad == "blosc" && !cfg!(feature = "blosc") {
                " (blosc is a cargo feature of vrt-core, off by default: build with `--features vrt-core/blosc`; it needs a C compiler)"
            } else {
                ""
            };
            return Err(LoadErrorKind::Unsupported(format!(
                "{}: codec {bad:?}{hint}; this vrt decodes {}",
                key_location(root, &level.path),
                SUPPORTED_CODECS.iter().filter(|n| **n != "sharding_indexed").cloned().collect::<Vec<_>>().join(", ")
            )));
        }
    }
    Ok(())
}

/// The opened array of a level, with the codec check done first so that an unsupported codec
/// is named as such. `root` is a directory or an `http(s)://` URL (default HTTP timeout).
pub fn open_level(root: &Path, level: &Level) -> Result<LevelArray, LoadErrorKind> {
    check_codecs(root, level)?;
    open_level_in(&open_store(root, None)?, root, level)
}

/// [`open_level`] through an opened store (one HTTP client and its memory of failed keys).
pub fn open_level_in(store: &ZarrStore, root: &Path, level: &Level) -> Result<LevelArray, LoadErrorKind> {
    check_codecs(root, level)?;
    let node = format!("/{}", level.path);
    Array::open(store.clone(), &node).map_err(|e| LoadErrorKind::BadHeader(format!("{}: cannot open the array: {e}", key_location(root, &level.path))))
}
