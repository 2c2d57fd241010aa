//! How a volume instance is shown besides its transfer function: isosurfaces (contour surfaces)
//! and whether the direct volume rendering (DVR) of the transfer function is drawn at all.

use serde::{Deserialize, Serialize};

pub use crate::iso_style::{default_line_width, is_default_line_width, IsoStyle};
use crate::{ColorMap, Material};

/// Most isosurface levels one volume instance may have (the shader tracks them in a bit mask).
pub const MAX_ISO_LEVELS: usize = 8;

/// One contour surface: where the trilinearly interpolated field equals `level` (data units),
/// shaded like a triangle of the material `color`, `specular`, `shininess`, `opacity`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Isosurface {
    pub level: f32,
    #[serde(default = "default_color")]
    pub color: [f32; 3],
    #[serde(default = "one")]
    pub opacity: f32,
    #[serde(default = "default_specular")]
    pub specular: [f32; 3],
    #[serde(default = "default_shininess")]
    pub shininess: f32,
    /// Solid surface (the default) or mesh: lines where the surface crosses the voxel grid
    /// planes (`crate::iso_style`).
    #[serde(default, skip_serializing_if = "IsoStyle::is_solid")]
    pub style: IsoStyle,
    /// Mesh style: the lines' width on screen, in pixels.
    #[serde(default = "default_line_width", skip_serializing_if = "is_default_line_width")]
    pub line_width: f32,
    /// The path tracer's material (`Material`'s keys): GGX roughness in [0, 1] (`None`: from
    /// `shininess`), metalness in [0, 1], index of refraction in [1, 4] (1: no specular coat, a
    /// pure Lambert surface). `opacity` < 1 is a thin transmission.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub roughness: Option<f32>,
    #[serde(default, skip_serializing_if = "crate::mesh::is_zero")]
    pub metalness: f32,
    #[serde(default = "crate::mesh::default_ior", skip_serializing_if = "crate::mesh::is_default_ior")]
    pub ior: f32,
}

/// The default isosurface colour: a light grey-blue.
fn default_color() -> [f32; 3] {
    [0.7, 0.75, 0.85]
}
fn one() -> f32 {
    1.0
}
fn default_specular() -> [f32; 3] {
    [0.3, 0.3, 0.3]
}
fn default_shininess() -> f32 {
    32.0
}

impl Isosurface {
    /// An opaque isosurface of the default material at `level`.
    pub fn new(level: f32) -> Self {
        Self {
            level,
            color: default_color(),
            opacity: 1.0,
            specular: default_specular(),
            shininess: default_shininess(),
            style: IsoStyle::Solid,
            line_width: default_line_width(),
            roughness: None,
            metalness: 0.0,
            ior: crate::mesh::default_ior(),
        }
    }

    /// The surface material it is shaded with.
    pub fn material(&self) -> Material {
        Material {
            diffuse: self.color,
            specular: self.specular,
            shininess: self.shininess,
            opacity: self.opacity,
            roughness: self.roughness,
            metalness: self.metalness,
            ior: self.ior,
            ..Default::default()
        }
    }
}

/// Per-instance display options beyond the transfer function.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct VolumeDisplay {
    /// Draw the transfer function's emission-absorption volume (true by default); false shows
    /// only the isosurfaces.
    pub dvr: bool,
    /// Contour surfaces, at most [`MAX_ISO_LEVELS`].
    pub isosurfaces: Vec<Isosurface>,
    /// Lit DVR: gradient-based Blinn-Phong of the volume samples from the scene's lights,
    /// weighted by the gradient magnitude so that homogeneous regions stay unlit (off by default).
    pub lit: bool,
    /// Volume self-shadowing: the DVR samples are lit by what reaches them from each light
    /// through the volumes (this one included) and the surfaces in between (off by default).
    pub shadows: bool,
    /// Clipping planes (world space), at most [`MAX_CLIP_PLANES`]: only what lies on the side
    /// each normal points to is drawn (DVR and isosurfaces; shadow rays see the clipped volume).
    pub clip_planes: Vec<ClipPlane>,
    /// Axis-aligned clipping box in the volume's grid (voxel index) coordinates.
    pub clip_box: Option<ClipBox>,
    /// Colour by a second volume: replaces the RGB of the DVR samples and the colour of the
    /// isosurfaces (off by default).
    pub color_by: Option<ColorByVolume>,
    /// The path tracer's single-scattering albedo of this medium, in [0, 1] (times the transfer
    /// function's colour); `None`: `settings.path.albedo`.
    #[serde(default)]
    pub albedo: Option<f32>,
    /// The path tracer's Henyey-Greenstein asymmetry g of this medium, |g| < 1; `None`:
    /// `settings.path.g`.
    #[serde(default)]
    pub anisotropy: Option<f32>,
}

/// Colouring a volume instance by another volume sampled at the same world point through a
/// colour map (ChimeraX's "color by volume data value", e.g. a map by its local resolution).
///
/// The colouring volume is placed by its own grid placement (origin, axes) composed with the
/// coloured instance's transform, so two maps that share a frame line up. Its value (trilinear)
/// maps linearly from `range` to the colour map's [0, 1], clamped. Where the point lies outside
/// the colouring volume's box, the instance's own colour is kept (the transfer function's RGB,
/// the isosurface's material colour). Extinction and opacity still come from the instance's own
/// transfer function and isosurfaces; lit DVR and isosurface shading shade the new colour.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ColorByVolume {
    /// The colouring volume: an index into `Scene::volumes` (in a scene file, the 0-based
    /// position of its `[[volumes]]` entry). It is uploaded even with no visible instance.
    pub volume: usize,
    /// The colour map (default rainbow).
    #[serde(default)]
    pub map: ColorMap,
    /// `[low, high]` in the colouring volume's data units, mapped to the colour map's two ends;
    /// `None`: the colouring volume's finite minimum and maximum.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub range: Option<[f32; 2]>,
}

impl ColorByVolume {
    /// Colouring by volume `volume` with the rainbow map over its whole value range.
    pub fn new(volume: usize) -> Self {
        Self { volume, map: ColorMap::Rainbow, range: None }
    }

    /// The range used for a colouring volume with these statistics: `range`, or min..max
    /// (widened to a non-empty interval for a constant volume).
    pub fn effective_range(&self, stats: &crate::VolumeStats) -> [f32; 2] {
        match self.range {
            Some(r) => r,
            None => {
                let (lo, hi) = (stats.min, stats.max);
                if hi > lo {
                    [lo, hi]
                } else {
                    [lo - 0.5, lo + 0.5]
                }
            }
        }
    }

    /// The colour at data value `v` (the CPU twin of the shader's lookup).
    pub fn color_at(&self, v: f32, stats: &crate::VolumeStats) -> [f32; 3] {
        let [lo, hi] = self.effective_range(stats);
        self.map.eval((v - lo) / (hi - lo))
    }

    pub fn validate(&self) -> Result<(), String> {
        if let Some([lo, hi]) = self.range {
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                return Err(format!("color_by range [{lo}, {hi}] needs finite low < high"));
            }
        }
        Ok(())
    }
}

/// Most clipping planes per volume instance.
pub const MAX_CLIP_PLANES: usize = 8;

/// A clipping plane through `point` keeping the half-space `normal` points into.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClipPlane {
    pub point: [f32; 3],
    pub normal: [f32; 3],
}

impl ClipPlane {
    /// Checks that the point is finite and the normal finite and non-zero.
    pub fn validate(&self) -> Result<(), String> {
        let n = glam::Vec3::from(self.normal);
        if !(self.point.iter().all(|x| x.is_finite()) && n.is_finite() && n.length() > 1e-12) {
            return Err(format!("clipping plane (point {:?}, normal {:?}) needs a finite point and a finite, non-zero normal", self.point, self.normal));
        }
        Ok(())
    }

    /// The kept half-space as `(n, d)` with unit `n`: `n . x + d >= 0`.
    pub fn half_space(&self) -> [f32; 4] {
        let n = glam::Vec3::from(self.normal).normalize();
        [n.x, n.y, n.z, -n.dot(glam::Vec3::from(self.point))]
    }
}

/// Most scene-wide clipping planes ([`crate::Scene::clip_planes`]).
pub const MAX_SCENE_CLIP_PLANES: usize = 8;

/// A scene-wide clipping plane through `point` keeping the half-space `normal` points into. It
/// clips every volume instance (DVR and isosurfaces, combined with the instance's own planes and
/// box) and, with `surfaces`, also the triangle meshes and molecules: their hits in the removed
/// half-space are ignored by every ray (camera, shadow and AO rays alike), so the cut opens the
/// surface and shows its inside, and clipped-away geometry casts no shadow.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneClipPlane {
    pub point: [f32; 3],
    pub normal: [f32; 3],
    /// Also clip meshes and molecules (default false: volumes only).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub surfaces: bool,
}

impl SceneClipPlane {
    /// The plane without the surface flag.
    pub fn plane(&self) -> ClipPlane {
        ClipPlane { point: self.point, normal: self.normal }
    }

    /// Parses `px,py,pz,nx,ny,nz[,surfaces]` (the command line's and the viewer script's form)
    /// and checks the plane.
    pub fn parse(text: &str) -> Result<Self, String> {
        let mut parts: Vec<&str> = text.split(',').map(str::trim).collect();
        let surfaces = parts.last() == Some(&"surfaces");
        if surfaces {
            parts.pop();
        }
        let c = parts.iter().map(|x| x.parse::<f32>()).collect::<Result<Vec<f32>, _>>().map_err(|_| format!("{text:?}: expected comma-separated numbers"))?;
        if c.len() != 6 {
            return Err(format!("{text:?}: expected six numbers px,py,pz,nx,ny,nz, optionally followed by `,surfaces`"));
        }
        let p = Self { point: [c[0], c[1], c[2]], normal: [c[3], c[4], c[5]], surfaces };
        p.plane().validate().map_err(|e| format!("{text:?}: {e}"))?;
        Ok(p)
    }

    /// Checks every plane of a scene: at most [`MAX_SCENE_CLIP_PLANES`], each finite with a non-zero normal.
    pub fn validate_all(planes: &[SceneClipPlane]) -> Result<(), String> {
        if planes.len() > MAX_SCENE_CLIP_PLANES {
            return Err(format!("{} scene clipping planes but at most {MAX_SCENE_CLIP_PLANES}", planes.len()));
        }
        for (i, p) in planes.iter().enumerate() {
            p.plane().validate().map_err(|e| format!("scene {e} (plane {i})"))?;
        }
        Ok(())
    }
}

/// A box `[min, max]` in voxel index coordinates (voxel centres at integers; the whole grid is
/// `[-0.5, n - 0.5]`): only the part of the volume inside it is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClipBox {
    pub min: [f32; 3],
    pub max: [f32; 3],
}

impl Default for VolumeDisplay {
    fn default() -> Self {
        Self {
            dvr: true,
            isosurfaces: Vec::new(),
            lit: false,
            shadows: false,
            clip_planes: Vec::new(),
            clip_box: None,
            color_by: None,
            albedo: None,
            anisotropy: None,
        }
    }
}

impl VolumeDisplay {
    /// Only isosurfaces at these levels (no DVR).
    pub fn isosurfaces(levels: &[f32]) -> Self {
        Self { dvr: false, isosurfaces: levels.iter().map(|&l| Isosurface::new(l)).collect(), ..Default::default() }
    }

    pub fn validate(&self) -> Result<(), String> {
        if self.isosurfaces.len() > MAX_ISO_LEVELS {
            return Err(format!("{} isosurfaces but at most {MAX_ISO_LEVELS} per volume instance", self.isosurfaces.len()));
        }
        if self.clip_planes.len() > MAX_CLIP_PLANES {
            return Err(format!("{} clipping planes but at most {MAX_CLIP_PLANES} per volume instance", self.clip_planes.len()));
        }
        for p in &self.clip_planes {
            p.validate()?;
        }
        if let Some(b) = &self.clip_box {
            if !(b.min.iter().chain(&b.max).all(|x| x.is_finite()) && (0..3).all(|a| b.min[a] <= b.max[a])) {
                return Err(format!("clipping box {b:?} needs finite min <= max"));
            }
        }
        if let Some(c) = &self.color_by {
            c.validate()?;
        }
        if let Some(a) = self.albedo {
            if !(a.is_finite() && (0.0..=1.0).contains(&a)) {
                return Err(format!("albedo = {a}: the single-scattering albedo must be in [0, 1]"));
            }
        }
        if let Some(g) = self.anisotropy {
            if !(g.is_finite() && g.abs() < 1.0) {
                return Err(format!("anisotropy = {g}: the Henyey-Greenstein asymmetry must satisfy |g| < 1"));
            }
        }
        for s in &self.isosurfaces {
            if !s.level.is_finite() {
                return Err(format!("isosurface level {} is not finite", s.level));
            }
            s.material().validate().map_err(|e| format!("isosurface at {}: {e}", s.level))?;
            if !(s.line_width.is_finite() && s.line_width > 0.0 && s.line_width <= crate::iso_style::MAX_LINE_WIDTH) {
                return Err(format!("isosurface at {}: line_width {} must be in (0, {}] pixels", s.level, s.line_width, crate::iso_style::MAX_LINE_WIDTH));
            }
        }
        Ok(())
    }
}
