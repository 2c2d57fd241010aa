//! `vrt.Scene`: volumes, meshes, lights, camera and settings, as in a scene file.

use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};

use glam::{Mat3, Vec3};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use serde_json::Value;
use vrt_core::{Camera, Light, Projection, Scene};

use crate::convert::{self, AxisOrder};
use crate::errors::*;

static NEXT_ID: AtomicU64 = AtomicU64::new(1);

/// `Scene(**settings)`: volumes, meshes, lights, a camera and render settings, as in a scene file.
///
/// A new scene is empty with one white directional light (as a scene file without
/// `[[lights]]`) and the default settings, changed by keyword arguments with the scene file's
/// `[settings]` names (`Scene(width=640, height=480, ao=True, step_size=0.25)`; see `set`).
/// Until the camera is placed (`look_at`, `orbit`, `fit`, `camera = {...}`) it is fitted to
/// the scene whenever a volume or mesh is added. Volume and mesh instances are numbered
/// separately, in the order they were added.
#[pyclass(name = "Scene", module = "vrt", subclass)]
pub struct PyScene {
    pub scene: Scene,
    /// Until the camera is placed (`look_at`, `camera = ...`, `fit`, a loaded scene file),
    /// adding a volume or mesh fits it to the scene, as a scene file without `[camera]` does.
    pub camera_placed: bool,
    /// Identifies this scene to a renderer's cache of prepared (uploaded) scenes.
    pub id: u64,
    /// Bumped by every change that needs a new upload (volumes, meshes, transfer functions).
    pub generation: u64,
    /// Volumes and meshes made from arrays (written beside the scene file by `save`).
    pub in_memory_volumes: Vec<usize>,
    pub in_memory_meshes: Vec<usize>,
    /// Cartoons and molecular surfaces, attached to `scene` only while a renderer uploads it
    /// (`vrt_core::molecule::derived::DerivedGeometry`).
    pub derived: vrt_core::molecule::derived::DerivedGeometry,
    /// The scene file's `[figure]` and `[movie]` tables (read by `load_scene`, written by
    /// `save` and `to_toml`; the defaults of `save_image` and `movie`).
    pub tables: vrt_core::scene_file::SceneTables,
}

fn default_light() -> Light {
    Light::default_key()
}

impl PyScene {
    pub fn from_scene(scene: Scene, camera_placed: bool) -> Self {
        Self {
            scene,
            camera_placed,
            id: NEXT_ID.fetch_add(1, Ordering::Relaxed),
            generation: 0,
            in_memory_volumes: vec![],
            in_memory_meshes: vec![],
            derived: Default::default(),
            tables: Default::default(),
        }
    }

    pub(crate) fn changed(&mut self) {
        self.generation += 1;
        if !self.camera_placed {
            self.scene.fit_camera();
        }
    }

    fn check_volume(&self, instance: usize) -> PyResult<()> {
        if instance >= self.scene.volume_instances.len() {
            return Err(arg_err(format!("no volume instance {instance} (the scene has {})", self.scene.volume_instances.len())));
        }
        Ok(())
    }

    fn camera_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        convert::json_to_py(py, &serde_json::to_value(self.scene.camera).expect("serialisable"))
    }
}

#[pymethods]
impl PyScene {
    /// `Scene(**settings)`: an empty scene with one white directional light (as a scene file
    /// without `[[lights]]`), the default settings overridden by the keyword arguments.
    #[new]
    #[pyo3(signature = (**settings))]
    fn new(settings: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let mut scene = Scene::default();
        scene.lights.push(default_light());
        if let Some(kw) = settings {
            convert::apply_settings(&mut scene.settings, kw)?;
        }
        Ok(Self::from_scene(scene, false))
    }

    /// Adds a volume from a 3-D numpy array; returns its volume instance index.
    ///
    /// `array[z, y, x]` (the default `axes="zyx"`, as mrcfile gives it; x varies fastest in a
    /// C-ordered array) or `array[x, y, z]` with `axes="xyz"`. The centre of voxel `[0, 0, 0]`
    /// lies at `origin`, and neighbouring voxel centres are `spacing` apart along x, y and z
    /// (both given in x, y, z order), so the box spans `origin - spacing/2` to
    /// `origin + (n - 1/2) * spacing`: the placement vrt's MRC reader gives a map whose header
    /// ORIGIN is `origin` and whose voxel size is `spacing`.
    ///
    /// dtypes: uint8, int8, uint16, int16, float32 are stored as they are; float64 is converted
    /// to float32. vrt keeps its own x-fastest copy of the voxels (the GPU upload reads it): a
    /// C-ordered `zyx` array (or a Fortran-ordered `xyz` one) is copied with one memcpy, any
    /// other layout (Fortran order, strided slices) in one strided pass; no temporary copy is
    /// made in either case. `albedo`, `anisotropy`: the path tracer's medium (`set_medium`).
    #[pyo3(signature = (array, spacing=None, origin=None, transfer=None, *, axes="zyx", name=None, transform=None, albedo=None, anisotropy=None))]
    #[allow(clippy::too_many_arguments)]
    fn add_volume(
        &mut self,
        py: Python<'_>,
        array: &Bound<'_, PyAny>,
        spacing: Option<&Bound<'_, PyAny>>,
        origin: Option<&Bound<'_, PyAny>>,
        transfer: Option<&Bound<'_, PyAny>>,
        axes: &str,
        name: Option<String>,
        transform: Option<&Bound<'_, PyAny>>,
        albedo: Option<f32>,
        anisotropy: Option<f32>,
    ) -> PyResult<usize> {
        let order = AxisOrder::parse(axes)?;
        let spacing = match spacing {
            Some(s) if !s.is_none() => convert::vec3(s, "add_volume: spacing")?,
            _ => Vec3::ONE,
        };
        let origin = match origin {
            Some(o) if !o.is_none() => convert::vec3(o, "add_volume: origin")?,
            _ => Vec3::ZERO,
        };
        let t = convert::transform(transform)?;
        let name = name.unwrap_or_else(|| format!("array{}", self.scene.volumes.len()));
        let vol = convert::volume_from_array(py, array, spacing, origin, order, name)?;
        let tf = convert::transfer(transfer, &vol.stats)?;
        let i = self.scene.add_volume(vol, t, tf);
        self.in_memory_volumes.push(self.scene.volumes.len() - 1);
        self.changed();
        self.set_medium(i, albedo, anisotropy)?;
        Ok(i)
    }

    /// Sets the path tracer's medium of volume instance `instance`: its single-scattering
    /// `albedo` in [0, 1] and Henyey-Greenstein `anisotropy` g (|g| < 1); None: the settings'
    /// `path` default (`albedo`, `g`). Bad values raise ArgumentError naming the key.
    #[pyo3(signature = (instance, albedo=None, anisotropy=None))]
    fn set_medium(&mut self, instance: usize, albedo: Option<f32>, anisotropy: Option<f32>) -> PyResult<()> {
        self.check_volume(instance)?;
        let d = vrt_core::VolumeDisplay { albedo, anisotropy, ..self.scene.volume_instances[instance].display.clone() };
        d.validate().map_err(|e| arg_err(format!("set_medium: volume instance {instance}: {e}")))?;
        (self.scene.volume_instances[instance].display, self.generation) = (d, self.generation + 1);
        Ok(())
    }

    /// Adds a triangle mesh from `vertices` (N, 3) and `faces` (M, 3) vertex indices; returns
    /// its mesh instance index. `material` is a dict with the scene file's keys (`diffuse`,
    /// `specular`, `shininess`, `opacity`). Normals are area-weighted vertex normals.
    #[pyo3(signature = (vertices, faces, *, material=None, transform=None, name=None))]
    fn add_mesh(
        &mut self,
        vertices: &Bound<'_, PyAny>,
        faces: &Bound<'_, PyAny>,
        material: Option<&Bound<'_, PyAny>>,
        transform: Option<&Bound<'_, PyAny>>,
        name: Option<String>,
    ) -> PyResult<usize> {
        let mat = convert::material(material)?;
        let t = convert::transform(transform)?;
        let name = name.unwrap_or_else(|| format!("mesh{}", self.scene.meshes.len()));
        let mesh = convert::mesh_from_arrays(vertices, faces, mat, name)?;
        let i = self.scene.add_mesh(mesh, t);
        // As the instance material, so that a saved scene file keeps it.
        self.scene.mesh_instances[i].material_override = Some(mat);
        self.in_memory_meshes.push(self.scene.meshes.len() - 1);
        self.changed();
        Ok(i)
    }

    /// Loads a volume or mesh file of any format vrt reads (MRC/CCP4, DX, cube, NRRD, raw with
    /// `raw={"dims": [...], "type": "u8", ...}`, OBJ); returns the new volume or mesh instance
    /// index. A volume takes `transfer` (default: the grey preset, as in scene files).
    /// An OME-Zarr image (a `.zarr` directory or an `http://.../x.zarr` URL) takes `level`
    /// (0 = finest; default the finest within 4 GiB), `channel` (an index or an omero label),
    /// `time`, and `storage`: "memory" (default) or "streamed" (only the metadata and coarsest
    /// level are read now, finer bricks while rendering: `Renderer(gpu_memory=...)`).
    #[pyo3(signature = (path, transfer=None, *, raw=None, cube_units=None, transform=None, material=None, name=None, level=None, channel=None, time=None, storage=None))]
    #[allow(clippy::too_many_arguments)]
    fn load(
        &mut self,
        py: Python<'_>,
        path: PathBuf,
        transfer: Option<&Bound<'_, PyAny>>,
        raw: Option<&Bound<'_, PyAny>>,
        cube_units: Option<&str>,
        transform: Option<&Bound<'_, PyAny>>,
        material: Option<&Bound<'_, PyAny>>,
        name: Option<String>,
        level: Option<usize>,
        channel: Option<&Bound<'_, PyAny>>,
        time: Option<u64>,
        storage: Option<&str>,
    ) -> PyResult<usize> {
        let zarr = crate::convert::zarr_options(&path, level, channel, time, storage)?;
        self.load_file(py, path, transfer, raw, cube_units, transform, material, name, zarr)
    }

    /// Adds an atomic model from a PDB or mmCIF file (plain or `.gz`), in the file's frame (a
    /// map and its model line up without a transform). `representations` is a list of dicts with
    /// the scene file's keys (`style` = "space-filling" | "ball-and-stick" | "licorice", `color` =
    /// "element" | "chain" | "residue" | "b-factor" | (r, g, b), `selection`, `opacity`,
    /// `atom_scale`, `bond_radius`, `specular`, `shininess`); the keyword arguments `style`,
    /// `color`, `selection` and `opacity` describe one representation instead. Default:
    /// ball-and-stick coloured by element, without waters. `model` is 1-based; `assembly` builds
    /// a biological assembly. Returns the molecule instance index.
    #[pyo3(signature = (path, *, style=None, color=None, selection=None, opacity=None, representations=None, model=None, assembly=None, transform=None, name=None, trajectory=None, frame=None))]
    #[allow(clippy::too_many_arguments)]
    fn add_molecule(
        &mut self,
        py: Python<'_>,
        path: PathBuf,
        style: Option<String>,
        color: Option<&Bound<'_, PyAny>>,
        selection: Option<String>,
        opacity: Option<f32>,
        representations: Option<&Bound<'_, PyAny>>,
        model: Option<u32>,
        assembly: Option<String>,
        transform: Option<&Bound<'_, PyAny>>,
        name: Option<String>,
        trajectory: Option<PathBuf>,
        frame: Option<usize>,
    ) -> PyResult<usize> {
        self.add_molecule_file(py, path, style, color, selection, opacity, representations, model, assembly, transform, name, trajectory, frame)
    }

    /// Number of molecule instances.
    #[getter]
    fn molecule_count(&self) -> usize {
        self.scene.molecule_instances.len()
    }

    /// Shows frame `n` (0-based) of a molecule's trajectory (the later models of a multi-model
    /// file, or the `trajectory=` file of `add_molecule`): every copy of the molecule moves;
    /// the next render rebuilds only the molecule acceleration structure. `molecule` is the
    /// molecule's index (default 0, the first molecule added or loaded). A frame out of range,
    /// a truncated frame or a file that no longer reads raises `LoadError` naming the file.
    #[pyo3(signature = (n, molecule=0))]
    fn set_frame(&mut self, py: Python<'_>, n: usize, molecule: usize) -> PyResult<()> {
        let count = self.scene.molecules.len();
        let m = self.scene.molecules.get_mut(molecule).ok_or_else(|| arg_err(format!("set_frame: no molecule {molecule} (the scene has {count})")))?;
        py.detach(|| guard(|| m.set_frame(n).map_err(trajectory_err)))?;
        // Cartoons and surfaces follow the frame (rebuilt at the next render).
        self.derived.update_for_frame(&self.scene, molecule);
        Ok(())
    }

    /// Number of frames of molecule `molecule` (1 without a trajectory).
    #[pyo3(signature = (molecule=0))]
    fn frame_count(&self, molecule: usize) -> PyResult<usize> {
        let m = self
            .scene
            .molecules
            .get(molecule)
            .ok_or_else(|| arg_err(format!("frame_count: no molecule {molecule} (the scene has {})", self.scene.molecules.len())))?;
        Ok(m.frame_count())
    }

    /// The frame molecule `molecule` shows.
    #[pyo3(signature = (molecule=0))]
    fn frame(&self, molecule: usize) -> PyResult<usize> {
        let m = self
            .scene
            .molecules
            .get(molecule)
            .ok_or_else(|| arg_err(format!("frame: no molecule {molecule} (the scene has {})", self.scene.molecules.len())))?;
        Ok(m.frame)
    }

    /// Replaces the representations of molecule instance `instance`: a list of dicts with the
    /// scene file's keys (`style` = "cartoon" | "surface" | "space-filling" | "ball-and-stick" |
    /// "licorice", `color`, `selection`, `opacity`, `surface_spacing`, `surface_radius_scale`,
    /// `surface_level`, `surface_color_by`, ...). Cartoons and surfaces are rebuilt at the next
    /// render.
    fn set_representations(&mut self, instance: usize, representations: &Bound<'_, PyAny>) -> PyResult<()> {
        use vrt_core::molecule::scene_entry::RepresentationSpec;
        let n = self.scene.molecule_instances.len();
        if instance >= n {
            return Err(arg_err(format!("no molecule instance {instance} (the scene has {n})")));
        }
        let specs: Vec<RepresentationSpec> = convert::from_json(convert::to_json(representations, "representations")?, "representations")?;
        if specs.is_empty() {
            return Err(arg_err("set_representations: `representations` is empty".to_string()));
        }
        let reps = specs
            .iter()
            .enumerate()
            .map(|(k, s)| s.to_representation().map_err(|e| arg_err(format!("set_representations: representation {k}: {e}"))))
            .collect::<PyResult<Vec<_>>>()?;
        self.scene.molecule_instances[instance].representations = reps;
        self.changed();
        Ok(())
    }

    /// The styles of molecule instance `instance`'s representations, in order.
    fn molecule_styles(&self, instance: usize) -> PyResult<Vec<String>> {
        let mi = self.scene.molecule_instances.get(instance).ok_or_else(|| arg_err(format!("no molecule instance {instance}")))?;
        Ok(mi.representations.iter().map(|r| r.style.name().to_string()).collect())
    }

    /// What the last render derived from the molecules: `cartoon_meshes`, `cartoon_triangles`
    /// (over every assembly copy), `surfaces` (volumes), `surface_voxels`, `surface_on`
    /// (where the densities were computed: "GPU" or "CPU") and `surface_fallback` (why a grid
    /// was computed on the CPU instead of the GPU, or None).
    #[getter]
    fn derived_geometry<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = self.derived.stats();
        let d = PyDict::new(py);
        d.set_item("cartoon_meshes", s.cartoon.meshes)?;
        d.set_item("cartoon_triangles", s.cartoon.triangles)?;
        d.set_item("surfaces", s.surfaces)?;
        d.set_item("surface_voxels", s.surface_voxels)?;
        d.set_item("surface_on", s.surface_on)?;
        d.set_item("surface_fallback", s.surface_fallback)?;
        Ok(d)
    }

    /// Replaces the transfer function of volume instance `instance`.
    fn set_transfer(&mut self, instance: usize, transfer: &Bound<'_, PyAny>) -> PyResult<()> {
        self.check_volume(instance)?;
        let v = self.scene.volume_instances[instance].volume;
        let tf = convert::transfer(Some(transfer), &self.scene.volumes[v].stats)?;
        self.scene.volume_instances[instance].transfer = tf;
        self.generation += 1;
        Ok(())
    }

    /// Adds a filtered copy of volume instance `instance`'s volume as a new volume (with the
    /// instance's transform) and returns its instance index. `filters` is one text or a list,
    /// applied in order: "gaussian:SIGMA" (voxels), "gaussian:SIGMA:world" (world units),
    /// "median" (3x3x3), "bin:F", "invert", "normalise" (`vrt_core::filters`). `transfer` as in
    /// `load` (default: the grey preset of the filtered values). The source stays as it was.
    #[pyo3(signature = (instance, filters, transfer=None, *, name=None))]
    fn filtered(
        &mut self,
        py: Python<'_>,
        instance: usize,
        filters: &Bound<'_, PyAny>,
        transfer: Option<&Bound<'_, PyAny>>,
        name: Option<String>,
    ) -> PyResult<usize> {
        self.check_volume(instance)?;
        let texts: Vec<String> = match filters.extract::<String>() {
            Ok(one) => vec![one],
            Err(_) => filters.extract::<Vec<String>>().map_err(|_| arg_err("filtered: `filters` must be a string or a list of strings"))?,
        };
        let chain: Vec<vrt_core::Filter> =
            texts.iter().map(|t| vrt_core::Filter::parse_list(t)).collect::<Result<Vec<_>, _>>().map_err(|e| arg_err(format!("filtered: {e}")))?.concat();
        let vi = &self.scene.volume_instances[instance];
        let (src, t) = (vi.volume, vi.transform);
        let volume = &self.scene.volumes[src];
        let mut out = py.detach(|| {
            guard(|| vrt_core::filters::apply_all(volume, &chain).map_err(|e| arg_err(format!("filtered: volume instance {instance} ({}): {e}", volume.name))))
        })?;
        if let Some(n) = name {
            out.name = n;
        }
        let tf = convert::transfer(transfer, &out.stats)?;
        let in_memory = out.source.is_none();
        let i = self.scene.add_volume(out, t, tf);
        if in_memory {
            self.in_memory_volumes.push(self.scene.volume_instances[i].volume);
        }
        self.changed();
        Ok(i)
    }

    /// What vrt knows of volume instance `instance`: name, dims (x, y, z), voxel type,
    /// format, source file, spacing, origin, value statistics, the transfer function's points,
    /// `unit_to_world` (4x4, rows: the unit cube [0, 1]^3 to the world box, instance transform
    /// included) and `reference_length` (the world length over which a transfer-function alpha
    /// applies: the shortest voxel edge).
    fn volume_info<'py>(&self, py: Python<'py>, instance: usize) -> PyResult<Bound<'py, PyAny>> {
        self.check_volume(instance)?;
        let vi = &self.scene.volume_instances[instance];
        let v = &self.scene.volumes[vi.volume];
        let m = vi.transform * v.unit_to_world();
        let st = &v.stats;
        let info = serde_json::json!({
            "name": v.name,
            "dims": v.dims,
            "voxel_type": v.data.voxel_type().name(),
            "format": v.format,
            "source": v.source.as_ref().map(|p| p.display().to_string()),
            "spacing": v.voxel_size().to_array(),
            "origin": v.origin.to_array(),
            "stats": { "min": st.min, "max": st.max, "mean": st.mean, "std": st.std, "rms": st.rms, "nan_count": st.nan_count, "inf_count": st.inf_count },
            "transfer": vrt_core::scene_file::TransferSpec::from_transfer(&vi.transfer),
            "unit_to_world": m.transpose().to_cols_array_2d(),
            "reference_length": guard(|| Ok(vrt_gpu::renderer::instance_reference_length(&self.scene, instance)))?,
            "visible": vi.visible,
        });
        convert::json_to_py(py, &info)
    }

    /// Number of volume instances.
    #[getter]
    fn volume_count(&self) -> usize {
        self.scene.volume_instances.len()
    }

    /// Number of mesh instances.
    #[getter]
    fn mesh_count(&self) -> usize {
        self.scene.mesh_instances.len()
    }

    // --- camera ---------------------------------------------------------------------------

    /// Places the camera at `eye` looking at `target`. `fov_y_deg` switches to (or sets) a
    /// perspective projection, `orthographic_height` to an orthographic one; otherwise the
    /// projection stays.
    #[pyo3(signature = (eye, target, up=None, *, fov_y_deg=None, orthographic_height=None))]
    fn look_at(
        &mut self,
        eye: &Bound<'_, PyAny>,
        target: &Bound<'_, PyAny>,
        up: Option<&Bound<'_, PyAny>>,
        fov_y_deg: Option<f32>,
        orthographic_height: Option<f32>,
    ) -> PyResult<()> {
        let mut cam = self.scene.camera;
        cam.eye = convert::vec3(eye, "look_at: eye")?;
        cam.target = convert::vec3(target, "look_at: target")?;
        cam.up = match up {
            Some(u) if !u.is_none() => convert::vec3(u, "look_at: up")?,
            _ => Vec3::Y,
        };
        match (fov_y_deg, orthographic_height) {
            (Some(_), Some(_)) => return Err(arg_err("look_at: give fov_y_deg or orthographic_height, not both")),
            (Some(f), None) => cam.projection = Projection::Perspective { fov_y_deg: f },
            (None, Some(h)) => cam.projection = Projection::Orthographic { height: h },
            (None, None) => {}
        }
        cam.validate().map_err(|e| arg_err(format!("look_at: {e}")))?;
        self.scene.camera = cam;
        self.camera_placed = true;
        Ok(())
    }

    /// Moves the camera back along its view direction until the whole scene is in view.
    fn fit(&mut self) {
        self.scene.fit_camera();
        self.camera_placed = true;
    }

    /// Orbits the camera about its target: `yaw_deg` about the up vector, then `pitch_deg`
    /// about the camera's right axis (positive looks from higher up).
    #[pyo3(signature = (yaw_deg, pitch_deg=0.0))]
    fn orbit(&mut self, yaw_deg: f32, pitch_deg: f32) -> PyResult<()> {
        if !(yaw_deg.is_finite() && pitch_deg.is_finite()) {
            return Err(arg_err(format!("orbit: angles {yaw_deg}, {pitch_deg} must be finite")));
        }
        let c = &mut self.scene.camera;
        let up = c.up.normalize_or(Vec3::Y);
        let offset = c.eye - c.target;
        let right = (-offset).cross(up).normalize_or(Vec3::X);
        let r = Mat3::from_axis_angle(right, -pitch_deg.to_radians()) * Mat3::from_axis_angle(up, yaw_deg.to_radians());
        let new_offset = r * offset;
        if new_offset.normalize_or_zero().cross(up).length() < 1e-4 {
            return Err(arg_err("orbit: the camera would look straight along its up vector"));
        }
        c.eye = c.target + new_offset;
        self.camera_placed = true;
        Ok(())
    }

    /// The camera as a scene-file dict (`eye`, `target`, `up`, `projection`); assign a dict
    /// with the same keys to replace it.
    #[getter]
    fn get_camera<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.camera_dict(py)
    }

    #[setter]
    fn set_camera(&mut self, value: &Bound<'_, PyAny>) -> PyResult<()> {
        let mut base = serde_json::to_value(self.scene.camera).expect("serialisable");
        let given = convert::to_json(value, "camera")?;
        let Value::Object(g) = given else { return Err(arg_err("camera: expected a dict with eye, target, up, projection")) };
        for (k, v) in g {
            if !base.as_object().expect("object").contains_key(&k) {
                return Err(arg_err(format!("unknown camera key `{k}` (known: eye, target, up, projection)")));
            }
            base[&k] = v;
        }
        let cam: Camera = convert::from_json(base, "camera")?;
        cam.validate().map_err(|e| arg_err(format!("camera: {e}")))?;
        self.scene.camera = cam;
        self.camera_placed = true;
        Ok(())
    }

    // --- lights ---------------------------------------------------------------------------

    /// Adds a light with the scene file's keys: `type="directional"` with `direction` (from the
    /// light into the scene) or `type="point"` with `position`; `color`, `intensity`.
    #[pyo3(signature = (**light))]
    fn add_light(&mut self, py: Python<'_>, light: Option<&Bound<'_, PyDict>>) -> PyResult<()> {
        let d = match light {
            Some(d) => d.clone(),
            None => PyDict::new(py),
        };
        let l = convert::light(d.as_any())?;
        self.scene.lights.push(l);
        Ok(())
    }

    /// Removes every light (surfaces then show only the ambient term).
    fn clear_lights(&mut self) {
        self.scene.lights.clear();
    }

    /// The lights as scene-file dicts; assign a list of dicts to replace them.
    #[getter]
    fn get_lights<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        convert::json_to_py(py, &serde_json::to_value(&self.scene.lights).expect("serialisable"))
    }

    #[setter]
    fn set_lights(&mut self, value: &Bound<'_, PyAny>) -> PyResult<()> {
        let mut lights = Vec::new();
        for (i, item) in value.try_iter()?.enumerate() {
            lights.push(convert::light(&item?).map_err(|e| arg_err(format!("lights[{i}]: {e}")))?);
        }
        self.scene.lights = lights;
        Ok(())
    }

    /// The path tracer's environment light as a scene-file dict (`None`: black). Assign a dict
    /// (`{"type": "constant", "color": [r, g, b]}`, `{"type": "map", "path": "sky.hdr",
    /// "intensity": 1.0, "rotation_deg": 0.0}`), a string (an .hdr file or "r,g,b") or `None`.
    #[getter]
    fn get_environment<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        convert::json_to_py(py, &serde_json::to_value(&self.scene.environment).expect("serialisable"))
    }

    #[setter]
    fn set_environment(&mut self, value: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        self.scene.environment = value.filter(|v| !v.is_none()).map(convert::environment).transpose()?;
        Ok(())
    }

    // --- clipping -------------------------------------------------------------------------

    /// The scene-wide clipping planes as scene-file dicts (`point`, `normal`, `surfaces`);
    /// assign a list of dicts (at most 8) to replace them. Each clips every volume and, with
    /// `surfaces=True`, the meshes and molecules.
    #[getter]
    fn get_clip_planes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        convert::json_to_py(py, &serde_json::to_value(&self.scene.clip_planes).expect("serialisable"))
    }

    #[setter]
    fn set_clip_planes(&mut self, value: &Bound<'_, PyAny>) -> PyResult<()> {
        let mut planes = Vec::new();
        for (i, item) in value.try_iter()?.enumerate() {
            let what = format!("clip_planes[{i}]");
            planes.push(convert::from_json::<vrt_core::SceneClipPlane>(convert::to_json(&item?, &what)?, &what)?);
        }
        vrt_core::SceneClipPlane::validate_all(&planes).map_err(|e| arg_err(format!("clip_planes: {e}")))?;
        self.scene.clip_planes = planes;
        Ok(())
    }

    // --- settings -------------------------------------------------------------------------

    /// Changes settings by keyword, with the scene file's `[settings]` names: `width`, `height`,
    /// `step_size`, `shadows`, `volume_shadows`, `transparency`, `max_layers`, `ao` (a dict of
    /// `enabled`, `radius_voxels`, `surface_radius`, `directions`, `steps`, `strength`, or a
    /// bool), `background` (3 or 4 numbers), `ambient`, `empty_space_skipping`,
    /// `adaptive_step`, `early_termination`.
    #[pyo3(signature = (**settings))]
    fn set(&mut self, settings: Option<&Bound<'_, PyDict>>) -> PyResult<()> {
        if let Some(kw) = settings {
            convert::apply_settings(&mut self.scene.settings, kw)?;
        }
        Ok(())
    }

    /// The settings as a scene-file dict (a copy: change them with `set(...)`).
    #[getter]
    fn settings<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        convert::json_to_py(py, &serde_json::to_value(self.scene.settings).expect("serialisable"))
    }

    // --- files ----------------------------------------------------------------------------

    /// The scene-file TOML text, with file paths relative to `relative_to` (a directory,
    /// default the current one). A volume or mesh made from arrays has no file to name: this
    /// raises `SceneError` for such a scene; `save(path)` writes their data beside the scene
    /// file and works for every scene.
    #[pyo3(signature = (relative_to=None))]
    fn to_toml(&self, relative_to: Option<PathBuf>) -> PyResult<String> {
        let dir = relative_to.unwrap_or_else(|| PathBuf::from("."));
        let unsaved = self.scene.volumes.iter().filter(|v| v.source.is_none() && v.file_format == vrt_core::VolumeFileFormat::InMemory).count()
            + self.in_memory_meshes.iter().filter(|&&i| self.scene.meshes[i].source.is_none()).count();
        if unsaved > 0 {
            return Err(SceneError::new_err(format!(
                "{unsaved} volume(s) or mesh(es) of this scene come from arrays and have no file for to_toml() to name; \
                 scene.save(path) writes them beside the scene file (as .raw and .obj) and then the TOML"
            )));
        }
        guard(|| vrt_core::scene_file::scene_to_string_with(&self.scene, &self.tables, &dir, std::path::Path::new("<scene>")).map_err(scene_err))
    }

    /// Writes the scene file `path`. Volumes and meshes made from arrays are first written
    /// beside it as `<stem>.volume<i>.raw` (little-endian voxels, x fastest; the scene file
    /// records dims, type and spacing, and the origin moves into the instance transform) and
    /// `<stem>.mesh<i>.obj`; `vrt.load_scene(path)` reads it all back.
    fn save(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        let (scene, vols, meshes, tables) = (&self.scene, &self.in_memory_volumes, &self.in_memory_meshes, &self.tables);
        py.detach(|| {
            guard(|| {
                let with_files = crate::sidecar::with_sidecars(scene, &path, vols, meshes).map_err(scene_err)?;
                vrt_core::scene_file::save_scene_with(&with_files, tables, &path).map_err(scene_err)
            })
        })
    }

    /// Moves the contents of `other` into this scene (used by `vrt.load_scene` to fill an
    /// instance of a Python subclass); `other` is left empty.
    fn _take_from(&mut self, other: &Bound<'_, PyScene>) -> PyResult<()> {
        let mut o = other.try_borrow_mut()?;
        self.scene = std::mem::take(&mut o.scene);
        self.camera_placed = o.camera_placed;
        self.in_memory_volumes = std::mem::take(&mut o.in_memory_volumes);
        self.in_memory_meshes = std::mem::take(&mut o.in_memory_meshes);
        self.tables = std::mem::take(&mut o.tables);
        self.generation += 1;
        o.generation += 1;
        Ok(())
    }

    /// The scene file's `[figure]` table as a dict (`{}`: none); assign a dict of its keys
    /// (`outline_width`, `depth_cue`, `supersample`, ...) or `None`. `load_scene` reads it,
    /// `save` and `to_toml` write it (`save_image` takes its options as arguments).
    #[getter]
    fn get_figure_table<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        crate::convert::table_to_py(py, self.tables.figure.as_ref())
    }

    #[setter]
    fn set_figure_table(&mut self, value: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        self.tables.figure = crate::convert::figure_from_py(value)?;
        Ok(())
    }

    /// The scene file's `[movie]` table as a dict (`{}`: none; keys as `movie(...)` takes
    /// them, `path` for the camera path); assign a dict or `None`. `load_scene` reads it,
    /// `save` and `to_toml` write it; `python -m vrt.ray_movie` renders it.
    #[getter]
    fn get_movie_table<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        crate::convert::table_to_py(py, self.tables.movie.as_ref())
    }

    #[setter]
    fn set_movie_table(&mut self, value: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        self.tables.movie = crate::convert::movie_from_py(value)?;
        Ok(())
    }

    fn __repr__(&self) -> String {
        let s = &self.scene;
        format!(
            "vrt.Scene({} volume instance(s), {} mesh instance(s), {} light(s), {}x{})",
            s.volume_instances.len(),
            s.mesh_instances.len(),
            s.lights.len(),
            s.settings.width,
            s.settings.height
        )
    }
}

/// Reads a scene file (TOML; docs/scene-files.md) into a `Scene`.
#[pyfunction]
pub fn load_scene(py: Python<'_>, path: PathBuf) -> PyResult<PyScene> {
    let (scene, tables) = py.detach(|| {
        guard(|| Ok((vrt_core::scene_file::load_scene(&path).map_err(scene_err)?, vrt_core::figure_tables::load_scene_tables(&path).map_err(scene_err)?)))
    })?;
    let mut s = PyScene::from_scene(scene, true);
    s.tables = tables;
    Ok(s)
}
