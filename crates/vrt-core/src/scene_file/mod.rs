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
//! type = "directional"          # or "point" with `position`; "sphere" with `position`,
//! direction = [-0.4, -0.8, -0.5] # `radius`; "rect" with `corner`, `edge_u`, `edge_v`
//! color = [1.0, 1.0, 1.0]
//! intensity = 1.0
//!
//! [environment]                 # the path tracer's; absent: black
//! type = "map"                  # or "constant" with `color = [r, g, b]`
//! path = "sky.hdr"              # Radiance .hdr, relative to this file
//! intensity = 1.0
//! rotation_deg = 0.0            # about +Y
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
//! # albedo = 0.8               # path tracer: single-scattering albedo in [0, 1] (default settings.path.albedo)
//! # anisotropy = 0.7           # path tracer: Henyey-Greenstein g, |g| < 1 (default settings.path.g)
//! # clip_planes = [{ point = [0, 0, 0], normal = [0, 0, -1] }]   # keep the side the normal points to
//! # clip_box = { min = [0, 0, 0], max = [31, 31, 15] }          # in voxel index coordinates
//! # color_by = { volume = 1, map = "rainbow", range = [7.0, 14.0] } # colour by [[volumes]] entry 1
//! # origin = [0, 0, 0]          # replaces the header's placement: world position of voxel (0,0,0)
//! # voxel_size = 3.54           # or [x, y, z]: voxel edge lengths (axis directions kept)
//! # precision = "f32"           # GPU precision of u16/i16/f32 data: "auto" (f16), "u8" or "f32"
//! # filters = ["gaussian:1.5", "invert"]  # applied in order after reading (`crate::filters`)
//! # planes = { axes = "xyz", position = [32, 32, 20], colormap = "grey", range = [0, 255], slab = 5, slab_mode = "max" }
//! # zone = { molecule = 0, selection = "chain A", distance = 3.0 }  # only near these atoms (`crate::zone`)
//! # isosurfaces = [{ level = 0.8, style = "mesh", line_width = 1.5 }]  # grid-line mesh (`crate::iso_style`)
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
//! # path tracer: roughness (default from shininess), metalness = 0, ior = 1.5,
//! # transmission (default 1 - opacity), thin = true (false: refracting glass)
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

//!
//! Files: the file's types here, [`transform`] (transforms and transfer functions), [`load`]
//! (file to [`Scene`]) and [`save`] (scene to file).

mod load;
mod save;
pub mod transform;

use serde::{Deserialize, Serialize};

use crate::io::{RawSpec, Units};
use crate::{Camera, Light, Material, RenderSettings};

pub use load::{load_scene, load_scene_str, MAX_SCENE_FILE_BYTES};
pub use save::{relative_path, save_scene, save_scene_with, scene_file_text, scene_to_string, scene_to_string_with, to_scene_file, SceneTables};
pub use transform::{rotation_from_deg, Scale, TransferSpec, TransformSpec};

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
    /// The path tracer's environment light (`[environment]`, [`crate::Environment`]; a map's
    /// `path` is relative to the scene file).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub environment: Option<crate::Environment>,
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
    /// Figure options (`[figure]`: outlines, depth cue, supersampling, ...); read by
    /// `figure_tables::load_figure_tables`, not part of [`crate::Scene`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub figure: Option<crate::figure::FigureSettings>,
    /// A movie's camera path and keyframes (`[movie]`); read by
    /// `figure_tables::load_figure_tables`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub movie: Option<crate::movie::MovieSpec>,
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
    /// OME-Zarr resolution level (0 = finest; default: the finest within the load budget).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub level: Option<usize>,
    /// OME-Zarr channel: an index or an omero label (default the first).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub channel: Option<crate::io::zarr::Channel>,
    /// OME-Zarr time point (default the first).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time: Option<u64>,
    /// `"streamed"`: an OME-Zarr streamed from its own levels (its metadata and coarsest level
    /// read now, finer bricks on demand; `vrt render` then uses streamed storage).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub storage: Option<String>,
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
    /// The path tracer's single-scattering albedo of this medium, in [0, 1] (default
    /// `settings.path.albedo`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub albedo: Option<f32>,
    /// The path tracer's Henyey-Greenstein asymmetry g of this medium, |g| < 1 (default
    /// `settings.path.g`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub anisotropy: Option<f32>,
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
    /// Show the map only within `distance` of the `selection` atoms of `[[molecules]]` entry
    /// `molecule` (`crate::zone`), applied after the filters.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub zone: Option<crate::zone::Zone>,
    /// Planes through the volume drawn in 3D (`crate::planes::Planes`: axes, position, planes,
    /// color, colormap, range, slab, slab_mode, opacity), of the entry's first instance.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub planes: Option<crate::planes::Planes>,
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
    /// See [`VolumeEntry::albedo`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub albedo: Option<f32>,
    /// See [`VolumeEntry::anisotropy`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub anisotropy: Option<f32>,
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

#[cfg(test)]
mod tests {
    use super::transform::close;
    use super::*;
    use glam::{EulerRot, Mat3, Mat4, Quat, Vec3};
    use std::path::{Path, PathBuf};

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
