//! DCD (CHARMM / NAMD / OpenMM) trajectories: Fortran unformatted records, each framed by its
//! byte length as a 4-byte integer before and after, in either byte order (told by the first
//! record's length, 84).
//!
//! Header: record 1 is `CORD` and 20 integers (`ICNTRL`: 0 frames, 1 first step, 2 step
//! interval, 8 fixed atoms, 9 the time step as f32, 10 the unit-cell flag, 11 the 4D flag, 19 the
//! CHARMM version, non-zero for CHARMM-style files); record 2 the titles (an integer count and
//! 80 characters each); record 3 the atom count. Each frame: with the unit-cell flag of a CHARMM
//! file, a 48-byte record of 6 f64 (a, gamma, b, beta, alpha, c: lengths in Å, angles in degrees or,
//! as NAMD writes them, their cosines); then the x, y and z records (f32 per atom, Å); a 4D file
//! has a fourth record (skipped). Files with fixed atoms and 8-byte record markers are refused.
//!
//! Frames all have the same size, so the index is arithmetic and checked against the file's
//! length: a last frame cut short is counted and reading it reports it truncated.

use std::io::{Read, Seek, SeekFrom};
use std::path::Path;

use glam::Vec3;

use super::{read_at, Frame, PeriodicBox, TrajectoryError};

/// Layout of a DCD file's frames.
pub struct DcdIndex {
    pub atoms: usize,
    pub frames: usize,
    big_endian: bool,
    /// Offset of frame 0, bytes per frame.
    first: u64,
    frame_bytes: u64,
    unit_cell: bool,
    /// The file's length when indexed.
    len: u64,
}

fn int(b: &[u8], at: usize, big: bool) -> i32 {
    let w = [b[at], b[at + 1], b[at + 2], b[at + 3]];
    if big {
        i32::from_be_bytes(w)
    } else {
        i32::from_le_bytes(w)
    }
}

impl DcdIndex {
    pub fn build(file: &mut std::fs::File, len: u64, path: &Path) -> Result<DcdIndex, TrajectoryError> {
        let bad = |detail: String| TrajectoryError::BadFile { file: path.to_path_buf(), detail };
        let io = |source| TrajectoryError::Io { file: path.to_path_buf(), source };
        let mut head = [0u8; 92];
        if len < 92 {
            return Err(bad(format!("{len} bytes: shorter than a DCD header (92 bytes for its first record)")));
        }
        file.seek(SeekFrom::Start(0)).map_err(io)?;
        file.read_exact(&mut head).map_err(io)?;
        let big = if int(&head, 0, false) == 84 {
            false
        } else if int(&head, 0, true) == 84 {
            true
        } else {
            return Err(bad(
                "the first record is not 84 bytes long in either byte order: not a DCD file (or one with 8-byte record markers, which is not read)".into(),
            ));
        };
        if &head[4..8] != b"CORD" {
            return Err(bad(format!("the first record starts with {:?}, not \"CORD\"", String::from_utf8_lossy(&head[4..8]))));
        }
        if int(&head, 88, big) != 84 {
            return Err(bad("the first record's closing length is not 84".into()));
        }
        let icntrl = |k: usize| int(&head, 8 + 4 * k, big);
        let charmm = icntrl(19) != 0;
        let fixed = icntrl(8);
        if fixed != 0 {
            return Err(bad(format!("{fixed} fixed atoms: DCD files with fixed atoms are not read")));
        }
        let unit_cell = charmm && icntrl(10) != 0;
        let four_d = charmm && icntrl(11) != 0;
        // Title record.
        let mut w = [0u8; 4];
        let mut at = 92u64;
        let mut read_int = |at: u64, what: &str| -> Result<i32, TrajectoryError> {
            if at + 4 > len {
                return Err(bad(format!("the header ends before its {what}")));
            }
            file.seek(SeekFrom::Start(at)).map_err(io)?;
            file.read_exact(&mut w).map_err(io)?;
            Ok(int(&w, 0, big))
        };
        let title_len = read_int(at, "title record")?;
        if title_len < 4 || (title_len as u64) > len {
            return Err(bad(format!("the title record's length {title_len} is not possible")));
        }
        if read_int(at + 4 + title_len as u64, "title record's end")? != title_len {
            return Err(bad("the title record's closing length differs from its opening one".into()));
        }
        at += 8 + title_len as u64;
        if read_int(at, "atom count")? != 4 || read_int(at + 8, "atom count")? != 4 {
            return Err(bad("the atom-count record is not 4 bytes long".into()));
        }
        let atoms = read_int(at + 4, "atom count")?;
        if atoms <= 0 {
            return Err(bad(format!("the atom count {atoms} is not positive")));
        }
        let atoms = atoms as usize;
        let first = at + 12;
        let coords = 3 + four_d as u64;
        let frame_bytes = if unit_cell { 56 } else { 0 } + coords * (8 + 4 * atoms as u64);
        let body = len.saturating_sub(first);
        let full = body / frame_bytes;
        let partial = (!body.is_multiple_of(frame_bytes)) as u64;
        // The header's frame count (ICNTRL 0) lags behind the file when a writer crashed or
        // appended: the file's length decides.
        let frames = (full + partial) as usize;
        Ok(DcdIndex { atoms, frames, big_endian: big, first, frame_bytes, unit_cell, len })
    }

    pub fn read(&self, file: &mut std::fs::File, n: usize, path: &Path) -> Result<Frame, TrajectoryError> {
        let offset = self.first + n as u64 * self.frame_bytes;
        super::check_in_file(offset, self.frame_bytes, self.len, path, n)?;
        let mut bytes = vec![0u8; self.frame_bytes as usize];
        read_at(file, offset, &mut bytes, path, n)?;
        let big = self.big_endian;
        let bad = |detail: String| TrajectoryError::BadFile { file: path.to_path_buf(), detail: format!("frame {n}: {detail}") };
        let mut at = 0usize;
        let mut periodic_box = None;
        if self.unit_cell {
            if int(&bytes, 0, big) != 48 || int(&bytes, 52, big) != 48 {
                return Err(bad("the unit-cell record is not 48 bytes long".into()));
            }
            let f = |k: usize| {
                let w: [u8; 8] = bytes[4 + 8 * k..12 + 8 * k].try_into().expect("8 bytes");
                if big {
                    f64::from_be_bytes(w)
                } else {
                    f64::from_le_bytes(w)
                }
            };
            let (a, gamma, b, beta, alpha, c) = (f(0), f(1), f(2), f(3), f(4), f(5));
            // NAMD writes the cosines of the angles, CHARMM the angles in degrees.
            let deg = |v: f64| if (-1.0..=1.0).contains(&v) { 90.0 - v.asin().to_degrees() } else { v };
            periodic_box = PeriodicBox::from_lengths_angles(a, b, c, deg(alpha), deg(beta), deg(gamma)).filter(PeriodicBox::is_valid);
            at = 56;
        }
        let rec = 4 * self.atoms;
        let mut xyz = [Vec::new(), Vec::new(), Vec::new()];
        for (axis, out) in xyz.iter_mut().enumerate() {
            if int(&bytes, at, big) as i64 != rec as i64 || int(&bytes, at + 4 + rec, big) as i64 != rec as i64 {
                return Err(bad(format!("the {} record is not {rec} bytes long", ["x", "y", "z"][axis])));
            }
            *out = bytes[at + 4..at + 4 + rec]
                .chunks_exact(4)
                .map(|w| {
                    let w = [w[0], w[1], w[2], w[3]];
                    if big {
                        f32::from_be_bytes(w)
                    } else {
                        f32::from_le_bytes(w)
                    }
                })
                .collect();
            at += rec + 8;
        }
        let positions: Vec<Vec3> = (0..self.atoms).map(|i| Vec3::new(xyz[0][i], xyz[1][i], xyz[2][i])).collect();
        if let Some(i) = positions.iter().position(|p| !p.is_finite()) {
            return Err(bad(format!("atom {i}'s coordinates are not finite")));
        }
        Ok(Frame { positions, periodic_box, time_ps: None })
    }
}

/// Writes frames as a CHARMM-style DCD file (positions in Å; `big_endian` picks the byte order;
/// with `unit_cell`, each frame's box as lengths and angles in degrees, orthorhombic when the
/// frame has none), for tests and generated benchmarks.
pub fn write_dcd(path: &Path, frames: &[Frame], big_endian: bool, unit_cell: bool) -> std::io::Result<()> {
    use std::io::Write;
    let atoms = frames.first().map_or(0, |f| f.positions.len());
    let mut out = std::io::BufWriter::new(std::fs::File::create(path)?);
    let i = |v: i32| if big_endian { v.to_be_bytes() } else { v.to_le_bytes() };
    let record = |out: &mut std::io::BufWriter<std::fs::File>, body: &[u8]| -> std::io::Result<()> {
        out.write_all(&i(body.len() as i32))?;
        out.write_all(body)?;
        out.write_all(&i(body.len() as i32))
    };
    let mut r1 = b"CORD".to_vec();
    let mut icntrl = [0i32; 20];
    icntrl[0] = frames.len() as i32;
    icntrl[2] = 1;
    icntrl[10] = unit_cell as i32;
    icntrl[19] = 24;
    for v in icntrl {
        r1.extend(i(v));
    }
    record(&mut out, &r1)?;
    let mut title = i(1).to_vec();
    let mut line = b"REMARKS written by vrt".to_vec();
    line.resize(80, b' ');
    title.extend(line);
    record(&mut out, &title)?;
    record(&mut out, &i(atoms as i32))?;
    for f in frames {
        if unit_cell {
            let (l, ang) = match f.periodic_box {
                Some(b) => {
                    let [a, bv, c] = b.vectors;
                    let angle = |u: Vec3, v: Vec3| u.angle_between(v).to_degrees() as f64;
                    (b.lengths(), [angle(bv, c), angle(a, c), angle(a, bv)])
                }
                None => (Vec3::ZERO, [90.0; 3]),
            };
            let cell = [l.x as f64, ang[2], l.y as f64, ang[1], ang[0], l.z as f64];
            let body: Vec<u8> = cell.iter().flat_map(|v| if big_endian { v.to_be_bytes() } else { v.to_le_bytes() }).collect();
            record(&mut out, &body)?;
        }
        for axis in 0..3 {
            let body: Vec<u8> = f.positions.iter().flat_map(|p| if big_endian { p[axis].to_be_bytes() } else { p[axis].to_le_bytes() }).collect();
            record(&mut out, &body)?;
        }
    }
    out.flush()
}
