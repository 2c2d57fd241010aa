//! OpenDX scalar grids (`.dx`, `.dx.gz`) as APBS, GridDataFormats and PyMOL write them.
//!
//! Reads `object N class gridpositions counts nx ny nz`, `origin`, three `delta` lines (any
//! direction, so skewed grids work), and `object N class array ... items N [data] follows`
//! with ASCII data, z fastest (reordered to x fastest). Comments (`#`), blank lines, quoted
//! words (`type "double"`), tabs, a short last data line and trailing `attribute` / `object
//! ... class field` / `component` lines are accepted. Binary (`binary`, `ieee`, `data file`)
//! arrays and arrays of vectors (rank > 0) are rejected with a clear error.

use std::io::BufRead;
use std::path::Path;

use glam::{Mat3, Vec3};

use super::text::{parse_f64, read_values, LineReader, Values};
use super::{checked_voxel_count, compress, finish, permute, LoadOptions};
use crate::{LoadError, LoadErrorKind, Volume, VolumeFileFormat, VoxelData};

/// Loads an OpenDX file, streaming it line by line (gzip decompressed on the fly): memory is
/// one capped line plus the voxels, which the header's counts must fit into
/// `LoadOptions::max_bytes` before they are read.
pub fn load_dx(path: &Path, opts: &LoadOptions) -> Result<Volume, LoadError> {
    let inp = compress::open(path).map_err(|k| LoadError::new(path, k))?;
    let room = (!inp.compressed).then_some(inp.file_len);
    parse(path, LineReader::new(inp.reader), inp.compressed, room, opts).map_err(|k| LoadError::new(path, k))
}

/// Parses OpenDX text already in memory (`path` names the volume and its errors).
pub fn parse_dx(path: &Path, bytes: &[u8], opts: &LoadOptions) -> Result<Volume, LoadError> {
    parse(path, LineReader::new(bytes), false, Some(bytes.len() as u64), opts).map_err(|k| LoadError::new(path, k))
}

/// `room`: size of the input in bytes when known (bounds the first allocation of the values).
fn parse<R: BufRead>(path: &Path, mut lines: LineReader<R>, gz: bool, room: Option<u64>, opts: &LoadOptions) -> Result<Volume, LoadErrorKind> {
    let mut counts: Option<[u64; 3]> = None;
    let mut origin: Option<Vec3> = None;
    let mut deltas: Vec<Vec3> = Vec::new();
    let mut data_start: Option<(u64, String)> = None;
    while let Some((line_no, raw_line)) = lines.next_line()? {
        let line = String::from_utf8_lossy(raw_line);
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        if raw_line.iter().any(|&c| c < 0x20 && !matches!(c, b'\t' | b'\r')) {
            return Err(LoadErrorKind::BadHeader(format!("line {line_no}: binary bytes in the header (not an OpenDX text file?)")));
        }
        let toks: Vec<String> = line.split_whitespace().map(|t| t.trim_matches('"').to_ascii_lowercase()).collect();
        let bad = |what: &str| LoadErrorKind::BadHeader(format!("line {line_no}: {what}: {line:?}"));
        let num3 = |t: &[String]| -> Option<[f64; 3]> {
            if t.len() < 3 {
                return None;
            }
            Some([parse_f64(&t[0])?, parse_f64(&t[1])?, parse_f64(&t[2])?])
        };
        match toks[0].as_str() {
            "object" => {
                let class = toks.iter().position(|t| t == "class").and_then(|i| toks.get(i + 1)).map(String::as_str).unwrap_or("");
                match class {
                    "gridpositions" => {
                        let i = toks.iter().position(|t| t == "counts").ok_or_else(|| bad("gridpositions without counts"))?;
                        let c = &toks[i + 1..];
                        if c.len() != 3 {
                            return Err(bad("expected three grid counts (only 3-D grids are supported)"));
                        }
                        let mut n = [0u64; 3];
                        for k in 0..3 {
                            n[k] = c[k].parse::<u64>().map_err(|_| bad("grid counts must be non-negative integers"))?;
                        }
                        counts = Some(n);
                    }
                    "array" => {
                        let get = |key: &str| toks.iter().position(|t| t == key).and_then(|i| toks.get(i + 1)).cloned();
                        if let Some(r) = get("rank") {
                            if r != "0" {
                                return Err(LoadErrorKind::Unsupported(format!("line {line_no}: array of rank {r}; only scalar (rank 0) data are supported")));
                            }
                        }
                        if let Some(s) = get("shape") {
                            if s != "1" {
                                return Err(LoadErrorKind::Unsupported(format!("line {line_no}: array of shape {s}; only scalar data are supported")));
                            }
                        }
                        if toks.iter().any(|t| matches!(t.as_str(), "binary" | "ieee" | "msb" | "lsb" | "xdr")) {
                            return Err(LoadErrorKind::Unsupported(format!("line {line_no}: binary DX data; only ASCII data are supported")));
                        }
                        let items = get("items").ok_or_else(|| bad("array without items"))?;
                        let items = items.parse::<u64>().map_err(|_| bad("items must be a non-negative integer"))?;
                        let ty = get("type").unwrap_or_else(|| "float".into());
                        if !toks.iter().any(|t| t == "follows") {
                            return Err(LoadErrorKind::Unsupported(format!(
                                "line {line_no}: data not inline (no `follows`); DX data in a separate file or at a byte offset are not supported"
                            )));
                        }
                        data_start = Some((items, ty));
                        break;
                    }
                    // gridconnections, field and anything else carry nothing we need.
                    _ => {}
                }
            }
            "origin" => {
                origin = Some(num3(&toks[1..]).map(|v| Vec3::new(v[0] as f32, v[1] as f32, v[2] as f32)).ok_or_else(|| bad("origin needs three numbers"))?)
            }
            "delta" => {
                let v = num3(&toks[1..]).ok_or_else(|| bad("delta needs three numbers"))?;
                if deltas.len() == 3 {
                    return Err(bad("more than three delta lines"));
                }
                deltas.push(Vec3::new(v[0] as f32, v[1] as f32, v[2] as f32));
            }
            "attribute" | "component" | "end" => {}
            _ => {
                // A number where the header should be: no array header was found before it.
                return Err(LoadErrorKind::BadHeader(format!("line {line_no}: unexpected {:?} (not an OpenDX header line)", truncate(line, 40))));
            }
        }
    }
    if !lines.saw_text {
        return Err(LoadErrorKind::BadHeader("the file is empty".into()));
    }
    let (items, ty) = data_start.ok_or_else(|| LoadErrorKind::BadHeader("no `object ... class array ... follows` line: not an OpenDX scalar grid".into()))?;
    let counts = counts.ok_or_else(|| LoadErrorKind::BadHeader("no `class gridpositions counts` line".into()))?;
    let origin = origin.ok_or_else(|| LoadErrorKind::BadHeader("no `origin` line".into()))?;
    if deltas.len() != 3 {
        return Err(LoadErrorKind::BadHeader(format!("expected three `delta` lines, found {}", deltas.len())));
    }
    let n = checked_voxel_count(counts, 4, opts.max_bytes)?;
    if items != n as u64 {
        return Err(LoadErrorKind::BadHeader(format!(
            "array has {items} items but the grid counts {}x{}x{} need {n} (dims disagree with the data size)",
            counts[0], counts[1], counts[2]
        )));
    }
    let room = room.map(|r| r.saturating_sub(lines.consumed));
    let Values { values, extra_at } = read_values(&mut lines, n, "DX data", room, &opts.progress)?;
    if let Some(line) = extra_at {
        return Err(LoadErrorKind::BadData(format!("more than the {n} values the header declares (line {line})")));
    }
    let dims = [counts[0] as u32, counts[1] as u32, counts[2] as u32];
    // DX order: z fastest, then y, then x.
    let values = permute(&values, [counts[2] as usize, counts[1] as usize, counts[0] as usize], [2, 1, 0]);
    let axes = Mat3::from_cols(deltas[0], deltas[1], deltas[2]);
    let skew = if is_diag(axes) { "" } else { ", skewed deltas" };
    let note = if matches!(ty.as_str(), "double") { " (double read as f32)" } else { "" };
    let format = format!("OpenDX {ty}{note}{skew}{}", if gz { ", gzip" } else { "" });
    finish(path, dims, VoxelData::F32(values), origin, axes, format, VolumeFileFormat::Dx)
}

fn is_diag(m: Mat3) -> bool {
    m.x_axis.y == 0.0 && m.x_axis.z == 0.0 && m.y_axis.x == 0.0 && m.y_axis.z == 0.0 && m.z_axis.x == 0.0 && m.z_axis.y == 0.0
}

fn truncate(s: &str, n: usize) -> String {
    s.chars().take(n).collect()
}
