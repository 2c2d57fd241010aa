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
