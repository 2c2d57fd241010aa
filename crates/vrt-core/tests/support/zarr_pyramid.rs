//! The subsampled OME-Zarr pyramid the zarr tests of vrt-core write (io_zarr_http.rs,
//! io_zarr_stream.rs): Zarr v2, raw little-endian u16 chunks, 3 levels; level 0 is N^3 in
//! chunks of C0^3, level l holds the field at level-0 index 2^l i in chunks C0 / 2^l.

use std::path::Path;

pub const N: u64 = 8;
pub const C0: u64 = 4;

pub fn field(i: u64, j: u64, k: u64) -> u16 {
    (i + 10 * j + 100 * k) as u16
}

/// Levels of 8, 4, 2 voxels a side (chunks 4, 2, 1), scales `scale(l)` on every axis.
pub fn write_pyramid(root: &Path, scale: impl Fn(u32) -> f64) {
    std::fs::create_dir_all(root).unwrap();
    std::fs::write(root.join(".zgroup"), r#"{"zarr_format": 2}"#).unwrap();
    let axes = r#"[{"name": "z", "type": "space"}, {"name": "y", "type": "space"}, {"name": "x", "type": "space"}]"#;
    let ds: Vec<String> =
        (0..3).map(|l| format!(r#"{{"path": "{l}", "coordinateTransformations": [{{"type": "scale", "scale": [{s}, {s}, {s}]}}]}}"#, s = scale(l))).collect();
    std::fs::write(root.join(".zattrs"), format!(r#"{{"multiscales": [{{"version": "0.4", "axes": {axes}, "datasets": [{}]}}]}}"#, ds.join(", "))).unwrap();
    for l in 0..3u32 {
        let f = 1u64 << l;
        let (n, c) = (N / f, C0 / f);
        let dir = root.join(l.to_string());
        std::fs::create_dir_all(&dir).unwrap();
        let meta = format!(
            r#"{{"zarr_format": 2, "shape": [{n}, {n}, {n}], "chunks": [{c}, {c}, {c}], "dtype": "<u2", "compressor": null, "fill_value": 0, "order": "C", "filters": null}}"#
        );
        std::fs::write(dir.join(".zarray"), meta).unwrap();
        for (ck, cj, ci) in (0..n / c).flat_map(|a| (0..n / c).flat_map(move |b| (0..n / c).map(move |d| (a, b, d)))) {
            let mut bytes = Vec::new();
            for k in ck * c..(ck + 1) * c {
                for j in cj * c..(cj + 1) * c {
                    for i in ci * c..(ci + 1) * c {
                        bytes.extend_from_slice(&field(i * f, j * f, k * f).to_le_bytes());
                    }
                }
            }
            std::fs::write(dir.join(format!("{ck}.{cj}.{ci}")), bytes).unwrap();
        }
    }
}
