//! OME-Zarr pyramids written here (metadata JSON by hand, chunks with `zarrs`' writer) from a
//! known field, then read back: every level's values and placement, the channel and time
//! selection, the default level under a budget, `vrt info`'s text, fill values for missing
//! chunks, and errors that name the bad file.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use serde_json::json;
use vrt_core::io::zarr::{Channel, ZarrOptions};
use vrt_core::io::{load_volume_with, LoadOptions};
use vrt_core::{VolumeFileFormat, VoxelData};

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("vrt-io-zarr-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Level-0 grid (x, y, z) and chunk shape (z, y, x): partial edge chunks on every axis.
const N0: [u64; 3] = [13, 11, 9];
const CHUNK: [u64; 3] = [4, 5, 3];
/// Level-0 voxel size (x, y, z) and centre of voxel 0.
const S0: [f64; 3] = [0.5, 0.25, 2.0];
const T0: [f64; 3] = [-3.0, 1.5, 10.0];

/// The field at level-0 index (i, j, k), channel c, time t.
fn field(i: u64, j: u64, k: u64, c: u64, t: u64) -> f64 {
    (i + 10 * j + 100 * k + 1000 * c + 2000 * t) as f64
}

#[derive(Clone, Copy, PartialEq)]
enum Ty {
    U16,
    F32,
}

struct Spec {
    v3: bool,
    ty: Ty,
    /// Zarr v2 compressor id / v3 bytes-to-bytes codec name, or "raw".
    codec: &'static str,
    channels: u64,
    times: u64,
    levels: u32,
    fill: f64,
}

/// Writes the pyramid: level l subsamples level 0 by 2^l (voxel 2^l * i of level 0), so its
/// scale is 2^l times level 0's and its translation is level 0's.
fn write_pyramid(root: &Path, s: &Spec) {
    std::fs::create_dir_all(root).unwrap();
    let mut axes = Vec::new();
    if s.times > 1 {
        axes.push(json!({"name": "t", "type": "time", "unit": "second"}));
    }
    if s.channels > 1 {
        axes.push(json!({"name": "c", "type": "channel"}));
    }
    for n in ["z", "y", "x"] {
        axes.push(json!({"name": n, "type": "space", "unit": "micrometer"}));
    }
    let lead = axes.len() - 3;
    let mut datasets = Vec::new();
    for l in 0..s.levels {
        let f = (1u64 << l) as f64;
        let mut scale = vec![1.0; lead];
        scale.extend([S0[2] * f, S0[1] * f, S0[0] * f]);
        let mut tr = vec![0.0; lead];
        tr.extend([T0[2], T0[1], T0[0]]);
        datasets.push(json!({"path": l.to_string(), "coordinateTransformations": [
            {"type": "scale", "scale": scale}, {"type": "translation", "translation": tr}]}));
        write_level(root, s, l, lead);
    }
    let ms = json!({"version": if s.v3 { "0.5" } else { "0.4" }, "name": "field", "axes": axes, "datasets": datasets});
    let labels: Vec<_> = (0..s.channels).map(|c| json!({"label": format!("ch{c}")})).collect();
    if s.v3 {
        let mut ome = json!({"version": "0.5", "multiscales": [ms]});
        if s.channels > 1 {
            ome["omero"] = json!({"channels": labels});
        }
        let g = json!({"zarr_format": 3, "node_type": "group", "attributes": {"ome": ome}});
        std::fs::write(root.join("zarr.json"), g.to_string()).unwrap();
    } else {
        std::fs::write(root.join(".zgroup"), json!({"zarr_format": 2}).to_string()).unwrap();
        let mut a = json!({"multiscales": [ms]});
        if s.channels > 1 {
            a["omero"] = json!({"channels": labels});
        }
        std::fs::write(root.join(".zattrs"), a.to_string()).unwrap();
    }
}

fn level_dims(l: u32) -> [u64; 3] {
    N0.map(|n| n.div_ceil(1 << l))
}

fn write_level(root: &Path, s: &Spec, l: u32, lead: usize) {
    let dir = root.join(l.to_string());
    std::fs::create_dir_all(&dir).unwrap();
    let [nx, ny, nz] = level_dims(l);
    let mut shape: Vec<u64> = Vec::new();
    if s.times > 1 {
        shape.push(s.times);
    }
    if s.channels > 1 {
        shape.push(s.channels);
    }
    shape.extend([nz, ny, nx]);
    let mut chunks = vec![1u64; lead];
    chunks.extend(CHUNK);
    let fill = if s.ty == Ty::U16 { json!(s.fill as u16) } else { json!(s.fill) };
    if s.v3 {
        let mut codecs = vec![json!({"name": "bytes", "configuration": {"endian": "little"}})];
        match s.codec {
            "raw" => {}
            // Shards of the chunk shape, each of two inner chunks along z, with a crc32c index.
            "sharding" => {
                let mut inner = vec![1u64; lead];
                inner.extend([CHUNK[0] / 2, CHUNK[1], CHUNK[2]]);
                let zstd = json!({"name": "zstd", "configuration": {"level": 3, "checksum": false}});
                let conf = json!({"chunk_shape": inner, "codecs": [codecs[0].clone(), zstd],
                    "index_codecs": [codecs[0].clone(), {"name": "crc32c"}], "index_location": "end"});
                codecs = vec![json!({"name": "sharding_indexed", "configuration": conf})];
            }
            "zstd" => codecs.push(json!({"name": "zstd", "configuration": {"level": 3, "checksum": false}})),
            c => codecs.push(json!({"name": c, "configuration": {"level": 5}})),
        }
        let m = json!({"zarr_format": 3, "node_type": "array", "shape": shape,
            "data_type": if s.ty == Ty::U16 { "uint16" } else { "float32" },
            "chunk_grid": {"name": "regular", "configuration": {"chunk_shape": chunks}},
            "chunk_key_encoding": {"name": "default", "configuration": {"separator": "/"}},
            "fill_value": fill, "codecs": codecs});
        std::fs::write(dir.join("zarr.json"), m.to_string()).unwrap();
    } else {
        let compressor = match s.codec {
            "raw" => json!(null),
            c => json!({"id": c, "level": 3}),
        };
        let m = json!({"zarr_format": 2, "shape": shape, "chunks": chunks,
            "dtype": if s.ty == Ty::U16 { "<u2" } else { "<f4" }, "compressor": compressor,
            "fill_value": fill, "order": "C", "filters": null, "dimension_separator": "/"});
        std::fs::write(dir.join(".zarray"), m.to_string()).unwrap();
    }
    let store = Arc::new(zarrs::filesystem::FilesystemStore::new(root).unwrap());
    let array = zarrs::array::Array::open(store, &format!("/{l}")).unwrap();
    let f = 1u64 << l;
    let mut vals = Vec::new();
    for t in 0..s.times {
        for c in 0..s.channels {
            for k in 0..nz {
                for j in 0..ny {
                    for i in 0..nx {
                        vals.push(field(i * f, j * f, k * f, c, t));
                    }
                }
            }
        }
    }
    let ranges: Vec<std::ops::Range<u64>> = shape.iter().map(|&n| 0..n).collect();
    match s.ty {
        Ty::U16 => array.store_array_subset(&ranges, vals.iter().map(|&v| v as u16).collect::<Vec<u16>>()).unwrap(),
        Ty::F32 => array.store_array_subset(&ranges, vals.iter().map(|&v| v as f32).collect::<Vec<f32>>()).unwrap(),
    }
}

fn opts(level: Option<usize>, channel: Option<Channel>, time: Option<u64>) -> LoadOptions {
    LoadOptions { zarr: ZarrOptions { level, channel, time, level_budget: None, ..Default::default() }, ..Default::default() }
}

fn values(d: &VoxelData) -> Vec<f64> {
    match d {
        VoxelData::U16(v) => v.iter().map(|&x| x as f64).collect(),
        VoxelData::F32(v) => v.iter().map(|&x| x as f64).collect(),
        _ => panic!("unexpected voxel type"),
    }
}

/// Every voxel of the loaded level equals the field at the level-0 index its world position
/// maps back to (which checks the placement too), or `fill` where `hole(level-0 index)`.
fn check_level(root: &Path, l: u32, c: u64, t: u64, o: &LoadOptions, hole: impl Fn([u64; 3]) -> bool, fill: f64) {
    let v = load_volume_with(root, o).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(v.dims, level_dims(l).map(|d| d as u32), "level {l} dims");
    let vals = values(&v.data);
    let [nx, ny, _] = v.dims.map(|d| d as usize);
    for (n, &got) in vals.iter().enumerate() {
        let idx = [n % nx, (n / nx) % ny, n / (nx * ny)];
        let p = v.origin.as_dvec3() + v.axes.as_dmat3() * glam::DVec3::new(idx[0] as f64, idx[1] as f64, idx[2] as f64);
        let back: [f64; 3] = std::array::from_fn(|a| (p[a] - T0[a]) / S0[a]);
        let i0 = back.map(|b| b.round() as u64);
        for a in 0..3 {
            assert!((back[a] - i0[a] as f64).abs() < 1e-4, "level {l} voxel {idx:?}: world {p} is not on a level-0 voxel");
        }
        let want = if hole(i0) { fill } else { field(i0[0], i0[1], i0[2], c, t) };
        assert_eq!(got, want, "level {l} voxel {idx:?} (level-0 index {i0:?}), channel {c}, time {t}");
    }
}

#[test]
fn pyramids_v2_and_v3_read_back_at_every_level() {
    let cases = [
        ("v2-u16-zstd", Spec { v3: false, ty: Ty::U16, codec: "zstd", channels: 2, times: 1, levels: 3, fill: 0.0 }),
        ("v2-f32-raw", Spec { v3: false, ty: Ty::F32, codec: "raw", channels: 1, times: 1, levels: 2, fill: 0.0 }),
        ("v3-u16-gzip", Spec { v3: true, ty: Ty::U16, codec: "gzip", channels: 2, times: 2, levels: 2, fill: 0.0 }),
        ("v3-f32-zstd", Spec { v3: true, ty: Ty::F32, codec: "zstd", channels: 1, times: 1, levels: 3, fill: 0.0 }),
        ("v3-u16-sharded", Spec { v3: true, ty: Ty::U16, codec: "sharding", channels: 2, times: 1, levels: 2, fill: 0.0 }),
    ];
    for (name, s) in &cases {
        let root = tmp(name).join("img.zarr");
        write_pyramid(&root, s);
        for l in 0..s.levels {
            for c in 0..s.channels {
                for t in 0..s.times {
                    let ch = if c == 1 { Some(Channel::Label("ch1".into())) } else { Some(Channel::Index(c)) };
                    let o = opts(Some(l as usize), ch.filter(|_| s.channels > 1), Some(t).filter(|_| s.times > 1));
                    check_level(&root, l, c, t, &o, |_| false, 0.0);
                }
            }
        }
        let v = load_volume_with(&root, &opts(Some(1), None, None)).unwrap();
        assert!(matches!(v.file_format, VolumeFileFormat::Zarr(z) if z.level == 1 && z.levels == s.levels && !z.auto_level), "{name}: {:?}", v.file_format);
        assert_eq!(v.name, "img");
        assert!(v.format.contains(&format!("Zarr v{}", if s.v3 { 3 } else { 2 })), "{name}: {}", v.format);
        // `vrt info` names every level with its shape.
        let text = vrt_core::info::describe_file(&root).unwrap();
        for l in 0..s.levels {
            let [nx, ny, nz] = level_dims(l);
            assert!(text.contains(&format!("level {l} (\"{l}\"): shape ")), "{name}: {text}");
            assert!(text.contains(&format!("{nz} x {ny} x {nx}, ")), "{name}: level {l} shape missing in\n{text}");
        }
        assert!(text.contains(s.codec), "{name}: {text}");
        let _ = std::fs::remove_dir_all(root.parent().unwrap());
    }
}

#[test]
fn default_level_is_the_finest_within_the_budget() {
    let root = tmp("budget").join("img.zarr");
    write_pyramid(&root, &Spec { v3: true, ty: Ty::U16, codec: "zstd", channels: 1, times: 1, levels: 3, fill: 0.0 });
    // Level 0: 13*11*9*2 = 2574 bytes, level 1: 7*6*5*2 = 420, level 2: 4*3*3*2 = 72.
    let mut o = opts(None, None, None);
    let v = load_volume_with(&root, &o).unwrap();
    assert!(matches!(v.file_format, VolumeFileFormat::Zarr(z) if z.level == 0 && z.auto_level));
    o.zarr.level_budget = Some(2000);
    let v = load_volume_with(&root, &o).unwrap();
    assert!(matches!(v.file_format, VolumeFileFormat::Zarr(z) if z.level == 1 && z.auto_level), "{:?}", v.file_format);
    assert!(v.format.contains("level 1 of 3") && v.format.contains("level 0 needs 2.5 KiB"), "{}", v.format);
    check_level(&root, 1, 0, 0, &o, |_| false, 0.0);
    // The host cap counts as well.
    let o2 = LoadOptions { max_bytes: 100, ..opts(None, None, None) };
    assert!(matches!(load_volume_with(&root, &o2).unwrap().file_format, VolumeFileFormat::Zarr(z) if z.level == 2));
    let o3 = LoadOptions { max_bytes: 50, ..opts(None, None, None) };
    let e = load_volume_with(&root, &o3).unwrap_err().to_string();
    assert!(e.contains("img.zarr") && e.contains("coarsest level (2) needs 72 bytes"), "{e}");
    let e = load_volume_with(&root, &opts(Some(3), None, None)).unwrap_err().to_string();
    assert!(e.contains("level 3 asked for, but the image has 3 levels"), "{e}");
    let _ = std::fs::remove_dir_all(root.parent().unwrap());
}

#[test]
fn a_missing_chunk_is_the_fill_value() {
    for v3 in [false, true] {
        let root = tmp(&format!("fill-{v3}")).join("img.zarr");
        write_pyramid(&root, &Spec { v3, ty: Ty::U16, codec: "zstd", channels: 1, times: 1, levels: 1, fill: 42.0 });
        // Chunk (z, y, x) = (1, 0, 2) of 4 x 5 x 3 voxels: z 4..8, y 0..5, x 6..9.
        let key = if v3 { "0/c/1/0/2" } else { "0/1/0/2" };
        std::fs::remove_file(root.join(key)).unwrap();
        let hole = |i: [u64; 3]| (6..9).contains(&i[0]) && (0..5).contains(&i[1]) && (4..8).contains(&i[2]);
        check_level(&root, 0, 0, 0, &opts(Some(0), None, None), hole, 42.0);
        let _ = std::fs::remove_dir_all(root.parent().unwrap());
    }
}

#[test]
fn bad_files_give_errors_naming_them() {
    let d = tmp("bad");
    let spec = |v3| Spec { v3, ty: Ty::U16, codec: "zstd", channels: 1, times: 1, levels: 2, fill: 0.0 };
    let err = |root: &Path, o: &LoadOptions| load_volume_with(root, o).unwrap_err().to_string();
    // A corrupt chunk: named with its file.
    for v3 in [false, true] {
        let root = d.join(format!("corrupt-{v3}.zarr"));
        write_pyramid(&root, &spec(v3));
        let key = if v3 { "1/c/1/1/0" } else { "1/1/1/0" };
        std::fs::write(root.join(key), b"this is not zstd data").unwrap();
        let e = err(&root, &opts(Some(1), None, None));
        assert!(e.contains(&root.join(key).display().to_string()) && e.contains("does not decode"), "{e}");
        // The other level still loads.
        check_level(&root, 0, 0, 0, &opts(Some(0), None, None), |_| false, 0.0);
        // A corrupt chunk of level 0 (level 1 intact) is a hole refilled from level 1, named
        // in the warnings.
        let root = d.join(format!("corrupt0-{v3}.zarr"));
        write_pyramid(&root, &spec(v3));
        let key0 = if v3 { "0/c/1/1/0" } else { "0/1/1/0" };
        std::fs::write(root.join(key0), b"not zstd either").unwrap();
        let v = load_volume_with(&root, &opts(Some(0), None, None)).unwrap();
        assert_eq!(v.warnings.len(), 1, "{:?}", v.warnings);
        assert!(v.warnings[0].contains(&root.join(key0).display().to_string()) && v.warnings[0].contains("level 1's"), "{:?}", v.warnings);
    }
    // Malformed group metadata.
    let root = d.join("badjson.zarr");
    write_pyramid(&root, &spec(false));
    std::fs::write(root.join(".zattrs"), "{\"multiscales\": [").unwrap();
    let e = err(&root, &LoadOptions::default());
    assert!(e.contains(".zattrs: not valid JSON"), "{e}");
    let root3 = d.join("badjson3.zarr");
    write_pyramid(&root3, &spec(true));
    std::fs::write(root3.join("zarr.json"), "[1, 2").unwrap();
    let e = err(&root3, &LoadOptions::default());
    assert!(e.contains("zarr.json: not valid JSON"), "{e}");
    // A group without multiscales; no metadata at all; an array instead of a group.
    std::fs::write(root.join(".zattrs"), "{\"other\": 1}").unwrap();
    assert!(err(&root, &LoadOptions::default()).contains("no `multiscales` attribute"));
    std::fs::remove_file(root.join(".zattrs")).unwrap();
    assert!(err(&root, &LoadOptions::default()).contains("not an OME-Zarr group"));
    std::fs::write(root3.join("zarr.json"), json!({"zarr_format": 3, "node_type": "array"}).to_string()).unwrap();
    assert!(err(&root3, &LoadOptions::default()).contains("not a group"));
    assert!(err(&d.join("absent.zarr"), &LoadOptions::default()).contains("does not exist"));
    // A level whose array metadata is missing or malformed.
    let root = d.join("badlevel.zarr");
    write_pyramid(&root, &spec(false));
    std::fs::write(root.join("1/.zarray"), "{\"shape\": 5}").unwrap();
    let e = err(&root, &LoadOptions::default());
    assert!(e.contains(&root.join("1/.zarray").display().to_string()) && e.contains("`shape`"), "{e}");
    std::fs::remove_file(root.join("1/.zarray")).unwrap();
    let e = err(&root, &LoadOptions::default());
    assert!(e.contains("1/.zarray: missing"), "{e}");
    // An unsupported codec and data type.
    let root = d.join("codec.zarr");
    write_pyramid(&root, &spec(false));
    let z = root.join("0/.zarray");
    let m: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&z).unwrap()).unwrap();
    let mut blosc = m.clone();
    blosc["compressor"] = json!({"id": "lzma"});
    std::fs::write(&z, blosc.to_string()).unwrap();
    let e = err(&root, &opts(Some(0), None, None));
    assert!(e.contains("unsupported") && e.contains("\"lzma\""), "{e}");
    let mut complex = m.clone();
    complex["dtype"] = json!("<c8");
    std::fs::write(&z, complex.to_string()).unwrap();
    let e = err(&root, &opts(Some(0), None, None));
    assert!(e.contains("data type \"<c8\""), "{e}");
    // Transforms: a non-positive scale, a wrong count, an unknown type.
    let root = d.join("tf.zarr");
    write_pyramid(&root, &spec(false));
    let za = root.join(".zattrs");
    let a: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&za).unwrap()).unwrap();
    for (patch, want) in [
        (json!([{"type": "scale", "scale": [1.0, 0.0, 1.0]}]), "every scale must be positive"),
        (json!([{"type": "scale", "scale": [1.0, 1.0]}]), "has 2 values for 3 axes"),
        (json!([{"type": "affine", "affine": []}]), "type \"affine\""),
    ] {
        let mut b = a.clone();
        b["multiscales"][0]["datasets"][0]["coordinateTransformations"] = patch;
        std::fs::write(&za, b.to_string()).unwrap();
        let e = err(&root, &LoadOptions::default());
        assert!(e.contains(".zattrs") && e.contains(want), "{e}");
    }
    // A channel or time point that is not there.
    let root = d.join("sel.zarr");
    write_pyramid(&root, &Spec { channels: 2, ..spec(true) });
    assert!(err(&root, &opts(None, Some(Channel::Index(2)), None)).contains("channel 2 asked for, but axis \"c\" has 2"));
    assert!(err(&root, &opts(None, Some(Channel::Label("GFP".into())), None)).contains("no channel labelled \"GFP\" (labels: \"ch0\", \"ch1\")"));
    assert!(err(&root, &opts(None, None, Some(1))).contains("no time point axis"));
    let _ = std::fs::remove_dir_all(&d);
}
