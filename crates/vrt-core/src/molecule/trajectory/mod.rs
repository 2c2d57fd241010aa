//! Trajectories: the frames of a molecule's coordinates, from the later models of a multi-model
//! PDB or mmCIF file (held in memory, as the file was read whole) or from an MD trajectory file
//! streamed from disk (XTC through the `molly` crate, DCD, multi-frame GRO).
//!
//! A streamed file is indexed once when it is opened (the byte offset and size of every frame,
//! read from the frame headers without decoding coordinates), and each frame is decoded on demand
//! and kept in a small cache of at most [`CACHE_BYTES`] (at least two frames), so a trajectory
//! larger than memory plays. Coordinates are in Å (XTC and GRO store nm and are scaled by 10).
//!
//! Every problem is a [`TrajectoryError`] naming the file and the frame: a trajectory whose atom
//! count differs from its topology's, a truncated frame, a frame index out of range.

pub mod dcd;
pub mod pbox;
pub mod scene;
pub mod xtc;

use std::collections::VecDeque;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use glam::Vec3;

pub use pbox::PeriodicBox;

/// Most bytes of decoded frames a [`Trajectory`] keeps (at least two frames are kept).
pub const CACHE_BYTES: usize = 256 << 20;

/// One frame: a position per atom of the topology, in Å, and the periodic box if the file has one.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Frame {
    pub positions: Vec<Vec3>,
    pub periodic_box: Option<PeriodicBox>,
    /// Simulation time in ps, where the file stores it (XTC).
    pub time_ps: Option<f32>,
}

/// The trajectory formats.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TrajectoryFormat {
    /// The models of the topology file (PDB `MODEL`, mmCIF `pdbx_PDB_model_num`, GRO frames).
    Models,
    Xtc,
    Dcd,
}

impl TrajectoryFormat {
    /// From a file name's extension (`.xtc`, `.dcd`), case-insensitive.
    pub fn of_path(path: &Path) -> Option<Self> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        match ext.as_str() {
            "xtc" => Some(Self::Xtc),
            "dcd" => Some(Self::Dcd),
            _ => None,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Self::Models => "models",
            Self::Xtc => "XTC",
            Self::Dcd => "DCD",
        }
    }
}

/// What went wrong with a trajectory; every message names the file.
#[derive(Debug, thiserror::Error)]
pub enum TrajectoryError {
    #[error("{}: {source}", file.display())]
    Io { file: PathBuf, source: std::io::Error },
    #[error("{}: not a trajectory file: the extension is neither .xtc nor .dcd", file.display())]
    UnknownFormat { file: PathBuf },
    #[error("{}: {detail}", file.display())]
    BadFile { file: PathBuf, detail: String },
    #[error("{}: frame {frame} is truncated: {detail}", file.display())]
    Truncated { file: PathBuf, frame: usize, detail: String },
    #[error("{}: frame {frame} is out of range (the trajectory has {count} frames, 0 to {})", file.display(), count.saturating_sub(1))]
    OutOfRange { file: PathBuf, frame: usize, count: usize },
    #[error(
        "{} has {trajectory_atoms} atoms per frame but its topology {} has {topology_atoms}: a trajectory must have the topology's atoms, in its order",
        trajectory.display(),
        topology.display()
    )]
    AtomCount { trajectory: PathBuf, topology: PathBuf, trajectory_atoms: usize, topology_atoms: usize },
}

/// Where a trajectory's frames come from.
enum Source {
    /// Every frame in memory (models of the topology file).
    Memory(Vec<Arc<Frame>>),
    Xtc(xtc::XtcIndex),
    Dcd(dcd::DcdIndex),
}

/// Decoded frames, most recently used last.
struct Cache {
    frames: VecDeque<(usize, Arc<Frame>)>,
    capacity: usize,
}

/// The frames of one molecule.
pub struct Trajectory {
    /// The file (for models: the topology file, or `None` for molecules made in memory).
    pub path: Option<PathBuf>,
    pub format: TrajectoryFormat,
    atom_count: usize,
    source: Source,
    cache: Mutex<Cache>,
    file: Option<Mutex<std::fs::File>>,
}

impl std::fmt::Debug for Trajectory {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Trajectory")
            .field("path", &self.path)
            .field("format", &self.format)
            .field("atoms", &self.atom_count)
            .field("frames", &self.frame_count())
            .finish()
    }
}

impl Trajectory {
    /// Frames held in memory (the models of a file); every frame must have `atom_count` atoms.
    pub fn from_frames(path: Option<PathBuf>, frames: Vec<Frame>) -> Trajectory {
        let atom_count = frames.first().map_or(0, |f| f.positions.len());
        let frames: Vec<Arc<Frame>> = frames.into_iter().map(Arc::new).collect();
        let capacity = frames.len();
        Trajectory {
            path,
            format: TrajectoryFormat::Models,
            atom_count,
            source: Source::Memory(frames),
            cache: Mutex::new(Cache { frames: VecDeque::new(), capacity }),
            file: None,
        }
    }

    /// Opens an XTC or DCD file (by extension), indexes its frames and checks its atom count
    /// against the topology's (`topology` names the topology file in the message).
    pub fn open(path: &Path, topology: &Path, topology_atoms: usize) -> Result<Trajectory, TrajectoryError> {
        let t = Self::open_unchecked(path)?;
        if t.atom_count != topology_atoms {
            return Err(TrajectoryError::AtomCount {
                trajectory: path.to_path_buf(),
                topology: topology.to_path_buf(),
                trajectory_atoms: t.atom_count,
                topology_atoms,
            });
        }
        Ok(t)
    }

    /// Opens and indexes an XTC or DCD file without a topology (`vrt info`).
    pub fn open_unchecked(path: &Path) -> Result<Trajectory, TrajectoryError> {
        let format = TrajectoryFormat::of_path(path).ok_or_else(|| TrajectoryError::UnknownFormat { file: path.to_path_buf() })?;
        let io = |source| TrajectoryError::Io { file: path.to_path_buf(), source };
        let meta = std::fs::metadata(path).map_err(io)?;
        if !meta.is_file() {
            return Err(TrajectoryError::BadFile { file: path.to_path_buf(), detail: "not a regular file".into() });
        }
        let mut file = std::fs::File::open(path).map_err(io)?;
        let (source, atom_count) = match format {
            TrajectoryFormat::Xtc => {
                let ix = xtc::XtcIndex::build(&mut file, meta.len(), path)?;
                let n = ix.atoms;
                (Source::Xtc(ix), n)
            }
            TrajectoryFormat::Dcd => {
                let ix = dcd::DcdIndex::build(&mut file, meta.len(), path)?;
                let n = ix.atoms;
                (Source::Dcd(ix), n)
            }
            TrajectoryFormat::Models => unreachable!("of_path never gives Models"),
        };
        let frame_bytes = (atom_count * 12).max(1);
        let capacity = (CACHE_BYTES / frame_bytes).max(2);
        Ok(Trajectory {
            path: Some(path.to_path_buf()),
            format,
            atom_count,
            source,
            cache: Mutex::new(Cache { frames: VecDeque::new(), capacity }),
            file: Some(Mutex::new(file)),
        })
    }

    pub fn frame_count(&self) -> usize {
        match &self.source {
            Source::Memory(f) => f.len(),
            Source::Xtc(ix) => ix.frames.len(),
            Source::Dcd(ix) => ix.frames,
        }
    }

    pub fn atom_count(&self) -> usize {
        self.atom_count
    }

    /// The file for messages.
    pub fn display_path(&self) -> PathBuf {
        self.path.clone().unwrap_or_else(|| PathBuf::from("(in memory)"))
    }

    /// Frame `n` (0-based), decoded from the file or taken from the cache.
    pub fn frame(&self, n: usize) -> Result<Arc<Frame>, TrajectoryError> {
        let count = self.frame_count();
        if n >= count {
            return Err(TrajectoryError::OutOfRange { file: self.display_path(), frame: n, count });
        }
        if let Source::Memory(f) = &self.source {
            return Ok(f[n].clone());
        }
        {
            let mut c = self.cache.lock().unwrap_or_else(|e| e.into_inner());
            if let Some(k) = c.frames.iter().position(|(i, _)| *i == n) {
                let hit = c.frames.remove(k).expect("position is in range");
                c.frames.push_back(hit.clone());
                return Ok(hit.1);
            }
        }
        let file = self.file.as_ref().expect("streamed trajectories hold their file");
        let path = self.display_path();
        let frame = {
            let mut f = file.lock().unwrap_or_else(|e| e.into_inner());
            match &self.source {
                Source::Xtc(ix) => ix.read(&mut f, n, &path)?,
                Source::Dcd(ix) => ix.read(&mut f, n, &path)?,
                Source::Memory(_) => unreachable!("returned above"),
            }
        };
        let frame = Arc::new(frame);
        let mut c = self.cache.lock().unwrap_or_else(|e| e.into_inner());
        while c.frames.len() >= c.capacity {
            c.frames.pop_front();
        }
        c.frames.push_back((n, frame.clone()));
        Ok(frame)
    }

    /// Bounds the cache to `bytes` of decoded frames (at least one frame).
    pub fn with_cache_bytes(self, bytes: usize) -> Trajectory {
        let capacity = (bytes / (self.atom_count * 12).max(1)).max(1);
        if let Ok(mut c) = self.cache.lock() {
            c.capacity = capacity;
            c.frames.clear();
        }
        self
    }

    /// How many decoded frames the cache holds now (for tests of its bound).
    pub fn cached_frames(&self) -> usize {
        self.cache.lock().map(|c| c.frames.len()).unwrap_or(0)
    }

    /// The most frames the cache keeps.
    pub fn cache_capacity(&self) -> usize {
        self.cache.lock().map(|c| c.capacity).unwrap_or(0)
    }
}

/// `vrt info` text for a trajectory file: format, frames, atoms, the first frame's box.
pub fn describe_trajectory(path: &Path) -> Result<String, TrajectoryError> {
    let t = Trajectory::open_unchecked(path)?;
    let mut s = format!("{}: {} trajectory\n  frames: {}, atoms: {}", path.display(), t.format.name(), t.frame_count(), t.atom_count());
    // A corrupt header's atom count must not make `vrt info` allocate gigabytes.
    if t.atom_count() > 100_000_000 {
        return Ok(s + "\n  periodic box: not read (more than 100M atoms per frame)");
    }
    match t.frame(0).map(|f| f.periodic_box) {
        Ok(Some(b)) => s += &format!("\n  periodic box (frame 0): {}", describe_box(&b)),
        Ok(None) => s += "\n  periodic box: none",
        Err(e) => s += &format!("\n  frame 0: {e}"),
    }
    Ok(s)
}

/// Box edge lengths and angles, for messages.
pub fn describe_box(b: &PeriodicBox) -> String {
    let [a, bb, c] = b.vectors;
    let l = b.lengths();
    let ang = |u: Vec3, v: Vec3| u.angle_between(v).to_degrees();
    format!("{:.2} x {:.2} x {:.2} Å, angles {:.1} {:.1} {:.1}°", l.x, l.y, l.z, ang(bb, c), ang(a, c), ang(a, bb))
}

/// A frame of `size` bytes at `offset` must lie in a file of `len` bytes (checked before its
/// buffer is allocated: a corrupt size must not ask for gigabytes).
pub(crate) fn check_in_file(offset: u64, size: u64, len: u64, path: &Path, frame: usize) -> Result<(), TrajectoryError> {
    if offset.saturating_add(size) > len {
        return Err(TrajectoryError::Truncated {
            file: path.to_path_buf(),
            frame,
            detail: format!("it needs {size} bytes from offset {offset} but the file has {len}"),
        });
    }
    Ok(())
}

/// Reads exactly `buf.len()` bytes at `offset`; a short read is a truncated frame.
pub(crate) fn read_at(file: &mut std::fs::File, offset: u64, buf: &mut [u8], path: &Path, frame: usize) -> Result<(), TrajectoryError> {
    use std::io::{Read, Seek, SeekFrom};
    file.seek(SeekFrom::Start(offset)).map_err(|source| TrajectoryError::Io { file: path.to_path_buf(), source })?;
    file.read_exact(buf).map_err(|e| match e.kind() {
        std::io::ErrorKind::UnexpectedEof => TrajectoryError::Truncated {
            file: path.to_path_buf(),
            frame,
            detail: format!("the file ends before the frame's {} bytes at offset {offset}", buf.len()),
        },
        _ => TrajectoryError::Io { file: path.to_path_buf(), source: e },
    })
}
