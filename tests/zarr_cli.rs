//! The OME-Zarr flags of the CLI, without a GPU: `vrt info x.zarr` lists every level and the one
//! a render would load (also under `--zarr-budget`), and `--zarr-level` / `--zarr-channel` pick
//! what the scene gets. The pyramid is written by hand: Zarr v2 with uncompressed chunks
//! (little-endian u16 in C order), the layout the spec defines.

#[path = "../crates/vrt-core/tests/support/http_server.rs"]
mod http_server;

use std::path::Path;

use clap::Parser;

/// Writes a 2-level (c, z, y, x) pyramid, 2 channels, level 1 taking every second voxel of
/// level 0; value = x + 10 y + 100 z + 1000 c at level-0 indices. One chunk per level.
fn write_pyramid(root: &Path, n: [u64; 3]) {
    std::fs::create_dir_all(root).unwrap();
    std::fs::write(root.join(".zgroup"), r#"{"zarr_format": 2}"#).unwrap();
    let axes = r#"[{"name": "c", "type": "channel"}, {"name": "z", "type": "space"}, {"name": "y", "type": "space"}, {"name": "x", "type": "space"}]"#;
    let ds = |l: u32| format!(r#"{{"path": "{l}", "coordinateTransformations": [{{"type": "scale", "scale": [1, {s}, {s}, {s}]}}]}}"#, s = 1u32 << l);
    let attrs = format!(r#"{{"multiscales": [{{"version": "0.4", "axes": {axes}, "datasets": [{}, {}]}}]}}"#, ds(0), ds(1));
    std::fs::write(root.join(".zattrs"), attrs).unwrap();
    for l in 0..2u32 {
        let f = 1u64 << l;
        let [nx, ny, nz] = n.map(|d| d.div_ceil(f));
        let dir = root.join(l.to_string());
        std::fs::create_dir_all(&dir).unwrap();
        let meta = format!(
            r#"{{"zarr_format": 2, "shape": [2, {nz}, {ny}, {nx}], "chunks": [2, {nz}, {ny}, {nx}], "dtype": "<u2", "compressor": null, "fill_value": 0, "order": "C", "filters": null}}"#
        );
        std::fs::write(dir.join(".zarray"), meta).unwrap();
        let mut bytes = Vec::new();
        for c in 0..2 {
            for k in 0..nz {
                for j in 0..ny {
                    for i in 0..nx {
                        bytes.extend_from_slice(&((i * f + 10 * j * f + 100 * k * f + 1000 * c) as u16).to_le_bytes());
                    }
                }
            }
        }
        std::fs::write(dir.join("0.0.0.0"), bytes).unwrap();
    }
}

fn vrt_info(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_vrt")).arg("info").args(args).output().unwrap()
}

fn info(args: &[&str]) -> String {
    let out = vrt_info(args);
    assert!(out.status.success(), "vrt info {args:?}: {}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stdout).unwrap()
}

#[test]
fn info_lists_the_levels_and_the_flags_pick_level_and_channel() {
    let dir = std::env::temp_dir().join(format!("vrt-zarr-cli-{}", std::process::id()));
    let root = dir.join("field.zarr");
    write_pyramid(&root, [10, 6, 5]);
    let p = root.to_str().unwrap();
    let text = info(&[p]);
    assert!(text.contains("OME-Zarr 0.4 (Zarr v2)"), "{text}");
    assert!(text.contains("level 0 (\"0\"): shape 2 x 5 x 6 x 10, <u2, chunks 2 x 5 x 6 x 10, voxel 1 x 1 x 1"), "{text}");
    assert!(text.contains("level 1 (\"1\"): shape 2 x 3 x 3 x 5, <u2, chunks 2 x 3 x 3 x 5, voxel 2 x 2 x 2"), "{text}");
    assert!(text.contains("channels:    2") && text.contains("loads:       level 0"), "{text}");
    // Level 0's block is 10*6*5*2 = 600 bytes, level 1's 5*3*3*2 = 90.
    let text = info(&[p, "--zarr-budget", "500"]);
    assert!(text.contains("loads:       level 1 (level 1 of 2 (90 bytes): the finest within the 500 bytes load budget (level 0 needs 600 bytes)"), "{text}");
    let cli = vrt::cli::Cli::try_parse_from(["vrt", "info", p, "--zarr-level", "1", "--zarr-channel", "1"]).unwrap();
    let vrt::cli::Command::Info(a) = cli.command else { panic!("not info") };
    let scene = vrt::cli::render::scene_from_inputs(&a.files, &a.raw).unwrap();
    let v = &scene.volumes[0];
    assert_eq!(v.dims, [5, 3, 3]);
    let vrt::VoxelData::U16(d) = &v.data else { panic!("u16 expected") };
    // Voxel (i, j, k) of level 1 is level-0 voxel (2i, 2j, 2k), channel 1.
    let (i, j, k) = (1, 2, 1);
    assert_eq!(d[i + 5 * (j + 3 * k)], (2 * i + 10 * 2 * j + 100 * 2 * k + 1000) as u16);
    assert_eq!(v.axes.x_axis.x, 2.0);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn info_and_inputs_read_a_url_and_a_missing_url_is_an_error_naming_it() {
    let dir = std::env::temp_dir().join(format!("vrt-zarr-cli-http-{}", std::process::id()));
    write_pyramid(&dir.join("field.zarr"), [10, 6, 5]);
    let server = http_server::serve(&dir, Vec::new());
    let url = format!("{}/field.zarr", server.base);
    let text = info(&[&url, "--http-timeout", "2"]);
    assert!(text.contains(&format!("file:        {url}")) && text.contains("OME-Zarr 0.4 (Zarr v2)"), "{text}");
    assert!(text.contains("level 1 (\"1\"): shape 2 x 3 x 3 x 5, <u2, chunks 2 x 3 x 3 x 5, voxel 2 x 2 x 2"), "{text}");
    let cli = vrt::cli::Cli::try_parse_from(["vrt", "info", &url, "--zarr-level", "1", "--zarr-channel", "1"]).unwrap();
    let vrt::cli::Command::Info(a) = cli.command else { panic!("not info") };
    let scene = vrt::cli::render::scene_from_inputs(&a.files, &a.raw).unwrap();
    let vrt::VoxelData::U16(d) = &scene.volumes[0].data else { panic!("u16 expected") };
    assert_eq!(d[1 + 5 * (2 + 3)], (2 + 10 * 2 * 2 + 100 * 2 + 1000) as u16);
    let missing = format!("{}/nothing.zarr", server.base);
    let out = vrt_info(&[&missing]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains(&format!("{missing}/.zattrs")) && err.contains("not an OME-Zarr group"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}
