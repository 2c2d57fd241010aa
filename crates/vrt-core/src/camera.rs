//! Cameras: look-at or a camera-to-world matrix; perspective or orthographic.

use glam::{Mat4, Vec3};
use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum Projection {
    /// Vertical field of view in degrees.
    Perspective { fov_y_deg: f32 },
    /// Height of the view in world units.
    Orthographic { height: f32 },
}

/// A camera placed by eye, target and up.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Camera {
    pub eye: Vec3,
    pub target: Vec3,
    pub up: Vec3,
    pub projection: Projection,
}

impl Default for Camera {
    fn default() -> Self {
        Self::look_at(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, Vec3::Y, 35.0)
    }
}

/// Per-frame ray generation basis: ray through pixel centre (x, y) of a `w x h` image is
/// `origin + (2(x+0.5)/w - 1) * u + (1 - 2(y+0.5)/h) * v` and direction `w_dir` (+ u, v for
/// perspective), the thesis's `U*x + V*y + W`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RayBasis {
    pub eye: Vec3,
    pub u: Vec3,
    pub v: Vec3,
    pub w: Vec3,
    pub orthographic: bool,
}

impl Camera {
    pub fn look_at(eye: Vec3, target: Vec3, up: Vec3, fov_y_deg: f32) -> Self {
        Self { eye, target, up, projection: Projection::Perspective { fov_y_deg } }
    }

    /// From a camera-to-world matrix (camera looks down its -Z, +Y up), as OpenGL views do.
    /// `focus` is the distance to the orbit target along the view direction.
    pub fn from_matrix(cam_to_world: Mat4, focus: f32, projection: Projection) -> Self {
        let eye = cam_to_world.transform_point3(Vec3::ZERO);
        let fwd = cam_to_world.transform_vector3(-Vec3::Z).normalize_or(Vec3::NEG_Z);
        let up = cam_to_world.transform_vector3(Vec3::Y).normalize_or(Vec3::Y);
        Self { eye, target: eye + fwd * focus.max(1e-6), up, projection }
    }

    /// Camera-to-world matrix (right-handed, looking down -Z).
    pub fn to_matrix(&self) -> Mat4 {
        let f = self.forward();
        let r = f.cross(self.up).normalize_or(Vec3::X);
        let u = r.cross(f);
        Mat4::from_cols(r.extend(0.0), u.extend(0.0), (-f).extend(0.0), self.eye.extend(1.0))
    }

    pub fn forward(&self) -> Vec3 {
        (self.target - self.eye).normalize_or(Vec3::NEG_Z)
    }

    pub fn validate(&self) -> Result<(), CameraError> {
        let f = self.target - self.eye;
        if !(self.eye.is_finite() && self.target.is_finite() && self.up.is_finite()) {
            return Err(CameraError::NotFinite { eye: self.eye, target: self.target, up: self.up });
        }
        if f.length_squared() < 1e-20 {
            return Err(CameraError::EyeAtTarget { eye: self.eye });
        }
        if f.normalize().cross(self.up).length_squared() < 1e-12 {
            return Err(CameraError::UpParallel { up: self.up });
        }
        match self.projection {
            Projection::Perspective { fov_y_deg } if !(fov_y_deg > 0.0 && fov_y_deg < 179.0) => Err(CameraError::FieldOfView(fov_y_deg)),
            Projection::Orthographic { height } if !(height > 0.0 && height.is_finite()) => Err(CameraError::OrthographicHeight(height)),
            _ => Ok(()),
        }
    }

    /// Frames the world box `(lo, hi)` for an image of aspect `aspect` (width / height): looks at
    /// the box centre along the current view direction from the nearest distance at which all
    /// eight corners lie inside both the vertical and the horizontal field of view, with a 5%
    /// margin on each side. Orthographic cameras set their view height the same way and stand
    /// outside the box's bounding sphere. A non-finite or non-positive aspect counts as 1.
    pub fn fit_bounds(&mut self, lo: Vec3, hi: Vec3, aspect: f32) {
        /// Share of the half field of view the box may use.
        const FILL: f32 = 0.95;
        let aspect = if aspect.is_finite() && aspect > 0.0 { aspect } else { 1.0 };
        let c = (lo + hi) * 0.5;
        let r = ((hi - lo).length() * 0.5).max(1e-6);
        let w = self.forward();
        let right = w.cross(self.up).normalize_or(Vec3::X);
        let up = right.cross(w);
        // Corners relative to the centre, in camera axes (x right, y up, z away from the eye).
        let corners = (0..8).map(|i| {
            let p = Vec3::new(if i & 1 == 0 { lo.x } else { hi.x }, if i & 2 == 0 { lo.y } else { hi.y }, if i & 4 == 0 { lo.z } else { hi.z }) - c;
            Vec3::new(p.dot(right), p.dot(up), p.dot(w))
        });
        let dist = match &mut self.projection {
            Projection::Perspective { fov_y_deg } => {
                let ty = (fov_y_deg.to_radians() * 0.5).tan() * FILL;
                let tx = ty * aspect;
                // Corner depth d + z must reach |x| / tx and |y| / ty (and stay in front).
                let d = corners.map(|p| (p.x.abs() / tx).max(p.y.abs() / ty) - p.z).fold(0.0f32, f32::max);
                d.max(r * 1e-3)
            }
            Projection::Orthographic { height } => {
                let half = corners.map(|p| p.y.abs().max(p.x.abs() / aspect)).fold(0.0f32, f32::max);
                *height = (2.0 * half / FILL).max(1e-6);
                2.0 * r
            }
        };
        self.eye = c - w * dist;
        self.target = c;
    }

    /// Ray basis for an image of the given aspect ratio (width / height).
    pub fn basis(&self, aspect: f32) -> RayBasis {
        let w = self.forward();
        let right = w.cross(self.up).normalize_or(Vec3::X);
        let up = right.cross(w);
        match self.projection {
            Projection::Perspective { fov_y_deg } => {
                let h = (fov_y_deg.to_radians() * 0.5).tan();
                RayBasis { eye: self.eye, u: right * h * aspect, v: up * h, w, orthographic: false }
            }
            Projection::Orthographic { height } => {
                let h = height * 0.5;
                RayBasis { eye: self.eye, u: right * h * aspect, v: up * h, w, orthographic: true }
            }
        }
    }
}

/// What [`Camera::validate`] found wrong.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum CameraError {
    #[error("camera eye {eye}, target {target} and up {up} must be finite (a scene placed far beyond what 32-bit floats resolve gives such a camera: check the files' origins)")]
    NotFinite { eye: Vec3, target: Vec3, up: Vec3 },
    #[error("camera eye and target coincide (at {eye})")]
    EyeAtTarget { eye: Vec3 },
    #[error("camera up vector {up} is parallel to the view direction")]
    UpParallel { up: Vec3 },
    #[error("perspective field of view {0} degrees must be in (0, 179)")]
    FieldOfView(f32),
    #[error("orthographic height {0} must be > 0")]
    OrthographicHeight(f32),
}

impl RayBasis {
    /// Origin and unit direction of the ray through pixel centre `(x, y)`.
    pub fn ray(&self, x: f32, y: f32, width: u32, height: u32) -> (Vec3, Vec3) {
        let sx = 2.0 * (x + 0.5) / width as f32 - 1.0;
        let sy = 1.0 - 2.0 * (y + 0.5) / height as f32;
        if self.orthographic {
            (self.eye + self.u * sx + self.v * sy, self.w)
        } else {
            (self.eye, (self.w + self.u * sx + self.v * sy).normalize())
        }
    }
}
