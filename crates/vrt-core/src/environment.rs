//! The environment light of the path tracer: radiance arriving from infinitely far away, a
//! constant colour or an HDR equirectangular image (`.hdr`, Radiance RGBE, through the `image`
//! crate, or `.exr`, OpenEXR, through [`crate::io::exr`]), importance sampled by luminance.
//!
//! Directions: the image's row v (0 at the top) is the polar angle theta = pi v from +Y (up),
//! its column u the azimuth phi = 2 pi u + rotation about +Y, direction
//! `(sin theta sin phi, cos theta, sin theta cos phi)`: the image's centre column lies along -Z
//! (without rotation), its left edge along +Z. Texels are looked up nearest (no filtering), so
//! the sampling density is exactly proportional to what is looked up.
//!
//! Sampling (pbrt's piecewise-constant 2D distribution): texel weights w = luminance * sin(theta
//! at the row centre); a marginal CDF over rows and one conditional CDF per row. The
//! solid-angle pdf of a direction in texel (i, j) is p(j) p(i | j) W H / (2 pi^2 sin theta).
//! [`EnvironmentLight`] is the CPU twin of `shaders/lib/pt_env.wgsl` (tests compare them).

use std::path::{Path, PathBuf};

use glam::{Vec2, Vec3};
use serde::{Deserialize, Serialize};

/// The scene's environment (`[environment]` in scene files; `Scene::environment`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum Environment {
    /// Radiance `color * intensity` from every direction.
    Constant {
        color: [f32; 3],
        #[serde(default = "one")]
        intensity: f32,
    },
    /// An equirectangular HDR image (linear radiance) times `intensity`, turned by
    /// `rotation_deg` about +Y.
    Map {
        path: PathBuf,
        #[serde(default = "one")]
        intensity: f32,
        #[serde(default)]
        rotation_deg: f32,
    },
}

fn one() -> f32 {
    1.0
}

/// What is wrong with an environment; each message names the key or the file.
#[derive(Debug, thiserror::Error)]
pub enum EnvironmentError {
    #[error("environment.intensity {0} must be finite and >= 0")]
    Intensity(f32),
    #[error("environment.color {0:?} must be finite and >= 0")]
    Color([f32; 3]),
    #[error("environment.rotation_deg {0} must be finite")]
    Rotation(f32),
    #[error("environment map {}: {msg}", path.display())]
    File { path: PathBuf, msg: String },
    #[error("environment map {}: texel ({x}, {y}) is {value} (NaN, infinite or negative radiance)", path.display())]
    BadTexel { path: PathBuf, x: u32, y: u32, value: f32 },
}

impl Environment {
    /// Checks the keys (no file is read: [`EnvironmentMap::load`] reports the file's problems).
    pub fn validate(&self) -> Result<(), EnvironmentError> {
        let (intensity, color) = match self {
            Environment::Constant { color, intensity } => (*intensity, Some(*color)),
            Environment::Map { intensity, rotation_deg, .. } => {
                if !rotation_deg.is_finite() {
                    return Err(EnvironmentError::Rotation(*rotation_deg));
                }
                (*intensity, None)
            }
        };
        if !intensity.is_finite() || intensity < 0.0 {
            return Err(EnvironmentError::Intensity(intensity));
        }
        if let Some(c) = color {
            if c.iter().any(|x| !x.is_finite() || *x < 0.0) {
                return Err(EnvironmentError::Color(c));
            }
        }
        Ok(())
    }

    /// Parses the CLI's `--environment FILE|r,g,b`: three comma-separated numbers are a
    /// constant colour, anything else a map file.
    pub fn parse_arg(s: &str) -> Result<Self, EnvironmentError> {
        let parts: Vec<&str> = s.split(',').map(str::trim).collect();
        let env = if parts.len() == 3 && parts.iter().all(|p| p.parse::<f32>().is_ok()) {
            let c: Vec<f32> = parts.iter().map(|p| p.parse().unwrap_or(0.0)).collect();
            Environment::Constant { color: [c[0], c[1], c[2]], intensity: 1.0 }
        } else {
            Environment::Map { path: PathBuf::from(s), intensity: 1.0, rotation_deg: 0.0 }
        };
        env.validate()?;
        Ok(env)
    }

    /// Loads the map (if any) and builds its sampling distribution.
    pub fn resolve(&self) -> Result<EnvironmentLight, EnvironmentError> {
        self.validate()?;
        match self {
            Environment::Constant { color, intensity } => Ok(EnvironmentLight::Constant { radiance: color.map(|c| c * intensity) }),
            Environment::Map { path, intensity, rotation_deg } => {
                let map = EnvironmentMap::load(path)?;
                Ok(EnvironmentLight::Map(Box::new(EnvironmentSampler::new(map, *intensity, rotation_deg.to_radians()))))
            }
        }
    }
}

/// An equirectangular radiance image, rows top (theta = 0) to bottom.
#[derive(Clone, Debug, PartialEq)]
pub struct EnvironmentMap {
    pub width: u32,
    pub height: u32,
    pub texels: Vec<[f32; 3]>,
}

impl EnvironmentMap {
    /// Reads a Radiance `.hdr` file (the image crate's decoder) or an OpenEXR `.exr` file
    /// ([`crate::io::exr`]); other formats are refused by name, since 8-bit images hold no
    /// radiance.
    pub fn load(path: &Path) -> Result<Self, EnvironmentError> {
        let file_err = |msg: String| EnvironmentError::File { path: path.to_path_buf(), msg };
        let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).unwrap_or_default();
        if ext != "hdr" && ext != "exr" {
            return Err(file_err(format!("unsupported extension {ext:?}: an environment map must be a Radiance .hdr (RGBE) or OpenEXR .exr file")));
        }
        let bytes = std::fs::read(path).map_err(|e| file_err(format!("cannot read: {e}")))?;
        if ext == "exr" {
            let img = crate::io::exr::read_exr_rgb(&bytes).map_err(|e| file_err(e.to_string()))?;
            return Self::from_texels(path, img.width, img.height, img.texels);
        }
        let format = image::guess_format(&bytes).map_err(|e| file_err(format!("not an image: {e}")))?;
        if format != image::ImageFormat::Hdr {
            return Err(file_err(format!("is a {format:?} image, not a Radiance .hdr (RGBE) file")));
        }
        let img = image::load_from_memory_with_format(&bytes, image::ImageFormat::Hdr).map_err(|e| file_err(format!("cannot decode: {e}")))?;
        let rgb = img.into_rgb32f();
        let (width, height) = rgb.dimensions();
        let texels = rgb.pixels().map(|p| p.0).collect();
        Self::from_texels(path, width, height, texels)
    }

    /// A map from linear texels (`source` names it in errors): refuses empty sizes and any
    /// non-finite or negative value.
    pub fn from_texels(source: &Path, width: u32, height: u32, texels: Vec<[f32; 3]>) -> Result<Self, EnvironmentError> {
        if width == 0 || height == 0 || texels.len() != width as usize * height as usize {
            return Err(EnvironmentError::File { path: source.to_path_buf(), msg: format!("{width}x{height} with {} texels", texels.len()) });
        }
        for (k, t) in texels.iter().enumerate() {
            if let Some(&value) = t.iter().find(|x| !x.is_finite() || **x < 0.0) {
                let (x, y) = ((k % width as usize) as u32, (k / width as usize) as u32);
                return Err(EnvironmentError::BadTexel { path: source.to_path_buf(), x, y, value });
            }
        }
        Ok(Self { width, height, texels })
    }
}

/// Luminance (Rec. 709) of linear RGB: the sampling weight.
pub fn luminance(c: [f32; 3]) -> f32 {
    0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]
}

/// An environment resolved for rendering (the CPU twin of `shaders/lib/pt_env.wgsl`).
#[derive(Clone, Debug)]
pub enum EnvironmentLight {
    Constant { radiance: [f32; 3] },
    Map(Box<EnvironmentSampler>),
}

/// One solid-angle sample of the environment.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EnvSample {
    pub wi: Vec3,
    pub pdf: f32,
    pub radiance: [f32; 3],
}

const PI: f32 = std::f32::consts::PI;

impl EnvironmentLight {
    pub fn radiance(&self, wi: Vec3) -> [f32; 3] {
        match self {
            EnvironmentLight::Constant { radiance } => *radiance,
            EnvironmentLight::Map(s) => s.radiance(wi),
        }
    }

    /// Uniform over the sphere for a constant colour, by luminance for a map.
    pub fn sample(&self, u: [f32; 2]) -> EnvSample {
        match self {
            EnvironmentLight::Constant { radiance } => {
                let z = 1.0 - 2.0 * u[1];
                let r = (1.0 - z * z).max(0.0).sqrt();
                let phi = 2.0 * PI * u[0];
                EnvSample { wi: Vec3::new(r * phi.cos(), z, r * phi.sin()), pdf: 0.25 / PI, radiance: *radiance }
            }
            EnvironmentLight::Map(s) => s.sample(u),
        }
    }

    pub fn pdf(&self, wi: Vec3) -> f32 {
        match self {
            EnvironmentLight::Constant { .. } => 0.25 / PI,
            EnvironmentLight::Map(s) => s.pdf(wi),
        }
    }
}

/// A map with its sampling distribution.
#[derive(Clone, Debug)]
pub struct EnvironmentSampler {
    pub map: EnvironmentMap,
    pub intensity: f32,
    /// Radians about +Y.
    pub rotation: f32,
    /// Row CDF, `height + 1` entries from 0 to 1.
    pub marginal: Vec<f32>,
    /// Per row a CDF over its columns, `width + 1` entries each from 0 to 1.
    pub conditional: Vec<f32>,
}

/// Index of the interval of `cdf` (ascending, first 0, last 1) that holds `u` in [0, 1): the
/// largest i < n with cdf[i] <= u, which skips intervals of zero width. The same search as
/// `env_find` in pt_env.wgsl.
pub fn cdf_find(cdf: &[f32], u: f32) -> usize {
    let n = cdf.len() - 1;
    let (mut lo, mut hi) = (0usize, n);
    // Invariant: cdf[lo] <= u (or lo = 0), answer in [lo, hi).
    while hi - lo > 1 {
        let mid = (lo + hi) / 2;
        if cdf[mid] <= u {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

impl EnvironmentSampler {
    pub fn new(map: EnvironmentMap, intensity: f32, rotation: f32) -> Self {
        let (w, h) = (map.width as usize, map.height as usize);
        let mut weights: Vec<f32> = (0..w * h).map(|k| luminance(map.texels[k]) * (PI * ((k / w) as f32 + 0.5) / h as f32).sin()).collect();
        if weights.iter().all(|&x| x <= 0.0) {
            // A black map: sample by solid angle alone (its radiance is 0 anyway).
            weights = (0..w * h).map(|k| (PI * ((k / w) as f32 + 0.5) / h as f32).sin()).collect();
        }
        let mut conditional = vec![0.0f32; h * (w + 1)];
        let mut row_sums = vec![0.0f64; h];
        for j in 0..h {
            let row = &mut conditional[j * (w + 1)..(j + 1) * (w + 1)];
            let mut acc = 0.0f64;
            for i in 0..w {
                acc += weights[j * w + i] as f64;
                row[i + 1] = acc as f32;
            }
            row_sums[j] = acc;
            for (i, c) in row.iter_mut().enumerate() {
                *c = if acc > 0.0 { (*c as f64 / acc) as f32 } else { i as f32 / w as f32 };
            }
            row[w] = 1.0;
        }
        let total: f64 = row_sums.iter().sum();
        let mut marginal = vec![0.0f32; h + 1];
        let mut acc = 0.0f64;
        for j in 0..h {
            acc += row_sums[j];
            marginal[j + 1] = (acc / total) as f32;
        }
        marginal[h] = 1.0;
        Self { map, intensity, rotation, marginal, conditional }
    }

    /// Image coordinates (u, v) in [0, 1)^2 of a world direction.
    pub fn uv_of(&self, wi: Vec3) -> (f32, f32) {
        let d = wi.normalize();
        let phi = d.x.atan2(d.z) - self.rotation;
        let u = (phi / (2.0 * PI)).rem_euclid(1.0);
        // atan2, not acos(y): acos loses theta near the poles in f32 (pt_env.wgsl env_uv).
        let v = Vec2::new(d.x, d.z).length().atan2(d.y) / PI;
        (u, v)
    }

    fn texel_of(&self, u: f32, v: f32) -> (usize, usize) {
        let i = ((u * self.map.width as f32) as usize).min(self.map.width as usize - 1);
        let j = ((v * self.map.height as f32) as usize).min(self.map.height as usize - 1);
        (i, j)
    }

    pub fn radiance(&self, wi: Vec3) -> [f32; 3] {
        let (u, v) = self.uv_of(wi);
        let (i, j) = self.texel_of(u, v);
        self.map.texels[j * self.map.width as usize + i].map(|c| c * self.intensity)
    }

    /// Probability of texel (i, j) times the texel count (the density in image space).
    fn density_uv(&self, i: usize, j: usize) -> f32 {
        let w = self.map.width as usize;
        let pj = self.marginal[j + 1] - self.marginal[j];
        let pi = self.conditional[j * (w + 1) + i + 1] - self.conditional[j * (w + 1) + i];
        pj * pi * (w * self.map.height as usize) as f32
    }

    pub fn pdf(&self, wi: Vec3) -> f32 {
        let (u, v) = self.uv_of(wi);
        // sin(theta) of the direction itself (exact near the poles).
        let s = Vec2::new(wi.x, wi.z).length() / wi.length();
        if s <= 0.0 {
            return 0.0;
        }
        let (i, j) = self.texel_of(u, v);
        self.density_uv(i, j) / (2.0 * PI * PI * s)
    }

    pub fn sample(&self, u: [f32; 2]) -> EnvSample {
        let (w, h) = (self.map.width as usize, self.map.height as usize);
        let j = cdf_find(&self.marginal, u[1]);
        let dv = (u[1] - self.marginal[j]) / (self.marginal[j + 1] - self.marginal[j]).max(1e-30);
        let row = &self.conditional[j * (w + 1)..(j + 1) * (w + 1)];
        let i = cdf_find(row, u[0]);
        let du = (u[0] - row[i]) / (row[i + 1] - row[i]).max(1e-30);
        let (uu, vv) = ((i as f32 + du.clamp(0.0, 1.0)) / w as f32, (j as f32 + dv.clamp(0.0, 1.0)) / h as f32);
        let theta = PI * vv;
        let phi = 2.0 * PI * uu + self.rotation;
        let s = theta.sin();
        let wi = Vec3::new(s * phi.sin(), theta.cos(), s * phi.cos());
        let pdf = if s > 0.0 { self.density_uv(i, j) / (2.0 * PI * PI * s) } else { 0.0 };
        EnvSample { wi, pdf, radiance: self.map.texels[j * w + i].map(|c| c * self.intensity) }
    }
}
