//! Python values to vrt types: numpy arrays to volumes and meshes, and keyword arguments to the
//! scene-file types (settings, transfer functions, transforms, lights, camera), which are read
//! through serde with the scene file's names, so Python and TOML spell everything alike.

use glam::{Mat3, Vec3};
use numpy::ndarray::ArrayView3;
use numpy::prelude::*;
use numpy::{PyArray2, PyArray3, PyUntypedArray};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use serde_json::{Map, Value};
use vrt_core::figure::FigureSettings;
use vrt_core::movie::MovieSpec;
use vrt_core::scene_file::{TransferSpec, TransformSpec};
use vrt_core::{Light, Material, Mesh, Preset, RenderSettings, TransferFunction, Volume, VolumeStats, VoxelData};

use crate::errors::*;

/// A Python value (None, bool, int, float, str, dict, list, tuple, numpy array or scalar) as
/// JSON. Non-finite floats are refused here, naming `what`.
pub fn to_json(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Value> {
    if obj.is_none() {
        return Ok(Value::Null);
    }
    if let Ok(b) = obj.cast::<PyBool>() {
        return Ok(Value::Bool(b.is_true()));
    }
    if obj.cast::<PyInt>().is_ok() {
        if let Ok(i) = obj.extract::<i64>() {
            return Ok(Value::from(i));
        }
        return Err(arg_err(format!("{what}: integer {obj} is out of range")));
    }
    if let Ok(f) = obj.cast::<PyFloat>() {
        let x = f.value();
        return serde_json::Number::from_f64(x).map(Value::Number).ok_or_else(|| arg_err(format!("{what}: {x} is not a finite number")));
    }
    if let Ok(s) = obj.cast::<PyString>() {
        return Ok(Value::String(s.to_cow()?.into_owned()));
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        let mut m = Map::new();
        for (k, v) in d.iter() {
            let key: String = k.extract().map_err(|_| arg_err(format!("{what}: dictionary keys must be strings, got {k}")))?;
            let val = to_json(&v, &format!("{what}.{key}"))?;
            m.insert(key, val);
        }
        return Ok(Value::Object(m));
    }
    if let Ok(l) = obj.cast::<PyList>() {
        return l.iter().enumerate().map(|(i, x)| to_json(&x, &format!("{what}[{i}]"))).collect::<PyResult<Vec<_>>>().map(Value::Array);
    }
    if let Ok(t) = obj.cast::<PyTuple>() {
        return t.iter().enumerate().map(|(i, x)| to_json(&x, &format!("{what}[{i}]"))).collect::<PyResult<Vec<_>>>().map(Value::Array);
    }
    if obj.hasattr("tolist")? {
        // numpy arrays and scalars
        let l = obj.call_method0("tolist")?;
        if !l.is(obj) {
            return to_json(&l, what);
        }
    }
    Err(arg_err(format!("{what}: cannot use a value of type {}", obj.get_type().name()?)))
}

/// Reads a JSON value as `T`, the error naming `what`.
pub fn from_json<T: serde::de::DeserializeOwned>(v: Value, what: &str) -> PyResult<T> {
    serde_json::from_value(v).map_err(|e| arg_err(format!("{what}: {e}")))
}

/// Three finite numbers.
pub fn vec3(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec3> {
    let v = match to_json(obj, what)? {
        Value::Array(a) if a.len() == 3 => a,
        other => return Err(arg_err(format!("{what}: expected three numbers, got {other}"))),
    };
    let mut out = [0f32; 3];
    for (o, x) in out.iter_mut().zip(v) {
        *o = x.as_f64().ok_or_else(|| arg_err(format!("{what}: {x} is not a number")))? as f32;
        if !o.is_finite() {
            return Err(arg_err(format!("{what}: {o} is not finite")));
        }
    }
    Ok(Vec3::from_array(out))
}

// ---------------------------------------------------------------------------------------------
// Volumes

/// How a numpy array's axes map to x, y, z.
#[derive(Clone, Copy, PartialEq, Eq)]
pub enum AxisOrder {
    /// `array[z, y, x]` (mrcfile, numpy imaging): x is the last index.
    Zyx,
    /// `array[x, y, z]` (nibabel, many CT readers): x is the first index.
    Xyz,
}

impl AxisOrder {
    pub fn parse(s: &str) -> PyResult<Self> {
        match s {
            "zyx" => Ok(Self::Zyx),
            "xyz" => Ok(Self::Xyz),
            other => Err(arg_err(format!("add_volume: axes={other:?} must be \"zyx\" (array[z, y, x], the default) or \"xyz\" (array[x, y, z])"))),
        }
    }
}

/// Copies an array viewed as `[z, y, x]` into x-fastest order: one `memcpy` when the view is
/// C-contiguous, one strided pass otherwise (Fortran order, slices with steps, transposes).
/// Also reports whether the fast path was taken.
fn copy_zyx<T: Copy, U>(view: ArrayView3<'_, T>, order: AxisOrder, conv: impl Fn(T) -> U) -> (Vec<U>, [u32; 3], bool) {
    let v = match order {
        AxisOrder::Zyx => view,
        AxisOrder::Xyz => view.reversed_axes(),
    };
    let (nz, ny, nx) = v.dim();
    let dims = [nx as u32, ny as u32, nz as u32];
    match v.as_slice() {
        Some(s) => (s.iter().map(|&x| conv(x)).collect(), dims, true),
        None => (v.iter().map(|&x| conv(x)).collect(), dims, false),
    }
}

/// A shape as Python prints it: `(4, 5)`, `(3,)`.
fn shape_str(shape: &[usize]) -> String {
    match shape {
        [n] => format!("({n},)"),
        _ => format!("({})", shape.iter().map(|n| n.to_string()).collect::<Vec<_>>().join(", ")),
    }
}

/// The voxels of a numpy array, dims in x, y, z order and a description of the copy made.
pub fn voxels_from_array(array: &Bound<'_, PyAny>, order: AxisOrder) -> PyResult<(VoxelData, [u32; 3], String)> {
    let untyped = array.cast::<PyUntypedArray>().map_err(|_| {
        let ty = array.get_type().name().map(|n| n.to_string()).unwrap_or_default();
        arg_err(format!("add_volume: expected a 3-D numpy array, got {ty}"))
    })?;
    let shape = untyped.shape().to_vec();
    if untyped.ndim() != 3 {
        return Err(arg_err(format!("add_volume: the array must be 3-D (indexed [z, y, x]), got {}-D with shape {}", untyped.ndim(), shape_str(&shape))));
    }
    if shape.contains(&0) {
        return Err(arg_err(format!("add_volume: the array has zero size (shape {})", shape_str(&shape))));
    }
    if let Some(&big) = shape.iter().find(|&&n| n > u32::MAX as usize) {
        return Err(arg_err(format!("add_volume: axis length {big} exceeds {}", u32::MAX)));
    }
    let dtype = untyped.dtype();
    let dtype_name = dtype.to_string();
    let layout = if untyped.is_c_contiguous() {
        "C-ordered"
    } else if untyped.is_fortran_contiguous() {
        "Fortran-ordered"
    } else {
        "strided"
    };
    let borrow_err = |e: numpy::BorrowError| arg_err(format!("add_volume: cannot read the array: {e}"));
    macro_rules! take {
        ($t:ty, $variant:ident, $conv:expr) => {
            if let Ok(a) = array.cast::<PyArray3<$t>>() {
                let ro = a.try_readonly().map_err(borrow_err)?;
                let (v, dims, fast) = copy_zyx(ro.as_array(), order, $conv);
                let how = if fast { "copied with one memcpy" } else { "copied in one strided pass" };
                return Ok((VoxelData::$variant(v), dims, format!("numpy {dtype_name} array, {layout}, {how}")));
            }
        };
    }
    take!(u8, U8, |x| x);
    take!(i8, I8, |x| x);
    take!(u16, U16, |x| x);
    take!(i16, I16, |x| x);
    take!(f32, F32, |x| x);
    take!(f64, F32, |x: f64| x as f32);
    Err(arg_err(format!(
        "add_volume: unsupported dtype {dtype_name}: vrt stores uint8, int8, uint16, int16 and float32 voxels (float64 is converted to float32); \
         convert with array.astype(numpy.float32) (a byte-swapped array: array.astype(array.dtype.newbyteorder('=')))"
    )))
}

/// A volume from a numpy array: the centre of `array[0, 0, 0]` lies at `origin`, neighbouring
/// voxels are `spacing` apart along x, y and z. Computes the statistics with the GIL released.
pub fn volume_from_array(py: Python<'_>, array: &Bound<'_, PyAny>, spacing: Vec3, origin: Vec3, order: AxisOrder, name: String) -> PyResult<Volume> {
    if !(spacing.is_finite() && spacing.min_element() > 0.0) {
        return Err(arg_err(format!("add_volume: spacing {:?} must be three finite numbers > 0", spacing.to_array())));
    }
    let (data, dims, format) = voxels_from_array(array, order)?;
    let vol = py.detach(move || guard(|| Ok(Volume::new(name, dims, data, origin, Mat3::from_diagonal(spacing), format))))?;
    let bad = vol.stats.nan_count + vol.stats.inf_count;
    if bad == vol.voxel_count() {
        return Err(arg_err(format!("add_volume: no finite voxel: all {bad} values are NaN or infinite")));
    }
    Ok(vol)
}

// ---------------------------------------------------------------------------------------------
// Meshes

/// A mesh from `vertices` (N, 3) float32 and `faces` (M, 3) uint32 arrays (the Python layer
/// converts other dtypes and rejects negative indices).
pub fn mesh_from_arrays(vertices: &Bound<'_, PyAny>, faces: &Bound<'_, PyAny>, material: Material, name: String) -> PyResult<Mesh> {
    let v = vertices.cast::<PyArray2<f32>>().map_err(|_| arg_err("add_mesh: vertices must be an (N, 3) float32 array"))?;
    let f = faces.cast::<PyArray2<u32>>().map_err(|_| arg_err("add_mesh: faces must be an (M, 3) uint32 array of vertex indices"))?;
    let v = v.try_readonly().map_err(|e| arg_err(format!("add_mesh: cannot read vertices: {e}")))?;
    let f = f.try_readonly().map_err(|e| arg_err(format!("add_mesh: cannot read faces: {e}")))?;
    let (va, fa) = (v.as_array(), f.as_array());
    if va.ncols() != 3 || va.nrows() == 0 {
        return Err(arg_err(format!("add_mesh: vertices must have shape (N, 3) with N > 0, got {}", shape_str(va.shape()))));
    }
    if fa.ncols() != 3 || fa.nrows() == 0 {
        return Err(arg_err(format!("add_mesh: faces must have shape (M, 3) with M > 0, got {}", shape_str(fa.shape()))));
    }
    let positions: Vec<Vec3> = va.rows().into_iter().map(|r| Vec3::new(r[0], r[1], r[2])).collect();
    if let Some(i) = positions.iter().position(|p| !p.is_finite()) {
        return Err(arg_err(format!("add_mesh: vertex {i} {} is not finite", positions[i])));
    }
    let n = positions.len() as u32;
    let indices: Vec<[u32; 3]> = fa.rows().into_iter().map(|r| [r[0], r[1], r[2]]).collect();
    if let Some(i) = indices.iter().position(|t| t.iter().any(|&k| k >= n)) {
        return Err(arg_err(format!("add_mesh: face {i} {:?} indexes past the {n} vertices", indices[i])));
    }
    material.validate().map_err(|e| arg_err(format!("add_mesh: {e}")))?;
    Ok(Mesh::from_triangles(name, positions, indices, material))
}

/// A material from a dict with the scene file's keys (`diffuse`, `specular`, `shininess`,
/// `opacity`); missing keys take the defaults.
pub fn material(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Material> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else { return Ok(Material::default()) };
    let mut base = serde_json::to_value(Material::default()).expect("serialisable");
    merge_known(&mut base, to_json(obj, "material")?, "material")?;
    let m: Material = from_json(base, "material")?;
    m.validate().map_err(|e| arg_err(format!("material: {e}")))?;
    Ok(m)
}

// ---------------------------------------------------------------------------------------------
// Scene-file types

/// Merges the keys of `given` (an object) into `base`, refusing keys `base` does not have.
fn merge_known(base: &mut Value, given: Value, what: &str) -> PyResult<()> {
    let (Value::Object(b), Value::Object(g)) = (base, given) else { return Err(arg_err(format!("{what}: expected a dict"))) };
    for (k, v) in g {
        if !b.contains_key(&k) {
            let known: Vec<&str> = b.keys().map(String::as_str).collect();
            return Err(arg_err(format!("unknown {what} key `{k}` (known: {})", known.join(", "))));
        }
        b.insert(k, v);
    }
    Ok(())
}

/// A transfer function from a preset name, a list of `(value, (r, g, b, a))` or
/// `(value, (r, g, b, a), albedo)` points, or a
/// scene-file dict (`{"preset": ...}` or `{"points": [...], "opacity_scale": ...}`).
/// `None` gives the grey preset, as in scene files.
pub fn transfer(obj: Option<&Bound<'_, PyAny>>, stats: &VolumeStats) -> PyResult<TransferFunction> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else { return Ok(TransferFunction::preset(Preset::Grey, stats)) };
    let spec = match to_json(obj, "transfer")? {
        Value::String(s) => {
            let preset: Preset = serde_json::from_value(Value::String(s.clone())).map_err(|_| {
                arg_err(format!(
                    "transfer: unknown preset {s:?} (presets: \"grey\", \"density\", \"diverging\"; vrt.Scene also takes matplotlib colormap names)"
                ))
            })?;
            TransferSpec { preset: Some(preset), ..Default::default() }
        }
        Value::Array(points) => {
            let pts = points
                .into_iter()
                .enumerate()
                .map(|(i, p)| match p {
                    // (value, rgba) or (value, rgba, albedo): the albedo of the path tracer there.
                    Value::Array(mut tuple) if tuple.len() == 2 || tuple.len() == 3 => {
                        let albedo = if tuple.len() == 3 { tuple.pop() } else { None };
                        let rgba = tuple.pop().expect("two");
                        let value = tuple.pop().expect("two");
                        let mut point = serde_json::json!({ "value": value, "rgba": rgba });
                        if let Some(a) = albedo {
                            point["albedo"] = a;
                        }
                        Ok(point)
                    }
                    obj @ Value::Object(_) => Ok(obj),
                    other => Err(arg_err(format!(
                        "transfer point {i}: expected (value, (r, g, b, a)), (value, (r, g, b, a), albedo) or {{\"value\": v, \"rgba\": [r, g, b, a], \"albedo\": a}}, got {other}"
                    ))),
                })
                .collect::<PyResult<Vec<_>>>()?;
            from_json(serde_json::json!({ "points": pts }), "transfer")?
        }
        obj @ Value::Object(_) => from_json(obj, "transfer")?,
        other => return Err(arg_err(format!("transfer: expected a preset name, a list of points or a dict, got {other}"))),
    };
    spec.to_transfer(stats).map_err(|e| arg_err(format!("transfer: {e}")))
}

/// A 4x4 matrix (rows, translation in the last column, as in scene files) or a dict
/// `{"translate": ..., "rotate_deg": ..., "scale": ...}`; `None` is the identity.
pub fn transform(obj: Option<&Bound<'_, PyAny>>) -> PyResult<glam::Mat4> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else { return Ok(glam::Mat4::IDENTITY) };
    let spec: TransformSpec = match to_json(obj, "transform")? {
        rows @ Value::Array(_) => from_json(serde_json::json!({ "matrix": rows }), "transform (a 4x4 matrix)")?,
        obj @ Value::Object(_) => from_json(obj, "transform")?,
        other => return Err(arg_err(format!("transform: expected a 4x4 matrix or a dict, got {other}"))),
    };
    spec.to_mat4().map_err(|e| arg_err(format!("transform: {e}")))
}

/// Applies keyword settings (the scene file's `[settings]` names) to `s`. `ao` takes a dict of
/// AO keys (merged into the current ones) or a bool (`ao.enabled`); `path` a dict of path-tracer
/// keys (merged likewise; `integrator="path"` selects it); `background` takes 3 or 4
/// numbers. Unknown names and values of the wrong type raise, naming the setting.
pub fn apply_settings(s: &mut RenderSettings, kwargs: &Bound<'_, PyDict>) -> PyResult<()> {
    let mut cur = serde_json::to_value(*s).expect("serialisable");
    for (k, v) in kwargs.iter() {
        let key: String = k.extract()?;
        let Value::Object(map) = &mut cur else { unreachable!("settings serialise to an object") };
        if !map.contains_key(&key) {
            let known: Vec<&str> = map.keys().map(String::as_str).collect();
            return Err(arg_err(format!("unknown setting `{key}` (known: {})", known.join(", "))));
        }
        let val = to_json(&v, &format!("setting `{key}`"))?;
        match (key.as_str(), val) {
            ("ao", Value::Bool(b)) => map["ao"]["enabled"] = Value::Bool(b),
            ("ao", given @ Value::Object(_)) => merge_known(&mut map["ao"], given, "ao setting")?,
            // The path tracer's keys ([settings.path]), merged into the current ones.
            ("path", given @ Value::Object(_)) => merge_known(&mut map["path"], given, "path setting")?,
            ("background", Value::Array(mut a)) if a.len() == 3 => {
                a.push(Value::from(1.0));
                map.insert(key.clone(), Value::Array(a));
            }
            (_, val) => {
                map.insert(key.clone(), val);
            }
        }
        // Parse after each key so that a type error names the setting.
        serde_json::from_value::<RenderSettings>(cur.clone()).map_err(|e| arg_err(format!("setting `{key}`: {e}")))?;
    }
    let new: RenderSettings = from_json(cur, "settings")?;
    new.validate().map_err(|e| arg_err(format!("invalid setting: {e}")))?;
    *s = new;
    Ok(())
}

/// A light from scene-file keys: `type` ("directional" or "point"), `direction` or `position`,
/// `color` (default white), `intensity` (default 1).
pub fn light(kwargs: &Bound<'_, PyAny>) -> PyResult<Light> {
    let mut v = to_json(kwargs, "light")?;
    let Value::Object(m) = &mut v else { return Err(arg_err("light: expected a dict")) };
    m.entry("type").or_insert(Value::from("directional"));
    m.entry("color").or_insert(serde_json::json!([1.0, 1.0, 1.0]));
    m.entry("intensity").or_insert(Value::from(1.0));
    let l: Light = from_json(v, "light")?;
    l.validate().map_err(|e| arg_err(format!("light: {e}")))?;
    Ok(l)
}

/// An environment from a scene-file dict (`type = "constant"` with `color`, or `"map"` with
/// `path`; `intensity`, `rotation_deg`); a string is a map file or `"r,g,b"`, as the CLI's.
pub fn environment(value: &Bound<'_, PyAny>) -> PyResult<vrt_core::Environment> {
    if let Ok(s) = value.extract::<String>() {
        return vrt_core::Environment::parse_arg(&s).map_err(|e| arg_err(e.to_string()));
    }
    let env: vrt_core::Environment = from_json(to_json(value, "environment")?, "environment")?;
    env.validate().map_err(|e| arg_err(e.to_string()))?;
    Ok(env)
}

pub fn json_to_py<'py>(py: Python<'py>, v: &Value) -> PyResult<Bound<'py, PyAny>> {
    let json = py.import("json")?;
    json.call_method1("loads", (v.to_string(),))
}

/// A `[figure]` or `[movie]` table as a Python dict (`{}` for none).
pub fn table_to_py<'py, T: serde::Serialize>(py: Python<'py>, t: Option<&T>) -> PyResult<Bound<'py, PyAny>> {
    let v = t.map_or(serde_json::json!({}), |t| serde_json::to_value(t).expect("serialisable"));
    json_to_py(py, &v)
}

/// `scene.figure = {...}`: checked as a scene file's `[figure]` (`None` or `{}`: none).
pub fn figure_from_py(v: Option<&Bound<'_, PyAny>>) -> PyResult<Option<FigureSettings>> {
    let Some(v) = v.filter(|v| !v.is_none()) else { return Ok(None) };
    let j = to_json(v, "figure")?;
    if j.as_object().is_some_and(|o| o.is_empty()) {
        return Ok(None);
    }
    let f: FigureSettings = from_json(j, "figure")?;
    f.validate().map_err(|e| arg_err(format!("figure: {e}")))?;
    Ok(Some(f))
}

/// `scene.movie = {...}`: checked as a scene file's `[movie]` (`None` or `{}`: none).
pub fn movie_from_py(v: Option<&Bound<'_, PyAny>>) -> PyResult<Option<MovieSpec>> {
    let Some(v) = v.filter(|v| !v.is_none()) else { return Ok(None) };
    let j = to_json(v, "movie")?;
    if j.as_object().is_some_and(|o| o.is_empty()) {
        return Ok(None);
    }
    let m: MovieSpec = from_json(j, "movie")?;
    m.validate().map_err(|e| arg_err(format!("movie: {e}")))?;
    Ok(Some(m))
}

/// `Scene.load`'s `level`, `channel` (an index or a label) and `time`: OME-Zarr only.
fn zarr_level_options(
    path: &std::path::Path,
    level: Option<usize>,
    channel: Option<&Bound<'_, PyAny>>,
    time: Option<u64>,
) -> PyResult<vrt_core::io::zarr::ZarrOptions> {
    let channel = match channel.filter(|c| !c.is_none()) {
        None => None,
        Some(c) => match (c.extract::<u64>(), c.extract::<String>()) {
            (Ok(i), _) => Some(vrt_core::io::zarr::Channel::Index(i)),
            (_, Ok(l)) => Some(vrt_core::io::zarr::Channel::Label(l)),
            _ => return Err(arg_err(format!("load {}: `channel` is a channel index (int) or an omero label (str)", path.display()))),
        },
    };
    let z = vrt_core::io::zarr::ZarrOptions { level, channel, time, ..Default::default() };
    if z != vrt_core::io::zarr::ZarrOptions::default() && vrt_core::io::volume_format(path) != Some(vrt_core::io::VolumeFormat::Zarr) {
        return Err(arg_err(format!("load {}: `level`, `channel` and `time` apply to OME-Zarr (.zarr) images only", path.display())));
    }
    Ok(z)
}

/// The OME-Zarr options of `Scene.load`: `level`, `channel`, `time` (`zarr_level_options`)
/// and `storage`: `None` or `"memory"` loads one level into memory (`level`, else the finest
/// within 4 GiB); `"streamed"` streams a multi-level image from its own levels, as `vrt render
/// --bricks streamed` and a scene file's `storage = "streamed"` do: only its metadata and its
/// coarsest level are read now, finer bricks on demand while rendering (the renderer then uses
/// streamed storage). With `level` as well, or an image of one level, that level is loaded whole.
pub(crate) fn zarr_options(
    path: &std::path::Path,
    level: Option<usize>,
    channel: Option<&Bound<'_, PyAny>>,
    time: Option<u64>,
    storage: Option<&str>,
) -> PyResult<vrt_core::io::zarr::ZarrOptions> {
    let mut z = zarr_level_options(path, level, channel, time)?;
    z.stream = match storage {
        None | Some("memory") => false,
        Some("streamed") => true,
        Some(other) => return Err(arg_err(format!("load {}: storage={other:?}: expected \"memory\" or \"streamed\"", path.display()))),
    };
    if z.stream && vrt_core::io::volume_format(path) != Some(vrt_core::io::VolumeFormat::Zarr) {
        return Err(arg_err(format!("load {}: storage=\"streamed\" applies to OME-Zarr (.zarr) images only", path.display())));
    }
    Ok(z)
}
