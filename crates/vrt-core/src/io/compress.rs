//! Transparent gzip input: files are recognised as gzip by their magic bytes (`1f 8b`), not by
//! their name, and decompressed as a stream (multi-member gzip included).
//!
//! Every loader opens its file through [`open_regular`]; inside [`with_file_bytes`] a path
//! reads as bytes handed in instead (a file dropped on the web page, which has no file system),
//! so the loaders, their checks and their messages are the same for both.

use std::cell::RefCell;
use std::fs::File;
use std::io::{BufRead, BufReader, Cursor, Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use crate::LoadErrorKind;

/// The gzip magic number.
pub const GZIP_MAGIC: [u8; 2] = [0x1f, 0x8b];

/// Whether a byte slice starts with the gzip magic number.
pub fn is_gzip(bytes: &[u8]) -> bool {
    bytes.len() >= 2 && bytes[..2] == GZIP_MAGIC
}

/// An opened input file, decompressed on the fly when it is gzip.
pub struct Input {
    /// The (decompressed) byte stream.
    pub reader: Box<dyn BufRead>,
    /// Whether the file is gzip-compressed.
    pub compressed: bool,
    /// Size of the file on disk (compressed size for gzip).
    pub file_len: u64,
}

thread_local! {
    /// Paths that read as in-memory bytes on this thread ([`with_file_bytes`]).
    static IN_MEMORY: RefCell<Vec<(PathBuf, Arc<Vec<u8>>)>> = const { RefCell::new(Vec::new()) };
}

/// Runs `f` with `path` reading as `bytes` (for every loader `f` calls on this thread): the
/// loaders' entry for data that are not in a file, e.g. [`crate::io::load_volume_from_bytes`].
/// Any other path still reads from disk (a detached NRRD's data file, an OBJ's `.mtl`).
pub fn with_file_bytes<T>(path: &Path, bytes: Arc<Vec<u8>>, f: impl FnOnce() -> T) -> T {
    struct Pop;
    impl Drop for Pop {
        fn drop(&mut self) {
            IN_MEMORY.with(|m| m.borrow_mut().pop());
        }
    }
    IN_MEMORY.with(|m| m.borrow_mut().push((path.to_path_buf(), bytes)));
    let _pop = Pop;
    f()
}

/// A file opened by [`open_regular`]: on disk, or bytes from [`with_file_bytes`].
pub enum Opened {
    Disk(File),
    Memory(Cursor<SharedBytes>),
}

/// Bytes shared with the caller of [`with_file_bytes`], readable through a [`Cursor`].
pub struct SharedBytes(Arc<Vec<u8>>);

impl AsRef<[u8]> for SharedBytes {
    fn as_ref(&self) -> &[u8] {
        &self.0
    }
}

impl Read for Opened {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        match self {
            Opened::Disk(f) => f.read(buf),
            Opened::Memory(c) => c.read(buf),
        }
    }
}

impl Seek for Opened {
    fn seek(&mut self, to: SeekFrom) -> std::io::Result<u64> {
        match self {
            Opened::Disk(f) => f.seek(to),
            Opened::Memory(c) => c.seek(to),
        }
    }
}

/// Opens a regular file for reading and returns it with its size. Directories, devices
/// (`/dev/zero`), pipes and sockets are refused before a byte is read: their size says nothing
/// about what reading them would cost, and `/dev/zero` never ends.
pub fn open_regular(path: &Path) -> Result<(Opened, u64), LoadErrorKind> {
    if let Some(bytes) = IN_MEMORY.with(|m| m.borrow().iter().rev().find(|(p, _)| p == path).map(|(_, b)| b.clone())) {
        let len = bytes.len() as u64;
        return Ok((Opened::Memory(Cursor::new(SharedBytes(bytes))), len));
    }
    let f = File::open(path)?;
    let meta = f.metadata()?;
    if meta.is_dir() {
        return Err(LoadErrorKind::Io(std::io::Error::other("is a directory, not a file")));
    }
    if !meta.is_file() {
        return Err(LoadErrorKind::Unsupported("not a regular file (a device, pipe or socket): vrt reads only regular files".into()));
    }
    Ok((Opened::Disk(f), meta.len()))
}

/// Reads a whole regular, uncompressed text file of at most `limit` bytes (checked against its
/// size before reading). `what` names the kind of file in the message.
pub fn read_text_file(path: &Path, limit: u64, what: &str) -> Result<Vec<u8>, LoadErrorKind> {
    let (f, len) = open_regular(path)?;
    if len > limit {
        return Err(LoadErrorKind::TooLarge(format!("{what} of {}, more than the limit of {}", super::human_bytes(len), super::human_bytes(limit))));
    }
    let mut buf = Vec::new();
    buf.try_reserve_exact(len as usize).map_err(|_| LoadErrorKind::TooLarge(format!("cannot allocate {} for the {what}", super::human_bytes(len))))?;
    // `take`: a file that grows while it is read still stops at the limit.
    f.take(limit.saturating_add(1)).read_to_end(&mut buf)?;
    if buf.len() as u64 > limit {
        return Err(LoadErrorKind::TooLarge(format!("{what} grew past the limit of {} while it was read", super::human_bytes(limit))));
    }
    Ok(buf)
}

/// Opens a file, detecting gzip. Only regular files are read ([`open_regular`]).
pub fn open(path: &Path) -> Result<Input, LoadErrorKind> {
    let (f, file_len) = open_regular(path)?;
    let mut br = BufReader::with_capacity(1 << 16, f);
    let head = br.fill_buf()?;
    if is_gzip(head) {
        let gz = flate2::bufread::MultiGzDecoder::new(br);
        Ok(Input { reader: Box::new(BufReader::with_capacity(1 << 16, GzErrors(gz))), compressed: true, file_len })
    } else {
        Ok(Input { reader: Box::new(br), compressed: false, file_len })
    }
}

/// Maps flate2's errors on corrupt streams to `InvalidData` with a clear message, and keeps
/// `UnexpectedEof` (a cut-off gzip stream) as it is, so it reads as truncation.
struct GzErrors<R: Read>(R);

impl<R: Read> Read for GzErrors<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        self.0.read(buf).map_err(|e| match e.kind() {
            std::io::ErrorKind::UnexpectedEof => e,
            _ => std::io::Error::new(std::io::ErrorKind::InvalidData, format!("corrupt gzip stream: {e}")),
        })
    }
}

/// Reads a whole file into memory, decompressing gzip, refusing more than `limit` bytes
/// (after decompression). Returns the bytes and whether the file was compressed.
pub fn read_all(path: &Path, limit: u64) -> Result<(Vec<u8>, bool), LoadErrorKind> {
    read_all_with(path, limit, None)
}

/// Inflated bytes after which [`read_all_with`] starts comparing the inflation ratio.
pub const RATIO_CHECK_AFTER: u64 = 64 << 20;

/// [`read_all`], and with `max_ratio` a gzip stream that inflates to more than `max_ratio`
/// times the compressed bytes it has consumed (checked as it goes, once
/// [`RATIO_CHECK_AFTER`] bytes are out) is refused there: a 37 MB file that inflates to 10 GB
/// stops after 64 MiB instead of filling memory up to the limit. For text formats whose real
/// files compress a few times (molecules: 4 to 8), never for volumes (an empty mask compresses
/// a thousandfold).
pub fn read_all_with(path: &Path, limit: u64, max_ratio: Option<u64>) -> Result<(Vec<u8>, bool), LoadErrorKind> {
    let (f, file_len) = open_regular(path)?;
    let consumed = std::sync::Arc::new(std::sync::atomic::AtomicU64::new(0));
    let mut br = BufReader::with_capacity(1 << 16, Counting { inner: f, n: consumed.clone() });
    let compressed = is_gzip(br.fill_buf()?);
    if !compressed && file_len > limit {
        return Err(LoadErrorKind::TooLarge(format!("the file has {file_len} bytes, more than the limit of {}", super::human_bytes(limit))));
    }
    let mut reader: Box<dyn Read> = if compressed { Box::new(GzErrors(flate2::bufread::MultiGzDecoder::new(br))) } else { Box::new(br) };
    let mut buf = Vec::new();
    if !compressed {
        buf.try_reserve_exact(file_len as usize).map_err(|_| LoadErrorKind::TooLarge(format!("cannot allocate {}", super::human_bytes(file_len))))?;
    }
    let mut piece = vec![0u8; 1 << 20];
    loop {
        let n = reader.read(&mut piece).map_err(map_read_error)?;
        if n == 0 {
            break;
        }
        if buf.len() as u64 + n as u64 > limit {
            return Err(LoadErrorKind::TooLarge(format!("the decompressed data pass the limit of {}", super::human_bytes(limit))));
        }
        buf.extend_from_slice(&piece[..n]);
        if let (true, Some(r)) = (compressed, max_ratio) {
            let out = buf.len() as u64;
            let used = consumed.load(std::sync::atomic::Ordering::Relaxed).max(1);
            if out >= RATIO_CHECK_AFTER && out > r.saturating_mul(used) {
                return Err(LoadErrorKind::TooLarge(format!(
                    "the gzip stream inflates more than {r} times ({} from {} read so far; a gzip bomb?): stopped reading",
                    super::human_bytes(out),
                    super::human_bytes(used)
                )));
            }
        }
    }
    Ok((buf, compressed))
}

/// Counts the bytes read through it.
struct Counting<R: Read> {
    inner: R,
    n: std::sync::Arc<std::sync::atomic::AtomicU64>,
}

impl<R: Read> Read for Counting<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let k = self.inner.read(buf)?;
        self.n.fetch_add(k as u64, std::sync::atomic::Ordering::Relaxed);
        Ok(k)
    }
}

/// A read error as a load error: a cut-off stream becomes `Truncated`.
pub(crate) fn map_read_error(e: std::io::Error) -> LoadErrorKind {
    match e.kind() {
        std::io::ErrorKind::UnexpectedEof => LoadErrorKind::Truncated(format!("the compressed stream ends early ({e})")),
        std::io::ErrorKind::InvalidData => LoadErrorKind::BadData(e.to_string()),
        _ => LoadErrorKind::Io(e),
    }
}
