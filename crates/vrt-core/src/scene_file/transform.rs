//! Scene-file transforms (`T * R * S` or a matrix) and transfer functions (a preset or points).

use glam::{EulerRot, Mat3, Mat4, Vec3};
use serde::{Deserialize, Serialize};

use crate::{ControlPoint, Preset, TransferFunction};

/// `T * R * S`, or a full matrix.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TransformSpec {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub translate: Option<[f32; 3]>,
    /// Degrees about the fixed x, y and z axes, applied in that order.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rotate_deg: Option<[f32; 3]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scale: Option<Scale>,
    /// Row-major 4x4 matrix (each inner array is a row), instead of the fields above.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub matrix: Option<[[f32; 4]; 4]>,
}

/// A uniform or per-axis scale.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Scale {
    Uniform(f32),
    PerAxis([f32; 3]),
}

/// A preset or explicit control points.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TransferSpec {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub preset: Option<Preset>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub points: Option<Vec<ControlPoint>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub opacity_scale: Option<f32>,
}

/// Rotation matrix of `rotate_deg`: about x, then y, then z (fixed axes).
pub fn rotation_from_deg(deg: [f32; 3]) -> Mat3 {
    let [x, y, z] = deg.map(f32::to_radians);
    Mat3::from_rotation_z(z) * Mat3::from_rotation_y(y) * Mat3::from_rotation_x(x)
}

impl TransformSpec {
    /// The matrix this spec describes.
    pub fn to_mat4(&self) -> Result<Mat4, String> {
        if let Some(m) = self.matrix {
            if self.translate.is_some() || self.rotate_deg.is_some() || self.scale.is_some() {
                return Err("give either `matrix` or `translate`/`rotate_deg`/`scale`, not both".into());
            }
            let m = Mat4::from_cols_array_2d(&m).transpose();
            if !m.is_finite() {
                return Err("transform matrix is not finite".into());
            }
            return Ok(m);
        }
        let t = Vec3::from_array(self.translate.unwrap_or([0.0; 3]));
        let r = rotation_from_deg(self.rotate_deg.unwrap_or([0.0; 3]));
        let s = match self.scale {
            None => Vec3::ONE,
            Some(Scale::Uniform(s)) => Vec3::splat(s),
            Some(Scale::PerAxis(s)) => Vec3::from_array(s),
        };
        if !(t.is_finite() && r.is_finite() && s.is_finite()) {
            return Err("transform has a non-finite value".into());
        }
        if s.abs().min_element() == 0.0 {
            return Err(format!("scale {s} has a zero component"));
        }
        Ok(Mat4::from_translation(t) * Mat4::from_mat3(r * Mat3::from_diagonal(s)))
    }

    /// A spec for a matrix: translate/rotate/scale when that reproduces it (within 1e-5
    /// relative), else the full matrix. `None` for the identity.
    pub fn from_mat4(m: &Mat4) -> Option<Self> {
        if close(m, &Mat4::IDENTITY) {
            return None;
        }
        let (s, r, t) = m.to_scale_rotation_translation();
        let (z, y, x) = r.normalize().to_euler(EulerRot::ZYX);
        let round = |v: f32| {
            // Drop float noise such as 1e-7 degrees or 0.99999994 scales.
            let r = (v * 1e4).round() / 1e4;
            let out = if (r - v).abs() <= 1e-5 * v.abs().max(1.0) { r } else { v };
            out + 0.0 // no -0.0
        };
        let deg = [x, y, z].map(|a| round(a.to_degrees()));
        let s = s.to_array().map(round);
        let spec = TransformSpec {
            translate: (t != Vec3::ZERO).then(|| t.to_array()),
            rotate_deg: (deg != [0.0; 3]).then_some(deg),
            scale: if s == [1.0; 3] {
                None
            } else if s[0] == s[1] && s[1] == s[2] {
                Some(Scale::Uniform(s[0]))
            } else {
                Some(Scale::PerAxis(s))
            },
            matrix: None,
        };
        match spec.to_mat4() {
            Ok(back) if close(&back, m) => Some(spec),
            _ => Some(TransformSpec { matrix: Some(m.transpose().to_cols_array_2d()), ..Default::default() }),
        }
    }
}

pub(super) fn close(a: &Mat4, b: &Mat4) -> bool {
    let scale = a.to_cols_array().iter().chain(b.to_cols_array().iter()).fold(1f32, |m, x| m.max(x.abs()));
    a.to_cols_array().iter().zip(b.to_cols_array().iter()).all(|(x, y)| (x - y).abs() <= 1e-5 * scale)
}

impl TransferSpec {
    /// The transfer function for a volume with these statistics.
    pub fn to_transfer(&self, stats: &crate::VolumeStats) -> Result<TransferFunction, String> {
        let mut tf = match (&self.preset, &self.points) {
            (Some(_), Some(_)) => return Err("give either `preset` or `points`, not both".into()),
            (Some(p), None) => TransferFunction::preset(*p, stats),
            (None, Some(pts)) => {
                // Albedo errors name the point's index as written (`new` sorts by value).
                crate::transfer::check_albedo(pts).map_err(|e| e.to_string())?;
                TransferFunction::new(pts.clone())
            }
            (None, None) => TransferFunction::preset(Preset::Grey, stats),
        };
        if let Some(s) = self.opacity_scale {
            tf.opacity_scale = s;
        }
        tf.validate().map_err(|e| e.to_string())?;
        Ok(tf)
    }

    /// Explicit points of a transfer function.
    pub fn from_transfer(tf: &TransferFunction) -> Self {
        TransferSpec { preset: None, points: Some(tf.points.clone()), opacity_scale: Some(tf.opacity_scale) }
    }
}
