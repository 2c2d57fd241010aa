//! Each frame's camera and keyframed values.

use glam::{Quat, Vec3};

use super::time::{apply_time, TimePlan};
use super::{CameraPath, Ease, Keyframe, MovieError, MovieSpec, TimeTrack, MAX_FRAMES};
use crate::{Camera, Projection, Scene};

/// The eased fraction of a segment: `s` in 0..=1 mapped by `e` (in: s^2, out: 1 - (1 - s)^2,
/// in-out: 3s^2 - 2s^3).
pub fn ease(e: Ease, s: f32) -> f32 {
    let s = s.clamp(0.0, 1.0);
    match e {
        Ease::Linear => s,
        Ease::In => s * s,
        Ease::Out => 1.0 - (1.0 - s) * (1.0 - s),
        Ease::InOut => s * s * (3.0 - 2.0 * s),
    }
}

/// A movie checked against its scene: the frame count, the base camera and values, and the
/// keyframes by track.
#[derive(Clone, Debug)]
pub struct MoviePlan {
    pub spec: MovieSpec,
    pub frames: u32,
    base_camera: Camera,
    base_opacity: f32,
    base_clip: Option<[f32; 3]>,
    axis: Vec3,
    /// What time moves (`None`: time stays).
    pub time: Option<TimePlan>,
}

impl MoviePlan {
    /// Checks `spec` against `scene` (the keyed volume instance, isosurface and clipping plane
    /// exist) and keeps what the frames start from.
    pub fn new(spec: &MovieSpec, scene: &Scene) -> Result<Self, MovieError> {
        spec.validate()?;
        let time = TimePlan::new(spec, scene)?;
        let frames = match (&time, spec.frames_from_time()) {
            (Some(t), true) => {
                let left = t.steps.saturating_sub(spec.time_start as usize);
                let n = left.div_ceil(spec.time_stride as usize);
                if n == 0 {
                    return Err(MovieError::Time(format!("time_start {} is past the last step {} of the scene", spec.time_start, t.steps - 1)));
                }
                u32::try_from(n).ok().filter(|&n| n <= MAX_FRAMES).ok_or(MovieError::TooManyFrames(MAX_FRAMES))?
            }
            _ => spec.frame_count()?,
        };
        let keyed = |f: fn(&Keyframe) -> bool| spec.keyframes.iter().any(f);
        let vi = scene.volume_instances.get(spec.volume);
        if keyed(|k| k.iso_level.is_some()) && vi.and_then(|v| v.display.isosurfaces.get(spec.isosurface)).is_none() {
            return Err(MovieError::Scene(format!(
                "keyframes set iso_level but volume instance {} has no isosurface {} (the scene has {} volume instances)",
                spec.volume,
                spec.isosurface,
                scene.volume_instances.len()
            )));
        }
        if keyed(|k| k.opacity.is_some()) && vi.is_none() {
            return Err(MovieError::Scene(format!("keyframes set opacity but the scene has no volume instance {}", spec.volume)));
        }
        if keyed(|k| k.clip.is_some()) && scene.clip_planes.get(spec.clip_plane).is_none() {
            return Err(MovieError::Scene(format!(
                "keyframes set clip but the scene has no clipping plane {} ([[clip_planes]] has {})",
                spec.clip_plane,
                scene.clip_planes.len()
            )));
        }
        let axis = spec.axis.map(Vec3::from).unwrap_or(scene.camera.up).normalize_or(Vec3::Y);
        Ok(Self {
            spec: spec.clone(),
            frames,
            base_camera: scene.camera,
            base_opacity: vi.map_or(1.0, |v| v.transfer.opacity_scale),
            base_clip: scene.clip_planes.get(spec.clip_plane).map(|c| c.point),
            axis,
            time,
        })
        .and_then(|p| p.check_time())
    }

    /// Every frame's time step is one the scene holds.
    fn check_time(self) -> Result<Self, MovieError> {
        if let Some(t) = &self.time {
            let last = (0..self.frames).filter_map(|i| self.time_step(i)).max().unwrap_or(0);
            if last >= t.steps {
                return Err(MovieError::Time(format!(
                    "the movie reaches time step {last} but the scene has {} steps (0..={}){}",
                    t.steps,
                    t.steps - 1,
                    if t.series.is_empty() { String::new() } else { format!("; the series has {} files", t.series.len()) }
                )));
            }
        }
        Ok(self)
    }

    /// The time step of frame `i` (`None` where time stays).
    pub fn time_step(&self, i: u32) -> Option<usize> {
        self.time.as_ref()?;
        let s = &self.spec;
        if s.time == TimeTrack::Linear {
            return Some(s.time_start as usize + i as usize * s.time_stride as usize);
        }
        self.value(i, |k| k.time).map(|t| t.round().max(0.0) as usize)
    }

    /// Puts frame `i`'s time step into `scene` (molecule frames, the series' volume); reads
    /// trajectory frames and volume files, so it can fail (naming the file).
    pub fn apply_time(&self, i: u32, scene: &mut Scene) -> Result<(), MovieError> {
        match (&self.time, self.time_step(i)) {
            (Some(plan), Some(t)) => apply_time(plan, t, scene),
            _ => Ok(()),
        }
    }

    /// The turn angle in degrees of frame `i` of a turntable or rock. A turntable of a whole
    /// number of turns spreads them over `frames` steps (frame `frames` would repeat frame 0, so
    /// the loop is seamless: the last frame is at `degrees * (frames - 1) / frames`); any other
    /// angle ends on it (the last frame is at `degrees`). A rock is
    /// `rock_degrees * sin(2 pi cycles i / frames)`.
    pub fn angle(&self, i: u32) -> f32 {
        let s = &self.spec;
        let n = self.frames as f32;
        match s.path {
            CameraPath::Turntable => {
                let whole = (s.degrees / 360.0).fract() == 0.0 && s.degrees != 0.0;
                let steps = if whole || self.frames == 1 { n } else { n - 1.0 };
                s.degrees * i as f32 / steps
            }
            CameraPath::Rock => s.rock_degrees * (std::f32::consts::TAU * s.cycles * i as f32 / n).sin(),
            _ => 0.0,
        }
    }

    /// The camera of frame `i`.
    pub fn camera(&self, i: u32) -> Camera {
        let c = self.base_camera;
        match self.spec.path {
            CameraPath::Still => c,
            CameraPath::Turntable | CameraPath::Rock => {
                let q = Quat::from_axis_angle(self.axis, self.angle(i).to_radians());
                Camera { eye: c.target + q * (c.eye - c.target), up: q * c.up, ..c }
            }
            CameraPath::Keyframes => self.keyframed_camera(i),
        }
    }

    fn pose(&self, k: &Keyframe) -> Camera {
        let c = self.base_camera;
        let projection = match (c.projection, k.fov) {
            (Projection::Perspective { .. }, Some(f)) => Projection::Perspective { fov_y_deg: f },
            (p, _) => p,
        };
        Camera {
            eye: k.eye.map(Vec3::from).unwrap_or(c.eye),
            target: k.target.map(Vec3::from).unwrap_or(c.target),
            up: k.up.map(Vec3::from).unwrap_or(c.up),
            projection,
        }
    }

    /// Between two keyed poses: the target moves on a line, the eye's offset from the target
    /// turns on the great circle between the two (its length interpolated), and so does up.
    fn keyframed_camera(&self, i: u32) -> Camera {
        let keys: Vec<&Keyframe> = self.spec.keyframes.iter().filter(|k| k.eye.is_some()).collect();
        let (a, b, s) = segment(&keys, i);
        if std::ptr::eq(a, b) {
            return self.pose(a);
        }
        let (ca, cb) = (self.pose(a), self.pose(b));
        let target = ca.target.lerp(cb.target, s);
        let (da, db) = (ca.eye - ca.target, cb.eye - cb.target);
        let dir = Quat::IDENTITY.slerp(Quat::from_rotation_arc(da.normalize(), db.normalize()), s) * da.normalize();
        let dist = da.length() + (db.length() - da.length()) * s;
        let up = Quat::IDENTITY.slerp(Quat::from_rotation_arc(ca.up.normalize(), cb.up.normalize()), s) * ca.up.normalize();
        let projection = match (ca.projection, cb.projection) {
            (Projection::Perspective { fov_y_deg: fa }, Projection::Perspective { fov_y_deg: fb }) => Projection::Perspective { fov_y_deg: fa + (fb - fa) * s },
            (p, _) => p,
        };
        Camera { eye: target + dir * dist, target, up, projection }
    }

    /// A keyed value at frame `i` (`None` where no keyframe sets it).
    fn value(&self, i: u32, get: fn(&Keyframe) -> Option<f32>) -> Option<f32> {
        let keys: Vec<&Keyframe> = self.spec.keyframes.iter().filter(|k| get(k).is_some()).collect();
        if keys.is_empty() {
            return None;
        }
        let (a, b, s) = segment(&keys, i);
        let (va, vb) = (get(a)?, get(b)?);
        Some(va + (vb - va) * s)
    }

    /// The isosurface level of frame `i`, where keyframes set one.
    pub fn iso_level(&self, i: u32) -> Option<f32> {
        self.value(i, |k| k.iso_level)
    }
    pub fn opacity(&self, i: u32) -> Option<f32> {
        self.value(i, |k| k.opacity)
    }
    pub fn clip(&self, i: u32) -> Option<f32> {
        self.value(i, |k| k.clip)
    }

    /// Puts frame `i` into `scene` (the scene the plan was made from, or one frame of it): its
    /// camera and keyed values. The renderer's `update` then rewrites only what changed.
    pub fn apply(&self, i: u32, scene: &mut Scene) {
        scene.camera = self.camera(i);
        let s = &self.spec;
        if let Some(l) = self.iso_level(i) {
            if let Some(iso) = scene.volume_instances.get_mut(s.volume).and_then(|v| v.display.isosurfaces.get_mut(s.isosurface)) {
                iso.level = l;
            }
        }
        let opacity = self.opacity(i).unwrap_or(self.base_opacity);
        if let Some(v) = scene.volume_instances.get_mut(s.volume) {
            v.transfer.opacity_scale = opacity;
        }
        if let (Some(d), Some(p0), Some(plane)) = (self.clip(i), self.base_clip, scene.clip_planes.get_mut(s.clip_plane)) {
            let n = Vec3::from(plane.normal).normalize_or(Vec3::Z);
            plane.point = (Vec3::from(p0) + n * d).into();
        }
    }
}

/// The two keys around frame `i` (non-empty `keys`, in frame order) and the eased fraction
/// between them; before the first key and past the last the nearest key holds (a, a, 0).
fn segment<'a>(keys: &[&'a Keyframe], i: u32) -> (&'a Keyframe, &'a Keyframe, f32) {
    let Some(b) = keys.iter().position(|k| k.frame >= i) else {
        let last = keys[keys.len() - 1];
        return (last, last, 0.0);
    };
    if b == 0 {
        return (keys[0], keys[0], 0.0);
    }
    let (a, b) = (keys[b - 1], keys[b]);
    let s = (i - a.frame) as f32 / (b.frame - a.frame) as f32;
    (a, b, ease(b.ease, s))
}
