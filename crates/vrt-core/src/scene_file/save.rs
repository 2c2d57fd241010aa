//! [`Scene`] to scene file: paths relative to the scene file, explicit transfer points.

use std::path::{Component, Path, PathBuf};

use super::*;
use crate::io;
use crate::{MeshInstance, Scene, SceneError, VolumeInstance};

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
        environment: scene.environment.clone().map(|e| match e {
            crate::Environment::Map { path, intensity, rotation_deg } => {
                crate::Environment::Map { path: PathBuf::from(path_string(&relative_path(&path, scene_dir))), intensity, rotation_deg }
            }
            c => c,
        }),
        clip_planes: scene.clip_planes.clone(),
        ..Default::default()
    };
    for (i, v) in scene.volumes.iter().enumerate() {
        let mut e = VolumeEntry::default();
        match &v.source {
            Some(src) => {
                // A URL (an OME-Zarr over HTTP) is written as given.
                e.file = Some(match src.to_str().filter(|s| io::zarr::http::is_url(s)) {
                    Some(url) => url.to_string(),
                    None => path_string(&relative_path(src, scene_dir)),
                });
                let (raw, units) = io::reload_hints(v);
                e.raw = raw;
                e.cube_units = units;
                if let crate::VolumeFileFormat::Zarr(z) = v.file_format {
                    // Streamed from its own levels: the level in memory is the coarsest.
                    e.level = v.levels.is_none().then_some(z.level as usize);
                    e.storage = v.levels.is_some().then(|| "streamed".to_string());
                    e.channel = (z.channel > 0).then_some(crate::io::zarr::Channel::Index(z.channel as u64));
                    e.time = (z.time > 0).then_some(z.time as u64);
                }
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
        e.zone = v.zone.clone();
        let insts: Vec<&VolumeInstance> = scene.volume_instances.iter().filter(|vi| vi.volume == i).collect();
        if insts.len() == 1 {
            e.transform = TransformSpec::from_mat4(&insts[0].transform);
            e.transfer = Some(TransferSpec::from_transfer(&insts[0].transfer));
            e.visible = (!insts[0].visible).then_some(false);
            (e.isosurfaces, e.dvr, e.lit) = display_entry(&insts[0].display);
            (e.clip_planes, e.clip_box) = clip_entry(&insts[0].display);
            e.shadows = insts[0].display.shadows.then_some(true);
            e.color_by = insts[0].display.color_by;
            (e.albedo, e.anisotropy) = (insts[0].display.albedo, insts[0].display.anisotropy);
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
                            albedo: vi.display.albedo,
                            anisotropy: vi.display.anisotropy,
                        }
                    })
                    .collect(),
            );
        }
        // Planes of the entry's first instance (a scene file gives one set per volume entry).
        let first = scene.volume_instances.iter().position(|vi| vi.volume == i);
        e.planes = scene.planes.iter().find(|p| Some(p.volume_instance) == first).map(|p| p.planes.clone());
        out.volumes.push(e);
    }
    for (i, m) in scene.meshes.iter().enumerate() {
        // A molecule's periodic box is saved as its `periodic_box` key, plane meshes as their
        // volume's `planes` key.
        if m.source.is_none() && m.name.starts_with(crate::molecule::trajectory::scene::BOX_MESH_PREFIX) {
            continue;
        }
        if scene.mesh_instances.iter().enumerate().any(|(k, mi)| mi.mesh == i && crate::planes::is_plane_instance(scene, k)) {
            continue;
        }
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
        if let Some(t) = m.trajectory.as_ref().filter(|t| t.format != crate::molecule::trajectory::TrajectoryFormat::Models) {
            e.trajectory = t.path.as_ref().map(|p| path_string(&relative_path(p, scene_dir)));
        }
        e.frame = (m.frame != 0).then_some(m.frame);
        let box_name = crate::molecule::trajectory::scene::box_mesh_name(&m.name);
        e.periodic_box = scene.meshes.iter().any(|mesh| mesh.source.is_none() && mesh.name == box_name).then_some(true);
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

/// The `[figure]` and `[movie]` tables a scene file carries beside the scene (as
/// `figure_tables::load_figure_tables` reads them: a series' paths absolute or relative to the
/// working folder).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SceneTables {
    pub figure: Option<crate::figure::FigureSettings>,
    pub movie: Option<crate::movie::MovieSpec>,
}

/// Scene-file text for a scene (paths relative to `scene_dir`).
pub fn scene_to_string(scene: &Scene, scene_dir: &Path, name_for_errors: &Path) -> Result<String, SceneError> {
    scene_to_string_with(scene, &SceneTables::default(), scene_dir, name_for_errors)
}

/// Scene-file text for a scene and its `[figure]` and `[movie]` tables (paths, a series' too,
/// relative to `scene_dir`).
pub fn scene_to_string_with(scene: &Scene, tables: &SceneTables, scene_dir: &Path, name_for_errors: &Path) -> Result<String, SceneError> {
    let mut f = to_scene_file(scene, scene_dir, name_for_errors)?;
    f.figure = tables.figure.clone();
    f.movie = tables.movie.clone();
    if let Some(m) = &mut f.movie {
        m.series = m.series.as_ref().map(|s| s.map_paths(|p| path_string(&relative_path(Path::new(p), scene_dir))));
    }
    scene_file_text(&f, name_for_errors)
}

/// The text of a [`SceneFile`].
pub fn scene_file_text(f: &SceneFile, name_for_errors: &Path) -> Result<String, SceneError> {
    let body = toml::to_string(f).map_err(|e| SceneError::SceneFile { path: name_for_errors.to_path_buf(), msg: format!("cannot serialise: {e}") })?;
    Ok(format!("# vrt scene file (paths are relative to this file)\n{body}"))
}

/// Writes a scene file.
pub fn save_scene(scene: &Scene, path: &Path) -> Result<(), SceneError> {
    save_scene_with(scene, &SceneTables::default(), path)
}

/// Writes a scene file with its `[figure]` and `[movie]` tables.
pub fn save_scene_with(scene: &Scene, tables: &SceneTables, path: &Path) -> Result<(), SceneError> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let text = scene_to_string_with(scene, tables, &dir, path)?;
    std::fs::write(path, text).map_err(|e| SceneError::SceneFile { path: path.to_path_buf(), msg: format!("cannot write: {e}") })
}
