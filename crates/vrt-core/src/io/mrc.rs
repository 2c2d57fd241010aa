//! MRC 2014 / CCP4 maps (`.mrc .map .ccp4 .mrcs`, optionally gzip-compressed).
//!
//! * Modes 0 (int8; unsigned when an IMOD stamp says so), 1 (int16), 2 (float32), 6 (uint16)
//!   and 12 (float16, stored as f32). Complex and 4-bit modes are rejected.
//! * Byte order from the machine stamp (`44 41`/`44 44` little, `11 11` big); when the stamp
//!   is invalid or contradicts the header, the order that makes NX/NY/NZ, MODE and
//!   MAPC/MAPR/MAPS plausible wins (the format string says so).
//! * MAPC/MAPR/MAPS: the voxels are reordered so that the volume is x fastest along the crystal
//!   X, Y, Z axes; `dims` are in that order.
//! * NSYMBT bytes of extended header are skipped. (As in ChimeraX, a file whose size only fits
//!   without the extended header it declares is read without it.)
//! * Grid axes: the standard crystallographic orthogonalisation of the cell (a along x, b in
//!   the xy plane), column i divided by MX, MY, MZ. Cells of size 0 fall back to 1 Å voxels.
//! * Placement, following PyMOL (whose test files `h2o-elf-nstart-*.{mrc,ccp4}` define it):
//!   the first voxel lies at the MRC-2000 ORIGIN (words 50-52) when that is nonzero and the
//!   `MAP ` word is present, NSTART being ignored; otherwise at NSTART (permuted to X, Y, Z)
//!   times the grid axes. Then, when the legacy CCP4 skew flag LSKFLG (word 25) is 1, the skew
//!   transformation is applied on top: `Xo(atoms) = S^-1 Xo(map) + t` with S = SKWMAT (words
//!   26-34) and t = SKWTRN (words 35-37), so the skew translation adds to NSTART.

use std::path::Path;

use glam::{DMat3, DVec3, Mat3, Vec3};

use super::{checked_voxel_count, compress, finish, has_more, read_voxels_mapped, skip_bytes, FileType, LoadOptions};
use crate::{LoadError, LoadErrorKind, Volume};

/// Size of the fixed MRC header.
pub const HEADER_BYTES: usize = 1024;

/// IMOD's stamp in word 39.
const IMOD_STAMP: i32 = 1146047817;

/// The fields of an MRC header this reader uses (in file order; lengths in Å).
#[derive(Clone, Debug, PartialEq)]
pub struct MrcHeader {
    /// NC, NR, NS: columns, rows, sections (file order).
    pub n: [i32; 3],
    pub mode: i32,
    /// NCSTART, NRSTART, NSSTART (file order).
    pub nstart: [i32; 3],
    /// MX, MY, MZ (crystal order).
    pub m: [i32; 3],
    /// Cell lengths a, b, c.
    pub cell: [f32; 3],
    /// Cell angles alpha, beta, gamma in degrees.
    pub angles: [f32; 3],
    /// MAPC, MAPR, MAPS (1-based crystal axis of columns, rows, sections).
    pub axes: [i32; 3],
    pub dmin: f32,
    pub dmax: f32,
    pub dmean: f32,
    pub ispg: i32,
    pub nsymbt: i32,
    pub lskflg: i32,
    pub skwmat: [f32; 9],
    pub skwtrn: [f32; 3],
    pub imod_stamp: i32,
    pub imod_flags: i32,
    pub origin: [f32; 3],
    pub has_map_word: bool,
    pub machst: [u8; 4],
    pub big_endian: bool,
    /// Whether the byte order came from the plausibility check rather than the stamp.
    pub order_guessed: bool,
    pub rms: f32,
    pub labels: Vec<String>,
}

fn word_i32(h: &[u8], w: usize, big: bool) -> i32 {
    let b: [u8; 4] = h[4 * (w - 1)..4 * w].try_into().unwrap_or([0; 4]);
    if big {
        i32::from_be_bytes(b)
    } else {
        i32::from_le_bytes(b)
    }
}

fn word_f32(h: &[u8], w: usize, big: bool) -> f32 {
    f32::from_bits(word_i32(h, w, big) as u32)
}

/// Whether the header words make sense in a byte order (used to choose the order).
fn plausible(h: &[u8], big: bool) -> bool {
    let n = [word_i32(h, 1, big), word_i32(h, 2, big), word_i32(h, 3, big)];
    let mode = word_i32(h, 4, big);
    let ax = [word_i32(h, 17, big), word_i32(h, 18, big), word_i32(h, 19, big)];
    let axes_ok = ax == [0, 0, 0] || {
        let mut s = ax;
        s.sort();
        s == [1, 2, 3]
    };
    // Byte-swapped small numbers are huge, so these ranges tell the orders apart; zero and
    // negative sizes stay plausible here so that they get their own error message.
    n.iter().all(|&d| d.unsigned_abs() <= 1 << 24) && (0..=1024).contains(&mode) && axes_ok
}

/// Parses the 1024-byte header (byte order chosen as described in the module docs).
pub fn parse_header(h: &[u8]) -> Result<MrcHeader, LoadErrorKind> {
    if h.is_empty() {
        return Err(LoadErrorKind::BadHeader("the file is empty".into()));
    }
    if h.len() < HEADER_BYTES {
        return Err(LoadErrorKind::Truncated(format!("an MRC header needs {HEADER_BYTES} bytes, the file has only {}", h.len())));
    }
    let machst: [u8; 4] = h[212..216].try_into().unwrap_or([0; 4]);
    let stamp = match machst {
        [0x44, 0x41, ..] | [0x44, 0x44, ..] => Some(false),
        [0x11, 0x11, ..] => Some(true),
        _ => None,
    };
    let (le, be) = (plausible(h, false), plausible(h, true));
    let (big_endian, order_guessed) = match stamp {
        Some(big) if (big && be) || (!big && le) => (big, false),
        _ if le => (false, true),
        _ if be => (true, true),
        _ => {
            let w = |big| {
                format!(
                    "NX,NY,NZ = {},{},{}, MODE = {}, MAPC,MAPR,MAPS = {},{},{}",
                    word_i32(h, 1, big),
                    word_i32(h, 2, big),
                    word_i32(h, 3, big),
                    word_i32(h, 4, big),
                    word_i32(h, 17, big),
                    word_i32(h, 18, big),
                    word_i32(h, 19, big)
                )
            };
            let map = if &h[208..211] == b"MAP" { "" } else { " and no 'MAP ' word at byte 208" };
            return Err(LoadErrorKind::BadHeader(format!("not a valid MRC/CCP4 header{map}: little-endian it reads {}; big-endian {}", w(false), w(true))));
        }
    };
    let b = big_endian;
    let i3 = |w: usize| [word_i32(h, w, b), word_i32(h, w + 1, b), word_i32(h, w + 2, b)];
    let f3 = |w: usize| [word_f32(h, w, b), word_f32(h, w + 1, b), word_f32(h, w + 2, b)];
    let mut skwmat = [0f32; 9];
    for (i, s) in skwmat.iter_mut().enumerate() {
        *s = word_f32(h, 26 + i, b);
    }
    let nlabl = word_i32(h, 56, b).clamp(0, 10) as usize;
    let labels = (0..nlabl)
        .map(|i| String::from_utf8_lossy(&h[224 + 80 * i..224 + 80 * (i + 1)]).trim_matches(|c: char| c == '\0' || c.is_whitespace()).to_string())
        .filter(|s| !s.is_empty())
        .collect();
    Ok(MrcHeader {
        n: i3(1),
        mode: word_i32(h, 4, b),
        nstart: i3(5),
        m: i3(8),
        cell: f3(11),
        angles: f3(14),
        axes: i3(17),
        dmin: word_f32(h, 20, b),
        dmax: word_f32(h, 21, b),
        dmean: word_f32(h, 22, b),
        ispg: word_i32(h, 23, b),
        nsymbt: word_i32(h, 24, b),
        lskflg: word_i32(h, 25, b),
        skwmat,
        skwtrn: f3(35),
        imod_stamp: word_i32(h, 39, b),
        imod_flags: word_i32(h, 40, b),
        origin: f3(50),
        has_map_word: &h[208..211] == b"MAP",
        machst,
        big_endian,
        order_guessed,
        rms: word_f32(h, 55, b),
        labels,
    })
}

impl MrcHeader {
    /// Storage type of the voxels.
    pub(crate) fn file_type(&self) -> Result<FileType, LoadErrorKind> {
        match self.mode {
            0 if self.imod_stamp == IMOD_STAMP && self.imod_flags & 1 == 0 => Ok(FileType::U8),
            0 => Ok(FileType::I8),
            1 => Ok(FileType::I16),
            2 => Ok(FileType::F32),
            6 => Ok(FileType::U16),
            12 => Ok(FileType::F16),
            3 | 4 => Err(LoadErrorKind::Unsupported(format!(
                "MRC mode {} (complex {}) is not a scalar map",
                self.mode,
                if self.mode == 3 { "int16" } else { "float32" }
            ))),
            101 => Err(LoadErrorKind::Unsupported("MRC mode 101 (4-bit packed) is not supported".into())),
            m => Err(LoadErrorKind::Unsupported(format!("unknown MRC mode {m} (supported: 0 int8, 1 int16, 2 float32, 6 uint16, 12 float16)"))),
        }
    }

    /// Crystal axis (0-based) of file axes 0 (columns), 1 (rows), 2 (sections).
    pub fn axis_map(&self) -> Result<[usize; 3], LoadErrorKind> {
        if self.axes == [0, 0, 0] {
            return Ok([0, 1, 2]);
        }
        let mut s = self.axes;
        s.sort();
        if s != [1, 2, 3] {
            return Err(LoadErrorKind::BadHeader(format!("MAPC,MAPR,MAPS = {},{},{} is not a permutation of 1,2,3", self.axes[0], self.axes[1], self.axes[2])));
        }
        Ok([(self.axes[0] - 1) as usize, (self.axes[1] - 1) as usize, (self.axes[2] - 1) as usize])
    }
}

/// Standard orthogonalisation: columns are the cell vectors a, b, c (a along x, b in xy).
fn cell_matrix(len: [f64; 3], deg: [f64; 3]) -> DMat3 {
    let cs = |d: f64| {
        if (d - 90.0).abs() < 1e-4 {
            (0.0, 1.0)
        } else {
            let r = d.to_radians();
            (r.cos(), r.sin())
        }
    };
    let (ca, _) = cs(deg[0]);
    let (cb, _) = cs(deg[1]);
    let (cg, sg) = cs(deg[2]);
    let [a, b, c] = len;
    let cy = (ca - cb * cg) / sg;
    let cz = (1.0 - cb * cb - cy * cy).max(0.0).sqrt();
    DMat3::from_cols(DVec3::new(a, 0.0, 0.0), DVec3::new(b * cg, b * sg, 0.0), DVec3::new(c * cb, c * cy, c * cz))
}

fn valid_angles(a: [f32; 3]) -> bool {
    let s: f32 = a.iter().sum();
    let mx = a.iter().cloned().fold(f32::MIN, f32::max);
    a.iter().all(|&x| x.is_finite() && x > 0.0 && x < 180.0) && s < 360.0 && mx < 0.5 * s
}

/// Loads an MRC / CCP4 map.
pub fn load_mrc(path: &Path, opts: &LoadOptions) -> Result<Volume, LoadError> {
    read(path, opts).map_err(|k| LoadError::new(path, k))
}

fn read(path: &Path, opts: &LoadOptions) -> Result<Volume, LoadErrorKind> {
    let mut inp = compress::open(path)?;
    let mut head = Vec::with_capacity(HEADER_BYTES);
    std::io::Read::read_to_end(&mut std::io::Read::take(&mut inp.reader, HEADER_BYTES as u64), &mut head).map_err(compress::map_read_error)?;
    let h = parse_header(&head)?;
    let ty = h.file_type()?;
    let map = h.axis_map()?;
    if h.n.iter().any(|&d| d <= 0) {
        return Err(LoadErrorKind::BadHeader(format!("NX,NY,NZ = {},{},{} must be positive", h.n[0], h.n[1], h.n[2])));
    }
    if h.nsymbt < 0 {
        return Err(LoadErrorKind::BadHeader(format!("NSYMBT = {} (extended header size) is negative", h.nsymbt)));
    }
    let fdims = [h.n[0] as u64, h.n[1] as u64, h.n[2] as u64];
    let n = checked_voxel_count(fdims, ty.voxel_type().size_bytes() as u64, opts.max_bytes)?;
    let data_bytes = n as u64 * ty.size();
    let mut notes: Vec<String> = Vec::new();
    let mut ext = h.nsymbt as u64;
    if !inp.compressed {
        let have = inp.file_len;
        let need = HEADER_BYTES as u64 + ext + data_bytes;
        if have != need {
            if ext > 0 && have == HEADER_BYTES as u64 + data_bytes {
                notes.push(format!("NSYMBT {ext} ignored (no extended header in the file)"));
                ext = 0;
            } else if have < need {
                return Err(LoadErrorKind::Truncated(format!(
                    "header says {}x{}x{} voxels of mode {} ({data_bytes} bytes) after {} header bytes, {need} bytes in all, but the file has {have}",
                    h.n[0],
                    h.n[1],
                    h.n[2],
                    h.mode,
                    HEADER_BYTES as u64 + ext
                )));
            } else {
                return Err(LoadErrorKind::BadData(format!(
                    "the file has {have} bytes but header dims {}x{}x{} (mode {}) and NSYMBT {} account for {need}: {} unexplained bytes (dims disagree with the data size)",
                    h.n[0],
                    h.n[1],
                    h.n[2],
                    h.mode,
                    h.nsymbt,
                    have - need
                )));
            }
        }
    }
    skip_bytes(&mut inp.reader, ext, "extended header (NSYMBT)")?;
    if ext > 0 {
        notes.push(format!("{ext}-byte extended header skipped"));
    }
    let file_dims = [h.n[0] as usize, h.n[1] as usize, h.n[2] as usize];
    // Read straight into the grid's axis order (MAPC/MAPR/MAPS), no second full-size copy.
    let data = read_voxels_mapped(&mut inp.reader, ty, h.big_endian, file_dims, map, !inp.compressed, &opts.progress)?;
    debug_assert_eq!(data.len(), n);
    if inp.compressed
        && has_more(&mut inp.reader).map_err(|e| match e {
            LoadErrorKind::Io(e) => compress::map_read_error(e),
            e => e,
        })?
    {
        return Err(LoadErrorKind::BadData(format!(
            "the decompressed file continues past the {data_bytes} data bytes that header dims {}x{}x{} (mode {}) describe",
            h.n[0], h.n[1], h.n[2], h.mode
        )));
    }
    let mut dims = [0u32; 3];
    let mut nstart = [0f64; 3];
    for i in 0..3 {
        dims[map[i]] = h.n[i] as u32;
        nstart[map[i]] = h.nstart[i] as f64;
    }

    // Grid axes from the cell.
    let mut m = [0f64; 3];
    for i in 0..3 {
        m[i] = if h.m[i] > 0 { h.m[i] as f64 } else { dims[i] as f64 };
    }
    if h.m.iter().any(|&x| x <= 0) {
        notes.push("MX/MY/MZ <= 0, using the grid size".into());
    }
    let mut cell = [0f64; 3];
    let mut zero_cell = false;
    for i in 0..3 {
        let c = h.cell[i] as f64;
        cell[i] = if c.is_finite() && c > 0.0 {
            c
        } else {
            zero_cell = true;
            m[i]
        };
    }
    if zero_cell {
        notes.push("cell size missing, assuming 1 Å voxels".into());
    }
    let angles = if valid_angles(h.angles) {
        h.angles
    } else {
        notes.push(format!("invalid cell angles {:?}, using 90°", h.angles));
        [90.0; 3]
    };
    let cm = cell_matrix(cell, [angles[0] as f64, angles[1] as f64, angles[2] as f64]);
    let axes = DMat3::from_cols(cm.x_axis / m[0], cm.y_axis / m[1], cm.z_axis / m[2]);
    if angles.iter().any(|&a| (a - 90.0).abs() >= 1e-4) {
        notes.push(format!("cell angles {}°, {}°, {}° (non-orthogonal)", angles[0], angles[1], angles[2]));
    }

    // Placement.
    let orig = DVec3::new(h.origin[0] as f64, h.origin[1] as f64, h.origin[2] as f64);
    let use_origin = h.has_map_word && orig.is_finite() && orig.length_squared() > 0.0;
    let mut origin = if use_origin {
        notes.push("placed by ORIGIN".into());
        orig
    } else {
        if nstart != [0.0; 3] {
            notes.push(format!("placed by NSTART {},{},{}", nstart[0], nstart[1], nstart[2]));
        }
        axes * DVec3::from_array(nstart)
    };
    let mut axes = axes;
    if h.lskflg == 1 && h.skwmat.iter().chain(h.skwtrn.iter()).all(|x| x.is_finite()) {
        let s = DMat3::from_cols_array(&h.skwmat.map(|x| x as f64)).transpose(); // stored row by row
        let t = DVec3::new(h.skwtrn[0] as f64, h.skwtrn[1] as f64, h.skwtrn[2] as f64);
        if s.determinant().abs() > 1e-9 {
            let si = s.inverse();
            origin = si * origin + t;
            axes = si * axes;
            notes.push(format!("skew translation {}, {}, {}", h.skwtrn[0], h.skwtrn[1], h.skwtrn[2]));
        } else {
            notes.push("singular skew matrix ignored".into());
        }
    }

    let mut format = format!("MRC mode {} ({}), axes {},{},{}", h.mode, ty.name(), map[0] + 1, map[1] + 1, map[2] + 1);
    if ty == FileType::U8 {
        format.push_str(", unsigned bytes (IMOD)");
    }
    if h.big_endian {
        format.push_str(", big-endian");
    }
    if h.order_guessed {
        format.push_str(&format!(
            ", byte order detected (machine stamp {:02x}{:02x}{:02x}{:02x} not trusted)",
            h.machst[0], h.machst[1], h.machst[2], h.machst[3]
        ));
    }
    if !h.has_map_word {
        format.push_str(", no 'MAP ' word (pre-2000 header)");
    }
    for n in notes {
        format.push_str(", ");
        format.push_str(&n);
    }
    if inp.compressed {
        format.push_str(", gzip");
    }
    let field = if use_origin { "ORIGIN (header words 50-52)" } else { "NSTART (header words 5-7) times the voxel size" };
    super::check_placement(dims, origin, axes, field)?;
    let origin = Vec3::new(origin.x as f32, origin.y as f32, origin.z as f32);
    finish(path, dims, data, origin, axes.as_mat3(), format, crate::VolumeFileFormat::Mrc)
}

/// The header of an MRC file, for inspection.
pub fn read_header(path: &Path) -> Result<MrcHeader, LoadError> {
    let err = |k| LoadError::new(path, k);
    let mut inp = compress::open(path).map_err(err)?;
    let mut head = Vec::with_capacity(HEADER_BYTES);
    std::io::Read::read_to_end(&mut std::io::Read::take(&mut inp.reader, HEADER_BYTES as u64), &mut head).map_err(|e| err(compress::map_read_error(e)))?;
    parse_header(&head).map_err(err)
}

/// Grid axes of a crystallographic cell (for tests and tools): column i is cell vector i
/// divided by `m[i]`.
pub fn cell_axes(cell: [f32; 3], angles_deg: [f32; 3], m: [u32; 3]) -> Mat3 {
    let c = cell_matrix(cell.map(|x| x as f64), angles_deg.map(|x| x as f64));
    DMat3::from_cols(c.x_axis / m[0] as f64, c.y_axis / m[1] as f64, c.z_axis / m[2] as f64).as_mat3()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn orthogonalisation() {
        let m = cell_matrix([2.0, 3.0, 4.0], [90.0, 90.0, 120.0]);
        assert!((m.y_axis - DVec3::new(-1.5, 3.0 * (3f64.sqrt() / 2.0), 0.0)).length() < 1e-12);
        assert_eq!(m.z_axis, DVec3::new(0.0, 0.0, 4.0));
        let m = cell_matrix([1.0, 1.0, 1.0], [70.0, 80.0, 100.0]);
        // |c| = 1 and the angles between the vectors are the cell angles.
        let ang = |u: DVec3, v: DVec3| u.angle_between(v).to_degrees();
        assert!((m.z_axis.length() - 1.0).abs() < 1e-12);
        assert!((ang(m.y_axis, m.z_axis) - 70.0).abs() < 1e-9);
        assert!((ang(m.x_axis, m.z_axis) - 80.0).abs() < 1e-9);
        assert!((ang(m.x_axis, m.y_axis) - 100.0).abs() < 1e-9);
    }
}
