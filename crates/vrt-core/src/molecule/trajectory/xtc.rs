//! XTC (GROMACS compressed trajectory) files: the frame index is read here from the frame
//! headers (XDR, big-endian), and each frame is decoded by the `molly` crate from its bytes.
//!
//! A frame: magic (1995, or 2023 for files of more than ~300M atoms), natoms, step, time, the box
//! (3 x 3 f32, nm, one box vector per row), natoms again; then for at most 9 atoms the
//! coordinates as plain f32, else the precision, the integer minimum and maximum (3 x i32 each),
//! the small index and the byte count (u32; u64 for magic 2023) of the compressed data, padded
//! to 4 bytes. Headers are checked here before `molly` sees them (it asserts on them).

use std::io::{Read, Seek, SeekFrom};
use std::path::Path;

use glam::Vec3;

use super::{read_at, Frame, PeriodicBox, TrajectoryError};

const HEADER: u64 = 56;

/// Byte range of every frame of an XTC file.
pub struct XtcIndex {
    pub atoms: usize,
    /// (offset, size) of each frame.
    pub frames: Vec<(u64, u64)>,
    /// The file's length when indexed.
    len: u64,
}

fn be_u32(b: &[u8], at: usize) -> u32 {
    u32::from_be_bytes([b[at], b[at + 1], b[at + 2], b[at + 3]])
}

impl XtcIndex {
    /// Walks the headers of every frame (seeking over the coordinates). A frame whose bytes
    /// run past the end of the file is kept in the index, so reading it says it is truncated.
    pub fn build(file: &mut std::fs::File, len: u64, path: &Path) -> Result<XtcIndex, TrajectoryError> {
        let bad = |detail: String| TrajectoryError::BadFile { file: path.to_path_buf(), detail };
        let io = |source| TrajectoryError::Io { file: path.to_path_buf(), source };
        let mut frames = Vec::new();
        let mut atoms = None;
        let mut at = 0u64;
        let mut buf = vec![0u8; HEADER as usize + 40];
        while at < len {
            let k = frames.len();
            if len - at < HEADER {
                frames.push((at, HEADER));
                break;
            }
            let want = (HEADER + 40).min(len - at) as usize;
            file.seek(SeekFrom::Start(at)).map_err(io)?;
            file.read_exact(&mut buf[..want]).map_err(io)?;
            let magic = be_u32(&buf, 0);
            if magic != 1995 && magic != 2023 {
                return Err(bad(format!("frame {k} (offset {at}): magic number {magic} is not an XTC frame's (1995 or 2023)")));
            }
            let (n, n2) = (be_u32(&buf, 4) as usize, be_u32(&buf, 52) as usize);
            if n != n2 {
                return Err(bad(format!("frame {k} (offset {at}): the header gives two atom counts, {n} and {n2}")));
            }
            match atoms {
                None => atoms = Some(n),
                Some(a) if a != n => return Err(bad(format!("frame {k} (offset {at}) has {n} atoms, frame 0 has {a}"))),
                _ => {}
            }
            let size = if n <= 9 {
                HEADER + 12 * n as u64
            } else {
                let wide = magic == 2023;
                let need = HEADER as usize + 32 + if wide { 8 } else { 4 };
                if want < need {
                    frames.push((at, need as u64));
                    break;
                }
                let nbytes = if wide { u64::from_be_bytes(buf[88..96].try_into().expect("8 bytes")) } else { be_u32(&buf, 88) as u64 };
                need as u64 + nbytes.div_ceil(4) * 4
            };
            frames.push((at, size));
            at = at.saturating_add(size);
        }
        let atoms = atoms.ok_or_else(|| bad("no frames (the file is empty or shorter than one frame header)".into()))?;
        Ok(XtcIndex { atoms, frames, len })
    }

    /// Decodes frame `n` (in range).
    pub fn read(&self, file: &mut std::fs::File, n: usize, path: &Path) -> Result<Frame, TrajectoryError> {
        let (offset, size) = self.frames[n];
        super::check_in_file(offset, size, self.len, path, n)?;
        let mut bytes = vec![0u8; size as usize];
        read_at(file, offset, &mut bytes, path, n)?;
        let mut frame = molly::Frame::default();
        let mut reader = molly::XTCReader::new(std::io::Cursor::new(&bytes[..]));
        // The header was checked by `build`; the compressed stream is not, and a corrupt one can
        // make the decoder index out of bounds: that is an error of this frame, not a crash.
        let decoded = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| reader.read_frame(&mut frame)));
        let corrupt = |detail: String| TrajectoryError::BadFile { file: path.to_path_buf(), detail: format!("frame {n} (offset {offset}): {detail}") };
        match decoded {
            Ok(Ok(())) => {}
            Ok(Err(e)) if e.kind() == std::io::ErrorKind::UnexpectedEof => {
                return Err(TrajectoryError::Truncated { file: path.to_path_buf(), frame: n, detail: "its compressed coordinates end early".into() })
            }
            Ok(Err(e)) => return Err(corrupt(format!("cannot decode the coordinates: {e}"))),
            Err(_) => return Err(corrupt("the compressed coordinates are corrupt".into())),
        }
        if frame.positions.len() != self.atoms * 3 || frame.positions.iter().any(|v| !v.is_finite()) {
            return Err(corrupt("the decoded coordinates are not finite or not one per atom".into()));
        }
        let positions = frame.positions.chunks_exact(3).map(|p| Vec3::new(p[0], p[1], p[2]) * 10.0).collect();
        let b = frame.boxvec;
        let pbox = PeriodicBox { vectors: [Vec3::new(b[0], b[1], b[2]) * 10.0, Vec3::new(b[3], b[4], b[5]) * 10.0, Vec3::new(b[6], b[7], b[8]) * 10.0] };
        Ok(Frame { positions, periodic_box: pbox.is_valid().then_some(pbox), time_ps: Some(frame.time) })
    }
}

/// Writes frames (positions in Å, box vectors in Å) as an XTC file with `molly` at `precision`
/// (1000 = 0.001 nm, GROMACS's default), for tests and generated benchmarks.
pub fn write_xtc(path: &Path, frames: &[super::Frame], precision: f32) -> std::io::Result<()> {
    let file = std::io::BufWriter::new(std::fs::File::create(path)?);
    let mut w = molly::XTCWriter::new(file);
    for (k, f) in frames.iter().enumerate() {
        let v = f.periodic_box.map_or([Vec3::ZERO; 3], |b| b.vectors);
        let boxvec = [v[0].x, v[0].y, v[0].z, v[1].x, v[1].y, v[1].z, v[2].x, v[2].y, v[2].z].map(|x| x / 10.0);
        let positions = f.positions.iter().flat_map(|p| (*p / 10.0).to_array()).collect();
        let mf = molly::Frame { step: k as u32, time: f.time_ps.unwrap_or(k as f32), boxvec, precision, positions };
        w.write_frame(&mf)?;
    }
    use std::io::Write;
    w.file.flush()
}
