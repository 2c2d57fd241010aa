//! Movies: a camera path (turntable, rock, keyframed poses) and keyframed values (an isosurface
//! level, a transfer function's opacity, a clipping plane's position), as the scene file's
//! `[movie]` table says. [`MoviePlan`] turns the table into each frame's camera and values; the
//! renderer (`vrt_gpu::movie`) renders the frames. No GPU here.
//!
//! Time ([`time`]): trajectory frames and a numbered volume series, keyed by keyframes'
//! `time` or linear (`time = "linear"`), put in by [`MoviePlan::apply_time`].

mod path;
pub mod time;

pub use path::{ease, MoviePlan};
pub use time::{SeriesSpec, TimeTrack};

use serde::{Deserialize, Serialize};

/// Most frames of one movie.
pub const MAX_FRAMES: u32 = 1_000_000;

/// The camera's path.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CameraPath {
    /// The scene's camera throughout.
    Still,
    /// A turn of `degrees` about `axis` through the camera's target.
    #[default]
    Turntable,
    /// A swing of +-`rock_degrees` about `axis`, `cycles` times.
    Rock,
    /// Camera poses of the keyframes, interpolated with their ease.
    Keyframes,
}

/// How a keyframe's segment (from the keyframe before it) runs in time.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Ease {
    Linear,
    /// Starts slowly.
    In,
    /// Ends slowly.
    Out,
    /// Starts and ends slowly (smoothstep): the camera comes to rest at each keyframe.
    #[default]
    InOut,
}

/// One keyframe: at `frame`, whatever it sets.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Keyframe {
    pub frame: u32,
    /// Camera pose (path = "keyframes"): eye, and optionally target, up and vertical field of
    /// view in degrees (else the scene camera's).
    pub eye: Option<[f32; 3]>,
    pub target: Option<[f32; 3]>,
    pub up: Option<[f32; 3]>,
    pub fov: Option<f32>,
    /// Level of isosurface `movie.isosurface` of volume instance `movie.volume` (data units).
    pub iso_level: Option<f32>,
    /// Opacity scale of volume instance `movie.volume`'s transfer function.
    pub opacity: Option<f32>,
    /// Offset of scene clipping plane `movie.clip_plane` along its normal (world units) from
    /// where the scene file puts it.
    pub clip: Option<f32>,
    /// Time step (trajectory frame, series volume), interpolated and rounded to the nearest step.
    pub time: Option<f32>,
    /// The ease of the segment that ends at this keyframe.
    pub ease: Ease,
}

impl Keyframe {
    fn has_pose(&self) -> bool {
        self.eye.is_some() || self.target.is_some() || self.up.is_some() || self.fov.is_some()
    }
}

/// The scene file's `[movie]` table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MovieSpec {
    /// Frames (default: the last keyframe's frame + 1).
    pub frames: Option<u32>,
    /// Frames per second of an encoded movie.
    pub fps: f32,
    pub path: CameraPath,
    /// Turn axis (world; default the camera's up vector).
    pub axis: Option<[f32; 3]>,
    /// Turntable angle over the movie.
    pub degrees: f32,
    /// Rock amplitude in degrees and the number of swings.
    pub rock_degrees: f32,
    pub cycles: f32,
    /// Keyframes, in increasing frame order.
    pub keyframes: Vec<Keyframe>,
    /// The volume instance (and its isosurface) that `iso_level` and `opacity` keys change.
    pub volume: usize,
    pub isosurface: usize,
    /// The scene clipping plane that `clip` keys move.
    pub clip_plane: usize,
    /// Video codec of an encoded movie: "h264" (MP4) or "vp9" (WebM); default by the output's
    /// extension.
    pub codec: Option<String>,
    /// Time: "linear" (frame i shows step `time_start + i * time_stride`) or "none"; keyframes
    /// that set `time` key it instead.
    pub time: TimeTrack,
    pub time_start: u32,
    pub time_stride: u32,
    /// A numbered volume series replacing volume instance `volume`'s volume, one file per time
    /// step: a list of files or a pattern such as "maps/map_*.mrc" (relative to the scene file).
    pub series: Option<SeriesSpec>,
}

impl Default for MovieSpec {
    fn default() -> Self {
        Self {
            frames: None,
            fps: 30.0,
            path: CameraPath::Turntable,
            axis: None,
            degrees: 360.0,
            rock_degrees: 15.0,
            cycles: 1.0,
            keyframes: Vec::new(),
            volume: 0,
            isosurface: 0,
            clip_plane: 0,
            codec: None,
            time: TimeTrack::None,
            time_start: 0,
            time_stride: 1,
            series: None,
        }
    }
}

/// Video codecs `vrt movie` encodes with ffmpeg.
pub const CODECS: &[(&str, &str, &str)] = &[("h264", "mp4", "libx264"), ("vp9", "webm", "libvpx-vp9")];

/// What is wrong with a `[movie]` table (or the flags that make one).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum MovieError {
    #[error("a movie needs at least one frame (frames = 0)")]
    NoFrames,
    #[error("a movie of {0} frames is longer than {MAX_FRAMES}")]
    TooManyFrames(u32),
    #[error("no frame count: give `frames` (or --frames) or keyframes")]
    FrameCountMissing,
    #[error("keyframes out of order: keyframe {index} is at frame {frame}, not after frame {previous}")]
    KeyframeOrder { index: usize, frame: u32, previous: u32 },
    #[error("keyframe {index} is at frame {frame} but the movie has {frames} frames (0..={last})", last = frames - 1)]
    KeyframePastEnd { index: usize, frame: u32, frames: u32 },
    #[error("keyframe {index} sets a camera pose but path is not \"keyframes\"")]
    PoseWithoutKeyframePath { index: usize },
    #[error("path = \"keyframes\" but no keyframe sets a camera eye")]
    NoPoses,
    #[error("keyframe {index}: {what}")]
    Keyframe { index: usize, what: String },
    #[error("{name} = {value} must be {range}")]
    Range { name: &'static str, value: f32, range: &'static str },
    #[error("turn axis {0:?} must be a finite, non-zero vector")]
    Axis([f32; 3]),
    #[error("unknown codec {0:?}; known: h264 (MP4), vp9 (WebM)")]
    Codec(String),
    #[error("{0}")]
    Scene(String),
    #[error("time: {0}")]
    Time(String),
}

impl MovieSpec {
    /// The number of frames: `frames`, else the last keyframe's frame + 1.
    pub fn frame_count(&self) -> Result<u32, MovieError> {
        let n = match (self.frames, self.keyframes.last()) {
            (Some(n), _) => n,
            (None, Some(k)) => k.frame.saturating_add(1),
            (None, None) => return Err(MovieError::FrameCountMissing),
        };
        match n {
            0 => Err(MovieError::NoFrames),
            n if n > MAX_FRAMES => Err(MovieError::TooManyFrames(n)),
            n => Ok(n),
        }
    }

    /// Whether the frame count comes from the scene's time steps (linear time, no `frames`, no
    /// keyframes).
    pub fn frames_from_time(&self) -> bool {
        self.time == TimeTrack::Linear && self.frames.is_none() && self.keyframes.is_empty()
    }

    /// Checks the table on its own (what needs the scene is checked by [`MoviePlan::new`]).
    pub fn validate(&self) -> Result<(), MovieError> {
        for (index, w) in self.keyframes.windows(2).enumerate() {
            if w[1].frame <= w[0].frame {
                return Err(MovieError::KeyframeOrder { index: index + 1, frame: w[1].frame, previous: w[0].frame });
            }
        }
        if self.time_stride == 0 {
            return Err(MovieError::Range { name: "time_stride", value: 0.0, range: ">= 1" });
        }
        if self.time == TimeTrack::Linear && self.keyframes.iter().any(|k| k.time.is_some()) {
            return Err(MovieError::Time("time = \"linear\" and keyframes that set time: give one or the other".into()));
        }
        let frames = if self.frames_from_time() { MAX_FRAMES } else { self.frame_count()? };
        if !(self.fps > 0.0 && self.fps <= 1000.0) {
            return Err(MovieError::Range { name: "fps", value: self.fps, range: "in (0, 1000]" });
        }
        for (name, v) in [("degrees", self.degrees), ("rock_degrees", self.rock_degrees), ("cycles", self.cycles)] {
            if !v.is_finite() {
                return Err(MovieError::Range { name, value: v, range: "finite" });
            }
        }
        if let Some(a) = self.axis {
            let v = glam::Vec3::from(a);
            if !v.is_finite() || v.length_squared() < 1e-12 {
                return Err(MovieError::Axis(a));
            }
        }
        if let Some(c) = &self.codec {
            codec(c)?;
        }
        for (index, k) in self.keyframes.iter().enumerate() {
            if k.frame >= frames {
                return Err(MovieError::KeyframePastEnd { index, frame: k.frame, frames });
            }
            if k.has_pose() && self.path != CameraPath::Keyframes {
                return Err(MovieError::PoseWithoutKeyframePath { index });
            }
            let bad = |what: &str| Err(MovieError::Keyframe { index, what: what.to_string() });
            if (k.target.is_some() || k.up.is_some()) && k.eye.is_none() {
                return bad("a target or up needs an eye");
            }
            if let Some(f) = k.fov {
                if !(f > 0.0 && f < 179.0) {
                    return bad(&format!("fov {f} must be in (0, 179) degrees"));
                }
            }
            if let Some(o) = k.opacity {
                if !(o >= 0.0 && o.is_finite()) {
                    return bad(&format!("opacity {o} must be >= 0"));
                }
            }
            for (name, v) in [("eye", k.eye), ("target", k.target), ("up", k.up)] {
                if v.is_some_and(|v| !glam::Vec3::from(v).is_finite()) {
                    return bad(&format!("{name} must be finite"));
                }
            }
            if k.iso_level.is_some_and(|v| !v.is_finite()) || k.clip.is_some_and(|v| !v.is_finite()) {
                return bad("iso_level and clip must be finite");
            }
            if let Some(t) = k.time {
                if !(t >= 0.0 && t.is_finite()) {
                    return bad(&format!("time {t} must be a step >= 0"));
                }
            }
        }
        if self.path == CameraPath::Keyframes && !self.keyframes.iter().any(|k| k.eye.is_some()) {
            return Err(MovieError::NoPoses);
        }
        Ok(())
    }
}

/// The ffmpeg encoder and container extension of a codec name.
pub fn codec(name: &str) -> Result<(&'static str, &'static str), MovieError> {
    CODECS.iter().find(|(n, _, _)| n.eq_ignore_ascii_case(name)).map(|&(_, ext, enc)| (ext, enc)).ok_or_else(|| MovieError::Codec(name.to_string()))
}

#[cfg(test)]
mod tests;
