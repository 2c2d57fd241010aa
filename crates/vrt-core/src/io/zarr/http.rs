//! A read-only `zarrs` store over HTTP(S): `GET <base>/<key>`, with `Range` requests for the
//! partial reads that sharded arrays make, a connect timeout and a per-read timeout (a server
//! that stalls fails the request instead of hanging the load), and a memory of the keys that
//! failed so that naming a failed chunk does not wait for its timeout twice.
//!
//! A missing key (404, 403 or 410) of a metadata document (`zarr.json`, `.zarray`, `.zattrs`,
//! `.zgroup`) is "absent", as in a directory. A missing *chunk* is an error, not the fill value:
//! a server cannot tell a chunk that was never written from one that was lost, and a hole is
//! refilled from a coarser level with a warning naming it ([`super::read`]), where the local
//! store reads a missing chunk file as the fill value (the Zarr rule for sparse arrays).
//!
//! The client is `ureq` (blocking, no async runtime); this build speaks plain `http://`, and
//! `https://` where vrt-core is built with the `https` feature (rustls, ring).

use std::collections::HashMap;
use std::sync::Mutex;
use std::time::Duration;

use zarrs::storage::byte_range::{ByteRange, ByteRangeIterator};
use zarrs::storage::{Bytes, MaybeBytes, MaybeBytesIterator, ReadableStorageTraits, StorageError, StoreKey};

/// Default connect and read timeout of an HTTP store.
pub const DEFAULT_HTTP_TIMEOUT: Duration = Duration::from_secs(10);

/// The environment variable that sets the HTTP timeout in seconds (e.g. `2.5`) where no
/// option does.
pub const HTTP_TIMEOUT_ENV: &str = "VRT_HTTP_TIMEOUT";

pub use super::url::is_url;

/// The timeout to use: the option, else [`HTTP_TIMEOUT_ENV`], else [`DEFAULT_HTTP_TIMEOUT`].
pub fn http_timeout(option: Option<Duration>) -> Result<Duration, String> {
    if let Some(t) = option {
        return Ok(t);
    }
    match std::env::var(HTTP_TIMEOUT_ENV) {
        Ok(v) => match v.trim().parse::<f64>() {
            Ok(s) if s > 0.0 && s.is_finite() => Ok(Duration::from_secs_f64(s)),
            _ => Err(format!("{HTTP_TIMEOUT_ENV}={v:?} is not a positive number of seconds")),
        },
        Err(_) => Ok(DEFAULT_HTTP_TIMEOUT),
    }
}

/// Whether a store key is a metadata document (absent is normal) rather than a chunk.
fn is_metadata_key(key: &str) -> bool {
    let name = key.rsplit('/').next().unwrap_or(key);
    matches!(name, "zarr.json" | ".zarray" | ".zattrs" | ".zgroup" | ".zmetadata")
}

/// A read-only HTTP store rooted at a base URL (the Zarr group).
pub struct HttpStore {
    base: String,
    agent: ureq::Agent,
    timeout: Duration,
    /// Keys whose request failed, with the message: asked again, they fail at once.
    failed: Mutex<HashMap<String, String>>,
}

impl HttpStore {
    /// A store at `base` (`http://host:port/path/x.zarr`, trailing `/` optional).
    pub fn new(base: &str, timeout: Duration) -> Result<Self, String> {
        let base = base.trim_end_matches('/').to_string();
        if base.get(..8).is_some_and(|p| p.eq_ignore_ascii_case("https://")) && !cfg!(feature = "https") {
            return Err(format!("{base}: https:// is not built into this vrt (build vrt-core with the `https` cargo feature); http:// URLs are read"));
        }
        let config = ureq::Agent::config_builder()
            .timeout_connect(Some(timeout))
            .timeout_per_read(Some(timeout))
            .timeout_send_request(Some(timeout))
            .timeout_resolve(Some(timeout))
            .http_status_as_error(false)
            .max_redirects(5)
            .user_agent(concat!("vrt/", env!("CARGO_PKG_VERSION")))
            .build();
        Ok(Self { base, agent: config.into(), timeout, failed: Mutex::new(HashMap::new()) })
    }

    /// The URL of a key.
    pub fn url(&self, key: &str) -> String {
        format!("{}/{key}", self.base)
    }

    fn fail(&self, key: &str, msg: String) -> StorageError {
        self.failed.lock().unwrap_or_else(|p| p.into_inner()).insert(key.to_string(), msg.clone());
        StorageError::Other(msg)
    }

    /// One GET of `key` with an optional `Range` header value: `Ok(None)` where a metadata key
    /// is absent; the body, and whether the server honoured the range (206).
    fn fetch(&self, key: &str, range: Option<String>) -> Result<Option<(Vec<u8>, bool)>, StorageError> {
        if let Some(msg) = self.failed.lock().unwrap_or_else(|p| p.into_inner()).get(key) {
            return Err(StorageError::Other(msg.clone()));
        }
        let url = self.url(key);
        let mut req = self.agent.get(&url);
        if let Some(r) = &range {
            req = req.header("Range", r);
        }
        let timeout = self.timeout.as_secs_f64();
        let mut resp = match req.call() {
            Ok(r) => r,
            Err(ureq::Error::Timeout(_)) => return Err(self.fail(key, format!("{url}: no answer within the {timeout} s HTTP timeout"))),
            Err(e) => return Err(self.fail(key, format!("{url}: {e}"))),
        };
        let status = resp.status().as_u16();
        match status {
            200 | 206 => {}
            404 | 403 | 410 if is_metadata_key(key) => return Ok(None),
            _ => {
                let reason = resp.status().canonical_reason().unwrap_or("");
                return Err(self.fail(key, format!("{url}: HTTP {status} {reason}")));
            }
        }
        match resp.body_mut().with_config().read_to_vec() {
            Ok(b) => Ok(Some((b, status == 206))),
            Err(ureq::Error::Timeout(_)) => Err(self.fail(key, format!("{url}: the body stalled past the {timeout} s HTTP timeout"))),
            Err(e) => Err(self.fail(key, format!("{url}: reading the body: {e}"))),
        }
    }
}

/// The `Range` header of a byte range (`None`: the whole value).
fn range_header(r: &ByteRange) -> Option<String> {
    match *r {
        ByteRange::FromStart(0, None) => None,
        ByteRange::FromStart(o, None) => Some(format!("bytes={o}-")),
        ByteRange::FromStart(o, Some(n)) => Some(format!("bytes={o}-{}", (o + n).saturating_sub(1))),
        ByteRange::Suffix(n) => Some(format!("bytes=-{n}")),
    }
}

/// The part of a whole value that a range asks for (a server that ignored `Range`).
fn slice_whole(url: &str, whole: &Bytes, r: &ByteRange) -> Result<Bytes, StorageError> {
    let len = whole.len() as u64;
    let (s, e) = (r.start(len), r.end(len));
    if e > len || s > e {
        return Err(StorageError::Other(format!("{url}: byte range {r:?} outside the {len} bytes served")));
    }
    Ok(whole.slice(s as usize..e as usize))
}

impl ReadableStorageTraits for HttpStore {
    fn get_partial_many<'a>(&'a self, key: &StoreKey, byte_ranges: ByteRangeIterator<'a>) -> Result<MaybeBytesIterator<'a>, StorageError> {
        let k = key.as_str();
        let url = self.url(k);
        let ranges: Vec<ByteRange> = byte_ranges.collect();
        let mut out: Vec<Result<Bytes, StorageError>> = Vec::with_capacity(ranges.len());
        // A server that answers 200 to a range request sends the whole value: keep it for the
        // other ranges.
        let mut whole: Option<Bytes> = None;
        for r in &ranges {
            if let Some(w) = &whole {
                out.push(slice_whole(&url, w, r));
                continue;
            }
            let header = range_header(r);
            let Some((body, partial)) = self.fetch(k, header.clone())? else { return Ok(None) };
            let body = Bytes::from(body);
            if partial || header.is_none() {
                if let (ByteRange::FromStart(_, Some(n)), true) = (r, partial) {
                    if body.len() as u64 != *n {
                        out.push(Err(StorageError::Other(format!("{url}: asked for {n} bytes ({r:?}), the server sent {}", body.len()))));
                        continue;
                    }
                }
                if header.is_none() {
                    whole = Some(body.clone());
                }
                out.push(Ok(body));
            } else {
                out.push(slice_whole(&url, &body, r));
                whole = Some(body);
            }
        }
        Ok(Some(Box::new(out.into_iter())))
    }

    fn get(&self, key: &StoreKey) -> Result<MaybeBytes, StorageError> {
        Ok(self.fetch(key.as_str(), None)?.map(|(b, _)| Bytes::from(b)))
    }

    fn size_key(&self, key: &StoreKey) -> Result<Option<u64>, StorageError> {
        // No HEAD on every server: the size of what a GET returns.
        Ok(self.get(key)?.map(|b| b.len() as u64))
    }

    fn supports_get_partial(&self) -> bool {
        true
    }
}
