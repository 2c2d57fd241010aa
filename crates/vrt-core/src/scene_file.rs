//! TOML scene files.
//!
//! ```toml
//! # Everything is optional; paths are relative to the scene file.
//! [camera]                      # absent: fitted to the scene
//! eye = [0.3, 0.8, 4.6]
//! target = [-0.2, 0.0, 0.0]
//! up = [0.0, 1.0, 0.0]
//! projection = { type = "perspective", fov_y_deg = 40.0 }   # or { type = "orthographic", height = 3.0 }
//!
//! [settings]                    # RenderSettings; missing fields take their defaults
//! width = 800
//! height = 600
//!
//! [[lights]]                    # absent: one white directional light; `lights = []`: none
//! type = "directional"          # or "point" with `position`
//! direction = [-0.4, -0.8, -0.5]
//! color = [1.0, 1.0, 1.0]
//! intensity = 1.0
//!
//! [[volumes]]
//! file = "../data/EMD-3197.map" # or builtin = "bucky" (with size = 64)
//! # raw = { dims = [32, 32, 32], type = "u8", big_endian = false, header_bytes = 0, spacing = [1, 1, 1] }
//! # cube_units = "angstrom"     # or "bohr": force the length unit of a cube file
//! # name = "density"            # default: the file stem, or bucky{size}
//! transform = { translate = [0, 0, 0], rotate_deg = [0, 90, 0], scale = 0.01 }
//! # transform = { matrix = [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]] }  # rows; translation in the last column
//! transfer = { preset = "density" }    # "grey" | "density" | "diverging", keyed to the volume's statistics
//! # transfer = { points = [{ value = 0, rgba = [0,0,0,0] }, { value = 1, rgba = [1,1,1,0.5] }], opacity_scale = 1.0 }
//! # visible = false
//! # isosurfaces = [{ level = 0.8, color = [0.7, 0.75, 0.85], opacity = 1.0, specular = [0.3, 0.3, 0.3], shininess = 32 }]
//! # dvr = false                # draw only the isosurfaces (default true)
//! # lit = true                 # lit DVR: gradient Blinn-Phong from the lights (default false)
//! # shadows = true             # self-shadowing: samples shadowed towards each light (default false)
//! # clip_planes = [{ point = [0, 0, 0], normal = [0, 0, -1] }]   # keep the side the normal points to
//! # clip_box = { min = [0, 0, 0], max = [31, 31, 15] }          # in voxel index coordinates
//! # color_by = { volume = 1, map = "rainbow", range = [7.0, 14.0] } # colour by [[volumes]] entry 1
//! # origin = [0, 0, 0]          # replaces the header's placement: world position of voxel (0,0,0)
//! # voxel_size = 3.54           # or [x, y, z]: voxel edge lengths (axis directions kept)
//! # precision = "f32"           # GPU precision of u16/i16/f32 data: "auto" (f16), "u8" or "f32"
//! # filters = ["gaussian:1.5", "invert"]  # applied in order after reading (`crate::filters`)
//!
//! [[clip_planes]]              # scene-wide, at most 8: every volume instance is clipped
//! point = [0.0, 0.0, 0.0]
//! normal = [0.0, 0.0, -1.0]     # keep the side the normal points to
//! surfaces = true               # also clip meshes and molecules (default false)
//!
//! [[meshes]]
//! builtin = "spot"              # or file = "cow.obj"
//! transform = { translate = [0.2, -0.1, 0.1], rotate_deg = [0, -34.4, 0], scale = 1.1 }
//! material = { diffuse = [0.8, 0.3, 0.2], specular = [0.3, 0.3, 0.3], shininess = 32, opacity = 1 }
//! ```
//!
//! Several instances of one volume or mesh: `instances = [{ transform = {...}, transfer = {...},
//! visible = true }, ...]` in the entry instead of the inline `transform`/`visible` (an inline
//! `transfer` or `material` is then the default of the instances). Rotations are in degrees
//! about the fixed x, then y, then z axes (`R = Rz * Ry * Rx`); transforms are `T * R * S`.
//! Without a `transfer` a builtin bucky ball gets its own default, every other volume the grey
//! preset.
//!
//! [`save_scene`] writes each volume's and mesh's `source` path (relative to the scene file
//! where possible), the raw layout of `.raw` volumes, builtins for sourceless volumes named
//! `bucky{n}` and meshes named `spot`, explicit transfer points, and always the camera,
//! settings and lights. Instances are written grouped under their volume or mesh.

use std::path::{Component, Path, PathBuf};

use glam::{EulerRot, Mat3, Mat4, Vec3};
use serde::{Deserialize, Serialize};

use crate::io::{self, LoadOptions, RawSpec, Units};
use crate::{Camera, ControlPoint, Light, Material, MeshInstance, Preset, RenderSettings, Scene, SceneError, TransferFunction, VolumeInstance};

/// Current scene file version (written by [`save_scene`]; files without one are accepted).
pub const SCENE_FILE_VERSION: u32 = 1;

/// Largest builtin bucky ball size.
pub const MAX_BUCKY_SIZE: u32 = 256;

/// The whole file.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub version: Option<u32>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub camera: Option<Camera>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub settings: Option<RenderSettings>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lights: Option<Vec<Light>>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub volumes: Vec<VolumeEntry>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub meshes: Vec<MeshEntry>,
    /// Atomic models (see [`crate::molecule::scene_entry`]).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub molecules: Vec<crate::molecule::scene_entry::MoleculeEntry>,
    /// Scene-wide clipping planes (`[[clip_planes]]` with `point`, `normal`, `surfaces`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub clip_planes: Vec<crate::SceneClipPlane>,
}

/// A volume and its instance(s).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VolumeEntry {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub file: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub builtin: Option<String>,
    /// Grid size of a builtin volume (default 64).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub size: Option<u32>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub raw: Option<RawSpec>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cube_units: Option<Units>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub visible: Option<bool>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub transform: Option<TransformSpec>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub transfer: Option<TransferSpec>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub instances: Option<Vec<VolumeInstanceEntry>>,
    /// Contour surfaces (`crate::display::Isosurface`: level, color, opacity, specular, shininess).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub isosurfaces: Option<Vec<crate::Isosurface>>,
    /// false: draw only the isosurfaces, not the transfer function's volume.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dvr: Option<bool>,
    /// true: lit DVR (gradient Blinn-Phong from the scene's lights).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lit: Option<bool>,
    /// true: volume self-shadowing (the samples are shadowed by the volumes and surfaces
    /// between them and each light).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shadows: Option<bool>,
    /// Clipping planes `[{ point = [x, y, z], normal = [x, y, z] }]` (world; the normal's side is kept).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub clip_planes: Option<Vec<crate::ClipPlane>>,
    /// Clipping box `{ min = [i, j, k], max = [i, j, k] }` in voxel index coordinates.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub clip_box: Option<crate::ClipBox>,
    /// Colour by another volume: `{ volume = <index of its [[volumes]] entry>, map = "rainbow",
    /// range = [low, high] }` (`crate::ColorByVolume`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub color_by: Option<crate::ColorByVolume>,
    /// World position of voxel (0, 0, 0)'s centre, replacing the file header's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub origin: Option<[f32; 3]>,
    /// Voxel edge lengths (one number or `[x, y, z]`), replacing the file header's; the grid
    /// axis directions are kept.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub voxel_size: Option<Scale>,
    /// GPU precision of u16, i16 and f32 data: "auto" (f16 of the range-normalised value), "u8"
    /// or "f32" ([`crate::precision::Precision`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub precision: Option<String>,
    /// Filters applied after reading, in order (`crate::filters::scene_key`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub filters: Option<Vec<String>>,
}

/// One placed copy of a volume.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VolumeInstanceEntry {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub visible: Option<bool>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub transform: Option<TransformSpec>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub transfer: Option<TransferSpec>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub isosurfaces: Option<Vec<crate::Isosurface>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dvr: Option<bool>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lit: Option<bool>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shadows: Option<bool>,
    /// Clipping planes `[{ point = [x, y, z], normal = [x, y, z] }]` (world; the normal's side is kept).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub clip_planes: Option<Vec<crate::ClipPlane>>,
    /// Clipping box `{ min = [i, j, k], max = [i, j, k] }` in voxel index coordinates.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub clip_box: Option<crate::ClipBox>,
    /// Colour by another volume (see [`VolumeEntry::color_by`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub color_by: Option<crate::ColorByVolume>,
}

/// A mesh and its instance(s).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeshEntry {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub file: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub builtin: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub visible: Option<bool>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub transform: Option<TransformSpec>,
    /// Replaces every material of the mesh.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub material: Option<Material>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub instances: Option<Vec<MeshInstanceEntry>>,
}

/// One placed copy of a mesh.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeshInstanceEntry {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub visible: Option<bool>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub transform: Option<TransformSpec>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub material: Option<Material>,
}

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

fn close(a: &Mat4, b: &Mat4) -> bool {
    let scale = a.to_cols_array().iter().chain(b.to_cols_array().iter()).fold(1f32, |m, x| m.max(x.abs()));
    a.to_cols_array().iter().zip(b.to_cols_array().iter()).all(|(x, y)| (x - y).abs() <= 1e-5 * scale)
}

impl TransferSpec {
    /// The transfer function for a volume with these statistics.
    pub fn to_transfer(&self, stats: &crate::VolumeStats) -> Result<TransferFunction, String> {
        let mut tf = match (&self.preset, &self.points) {
            (Some(_), Some(_)) => return Err("give either `preset` or `points`, not both".into()),
            (Some(p), None) => TransferFunction::preset(*p, stats),
            (None, Some(pts)) => TransferFunction::new(pts.clone()),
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

/// Largest scene file read (a scene file names its data; it does not hold it).
pub const MAX_SCENE_FILE_BYTES: u64 = 16 << 20;

/// Loads a scene file.
pub fn load_scene(path: &Path) -> Result<Scene, SceneError> {
    let fail = |msg: String| SceneError::SceneFile { path: path.to_path_buf(), msg };
    let bytes = crate::io::compress::read_text_file(path, MAX_SCENE_FILE_BYTES, "scene file").map_err(|k| fail(format!("cannot read: {k}")))?;
    let text = String::from_utf8(bytes).map_err(|e| fail(format!("cannot read: not UTF-8 text (byte {})", e.utf8_error().valid_up_to())))?;
    let base = path.parent().unwrap_or(Path::new("."));
    load_scene_str(&text, base, path)
}

/// Builds a scene from scene-file text; relative paths are resolved against `base_dir`, and
/// errors name `name_for_errors`.
pub fn load_scene_str(text: &str, base_dir: &Path, name_for_errors: &Path) -> Result<Scene, SceneError> {
    let fail = |msg: String| SceneError::SceneFile { path: name_for_errors.to_path_buf(), msg };
    let file: SceneFile = toml::from_str(text).map_err(|e| fail(format!("{}", e).trim_end().to_string()))?;
    // RenderSettings takes defaults for missing fields and would silently ignore a misspelt
    // one; report unknown keys instead.
    if let Ok(table) = toml::from_str::<toml::Table>(text) {
        if let (Some(given), Ok(known)) = (table.get("settings"), toml::Value::try_from(RenderSettings::default())) {
            check_keys(given, &known, "settings").map_err(fail)?;
        }
    }
    if let Some(v) = file.version {
        if v > SCENE_FILE_VERSION {
            return Err(fail(format!("scene file version {v} is newer than this program's ({SCENE_FILE_VERSION})")));
        }
    }
    // Checked before any file is read.
    crate::SceneClipPlane::validate_all(&file.clip_planes).map_err(|m| fail(format!("clip_planes: {m}")))?;
    let mut scene = Scene::default();
    for (i, e) in file.volumes.iter().enumerate() {
        let what = || match (&e.file, &e.builtin) {
            (Some(f), _) => format!("volume {i} ({f})"),
            (_, Some(b)) => format!("volume {i} (builtin {b})"),
            _ => format!("volume {i}"),
        };
        let ctx = |m: String| fail(format!("{}: {m}", what()));
        let (mut vol, default_tf) = match (&e.file, &e.builtin) {
            (Some(_), Some(_)) => return Err(ctx("give either `file` or `builtin`, not both".into())),
            (None, None) => return Err(ctx("needs `file = \"...\"` or `builtin = \"bucky\"`".into())),
            (None, Some(b)) => {
                if e.raw.is_some() || e.cube_units.is_some() {
                    return Err(ctx("`raw` and `cube_units` apply to files, not builtins".into()));
                }
                match b.as_str() {
                    "bucky" => {
                        let n = e.size.unwrap_or(64);
                        if !(2..=MAX_BUCKY_SIZE).contains(&n) {
                            return Err(ctx(format!("size {n} must be in 2..={MAX_BUCKY_SIZE}")));
                        }
                        (crate::bucky::bucky_ball(n), Some(crate::default_scene::bucky_transfer()))
                    }
                    other => return Err(ctx(format!("unknown builtin volume {other:?} (known: \"bucky\")"))),
                }
            }
            (Some(f), None) => {
                if e.size.is_some() {
                    return Err(ctx("`size` applies to builtin volumes only".into()));
                }
                let p = resolve(base_dir, f);
                let opts = LoadOptions { raw: e.raw, cube_units: e.cube_units, ..Default::default() };
                let v = io::load_volume_with(&p, &opts).map_err(|err| fail(format!("volume {i}: {err}")))?;
                (v, None)
            }
        };
        if let Some(n) = &e.name {
            vol.name = n.clone();
        }
        if e.origin.is_some() || e.voxel_size.is_some() {
            let size = e.voxel_size.map(|s| match s {
                Scale::Uniform(x) => Vec3::splat(x),
                Scale::PerAxis(a) => Vec3::from_array(a),
            });
            vol.override_placement(e.origin.map(Vec3::from_array), size).map_err(ctx)?;
        }
        if let Some(p) = &e.precision {
            vol.precision = crate::precision::Precision::parse(p).map_err(ctx)?;
        }
        if let Some(f) = &e.filters {
            vol = crate::filters::scene_key::apply_entry(vol, f).map_err(ctx)?;
        }
        let make_tf = |spec: Option<&TransferSpec>| -> Result<TransferFunction, SceneError> {
            match (spec, &default_tf) {
                (Some(s), _) => s.to_transfer(&vol.stats).map_err(|m| ctx(format!("transfer: {m}"))),
                (None, Some(tf)) => Ok(tf.clone()),
                (None, None) => Ok(TransferFunction::preset(Preset::Grey, &vol.stats)),
            }
        };
        let make_display = |iso: Option<&Vec<crate::Isosurface>>,
                            dvr: Option<bool>,
                            lit: Option<bool>,
                            planes: Option<&Vec<crate::ClipPlane>>,
                            clip_box: Option<crate::ClipBox>,
                            color_by: Option<crate::ColorByVolume>| crate::VolumeDisplay {
            dvr: dvr.unwrap_or(true),
            isosurfaces: iso.cloned().unwrap_or_default(),
            lit: lit.unwrap_or(false),
            shadows: false,
            clip_planes: planes.cloned().unwrap_or_default(),
            clip_box,
            color_by,
        };
        let mut instances = Vec::new();
        match &e.instances {
            Some(list) => {
                if e.transform.is_some() || e.visible.is_some() {
                    return Err(ctx("with `instances`, put `transform` and `visible` in each instance".into()));
                }
                for (k, inst) in list.iter().enumerate() {
                    let transform = spec_matrix(inst.transform.as_ref()).map_err(|m| ctx(format!("instance {k}: {m}")))?;
                    let transfer = make_tf(inst.transfer.as_ref().or(e.transfer.as_ref()))?;
                    let mut display = make_display(
                        inst.isosurfaces.as_ref().or(e.isosurfaces.as_ref()),
                        inst.dvr.or(e.dvr),
                        inst.lit.or(e.lit),
                        inst.clip_planes.as_ref().or(e.clip_planes.as_ref()),
                        inst.clip_box.or(e.clip_box),
                        inst.color_by.or(e.color_by),
                    );
                    display.shadows = inst.shadows.or(e.shadows).unwrap_or(false);
                    instances.push((transform, transfer, inst.visible.unwrap_or(true), display));
                }
            }
            None => {
                let transform = spec_matrix(e.transform.as_ref()).map_err(ctx)?;
                instances.push((
                    transform,
                    make_tf(e.transfer.as_ref())?,
                    e.visible.unwrap_or(true),
                    crate::VolumeDisplay {
                        shadows: e.shadows.unwrap_or(false),
                        ..make_display(e.isosurfaces.as_ref(), e.dvr, e.lit, e.clip_planes.as_ref(), e.clip_box, e.color_by)
                    },
                ));
            }
        }
        scene.volumes.push(vol);
        let vi = scene.volumes.len() - 1;
        for (k, (transform, transfer, visible, display)) in instances.into_iter().enumerate() {
            display.validate().map_err(|m| fail(format!("volume {i} instance {k}: {m}")))?;
            scene.volume_instances.push(VolumeInstance { volume: vi, transform, transfer, visible, display });
        }
    }
    // Colour-by references (the colouring volume may come later in the file).
    let mut first_instance = 0;
    for (i, e) in file.volumes.iter().enumerate() {
        let n = e.instances.as_ref().map_or(1, Vec::len);
        for vi in &scene.volume_instances[first_instance..first_instance + n] {
            if let Some(c) = &vi.display.color_by {
                if c.volume >= scene.volumes.len() {
                    let name = e.file.as_deref().or(e.builtin.as_deref()).unwrap_or("?");
                    return Err(fail(format!(
                        "volume {i} ({name}): color_by.volume = {} but the file has {} [[volumes]] entries (0-based)",
                        c.volume,
                        scene.volumes.len()
                    )));
                }
            }
        }
        first_instance += n;
    }
    for (i, e) in file.meshes.iter().enumerate() {
        let what = match (&e.file, &e.builtin) {
            (Some(f), _) => format!("mesh {i} ({f})"),
            (_, Some(b)) => format!("mesh {i} (builtin {b})"),
            _ => format!("mesh {i}"),
        };
        let ctx = |m: String| fail(format!("{what}: {m}"));
        let mut mesh = match (&e.file, &e.builtin) {
            (Some(_), Some(_)) => return Err(ctx("give either `file` or `builtin`, not both".into())),
            (None, None) => return Err(ctx("needs `file = \"...\"` or `builtin = \"spot\"`".into())),
            (None, Some(b)) => match b.as_str() {
                "spot" => crate::default_scene::spot_cow(),
                other => return Err(ctx(format!("unknown builtin mesh {other:?} (known: \"spot\")"))),
            },
            (Some(f), None) => io::load_mesh(&resolve(base_dir, f)).map_err(|err| fail(format!("mesh {i}: {err}")))?,
        };
        if let Some(n) = &e.name {
            mesh.name = n.clone();
        }
        let check_mat = |m: Option<Material>| -> Result<Option<Material>, SceneError> {
            if let Some(mat) = &m {
                mat.validate().map_err(|msg| ctx(format!("material: {msg}")))?;
            }
            Ok(m)
        };
        let mut instances = Vec::new();
        match &e.instances {
            Some(list) => {
                if e.transform.is_some() || e.visible.is_some() {
                    return Err(ctx("with `instances`, put `transform` and `visible` in each instance".into()));
                }
                for (k, inst) in list.iter().enumerate() {
                    let transform = spec_matrix(inst.transform.as_ref()).map_err(|m| ctx(format!("instance {k}: {m}")))?;
                    instances.push((transform, check_mat(inst.material.or(e.material))?, inst.visible.unwrap_or(true)));
                }
            }
            None => instances.push((spec_matrix(e.transform.as_ref()).map_err(ctx)?, check_mat(e.material)?, e.visible.unwrap_or(true))),
        }
        scene.meshes.push(mesh);
        let mi = scene.meshes.len() - 1;
        for (transform, material_override, visible) in instances {
            scene.mesh_instances.push(MeshInstance { mesh: mi, transform, material_override, visible });
        }
    }
    for (i, e) in file.molecules.iter().enumerate() {
        let loaded = e.load(base_dir, spec_matrix).map_err(|m| fail(format!("molecule {i} ({}): {m}", e.file)))?;
        scene.molecules.push(loaded.molecule);
        let m = scene.molecules.len() - 1;
        for (transform, representations, assembly, visible) in loaded.instances {
            scene.molecule_instances.push(crate::MoleculeInstance { molecule: m, transform, representations, assembly, visible });
        }
    }
    scene.lights = match file.lights {
        Some(l) => l,
        None => vec![Light::default_key()],
    };
    scene.settings = file.settings.unwrap_or_default();
    scene.clip_planes = file.clip_planes;
    match file.camera {
        Some(c) => scene.camera = c,
        None => scene.fit_camera(),
    }
    scene.validate().map_err(|e| fail(e.to_string()))?;
    Ok(scene)
}

/// Every key of `given` (recursively through tables) must exist in `known`.
/// The scene-file keys of a display (absent where default).
fn display_entry(d: &crate::VolumeDisplay) -> (Option<Vec<crate::Isosurface>>, Option<bool>, Option<bool>) {
    ((!d.isosurfaces.is_empty()).then(|| d.isosurfaces.clone()), (!d.dvr).then_some(false), d.lit.then_some(true))
}

/// The scene-file placement keys of a volume (absent unless overridden).
fn placement_entry(v: &crate::Volume) -> (Option<[f32; 3]>, Option<Scale>) {
    let p = v.placement_override;
    let size = p.voxel_size.map(|s| if s.x == s.y && s.y == s.z { Scale::Uniform(s.x) } else { Scale::PerAxis(s.to_array()) });
    (p.origin.map(|o| o.to_array()), size)
}

/// The scene-file clipping keys of a display (absent where default).
fn clip_entry(d: &crate::VolumeDisplay) -> (Option<Vec<crate::ClipPlane>>, Option<crate::ClipBox>) {
    ((!d.clip_planes.is_empty()).then(|| d.clip_planes.clone()), d.clip_box)
}

fn check_keys(given: &toml::Value, known: &toml::Value, path: &str) -> Result<(), String> {
    if let (Some(g), Some(k)) = (given.as_table(), known.as_table()) {
        for (key, v) in g {
            match k.get(key) {
                Some(kv) => check_keys(v, kv, &format!("{path}.{key}"))?,
                None => {
                    let names: Vec<&str> = k.keys().map(String::as_str).collect();
                    return Err(format!("unknown setting `{path}.{key}` (known: {})", names.join(", ")));
                }
            }
        }
    }
    Ok(())
}

fn spec_matrix(spec: Option<&TransformSpec>) -> Result<Mat4, String> {
    match spec {
        Some(s) => s.to_mat4().map_err(|m| format!("transform: {m}")),
        None => Ok(Mat4::IDENTITY),
    }
}

fn resolve(base: &Path, file: &str) -> PathBuf {
    let p = Path::new(file);
    if p.is_absolute() {
        p.to_path_buf()
    } else {
        base.join(p)
    }
}

/// Absolute, lexically normalised path (symlinks resolved when the path exists).
fn absolute(p: &Path) -> PathBuf {
    if let Ok(c) = std::fs::canonicalize(p) {
        return c;
    }
    let p = if p.is_absolute() { p.to_path_buf() } else { std::env::current_dir().unwrap_or_default().join(p) };
    let mut out = PathBuf::new();
    for c in p.components() {
        match c {
            Component::ParentDir => {
                out.pop();
            }
            Component::CurDir => {}
            c => out.push(c.as_os_str()),
        }
    }
    out
}

/// `target` relative to directory `base` when they share a root, else `target` made absolute.
pub fn relative_path(target: &Path, base: &Path) -> PathBuf {
    let t = absolute(target);
    let b = absolute(base);
    let tc: Vec<Component> = t.components().collect();
    let bc: Vec<Component> = b.components().collect();
    let common = tc.iter().zip(bc.iter()).take_while(|(x, y)| x == y).count();
    // Must share at least the root (and the drive prefix on Windows).
    let root_len = tc.iter().take_while(|c| matches!(c, Component::Prefix(_) | Component::RootDir)).count();
    if common < root_len.max(1) {
        return t;
    }
    let mut out = PathBuf::new();
    for _ in common..bc.len() {
        out.push("..");
    }
    for c in &tc[common..] {
        out.push(c.as_os_str());
    }
    if out.as_os_str().is_empty() {
        out.push(".");
    }
    out
}

fn path_string(p: &Path) -> String {
    // Forward slashes keep scene files portable.
    p.components().map(|c| c.as_os_str().to_string_lossy().into_owned()).collect::<Vec<_>>().join("/").replace("//", "/")
}

/// The scene as a [`SceneFile`] whose paths are relative to `scene_dir`.
pub fn to_scene_file(scene: &Scene, scene_dir: &Path, name_for_errors: &Path) -> Result<SceneFile, SceneError> {
    let fail = |msg: String| SceneError::SceneFile { path: name_for_errors.to_path_buf(), msg };
    for (k, vi) in scene.volume_instances.iter().enumerate() {
        if vi.volume >= scene.volumes.len() {
            return Err(fail(format!("volume instance {k} names volume {} of {}", vi.volume, scene.volumes.len())));
        }
    }
    for (k, mi) in scene.mesh_instances.iter().enumerate() {
        if mi.mesh >= scene.meshes.len() {
            return Err(fail(format!("mesh instance {k} names mesh {} of {}", mi.mesh, scene.meshes.len())));
        }
    }
    let mut out = SceneFile {
        version: Some(SCENE_FILE_VERSION),
        camera: Some(scene.camera),
        settings: Some(scene.settings),
        lights: Some(scene.lights.clone()),
        clip_planes: scene.clip_planes.clone(),
        ..Default::default()
    };
    for (i, v) in scene.volumes.iter().enumerate() {
        let mut e = VolumeEntry::default();
        match &v.source {
            Some(src) => {
                e.file = Some(path_string(&relative_path(src, scene_dir)));
                let (raw, units) = io::reload_hints(v);
                e.raw = raw;
                e.cube_units = units;
                if v.name != io::volume_name(src) {
                    e.name = Some(v.name.clone());
                }
            }
            // Only a volume vrt made is saved as a builtin (an in-memory array named "bucky32"
            // is not the C60 density).
            None => match v.name.strip_prefix("bucky").and_then(|n| n.parse::<u32>().ok()).filter(|_| v.file_format == crate::VolumeFileFormat::Synthetic) {
                Some(n) if (2..=MAX_BUCKY_SIZE).contains(&n) => {
                    e.builtin = Some("bucky".into());
                    e.size = Some(n);
                }
                _ => {
                    return Err(fail(format!(
                        "volume {i} ({}) has no source file and is not a builtin (bucky<n>); save the volume to a file and set its source first",
                        v.name
                    )))
                }
            },
        }
        (e.origin, e.voxel_size) = placement_entry(v);
        e.precision = (v.precision != crate::precision::Precision::Auto).then(|| v.precision.name().to_string());
        e.filters = crate::filters::scene_key::entry(v);
        let insts: Vec<&VolumeInstance> = scene.volume_instances.iter().filter(|vi| vi.volume == i).collect();
        if insts.len() == 1 {
            e.transform = TransformSpec::from_mat4(&insts[0].transform);
            e.transfer = Some(TransferSpec::from_transfer(&insts[0].transfer));
            e.visible = (!insts[0].visible).then_some(false);
            (e.isosurfaces, e.dvr, e.lit) = display_entry(&insts[0].display);
            (e.clip_planes, e.clip_box) = clip_entry(&insts[0].display);
            e.shadows = insts[0].display.shadows.then_some(true);
            e.color_by = insts[0].display.color_by;
        } else {
            e.instances = Some(
                insts
                    .iter()
                    .map(|vi| {
                        let (isosurfaces, dvr, lit) = display_entry(&vi.display);
                        let (clip_planes, clip_box) = clip_entry(&vi.display);
                        VolumeInstanceEntry {
                            visible: (!vi.visible).then_some(false),
                            transform: TransformSpec::from_mat4(&vi.transform),
                            transfer: Some(TransferSpec::from_transfer(&vi.transfer)),
                            isosurfaces,
                            dvr,
                            lit,
                            shadows: vi.display.shadows.then_some(true),
                            clip_planes,
                            clip_box,
                            color_by: vi.display.color_by,
                        }
                    })
                    .collect(),
            );
        }
        out.volumes.push(e);
    }
    for (i, m) in scene.meshes.iter().enumerate() {
        let mut e = MeshEntry::default();
        match &m.source {
            Some(src) => {
                e.file = Some(path_string(&relative_path(src, scene_dir)));
                let stem = src.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
                if m.name != stem {
                    e.name = Some(m.name.clone());
                }
            }
            None if m.name == "spot" => e.builtin = Some("spot".into()),
            None => {
                return Err(fail(format!(
                    "mesh {i} ({}) has no source file and is not a builtin (spot); save the mesh to a file and set its source first",
                    m.name
                )))
            }
        }
        let insts: Vec<&MeshInstance> = scene.mesh_instances.iter().filter(|mi| mi.mesh == i).collect();
        if insts.len() == 1 {
            e.transform = TransformSpec::from_mat4(&insts[0].transform);
            e.material = insts[0].material_override;
            e.visible = (!insts[0].visible).then_some(false);
        } else {
            e.instances = Some(
                insts
                    .iter()
                    .map(|mi| MeshInstanceEntry {
                        visible: (!mi.visible).then_some(false),
                        transform: TransformSpec::from_mat4(&mi.transform),
                        material: mi.material_override,
                    })
                    .collect(),
            );
        }
        out.meshes.push(e);
    }
    for (i, m) in scene.molecules.iter().enumerate() {
        use crate::molecule::scene_entry::{MoleculeEntry, MoleculeInstanceEntry, RepresentationSpec};
        let Some(src) = &m.source else {
            return Err(fail(format!("molecule {i} ({}) has no source file; write it to a PDB or mmCIF file and set its source first", m.name)));
        };
        let mut e = MoleculeEntry { file: path_string(&relative_path(src, scene_dir)), ..Default::default() };
        let stem = crate::io::volume_name(src);
        if m.name != stem {
            e.name = Some(m.name.clone());
        }
        let specs = |r: &[crate::Representation]| Some(r.iter().map(RepresentationSpec::from_representation).collect());
        let insts: Vec<&crate::MoleculeInstance> = scene.molecule_instances.iter().filter(|mi| mi.molecule == i).collect();
        if insts.len() == 1 {
            e.transform = TransformSpec::from_mat4(&insts[0].transform);
            e.assembly = insts[0].assembly.clone();
            e.visible = (!insts[0].visible).then_some(false);
            e.representations = specs(&insts[0].representations);
        } else {
            e.instances = Some(
                insts
                    .iter()
                    .map(|mi| MoleculeInstanceEntry {
                        visible: (!mi.visible).then_some(false),
                        transform: TransformSpec::from_mat4(&mi.transform),
                        assembly: mi.assembly.clone(),
                        representations: specs(&mi.representations),
                    })
                    .collect(),
            );
        }
        out.molecules.push(e);
    }
    Ok(out)
}

/// Scene-file text for a scene (paths relative to `scene_dir`).
pub fn scene_to_string(scene: &Scene, scene_dir: &Path, name_for_errors: &Path) -> Result<String, SceneError> {
    let f = to_scene_file(scene, scene_dir, name_for_errors)?;
    let body = toml::to_string(&f).map_err(|e| SceneError::SceneFile { path: name_for_errors.to_path_buf(), msg: format!("cannot serialise: {e}") })?;
    Ok(format!("# vrt scene file (paths are relative to this file)\n{body}"))
}

/// Writes a scene file.
pub fn save_scene(scene: &Scene, path: &Path) -> Result<(), SceneError> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let text = scene_to_string(scene, &dir, path)?;
    std::fs::write(path, text).map_err(|e| SceneError::SceneFile { path: path.to_path_buf(), msg: format!("cannot write: {e}") })
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Quat;

    #[test]
    fn euler_convention() {
        let deg = [10.0f32, -35.0, 70.0];
        let r = rotation_from_deg(deg);
        let q = Quat::from_euler(EulerRot::ZYX, deg[2].to_radians(), deg[1].to_radians(), deg[0].to_radians());
        assert!((Mat3::from_quat(q) - r).to_cols_array().iter().all(|d| d.abs() < 1e-6));
    }

    #[test]
    fn transform_roundtrip() {
        let m = Mat4::from_translation(Vec3::new(1.0, -2.0, 3.0))
            * Mat4::from_mat3(rotation_from_deg([10.0, 20.0, 30.0]))
            * Mat4::from_scale(Vec3::new(2.0, 2.0, 2.0));
        let s = TransformSpec::from_mat4(&m).unwrap();
        assert!(s.matrix.is_none());
        assert_eq!(s.scale, Some(Scale::Uniform(2.0)));
        assert!(close(&s.to_mat4().unwrap(), &m));
        // Shear: falls back to the matrix.
        let mut sh = Mat4::IDENTITY;
        sh.y_axis.x = 0.5;
        let s = TransformSpec::from_mat4(&sh).unwrap();
        assert!(s.matrix.is_some());
        assert_eq!(s.to_mat4().unwrap(), sh);
        assert!(TransformSpec::from_mat4(&Mat4::IDENTITY).is_none());
    }

    #[test]
    fn relative_paths() {
        assert_eq!(relative_path(Path::new("/a/b/c/x.mrc"), Path::new("/a/b/d")), PathBuf::from("../c/x.mrc"));
        assert_eq!(relative_path(Path::new("/a/b/x.mrc"), Path::new("/a/b")), PathBuf::from("x.mrc"));
    }
}
