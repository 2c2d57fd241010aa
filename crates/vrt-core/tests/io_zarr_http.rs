//! OME-Zarr over HTTP: a pyramid written here (Zarr v2, raw little-endian u16 chunks, the
//! layout the spec defines) served from 127.0.0.1 by a tiny test server, with one chunk that
//! answers 404 and one that stalls past a 0.3 s timeout. The load completes; those chunks hold
//! the coarser level's values (nearest voxel by world position, the rule of
//! `io/zarr/holes.rs`), the warnings name both; every other voxel equals the field exactly. A
//! group whose metadata is missing or malformed, and a failed chunk of the coarsest level, are
//! errors naming the URL.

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
use zarr_pyramid::{field, C0, N};

/// The shared pyramid with scales 1, 2, 4.
fn write_pyramid(root: &Path) {
    zarr_pyramid::write_pyramid(root, |l| (1u32 << l) as f64);
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("vrt-zarr-http-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// Index at level l+1 of index i at level l (scales 2^l, translations 0): round(i / 2), clamped.
fn coarser(i: u64, n_coarse: u64) -> u64 {
    ((i as f64 / 2.0 + 0.5).floor() as u64).min(n_coarse - 1)
}

fn opts(level: Option<usize>) -> LoadOptions {
    LoadOptions { zarr: ZarrOptions { level, http_timeout: Some(Duration::from_millis(300)), ..Default::default() }, ..Default::default() }
}

fn u16s(d: &VoxelData) -> &[u16] {
    match d {
        VoxelData::U16(v) => v,
        _ => panic!("u16 expected"),
    }
}

#[test]
fn a_404_and_a_stalled_chunk_are_refilled_from_the_coarser_levels_and_named() {
    let root = tmp("holes").join("field.zarr");
    write_pyramid(&root);
    // Level 0 chunk (z 0, y 0, x 1) answers 404; level 1's chunk under it too (so it comes
    // from level 2); level 0 chunk (1, 1, 0) stalls 3 s, ten times the timeout.
    let rules = vec![
        ("/field.zarr/0/0.0.1".to_string(), Rule::NotFound),
        ("/field.zarr/1/0.0.1".to_string(), Rule::NotFound),
        ("/field.zarr/0/1.1.0".to_string(), Rule::Stall(Duration::from_secs(3))),
    ];
    let server = serve(root.parent().unwrap(), rules);
    let url = format!("{}/field.zarr", server.base);
    let t = Instant::now();
    let v = load_volume_with(Path::new(&url), &opts(None)).unwrap();
    let secs = t.elapsed().as_secs_f64();
    assert!(secs < 2.5, "the load took {secs} s: the stalled chunk was waited for more than about once");
    assert_eq!(v.dims, [8, 8, 8]);
    let d = u16s(&v.data);
    let (mut exact, mut from1, mut from2) = (0, 0, 0);
    for k in 0..N {
        for j in 0..N {
            for i in 0..N {
                let got = d[(i + N * (j + N * k)) as usize];
                let chunk = (k / C0, j / C0, i / C0);
                let want = if chunk == (0, 0, 1) {
                    // Level 0 -> level 1 (4^3, chunks 2^3); where that level-1 voxel lies in
                    // its failed chunk (0, 0, 1), level 1 -> level 2 (2^3).
                    let c1 = [k, j, i].map(|x| coarser(x, 4));
                    if c1.map(|x| x / 2) == [0, 0, 1] {
                        from2 += 1;
                        let c2 = c1.map(|x| coarser(x, 2) * 4);
                        field(c2[2], c2[1], c2[0])
                    } else {
                        from1 += 1;
                        field(c1[2] * 2, c1[1] * 2, c1[0] * 2)
                    }
                } else if chunk == (1, 1, 0) {
                    let c1 = |x: u64| coarser(x, 4) * 2;
                    from1 += 1;
                    field(c1(i), c1(j), c1(k))
                } else {
                    exact += 1;
                    field(i, j, k)
                };
                assert_eq!(got, want, "voxel ({i}, {j}, {k}) in chunk {chunk:?}");
            }
        }
    }
    // Chunk (0, 0, 1): x 4..8 -> level-1 x 2, 3, 3, 3 (all in its chunk x 1); y, z 0..4 ->
    // 0, 1, 1, 2 (3 of 4 in its chunk 0): 4 * 3 * 3 voxels from level 2, 28 from level 1.
    assert_eq!((exact, from1, from2), (6 * 64, 64 + 28, 36));
    let w = v.warnings.join("\n");
    assert_eq!(v.warnings.len(), 3, "{w}");
    assert!(w.contains(&format!("{url}/0/0.0.1")) && w.contains("HTTP 404"), "{w}");
    assert!(w.contains(&format!("{url}/1/0.0.1")), "{w}");
    assert!(w.contains(&format!("{url}/0/1.1.0")) && w.contains("0.3 s HTTP timeout"), "{w}");
    assert!(v.format.contains("3 failed chunks refilled"), "{}", v.format);
    // The stalled chunk was asked for once by the layer read, then failed at once.
    let asked = server.log.lock().unwrap().iter().filter(|p| p.ends_with("/0/1.1.0")).count();
    assert_eq!(asked, 1, "{:?}", server.log.lock().unwrap());
    eprintln!("holes test: load {secs:.2} s");
}

#[test]
fn missing_or_malformed_metadata_and_a_failed_coarsest_chunk_are_errors_naming_the_url() {
    let dir = tmp("errors");
    write_pyramid(&dir.join("field.zarr"));
    std::fs::create_dir_all(dir.join("bad.zarr")).unwrap();
    std::fs::write(dir.join("bad.zarr/.zattrs"), "{\"multiscales\": [").unwrap();
    let server = serve(&dir, vec![("/field.zarr/2/0.0.0".to_string(), Rule::NotFound)]);
    let t = Instant::now();
    let missing = format!("{}/missing.zarr", server.base);
    let e = load_volume_with(Path::new(&missing), &opts(None)).unwrap_err().to_string();
    assert!(e.contains(&format!("{missing}/zarr.json")) && e.contains(&format!("{missing}/.zattrs")) && e.contains("not an OME-Zarr group"), "{e}");
    let bad = format!("{}/bad.zarr", server.base);
    let e = load_volume_with(Path::new(&bad), &opts(None)).unwrap_err().to_string();
    assert!(e.contains(&format!("{bad}/.zattrs")) && e.contains("not valid JSON"), "{e}");
    // Level 2 is the coarsest: its failed chunk cannot be refilled.
    let url = format!("{}/field.zarr", server.base);
    let e = load_volume_with(Path::new(&url), &opts(Some(2))).unwrap_err().to_string();
    assert!(e.contains(&format!("{url}/2/0.0.0")) && e.contains("HTTP 404") && e.contains("no coarser level"), "{e}");
    // Nothing listens on this port any more: a connection error naming the URL, no hang.
    let dead = {
        let l = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
        format!("http://{}/x.zarr", l.local_addr().unwrap())
    };
    let e = load_volume_with(Path::new(&dead), &opts(None)).unwrap_err().to_string();
    assert!(e.contains(&format!("{dead}/zarr.json")), "{e}");
    // https:// needs the `https` feature (rustls); without it, an error saying so.
    let https = dead.replacen("http://", "https://", 1);
    let e = load_volume_with(Path::new(&https), &opts(None)).unwrap_err().to_string();
    if cfg!(feature = "https") {
        assert!(e.contains(&https), "{e}");
    } else {
        assert!(e.contains(&https) && e.contains("`https` cargo feature"), "{e}");
    }
    assert!(t.elapsed() < Duration::from_secs(3), "{:?}", t.elapsed());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_scene_file_names_a_url_with_level_and_saves_it_as_given() {
    let dir = tmp("scene");
    write_pyramid(&dir.join("field.zarr"));
    let server = serve(&dir, Vec::new());
    let url = format!("{}/field.zarr", server.base);
    let text = format!("[[volumes]]\nfile = \"{url}\"\nlevel = 1\n");
    let scene = vrt_core::scene_file::load_scene_str(&text, &dir, Path::new("t.toml")).unwrap();
    let v = &scene.volumes[0];
    assert_eq!(v.dims, [4, 4, 4]);
    let d = u16s(&v.data);
    for (n, &got) in d.iter().enumerate() {
        let (i, j, k) = (n as u64 % 4, n as u64 / 4 % 4, n as u64 / 16);
        assert_eq!(got, field(2 * i, 2 * j, 2 * k), "level-1 voxel ({i}, {j}, {k})");
    }
    assert!(v.warnings.is_empty(), "{:?}", v.warnings);
    assert_eq!(v.axes.x_axis.x, 2.0);
    let saved = vrt_core::scene_file::scene_to_string(&scene, &dir, Path::new("t.toml")).unwrap();
    assert!(saved.contains(&format!("file = \"{url}\"")) && saved.contains("level = 1"), "{saved}");
    let _ = std::fs::remove_dir_all(&dir);
}
