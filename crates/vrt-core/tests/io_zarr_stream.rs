//! Opening an OME-Zarr for streaming from its own levels (`io::zarr::levels`), without a GPU: a
//! 3-level pyramid written here (Zarr v2, raw little-endian u16 chunks; level l holds the field
//! at level-0 index 2^l i) opens as its coarsest level placed over level 0's box, and
//! `Volume::levels` reads any block of any level equal to the field. Over HTTP (a test server on
//! 127.0.0.1) a level-0 chunk answering 404 and one stalling past a 0.3 s timeout are refilled
//! from level 1 and named in the source's warnings; the read does not hang. A pyramid whose
//! levels do not halve is refused naming the level and the axis. A scene file's `storage =
//! "streamed"` opens the same way and is saved back.

#[path = "support/http_server.rs"]
mod http_server;
#[path = "support/zarr_pyramid.rs"]
mod zarr_pyramid;

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use http_server::{serve, Rule};
use vrt_core::io::zarr::ZarrOptions;
use vrt_core::io::{load_volume_with, LoadOptions};
use vrt_core::VoxelData;
use zarr_pyramid::{field, write_pyramid, C0, N};

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("vrt-zarr-stream-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn opts() -> LoadOptions {
    LoadOptions { zarr: ZarrOptions { stream: true, http_timeout: Some(Duration::from_millis(300)), ..Default::default() }, ..Default::default() }
}

fn u16s(d: VoxelData) -> Vec<u16> {
    match d {
        VoxelData::U16(v) => v,
        _ => panic!("u16 expected"),
    }
}

#[test]
fn opens_the_coarsest_level_and_reads_blocks_of_every_level() {
    let root = tmp("local").join("field.zarr");
    write_pyramid(&root, |l| (1u32 << l) as f64);
    let v = load_volume_with(&root, &opts()).expect("open");
    assert_eq!(v.dims, [2, 2, 2], "the coarsest level in memory");
    let want: Vec<u16> = (0..8u64).map(|i| field(4 * (i & 1), 4 * ((i >> 1) & 1), 4 * (i >> 2))).collect();
    assert_eq!(u16s(v.data.clone()), want, "its voxels are the file's level 2");
    let l = v.levels.clone().expect("levels");
    assert_eq!(l.level_dims(), &[[8; 3], [4; 3], [2; 3]]);
    // Level 0's box: voxel centres at 0..7 (scale 1, no translation), so [-0.5, 7.5] per axis.
    let m = v.unit_to_world();
    assert!((m.transform_point3(glam::Vec3::ZERO) - glam::Vec3::splat(-0.5)).length() < 1e-6);
    assert!((m.transform_point3(glam::Vec3::ONE) - glam::Vec3::splat(7.5)).length() < 1e-6);
    assert_eq!(vrt_core::pyramid::finest_axes(&v), glam::Mat3::IDENTITY, "level 0's voxel");
    assert_eq!(vrt_core::precision::atlas_value_range(&v), (0.0, 65535.0), "u16 texels span the type");
    // A block across chunk edges at every level.
    for (lev, lo, hi) in [(0usize, [3u32, 1, 2], [7u32, 6, 5]), (1, [1, 0, 1], [4, 3, 3]), (2, [0, 0, 0], [2, 2, 2])] {
        let got = u16s(l.read(lev, lo, hi).expect("read"));
        let f = 1u64 << lev;
        let mut want = Vec::new();
        for k in lo[2]..hi[2] {
            for j in lo[1]..hi[1] {
                for i in lo[0]..hi[0] {
                    want.push(field(i as u64 * f, j as u64 * f, k as u64 * f));
                }
            }
        }
        assert_eq!(got, want, "level {lev} block {lo:?}..{hi:?}");
    }
    assert!(l.take_warnings().is_empty());
    let ms = vrt_core::io::zarr::read_pyramid(&root).unwrap();
    assert!(vrt_core::io::zarr::levels::describe_streaming(&ms).starts_with("from its 3 levels with --bricks streamed"));
}

#[test]
fn over_http_a_404_and_a_stalled_chunk_are_refilled_and_named() {
    let root = tmp("http").join("field.zarr");
    write_pyramid(&root, |l| (1u32 << l) as f64);
    let rules = vec![("/field.zarr/0/0.0.1".to_string(), Rule::NotFound), ("/field.zarr/0/1.1.0".to_string(), Rule::Stall(Duration::from_secs(3)))];
    let server = serve(root.parent().unwrap(), rules);
    let url = format!("{}/field.zarr", server.base);
    let v = load_volume_with(Path::new(&url), &opts()).expect("open over HTTP");
    let l = v.levels.clone().expect("levels");
    let t = Instant::now();
    let got = u16s(l.read(0, [0; 3], [8; 3]).expect("level 0 whole, holes refilled"));
    let secs = t.elapsed().as_secs_f64();
    assert!(secs < 2.5, "the read took {secs} s");
    let (mut exact, mut refilled) = (0, 0);
    for k in 0..N {
        for j in 0..N {
            for i in 0..N {
                let chunk = (k / C0, j / C0, i / C0);
                let g = got[(i + N * (j + N * k)) as usize];
                if chunk == (0, 0, 1) || chunk == (1, 1, 0) {
                    // Refilled from level 1: the field at an even level-0 index.
                    assert!(g.is_multiple_of(2) && (g / 10).is_multiple_of(2) && (g / 100).is_multiple_of(2), "voxel {i},{j},{k}: {g}");
                    refilled += 1;
                } else {
                    assert_eq!(g, field(i, j, k), "voxel {i},{j},{k}");
                    exact += 1;
                }
            }
        }
    }
    assert_eq!((exact, refilled), (6 * 64, 2 * 64));
    let w = l.take_warnings().join("\n");
    assert!(w.contains(&format!("{url}/0/0.0.1")) && w.contains("HTTP 404"), "{w}");
    assert!(w.contains(&format!("{url}/0/1.1.0")) && w.contains("timeout"), "{w}");
}

#[test]
fn levels_that_do_not_halve_are_refused_naming_the_level() {
    let root = tmp("ratio").join("field.zarr");
    write_pyramid(&root, |l| [1.0, 3.0, 6.0][l as usize]);
    let e = load_volume_with(&root, &opts()).unwrap_err().to_string();
    assert!(e.contains("level 1") && e.contains("scale ratio 3") && e.contains("--zarr-level"), "{e}");
    let ms = vrt_core::io::zarr::read_pyramid(&root).unwrap();
    assert!(vrt_core::io::zarr::levels::describe_streaming(&ms).starts_with("not from its levels: level 1"));
    // Loading one level whole still works.
    let mut o = opts();
    o.zarr.level = Some(1);
    assert_eq!(load_volume_with(&root, &o).expect("one level").dims, [4; 3]);
}

#[test]
fn a_scene_file_streams_with_storage_streamed_and_saves_it_back() {
    let dir = tmp("scene");
    write_pyramid(&dir.join("field.zarr"), |l| (1u32 << l) as f64);
    let text = "[[volumes]]\nfile = \"field.zarr\"\nstorage = \"streamed\"\n";
    let scene = vrt_core::scene_file::load_scene_str(text, &dir, Path::new("t.toml")).unwrap();
    let v = &scene.volumes[0];
    assert!(v.levels.is_some() && v.dims == [2; 3], "the coarsest level, finer ones on demand");
    let saved = vrt_core::scene_file::scene_to_string(&scene, &dir, Path::new("t.toml")).unwrap();
    assert!(saved.contains("storage = \"streamed\"") && !saved.contains("level ="), "{saved}");
    let bad = vrt_core::scene_file::load_scene_str("[[volumes]]\nfile = \"field.zarr\"\nstorage = \"dense\"\n", &dir, Path::new("t.toml"));
    assert!(bad.unwrap_err().to_string().contains("storage \"dense\""));
    let _ = std::fs::remove_dir_all(&dir);
}
