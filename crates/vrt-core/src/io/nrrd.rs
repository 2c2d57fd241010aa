//! NRRD volumes (`.nrrd` with attached data, `.nhdr` with a detached `data file:`).
//!
//! Supported: 3-D scalar data (2-D is read as one slice); encodings `raw`, `gzip`/`gz` and
//! `text`/`ascii`/`txt`; types signed/unsigned char, short and ushort (kept), float (kept),
//! and int, uint, long long, unsigned long long and double (converted to f32, noted in the
//! format string); `endian`; `sizes`; `space directions` (any directions, so flipped or
//! oblique axes work); `space origin`; `spacings` (when there are no space directions);
//! `byte skip` (-1 = data at the end of a raw file; for gzip the skip applies to the
//! decompressed stream); `line skip`. Coordinates are kept in the file's space (e.g. LPS
//! millimetres); the format string names that space. `bzip2`/`hex` encodings, `data file:
//! LIST` and multi-file data are rejected with a clear error.

use std::io::{BufRead, BufReader, Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};

use glam::{Mat3, Vec3};

use super::text::{parse_f64, read_values, LineReader, Values, MAX_NRRD_TEXT_LINE_BYTES};
use super::{checked_voxel_count, compress, finish, has_more, read_voxels_mapped, skip_bytes, FileType, LoadOptions};
use crate::{LoadError, LoadErrorKind, Volume, VoxelData};

const MAX_HEADER_BYTES: usize = 1 << 20;

/// Loads a NRRD file (attached or detached header).
pub fn load_nrrd(path: &Path, opts: &LoadOptions) -> Result<Volume, LoadError> {
    read(path, opts)
}

fn file_type(t: &str) -> Option<FileType> {
    Some(match t {
        "signed char" | "int8" | "int8_t" => FileType::I8,
        "uchar" | "unsigned char" | "uint8" | "uint8_t" => FileType::U8,
        "short" | "short int" | "signed short" | "signed short int" | "int16" | "int16_t" => FileType::I16,
        "ushort" | "unsigned short" | "unsigned short int" | "uint16" | "uint16_t" => FileType::U16,
        "int" | "signed int" | "int32" | "int32_t" => FileType::I32,
        "uint" | "unsigned int" | "uint32" | "uint32_t" => FileType::U32,
        "longlong" | "long long" | "long long int" | "signed long long" | "signed long long int" | "int64" | "int64_t" => FileType::I64,
        "ulonglong" | "unsigned long long" | "unsigned long long int" | "uint64" | "uint64_t" => FileType::U64,
        "float" => FileType::F32,
        "double" => FileType::F64,
        _ => return None,
    })
}

/// Parses `(x,y,z)` vectors or `none` entries.
fn parse_vectors(s: &str) -> Result<Vec<Option<Vec<f64>>>, String> {
    let mut out = Vec::new();
    let mut rest = s.trim();
    while !rest.is_empty() {
        if let Some(r) = rest.strip_prefix("none") {
            out.push(None);
            rest = r.trim_start();
            continue;
        }
        if !rest.starts_with('(') {
            return Err(format!("expected `(x,y,z)` or `none` at {:?}", rest.chars().take(20).collect::<String>()));
        }
        let close = rest.find(')').ok_or("missing `)`")?;
        let inner = &rest[1..close];
        let v: Option<Vec<f64>> = inner.split(',').map(parse_f64).collect();
        out.push(Some(v.ok_or_else(|| format!("bad vector ({inner})"))?));
        rest = rest[close + 1..].trim_start();
    }
    Ok(out)
}

fn read(path: &Path, opts: &LoadOptions) -> Result<Volume, LoadError> {
    let err = |k| LoadError::new(path, k);
    let (f, file_len) = compress::open_regular(path).map_err(err)?;
    let mut r = BufReader::new(f);
    // Header: lines up to a blank line or the end of the file.
    let mut fields: Vec<(usize, String, String)> = Vec::new();
    let mut header_len = 0usize;
    let mut line_no = 0usize;
    let mut first = true;
    loop {
        let mut buf = Vec::new();
        let got = (&mut r).take(65536).read_until(b'\n', &mut buf).map_err(|e| err(e.into()))?;
        if got == 0 {
            break;
        }
        header_len += got;
        line_no += 1;
        if header_len > MAX_HEADER_BYTES || (buf.len() == 65536 && buf.last() != Some(&b'\n')) {
            return Err(err(LoadErrorKind::BadHeader("header line too long or no blank line ending the header in the first MiB (not a NRRD file?)".into())));
        }
        let line = String::from_utf8_lossy(&buf);
        let line = line.trim_end_matches(['\n', '\r']);
        if first {
            first = false;
            if !line.starts_with("NRRD000") {
                let shown: String = line.chars().take(16).filter(|c| !c.is_control()).collect();
                return Err(err(LoadErrorKind::BadHeader(format!("not a NRRD file: the first line must start with `NRRD000`, found {shown:?}"))));
            }
            continue;
        }
        if line.trim().is_empty() {
            break;
        }
        if line.starts_with('#') {
            continue;
        }
        if let Some(kv) = line.find(":=") {
            if line.find(": ").is_none_or(|f| kv < f) {
                continue; // key/value pair: not needed
            }
        }
        let Some(i) = line.find(": ") else {
            return Err(err(LoadErrorKind::BadHeader(format!(
                "line {line_no}: expected `field: value`, found {:?}",
                line.chars().take(60).collect::<String>()
            ))));
        };
        fields.push((line_no, line[..i].trim().to_ascii_lowercase(), line[i + 2..].trim().to_string()));
    }
    if first {
        return Err(err(LoadErrorKind::BadHeader("the file is empty".into())));
    }
    let get = |k: &str| fields.iter().find(|f| f.1 == k).map(|f| (f.0, f.2.clone()));
    let need = |k: &str| get(k).ok_or_else(|| err(LoadErrorKind::BadHeader(format!("required field `{k}` is missing"))));
    let bad = |ln: usize, msg: String| err(LoadErrorKind::BadHeader(format!("line {ln}: {msg}")));

    let (ln, dim) = need("dimension")?;
    let dim: usize = dim.parse().map_err(|_| bad(ln, format!("dimension {dim:?} is not a number")))?;
    if !(2..=3).contains(&dim) {
        return Err(err(LoadErrorKind::Unsupported(format!("NRRD dimension {dim}: only 3-D (or 2-D) scalar volumes are supported"))));
    }
    let (ln, ty_s) = need("type")?;
    let ty = file_type(&ty_s.to_ascii_lowercase()).ok_or_else(|| err(LoadErrorKind::Unsupported(format!("line {ln}: NRRD type {ty_s:?}"))))?;
    let (ln, sizes_s) = need("sizes")?;
    let sizes: Option<Vec<u64>> = sizes_s.split_whitespace().map(|s| s.parse().ok()).collect();
    let mut sizes = sizes.filter(|s| s.len() == dim).ok_or_else(|| bad(ln, format!("sizes {sizes_s:?} must be {dim} non-negative integers")))?;
    let (ln, enc) = need("encoding")?;
    let enc = enc.to_ascii_lowercase();
    let enc = match enc.as_str() {
        "raw" => "raw",
        "gzip" | "gz" => "gzip",
        "text" | "txt" | "ascii" => "text",
        other => return Err(err(LoadErrorKind::Unsupported(format!("line {ln}: NRRD encoding {other:?} (supported: raw, gzip, text)")))),
    };
    let big_endian = match get("endian") {
        Some((_, e)) if e.eq_ignore_ascii_case("big") => true,
        Some((_, e)) if e.eq_ignore_ascii_case("little") => false,
        Some((ln, e)) => return Err(bad(ln, format!("endian {e:?} must be little or big"))),
        None if ty.size() > 1 && enc != "text" => {
            return Err(err(LoadErrorKind::BadHeader("field `endian` is missing (required for multi-byte types)".into())))
        }
        None => false,
    };

    // Geometry.
    let mut axes = [Vec3::X, Vec3::Y, Vec3::Z];
    let mut origin = Vec3::ZERO;
    let mut geo_note = String::new();
    if let Some((ln, sd)) = get("space directions") {
        let v = parse_vectors(&sd).map_err(|m| bad(ln, format!("space directions: {m}")))?;
        if v.len() != dim {
            return Err(bad(ln, format!("space directions has {} entries for dimension {dim}", v.len())));
        }
        for (i, d) in v.iter().enumerate() {
            let d = d.as_ref().ok_or_else(|| {
                err(LoadErrorKind::Unsupported(format!("line {ln}: axis {i} is not a space axis (`none`); only scalar volumes are supported")))
            })?;
            if d.len() != 3 && !(d.len() == 2 && dim == 2) {
                return Err(err(LoadErrorKind::Unsupported(format!("line {ln}: {}-D space directions; only 3-D space is supported", d.len()))));
            }
            axes[i] = Vec3::new(d[0] as f32, d[1] as f32, d.get(2).copied().unwrap_or(0.0) as f32);
        }
        if let Some((ln, so)) = get("space origin") {
            let v = parse_vectors(&so).map_err(|m| bad(ln, format!("space origin: {m}")))?;
            match v.as_slice() {
                [Some(o)] if o.len() == 3 || o.len() == 2 => origin = Vec3::new(o[0] as f32, o[1] as f32, o.get(2).copied().unwrap_or(0.0) as f32),
                _ => return Err(bad(ln, format!("space origin {so:?} must be one vector"))),
            }
        }
    } else if let Some((ln, sp)) = get("spacings") {
        let v: Option<Vec<f64>> = sp.split_whitespace().map(parse_f64).collect();
        let v = v.filter(|v| v.len() == dim).ok_or_else(|| bad(ln, format!("spacings {sp:?} must be {dim} numbers")))?;
        // NaN is NRRD's "no spacing known" for an axis: unit spacing, said in the format
        // string. Zero and infinite spacings place nothing and are refused; a negative one
        // mirrors its axis (kept, and said).
        let mut unknown = Vec::new();
        for (i, s) in v.iter().enumerate() {
            if s.is_nan() {
                unknown.push(i.to_string());
                continue;
            }
            if !s.is_finite() || *s == 0.0 || (*s as f32).abs() < f32::MIN_POSITIVE {
                return Err(bad(ln, format!("spacings {sp:?}: axis {i} has spacing {s}; a spacing must be a finite non-zero number (or nan for unknown)")));
            }
            if *s < 0.0 {
                geo_note.push_str(&format!(", axis {i} spacing {s} (mirrored)"));
            }
            axes[i] *= *s as f32;
        }
        if !unknown.is_empty() {
            geo_note.push_str(&format!(", spacing of axis {} unknown (nan): unit voxels", unknown.join(", ")));
        }
        if let Some((_, mins)) = get("axis mins") {
            let m: Option<Vec<f64>> = mins.split_whitespace().map(parse_f64).collect();
            if let Some(m) = m.filter(|m| m.len() == dim && m.iter().all(|x| x.is_finite())) {
                origin = Vec3::new(m[0] as f32, m[1] as f32, m.get(2).copied().unwrap_or(0.0) as f32);
                geo_note.push_str(", origin from axis mins");
            }
        }
    } else {
        geo_note = ", no spacing given (unit voxels)".into();
    }
    if dim == 2 {
        sizes.push(1);
    }
    let space = get("space").map(|s| format!(", space {}", s.1)).unwrap_or_default();

    let (byte_skip, line_skip) = {
        let num = |k: &str| -> Result<i64, LoadError> {
            match get(k) {
                Some((ln, v)) => v.parse::<i64>().map_err(|_| bad(ln, format!("{k} {v:?} is not an integer"))),
                None => Ok(0),
            }
        };
        (num("byte skip")?, num("line skip")?)
    };
    if byte_skip < -1 || line_skip < 0 {
        return Err(err(LoadErrorKind::BadHeader(format!("byte skip {byte_skip} / line skip {line_skip} out of range"))));
    }
    if byte_skip == -1 && enc != "raw" {
        return Err(err(LoadErrorKind::BadHeader("byte skip -1 is only allowed with raw encoding".into())));
    }

    let n = checked_voxel_count([sizes[0], sizes[1], sizes[2]], ty.voxel_type().size_bytes() as u64, opts.max_bytes).map_err(err)?;
    let data_bytes = n as u64 * ty.size();

    // Where the data are.
    let detached = get("data file").or_else(|| get("datafile"));
    let (data_path, mut reader, data_start, data_len): (PathBuf, Box<dyn BufRead>, u64, u64) = match &detached {
        Some((ln, df)) => {
            let first = df.split_whitespace().next().unwrap_or("");
            if first == "LIST" || df.split_whitespace().count() > 1 {
                return Err(err(LoadErrorKind::Unsupported(format!("line {ln}: multi-file data (`data file: {df}`) is not supported"))));
            }
            let p = if Path::new(df).is_absolute() { PathBuf::from(df) } else { path.parent().unwrap_or(Path::new(".")).join(df) };
            let (f, len) = compress::open_regular(&p).map_err(|k| {
                let named = format!("data file named by the NRRD header {}", path.display());
                LoadError::new(
                    &p,
                    match k {
                        LoadErrorKind::Io(e) => LoadErrorKind::Io(std::io::Error::new(e.kind(), format!("{named}: {e}"))),
                        LoadErrorKind::Unsupported(m) => LoadErrorKind::Unsupported(format!("{named}: {m}")),
                        k => k,
                    },
                )
            })?;
            (p, Box::new(BufReader::new(f)), 0, len)
        }
        None => (path.to_path_buf(), Box::new(r), header_len as u64, file_len),
    };
    let derr = |k| LoadError::new(&data_path, k);
    // Uncompressed raw data: the file's size must hold what the header implies, checked
    // before anything is read (a header that promises 4 GiB over a 1 KiB file costs nothing).
    if enc == "raw" && byte_skip >= 0 && line_skip == 0 {
        let need = data_start.saturating_add(byte_skip as u64).saturating_add(data_bytes);
        if data_len < need {
            return Err(derr(LoadErrorKind::Truncated(format!(
                "sizes {}x{}x{} ({}) need {data_bytes} data bytes{}, the file has only {} after the header",
                sizes[0],
                sizes[1],
                sizes[2],
                ty.name(),
                if byte_skip > 0 { format!(" after a byte skip of {byte_skip}") } else { String::new() },
                data_len.saturating_sub(data_start)
            ))));
        }
    }
    for i in 0..line_skip {
        let mut buf = Vec::new();
        let got = (&mut reader).take(1 << 20).read_until(b'\n', &mut buf).map_err(|e| derr(e.into()))?;
        if got == 0 {
            return Err(derr(LoadErrorKind::Truncated(format!("line skip {line_skip}: the data end after {i} lines"))));
        }
    }
    let mut note = String::new();
    if ty.voxel_type() == crate::VoxelType::F32 && ty != FileType::F32 {
        note = format!(" (converted from {} to f32)", ty.name());
    }
    let data = match enc {
        "raw" => {
            if byte_skip == -1 {
                if data_len < data_bytes {
                    return Err(derr(LoadErrorKind::Truncated(format!("byte skip -1: the file has {data_len} bytes, the data need {data_bytes}"))));
                }
                let (mut f, _) = compress::open_regular(&data_path).map_err(derr)?;
                f.seek(SeekFrom::Start(data_len - data_bytes)).map_err(|e| derr(e.into()))?;
                read_voxels_mapped(&mut BufReader::new(f), ty, big_endian, [n, 1, 1], [0, 1, 2], true, &opts.progress).map_err(derr)?
            } else {
                skip_bytes(&mut reader, byte_skip as u64, "byte skip").map_err(derr)?;
                let there = data_len >= data_start + byte_skip as u64 + data_bytes;
                let v = read_voxels_mapped(&mut reader, ty, big_endian, [n, 1, 1], [0, 1, 2], there, &opts.progress).map_err(derr)?;
                if has_more(&mut reader).map_err(derr)? {
                    let extra = data_len.saturating_sub(data_start + byte_skip as u64 + data_bytes);
                    return Err(derr(LoadErrorKind::BadData(format!(
                        "{extra} bytes after the {data_bytes} data bytes of sizes {}x{}x{} ({}) (dims disagree with the data size)",
                        sizes[0],
                        sizes[1],
                        sizes[2],
                        ty.name()
                    ))));
                }
                v
            }
        }
        "gzip" => {
            let mut gz: Box<dyn Read> = Box::new(GzRead(flate2::bufread::MultiGzDecoder::new(reader)));
            skip_bytes(&mut gz, byte_skip as u64, "byte skip (after decompression)").map_err(derr)?;
            let v = read_voxels_mapped(&mut gz, ty, big_endian, [n, 1, 1], [0, 1, 2], false, &opts.progress).map_err(derr)?;
            if has_more(&mut gz).map_err(|k| {
                derr(match k {
                    LoadErrorKind::Io(e) => compress::map_read_error(e),
                    k => k,
                })
            })? {
                return Err(derr(LoadErrorKind::BadData(format!(
                    "the decompressed data continue past the {data_bytes} bytes of sizes {}x{}x{} ({}) (dims disagree with the data size)",
                    sizes[0],
                    sizes[1],
                    sizes[2],
                    ty.name()
                ))));
            }
            v
        }
        _ => {
            // Streamed line by line (each line capped), so only the values take memory.
            let mut lines = LineReader::with_cap(&mut reader, MAX_NRRD_TEXT_LINE_BYTES);
            let Values { values: v, extra_at } =
                read_values(&mut lines, n, "NRRD text data", Some(data_len.saturating_sub(data_start)), &opts.progress).map_err(derr)?;
            if let Some(line) = extra_at {
                return Err(derr(LoadErrorKind::BadData(format!("more than the {n} values the sizes declare (data line {line})"))));
            }
            to_type(v, ty)
        }
    };
    let dims = [sizes[0] as u32, sizes[1] as u32, sizes[2] as u32];
    let format = format!(
        "NRRD {}{note}, {}{}{space}{geo_note}",
        ty_s,
        if enc == "raw" {
            "raw"
        } else if enc == "gzip" {
            "gzip"
        } else {
            "text"
        },
        if detached.is_some() { ", detached data" } else { "" }
    );
    finish(path, dims, data, origin, Mat3::from_cols(axes[0], axes[1], axes[2]), format, crate::VolumeFileFormat::Nrrd).map_err(err)
}

/// Text values to the in-memory type of `ty` (saturating for integer types).
fn to_type(v: Vec<f32>, ty: FileType) -> VoxelData {
    match ty {
        FileType::U8 => VoxelData::U8(v.into_iter().map(|x| x as u8).collect()),
        FileType::I8 => VoxelData::I8(v.into_iter().map(|x| x as i8).collect()),
        FileType::U16 => VoxelData::U16(v.into_iter().map(|x| x as u16).collect()),
        FileType::I16 => VoxelData::I16(v.into_iter().map(|x| x as i16).collect()),
        _ => VoxelData::F32(v),
    }
}

/// Read adapter classifying gzip errors like [`compress`] does.
struct GzRead<R: Read>(R);

impl<R: Read> Read for GzRead<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        self.0.read(buf).map_err(|e| match e.kind() {
            std::io::ErrorKind::UnexpectedEof => e,
            _ => std::io::Error::new(std::io::ErrorKind::InvalidData, format!("corrupt gzip stream: {e}")),
        })
    }
}
