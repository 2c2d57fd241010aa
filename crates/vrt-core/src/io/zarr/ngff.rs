//! OME-NGFF multiscale metadata: the group's `multiscales` (axes, datasets and their
//! `coordinateTransformations`), read from `.zattrs` (NGFF 0.4, Zarr v2) or from `zarr.json`'s
//! `attributes.ome` (NGFF 0.5, Zarr v3), and each level's array metadata (`.zarray` /
//! `zarr.json`: shape, chunks, data type, codecs) as written, for describing the pyramid.
//! The voxels themselves are decoded by `zarrs` ([`super::read`]).
//!
//! Spec: <https://ngff.openmicroscopy.org/0.4/> and <https://ngff.openmicroscopy.org/0.5/>.
//! A dataset's transform is at most one `scale` then at most one `translation`; the
//! multiscale's own `coordinateTransformations` (optional) apply after every dataset's.

use std::path::{Path, PathBuf};

use serde_json::Value;

use super::store::{get_key, is_url_path, key_location, open_store, ZarrStore};
use crate::LoadErrorKind;

/// What an axis indexes (NGFF `axes[].type`; from the name where a 0.3 file gives names only).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AxisKind {
    Space,
    Time,
    Channel,
    /// A custom type: only a size-1 axis of this kind can be read.
    Other,
}

/// One axis of the multiscale image, in array order (slowest first).
#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    pub name: String,
    pub kind: AxisKind,
    pub unit: Option<String>,
}

/// One resolution level as the files describe it.
#[derive(Clone, Debug, PartialEq)]
pub struct Level {
    /// The dataset's path inside the group (e.g. `"0"`).
    pub path: String,
    /// Array shape, in array (axis) order.
    pub shape: Vec<u64>,
    /// Chunk shape, in array order (the shard shape where the array is sharded).
    pub chunks: Vec<u64>,
    /// Data type as the metadata names it (`"<u2"`, `"uint16"`).
    pub dtype: String,
    /// Codec / compressor names in pipeline order (`"zstd"`, `"bytes"`, `"gzip"`).
    pub codecs: Vec<String>,
    /// World step per array index (the composed scale), array order.
    pub scale: Vec<f64>,
    /// World position of index 0 (the composed translation), array order.
    pub translation: Vec<f64>,
}

/// The multiscale image of an OME-Zarr group.
#[derive(Clone, Debug, PartialEq)]
pub struct Multiscale {
    /// NGFF version (`"0.4"`, `"0.5"`).
    pub version: String,
    /// Zarr format of the group: 2 or 3.
    pub zarr_format: u8,
    pub name: Option<String>,
    pub axes: Vec<Axis>,
    /// Finest first, as the datasets list them.
    pub levels: Vec<Level>,
    /// Channel labels from `omero.channels[].label` (empty when absent).
    pub channel_labels: Vec<String>,
}

fn bad(file: &Path, msg: impl std::fmt::Display) -> LoadErrorKind {
    LoadErrorKind::BadHeader(format!("{}: {msg}", file.display()))
}

/// Reads and parses a JSON metadata document of the group; a missing one is `None`. Returns
/// its location (file or URL) for messages.
fn read_json(store: &ZarrStore, root: &Path, key: &str) -> Result<(Option<Value>, PathBuf), LoadErrorKind> {
    let file = PathBuf::from(key_location(root, key));
    let Some(text) = get_key(store, root, key)? else { return Ok((None, file)) };
    let v = serde_json::from_slice(&text).map_err(|e| bad(&file, format!("not valid JSON: {e}")))?;
    Ok((Some(v), file))
}

/// The group's metadata: `(zarr_format, attributes, file they came from)`.
fn group_attributes(store: &ZarrStore, root: &Path) -> Result<(u8, Value, PathBuf), LoadErrorKind> {
    if !is_url_path(root) && !root.is_dir() {
        let why = if root.exists() { "is not a directory" } else { "does not exist" };
        return Err(LoadErrorKind::Io(std::io::Error::new(std::io::ErrorKind::NotFound, format!("the Zarr group {why}"))));
    }
    let (meta, v3) = read_json(store, root, "zarr.json")?;
    if let Some(meta) = meta {
        if meta.get("zarr_format").and_then(Value::as_u64) != Some(3) {
            return Err(bad(&v3, "`zarr_format` is not 3"));
        }
        if meta.get("node_type").and_then(Value::as_str) != Some("group") {
            return Err(bad(&v3, "not a group (`node_type` is not \"group\"): an OME-Zarr image is a group of arrays"));
        }
        let attrs = meta.get("attributes").cloned().unwrap_or(Value::Null);
        return Ok((3, attrs, v3));
    }
    let (attrs, zattrs) = read_json(store, root, ".zattrs")?;
    match attrs {
        Some(a) => Ok((2, a, zattrs)),
        None => Err(LoadErrorKind::BadHeader(format!("neither {} (Zarr v3) nor {} (Zarr v2) exists: not an OME-Zarr group", v3.display(), zattrs.display()))),
    }
}

/// Reads the multiscale image of the OME-Zarr group at `root` (a directory or an `http(s)://`
/// URL; its first `multiscales` entry).
pub fn read_multiscale(root: &Path) -> Result<Multiscale, LoadErrorKind> {
    read_multiscale_in(&open_store(root, None)?, root)
}

/// [`read_multiscale`] through an opened store.
pub fn read_multiscale_in(store: &ZarrStore, root: &Path) -> Result<Multiscale, LoadErrorKind> {
    let (zarr_format, attrs, file) = group_attributes(store, root)?;
    // NGFF 0.5 keeps its keys under `ome`; 0.4 at the top of `.zattrs`.
    let (ome, outer_version) = match attrs.get("ome") {
        Some(o) => (o, o.get("version").and_then(Value::as_str).map(str::to_string)),
        None => (&attrs, None),
    };
    let ms = ome.get("multiscales").ok_or_else(|| bad(&file, "no `multiscales` attribute: not an OME-NGFF multiscale image"))?;
    let first = ms.as_array().and_then(|a| a.first()).ok_or_else(|| bad(&file, "`multiscales` is not a non-empty list"))?;
    let version = outer_version.or_else(|| first.get("version").and_then(Value::as_str).map(str::to_string)).unwrap_or_else(|| "unknown".into());
    let axes = parse_axes(first.get("axes"), &file)?;
    let global = parse_transforms(first.get("coordinateTransformations"), axes.len(), &file, "multiscales[0].coordinateTransformations")?;
    let datasets = first.get("datasets").and_then(Value::as_array).filter(|d| !d.is_empty());
    let datasets = datasets.ok_or_else(|| bad(&file, "`multiscales[0].datasets` is not a non-empty list"))?;
    let mut levels = Vec::with_capacity(datasets.len());
    for (i, d) in datasets.iter().enumerate() {
        let path = d.get("path").and_then(Value::as_str).ok_or_else(|| bad(&file, format!("datasets[{i}] has no `path`")))?;
        if path.is_empty() || path.split('/').any(|p| p == ".." || p.is_empty()) || path.starts_with('/') {
            return Err(bad(&file, format!("datasets[{i}].path {path:?} is not a relative path inside the group")));
        }
        let what = format!("datasets[{i}].coordinateTransformations");
        let (ds, dt) = parse_transforms(d.get("coordinateTransformations"), axes.len(), &file, &what)?;
        // Compose: world = gs * (ds * index + dt) + gt.
        let (gs, gt) = &global;
        let scale: Vec<f64> = (0..axes.len()).map(|a| gs[a] * ds[a]).collect();
        let translation: Vec<f64> = (0..axes.len()).map(|a| gs[a] * dt[a] + gt[a]).collect();
        let mut level = read_array_meta(store, root, path, zarr_format)?;
        if level.shape.len() != axes.len() {
            return Err(bad(
                &file,
                format!("dataset {path:?} has {} dimensions ({:?}) but the multiscale declares {} axes", level.shape.len(), level.shape, axes.len()),
            ));
        }
        level.scale = scale;
        level.translation = translation;
        levels.push(level);
    }
    let channel_labels = ome
        .get("omero")
        .and_then(|o| o.get("channels"))
        .and_then(Value::as_array)
        .map(|cs| cs.iter().enumerate().map(|(i, c)| c.get("label").and_then(Value::as_str).map_or_else(|| i.to_string(), str::to_string)).collect())
        .unwrap_or_default();
    let name = first.get("name").and_then(Value::as_str).map(str::to_string);
    Ok(Multiscale { version, zarr_format, name, axes, levels, channel_labels })
}

fn parse_axes(v: Option<&Value>, file: &Path) -> Result<Vec<Axis>, LoadErrorKind> {
    // NGFF 0.1/0.2 have no axes: the array is 5D, t c z y x.
    let Some(v) = v else {
        return Ok(["t", "c", "z", "y", "x"].iter().map(|n| axis_from_name(n)).collect());
    };
    let list = v.as_array().ok_or_else(|| bad(file, "`axes` is not a list"))?;
    let mut axes = Vec::with_capacity(list.len());
    for (i, a) in list.iter().enumerate() {
        let axis = match a {
            // NGFF 0.3: names only.
            Value::String(n) => axis_from_name(n),
            Value::Object(o) => {
                let name = o.get("name").and_then(Value::as_str).ok_or_else(|| bad(file, format!("axes[{i}] has no `name`")))?;
                let kind = match o.get("type").and_then(Value::as_str) {
                    Some("space") => AxisKind::Space,
                    Some("time") => AxisKind::Time,
                    Some("channel") => AxisKind::Channel,
                    Some(_) => AxisKind::Other,
                    None => axis_from_name(name).kind,
                };
                Axis { name: name.to_string(), kind, unit: o.get("unit").and_then(Value::as_str).map(str::to_string) }
            }
            _ => return Err(bad(file, format!("axes[{i}] is neither a name nor an object"))),
        };
        axes.push(axis);
    }
    let space = axes.iter().filter(|a| a.kind == AxisKind::Space).count();
    if !(2..=3).contains(&space) {
        return Err(bad(
            file,
            format!("the image has {space} space axes; vrt reads 2 or 3 (axes {:?})", axes.iter().map(|a| a.name.as_str()).collect::<Vec<_>>()),
        ));
    }
    for k in [AxisKind::Time, AxisKind::Channel] {
        if axes.iter().filter(|a| a.kind == k).count() > 1 {
            return Err(bad(file, format!("more than one {k:?} axis")));
        }
    }
    Ok(axes)
}

fn axis_from_name(n: &str) -> Axis {
    let kind = match n.to_ascii_lowercase().as_str() {
        "x" | "y" | "z" => AxisKind::Space,
        "t" => AxisKind::Time,
        "c" => AxisKind::Channel,
        _ => AxisKind::Other,
    };
    Axis { name: n.to_string(), kind, unit: None }
}

/// `(scale, translation)` of a transform list (identity where absent).
fn parse_transforms(v: Option<&Value>, n: usize, file: &Path, what: &str) -> Result<(Vec<f64>, Vec<f64>), LoadErrorKind> {
    let mut scale = vec![1.0; n];
    let mut translation = vec![0.0; n];
    let Some(v) = v else { return Ok((scale, translation)) };
    let list = v.as_array().ok_or_else(|| bad(file, format!("{what} is not a list")))?;
    let mut seen_translation = false;
    for (i, t) in list.iter().enumerate() {
        let ty = t.get("type").and_then(Value::as_str).ok_or_else(|| bad(file, format!("{what}[{i}] has no `type`")))?;
        let numbers = |key: &str| -> Result<Vec<f64>, LoadErrorKind> {
            if t.get("path").is_some() {
                return Err(LoadErrorKind::Unsupported(format!("{}: {what}[{i}]: a {ty} read from a `path` (only inline values are read)", file.display())));
            }
            let a = t.get(key).and_then(Value::as_array).ok_or_else(|| bad(file, format!("{what}[{i}] ({ty}) has no `{key}` list")))?;
            let xs: Option<Vec<f64>> = a.iter().map(Value::as_f64).collect();
            let xs = xs.ok_or_else(|| bad(file, format!("{what}[{i}].{key} holds a value that is not a number")))?;
            if xs.len() != n {
                return Err(bad(file, format!("{what}[{i}].{key} has {} values for {n} axes", xs.len())));
            }
            if let Some(x) = xs.iter().find(|x| !x.is_finite()) {
                return Err(bad(file, format!("{what}[{i}].{key} holds {x}")));
            }
            Ok(xs)
        };
        match ty {
            "identity" => {}
            "scale" => {
                let s = numbers("scale")?;
                if seen_translation {
                    return Err(bad(file, format!("{what}: a scale after the translation (NGFF allows scale, then translation)")));
                }
                if let Some(x) = s.iter().find(|&&x| x <= 0.0) {
                    return Err(bad(file, format!("{what}[{i}].scale holds {x}; every scale must be positive")));
                }
                scale.iter_mut().zip(&s).for_each(|(a, b)| *a *= b);
            }
            "translation" => {
                let t = numbers("translation")?;
                translation.iter_mut().zip(&t).for_each(|(a, b)| *a += b);
                seen_translation = true;
            }
            other => {
                return Err(LoadErrorKind::Unsupported(format!(
                    "{}: {what}[{i}] has type {other:?} (vrt reads identity, scale and translation)",
                    file.display()
                )))
            }
        }
    }
    Ok((scale, translation))
}

/// The array metadata of a level, as written (`.zarray` or `zarr.json`); transforms unset.
fn read_array_meta(store: &ZarrStore, root: &Path, path: &str, zarr_format: u8) -> Result<Level, LoadErrorKind> {
    let key = format!("{path}/{}", if zarr_format == 3 { "zarr.json" } else { ".zarray" });
    let (m, file) = read_json(store, root, &key)?;
    let m = m.ok_or_else(|| LoadErrorKind::BadHeader(format!("{}: missing (the metadata of dataset {path:?})", file.display())))?;
    let u64s = |v: Option<&Value>, key: &str| -> Result<Vec<u64>, LoadErrorKind> {
        let xs: Option<Vec<u64>> = v.and_then(Value::as_array).map(|a| a.iter().map(Value::as_u64).collect()).unwrap_or(None);
        xs.ok_or_else(|| bad(&file, format!("`{key}` is not a list of non-negative integers")))
    };
    let shape = u64s(m.get("shape"), "shape")?;
    let (chunks, dtype, codecs) = if zarr_format == 3 {
        if m.get("node_type").and_then(Value::as_str) != Some("array") {
            return Err(bad(&file, "not an array (`node_type` is not \"array\")"));
        }
        let grid = m.get("chunk_grid").and_then(|g| g.get("configuration")).and_then(|c| c.get("chunk_shape"));
        let chunks = u64s(grid, "chunk_grid.configuration.chunk_shape")?;
        let dtype = match m.get("data_type") {
            Some(Value::String(s)) => s.clone(),
            Some(Value::Object(o)) => o.get("name").and_then(Value::as_str).unwrap_or("?").to_string(),
            _ => return Err(bad(&file, "no `data_type`")),
        };
        let codecs = m.get("codecs").and_then(Value::as_array).ok_or_else(|| bad(&file, "no `codecs` list"))?;
        (chunks, dtype, codecs.iter().map(v3_codec_name).collect())
    } else {
        let chunks = u64s(m.get("chunks"), "chunks")?;
        let dtype = m.get("dtype").and_then(Value::as_str).ok_or_else(|| bad(&file, "`dtype` is not a string (structured dtypes are not read)"))?.to_string();
        let mut codecs: Vec<String> = Vec::new();
        if let Some(fs) = m.get("filters").and_then(Value::as_array) {
            codecs.extend(fs.iter().map(|f| f.get("id").and_then(Value::as_str).unwrap_or("?").to_string()));
        }
        match m.get("compressor") {
            None | Some(Value::Null) => codecs.push("raw".into()),
            Some(c) => codecs.push(c.get("id").and_then(Value::as_str).unwrap_or("?").to_string()),
        }
        (chunks, dtype, codecs)
    };
    if chunks.len() != shape.len() {
        return Err(bad(&file, format!("chunk shape {chunks:?} does not match the array shape {shape:?}")));
    }
    Ok(Level { path: path.to_string(), shape, chunks, dtype, codecs, scale: Vec::new(), translation: Vec::new() })
}

/// A v3 codec's name; a sharding codec lists its inner codecs: `sharding_indexed[bytes, zstd]`.
fn v3_codec_name(c: &Value) -> String {
    let name = c.get("name").and_then(Value::as_str).unwrap_or("?");
    match c.get("configuration").and_then(|k| k.get("codecs")).and_then(Value::as_array) {
        Some(inner) if name == "sharding_indexed" => format!("sharding_indexed[{}]", inner.iter().map(v3_codec_name).collect::<Vec<_>>().join(", ")),
        _ => name.to_string(),
    }
}
