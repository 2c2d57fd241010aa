//! Render settings and lights.

use glam::Vec3;
use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum Light {
    /// Light arriving from direction `-direction` (i.e. `direction` points from the light into the scene).
    Directional {
        direction: Vec3,
        color: [f32; 3],
        intensity: f32,
    },
    Point {
        position: Vec3,
        color: [f32; 3],
        intensity: f32,
    },
    /// A sphere of uniform emitted radiance `color * intensity` (every point, every outward
    /// direction). The direct integrator lights with it as a point light at its centre of the
    /// same power ([`Light::point_equivalent`]); the path tracer samples its surface.
    Sphere {
        position: Vec3,
        radius: f32,
        color: [f32; 3],
        intensity: f32,
    },
    /// A parallelogram `corner + a * edge_u + b * edge_v` (a, b in [0, 1]) emitting radiance
    /// `color * intensity` from the side `edge_u x edge_v` points to (one-sided). The direct
    /// integrator lights with it as a point light at its centre of the same power.
    Rect {
        corner: Vec3,
        edge_u: Vec3,
        edge_v: Vec3,
        color: [f32; 3],
        intensity: f32,
    },
}

impl Light {
    /// The default light of every scene vrt builds itself (the CLI, scene files without lights,
    /// the default scene, Python): white, from the upper left front.
    pub fn default_key() -> Self {
        Light::Directional { direction: Vec3::new(-0.4, -0.8, -0.5).normalize(), color: [1.0; 3], intensity: 1.0 }
    }

    pub fn validate(&self) -> Result<(), LightError> {
        let (v, c, i) = match self {
            Light::Directional { direction, color, intensity } => {
                if direction.length_squared() < 1e-20 {
                    return Err(LightError::ZeroDirection);
                }
                (*direction, color, intensity)
            }
            Light::Point { position, color, intensity } => (*position, color, intensity),
            Light::Sphere { position, radius, color, intensity } => {
                if !(radius.is_finite() && *radius > 0.0) {
                    return Err(LightError::Radius(*radius));
                }
                (*position, color, intensity)
            }
            Light::Rect { corner, edge_u, edge_v, color, intensity } => {
                if !(edge_u.is_finite() && edge_v.is_finite()) || edge_u.cross(*edge_v).length_squared() < 1e-20 {
                    return Err(LightError::DegenerateRect(*edge_u, *edge_v));
                }
                (*corner, color, intensity)
            }
        };
        if !i.is_finite() || *i < 0.0 {
            return Err(LightError::Intensity(*i));
        }
        if !v.is_finite() || c.iter().any(|x| !x.is_finite() || *x < 0.0) {
            return Err(LightError::BadValue(*self));
        }
        Ok(())
    }

    /// The light's power, in the scene's units: an area light's is pi * L * area (L = `color *
    /// intensity`, the sphere's area 4 pi r^2, the one-sided rectangle's |u x v|); a point
    /// light's 4 pi I; a directional light has none (`None`).
    pub fn power(&self) -> Option<[f32; 3]> {
        let l = |c: &[f32; 3], i: f32, k: f32| Some(c.map(|x| x * i * k));
        match self {
            Light::Directional { .. } => None,
            Light::Point { color, intensity, .. } => l(color, *intensity, 4.0 * std::f32::consts::PI),
            Light::Sphere { radius, color, intensity, .. } => l(color, *intensity, 4.0 * std::f32::consts::PI.powi(2) * radius * radius),
            Light::Rect { edge_u, edge_v, color, intensity, .. } => l(color, *intensity, std::f32::consts::PI * edge_u.cross(*edge_v).length()),
        }
    }

    /// The colour the direct integrator lights with (RGB times intensity): a directional
    /// light's irradiance, a point light's intensity, and for an area light the intensity of
    /// the point light at its centre of the same power (power / 4 pi: pi r^2 L for a sphere,
    /// which is also its intensity in every direction; |u x v| L / 4 for a rectangle).
    pub fn point_equivalent(&self) -> [f32; 3] {
        match self {
            Light::Directional { color, intensity, .. } | Light::Point { color, intensity, .. } => color.map(|c| c * intensity),
            _ => self.power().unwrap_or([0.0; 3]).map(|p| p / (4.0 * std::f32::consts::PI)),
        }
    }

    /// Where a point or area light is (an area light's centre); `None` for a directional light.
    pub fn centre(&self) -> Option<Vec3> {
        match *self {
            Light::Directional { .. } => None,
            Light::Point { position, .. } | Light::Sphere { position, .. } => Some(position),
            Light::Rect { corner, edge_u, edge_v, .. } => Some(corner + 0.5 * (edge_u + edge_v)),
        }
    }

    /// The light's intensity key (every kind has one).
    pub fn intensity_mut(&mut self) -> &mut f32 {
        match self {
            Light::Directional { intensity, .. } | Light::Point { intensity, .. } | Light::Sphere { intensity, .. } | Light::Rect { intensity, .. } => {
                intensity
            }
        }
    }
}

/// What [`Light::validate`] found wrong.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum LightError {
    #[error("directional light has a zero direction")]
    ZeroDirection,
    #[error("light {0:?} has a non-finite or negative value")]
    BadValue(Light),
    #[error("light intensity {0} must be finite and >= 0 (a light of negative power)")]
    Intensity(f32),
    #[error("sphere light radius {0} must be finite and > 0")]
    Radius(f32),
    #[error("rect light edges edge_u {0} and edge_v {1} span no area (or are not finite)")]
    DegenerateRect(Vec3, Vec3),
}

/// What [`RenderSettings::validate`] found wrong; each message names the setting.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum SettingsError {
    #[error("resolution {0}x{1} must be at least 1x1")]
    ResolutionZero(u32, u32),
    #[error("resolution {0}x{1} exceeds 16384 on a side")]
    ResolutionTooLarge(u32, u32),
    #[error("step size {0} (fraction of a voxel) must be in [0.01, 8]")]
    StepSize(f32),
    #[error("adaptive step opacity {0} must be in [0, 0.5] (0 = off)")]
    AdaptiveStep(f32),
    #[error("max translucent layers {0} must be in 1..=256")]
    MaxLayers(u32),
    #[error("background {0:?} must be in [0, 1]")]
    Background([f32; 4]),
    #[error("early termination {0} must be in (0, 1]")]
    EarlyTermination(f32),
    #[error("ambient {0} must be >= 0")]
    Ambient(f32),
    #[error("AO directions {0} must be in 1..=1024")]
    AoDirections(u32),
    #[error("AO steps {0} must be in 1..=256")]
    AoSteps(u32),
    #[error("AO radii must be > 0 (volume radius {0} voxels, surface radius {1})")]
    AoRadius(f32, f32),
    #[error("AO strength {0} must be in [0, 1]")]
    AoStrength(f32),
    #[error(transparent)]
    Path(#[from] crate::path_settings::PathSettingsError),
}

/// Ambient occlusion (Hernell et al. 2010 local AO for volumes; ray-cast AO for surfaces).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct AoSettings {
    pub enabled: bool,
    /// Radius of the AO sphere in voxels (of the volume being shaded) for volume AO.
    pub radius_voxels: f32,
    /// Radius in world units for surface AO.
    pub surface_radius: f32,
    /// Number of directions.
    pub directions: u32,
    /// March steps along each direction.
    pub steps: u32,
    /// 0 = no darkening, 1 = full.
    pub strength: f32,
}

impl Default for AoSettings {
    fn default() -> Self {
        Self { enabled: false, radius_voxels: 4.0, surface_radius: 0.25, directions: 16, steps: 8, strength: 1.0 }
    }
}

/// How empty-space skipping walks past empty macrocells (the image is the same either way; the
/// distance walk examines fewer cells).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SkipWalk {
    /// One empty macrocell per step.
    Cells,
    /// An empty cell stores its Chebyshev distance d to the nearest occupied cell; the ray
    /// leaves the whole empty cube of (2d - 1)^3 cells around it in one step.
    #[default]
    Distance,
}

/// Default largest opacity of one adaptive march step (see `RenderSettings::adaptive_step`).
pub const DEFAULT_ADAPTIVE_STEP: f32 = 0.05;

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct RenderSettings {
    pub width: u32,
    pub height: u32,
    /// Ray-march step as a fraction of the volume's smallest voxel spacing.
    pub step_size: f32,
    /// Shadow rays from triangle hits to each light.
    pub shadows: bool,
    /// Shadow rays also pass through the volumes, which absorb by their transfer function's
    /// extinction (exp(-optical depth) of the light reaching a surface). Needs `shadows`.
    pub volume_shadows: bool,
    /// Honour material opacity < 1 (otherwise every triangle is opaque).
    pub transparency: bool,
    /// Most translucent layers (triangles) composited per ray.
    pub max_layers: u32,
    pub ao: AoSettings,
    /// Premultiplied RGBA background shown where rays leave the scene.
    pub background: [f32; 4],
    /// Ambient light term for surfaces.
    pub ambient: f32,
    /// Empty-space skipping with the macrocell grid.
    pub empty_space_skipping: bool,
    /// How the skipping walk crosses empty macrocells.
    pub skip_walk: SkipWalk,
    /// Adaptive step (needs empty-space skipping): in a macrocell whose transfer function gives
    /// low extinction, a step spans up to 8 base steps as long as one step composites at most
    /// this opacity; dense cells keep `step_size`. 0 turns it off (every step is `step_size`).
    pub adaptive_step: f32,
    /// Stop a ray once its accumulated opacity passes this.
    pub early_termination: f32,
    /// Pre-integrated transfer functions (Engel, Kraus, Ertl 2001): each march step composites
    /// the emission-absorption integral between its front and back sample values (exact
    /// opacity for a field linear over the step; colour from a table built at `step_size`)
    /// instead of one midpoint sample. Needs the scene prepared with it on (the tables are
    /// allocated then). docs/rendering-model.md, "Pre-integrated transfer functions".
    pub preintegrate: bool,
    /// Which light-transport model renders (`"direct"`, the default, or `"path"`).
    pub integrator: crate::path_settings::Integrator,
    /// The path integrator's settings (read when `integrator` is `Path`).
    pub path: crate::path_settings::PathSettings,
}

impl Default for RenderSettings {
    fn default() -> Self {
        Self {
            width: 1024,
            height: 768,
            step_size: 0.5,
            shadows: true,
            volume_shadows: true,
            transparency: true,
            max_layers: 8,
            ao: AoSettings::default(),
            background: [0.1, 0.1, 0.12, 1.0],
            ambient: 0.15,
            empty_space_skipping: true,
            skip_walk: SkipWalk::Distance,
            adaptive_step: DEFAULT_ADAPTIVE_STEP,
            early_termination: 0.995,
            preintegrate: false,
            integrator: Default::default(),
            path: Default::default(),
        }
    }
}

impl RenderSettings {
    /// Rejects impossible settings with a message naming the setting.
    pub fn validate(&self) -> Result<(), SettingsError> {
        use SettingsError as E;
        if self.width == 0 || self.height == 0 {
            return Err(E::ResolutionZero(self.width, self.height));
        }
        if self.width > 16384 || self.height > 16384 {
            return Err(E::ResolutionTooLarge(self.width, self.height));
        }
        if !(self.step_size.is_finite() && self.step_size >= 0.01 && self.step_size <= 8.0) {
            return Err(E::StepSize(self.step_size));
        }
        if !(self.adaptive_step.is_finite() && (0.0..=0.5).contains(&self.adaptive_step)) {
            return Err(E::AdaptiveStep(self.adaptive_step));
        }
        if self.max_layers == 0 || self.max_layers > 256 {
            return Err(E::MaxLayers(self.max_layers));
        }
        if self.background.iter().any(|c| !c.is_finite() || *c < 0.0 || *c > 1.0) {
            return Err(E::Background(self.background));
        }
        if !(self.early_termination > 0.0 && self.early_termination <= 1.0) {
            return Err(E::EarlyTermination(self.early_termination));
        }
        if !(self.ambient.is_finite() && self.ambient >= 0.0) {
            return Err(E::Ambient(self.ambient));
        }
        let ao = &self.ao;
        if ao.enabled {
            if ao.directions == 0 || ao.directions > 1024 {
                return Err(E::AoDirections(ao.directions));
            }
            if ao.steps == 0 || ao.steps > 256 {
                return Err(E::AoSteps(ao.steps));
            }
            if !(ao.radius_voxels.is_finite() && ao.radius_voxels > 0.0 && ao.surface_radius.is_finite() && ao.surface_radius > 0.0) {
                return Err(E::AoRadius(ao.radius_voxels, ao.surface_radius));
            }
            if !(0.0..=1.0).contains(&ao.strength) {
                return Err(E::AoStrength(ao.strength));
            }
        }
        if self.integrator == crate::path_settings::Integrator::Path {
            self.path.validate()?;
        }
        Ok(())
    }
}
