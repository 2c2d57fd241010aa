//! Scene file to [`Scene`]: every entry checked and its files read, errors naming the scene
//! file and the entry.

use std::path::{Path, PathBuf};

use glam::{Mat4, Vec3};

use super::{Scale, SceneFile, TransferSpec, TransformSpec, MAX_BUCKY_SIZE, SCENE_FILE_VERSION};
use crate::io::{self, LoadOptions};
use crate::{Light, Material, MeshInstance, Preset, RenderSettings, Scene, SceneError, TransferFunction, VolumeInstance};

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
                if e.raw.is_some() || e.cube_units.is_some() || e.level.is_some() || e.channel.is_some() || e.time.is_some() {
                    return Err(ctx("`raw`, `cube_units`, `level`, `channel` and `time` apply to files, not builtins".into()));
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
                let stream = match e.storage.as_deref() {
                    None => false,
                    Some("streamed") => true,
                    Some(other) => return Err(ctx(format!("storage {other:?}: the only storage a volume entry names is \"streamed\""))),
                };
                let zarr = crate::io::zarr::ZarrOptions { level: e.level, channel: e.channel.clone(), time: e.time, stream, ..Default::default() };
                if zarr != Default::default() && io::volume_format(&p) != Some(io::VolumeFormat::Zarr) {
                    return Err(ctx("`level`, `channel`, `time` and `storage` apply to OME-Zarr (.zarr) volumes only".into()));
                }
                let opts = LoadOptions { raw: e.raw, cube_units: e.cube_units, zarr, ..Default::default() };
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
            albedo: None,
            anisotropy: None,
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
                    display.albedo = inst.albedo.or(e.albedo);
                    display.anisotropy = inst.anisotropy.or(e.anisotropy);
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
                        albedo: e.albedo,
                        anisotropy: e.anisotropy,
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
    // Entries of one file (same model and name) share one molecule: 10,000 entries of a file
    // read it once and hold it once.
    // (file, model, name, trajectory, frame) -> molecule.
    type ReadKey = (PathBuf, Option<u32>, Option<String>, Option<String>, Option<usize>);
    let mut read: Vec<(ReadKey, usize)> = Vec::new();
    for (i, e) in file.molecules.iter().enumerate() {
        let ctx = |m: String| fail(format!("molecule {i} ({}): {m}", crate::io::quote::truncated(&e.file, 200)));
        let key: ReadKey = (e.path(base_dir), e.model, e.name.clone(), e.trajectory.clone(), e.frame);
        let m = match read.iter().find(|(k, _)| *k == key) {
            Some(&(_, m)) => m,
            None => {
                scene.molecules.push(e.read(base_dir).map_err(ctx)?);
                read.push((key, scene.molecules.len() - 1));
                scene.molecules.len() - 1
            }
        };
        let first_instance = scene.molecule_instances.len();
        for (transform, representations, assembly, visible) in e.instances(&scene.molecules[m], spec_matrix).map_err(ctx)? {
            scene.molecule_instances.push(crate::MoleculeInstance { molecule: m, transform, representations, assembly, visible });
        }
        if e.periodic_box == Some(true) {
            let last = scene.molecule_instances.len();
            crate::molecule::trajectory::scene::add_periodic_box(&mut scene, m, first_instance..last).map_err(ctx)?;
        }
    }
    // Zones, once the molecules are read (entry i is volume i).
    for (i, e) in file.volumes.iter().enumerate() {
        if let Some(z) = &e.zone {
            crate::zone::apply(&mut scene, i, z).map_err(|err| fail(format!("volume {i}: {err}")))?;
        }
    }
    // Planes last: their meshes follow the [[meshes]] entries (entry i is volume i).
    for (i, e) in file.volumes.iter().enumerate() {
        if let Some(p) = &e.planes {
            let Some(k) = scene.volume_instances.iter().position(|vi| vi.volume == i) else { continue };
            crate::planes::add(&mut scene, k, p.clone()).map_err(|err| fail(format!("volume {i}: {err}")))?;
        }
    }
    scene.lights = match file.lights {
        Some(l) => l,
        None => vec![Light::default_key()],
    };
    scene.environment = match file.environment {
        Some(crate::Environment::Map { path, intensity, rotation_deg }) => {
            Some(crate::Environment::Map { path: resolve(base_dir, &path.to_string_lossy()), intensity, rotation_deg })
        }
        other => other,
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
    if p.is_absolute() || crate::io::zarr::store::is_url_path(p) {
        p.to_path_buf()
    } else {
        base.join(p)
    }
}
