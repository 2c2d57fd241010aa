//! Streaming an OME-Zarr from its own levels (`vrt::io::zarr::levels`, `vrt_gpu::stream`): the
//! test writes a 3-level Zarr v2 pyramid (128³, 64³, 32³ u16 in raw 16³ chunks; each coarse
//! level the rounded 2x2x2 mean of the one below) of a Gaussian blob and a single-voxel spike
//! (level 0: 65535, its level-2 mean 1024, under the transfer function's 3000 threshold), plus a
//! marker written into levels 1 and 2 only (a region where level 0 is empty). Opening it reads the
//! metadata and level 2 only (the volume's voxels equal the file's level 2, marker included); the
//! streamer reads level-0 bricks from the file on demand through a GPU cache of 1/16 of level 0
//! and a host cache of 4 bricks. Checked every frame: no hole (background where the resident
//! image has alpha > 0.03, outside the spike, which no coarse level shows), the spike's macrocells never skipped before its brick arrives, the
//! pool within its budget, and the process's peak host allocation during the updates (a counting
//! global allocator) under 1/16 of level 0. The first frame is the file's coarsest level (the
//! marker shows, the spike does not); after at most N = 24 frames the refined frame equals, bit
//! for bit (every pixel's f32 RGBA), the fully resident render: the same file streamed through a
//! cache that holds every brick the view needs (another pool size, other slots). Spike drawn,
//! marker gone; the resident render is within 0.01/255 of the bricked render of the level-0 voxels
//! (same normalisation; the sampler's filter there, the shader's for streamed bricks).

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};

use common::*;
use glam::{Mat3, Vec3};
use vrt::gpu::stream::{StreamOptions, Streamer};
use vrt::{BrickMode, Camera, Projection, Scene, StorageOptions, Volume, VoxelData};

struct Counting;
static CURRENT: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        let p = unsafe { System.alloc(l) };
        if !p.is_null() {
            let c = CURRENT.fetch_add(l.size(), Ordering::Relaxed) + l.size();
            PEAK.fetch_max(c, Ordering::Relaxed);
        }
        p
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) };
        CURRENT.fetch_sub(l.size(), Ordering::Relaxed);
    }
}

#[global_allocator]
static ALLOC: Counting = Counting;

const N: u32 = 128;
const BLOB: [f32; 3] = [64.0, 64.0, 64.0];
/// Inside level-0 brick (5, 4, 4), in no other brick's apron.
const SPIKE: [u32; 3] = [84, 70, 70];
/// Level-2 voxel of the marker (level-0 voxels 44..48, 64..68, 64..68).
const MARKER: [u32; 3] = [11, 16, 16];
/// N: the frames within which the streamed render equals the resident one.
const MAX_FRAMES: usize = 24;
const HOLE_ALPHA: f32 = 0.03;

fn level0() -> Vec<u16> {
    let mut d = Vec::with_capacity((N * N * N) as usize);
    for z in 0..N {
        for y in 0..N {
            for x in 0..N {
                let r2 = (x as f32 - BLOB[0]).powi(2) + (y as f32 - BLOB[1]).powi(2) + (z as f32 - BLOB[2]).powi(2);
                let v = if [x, y, z] == SPIKE { 65535.0 } else { (60000.0 * (-r2 / 50.0).exp()).round() };
                d.push(v as u16);
            }
        }
    }
    d
}

/// The rounded 2x2x2 mean (half up) of a cube of edge `n`.
fn halve(d: &[u16], n: u32) -> Vec<u16> {
    let (n, h) = (n as usize, n as usize / 2);
    let mut out = Vec::with_capacity(h * h * h);
    for z in 0..h {
        for y in 0..h {
            for x in 0..h {
                let mut s = 0u32;
                for k in 0..8 {
                    s += d[(2 * x + (k & 1)) + n * ((2 * y + ((k >> 1) & 1)) + n * (2 * z + (k >> 2)))] as u32;
                }
                out.push(((s + 4) / 8) as u16);
            }
        }
    }
    out
}

/// Writes one level (a cube of edge `n`) in raw 16³ chunks.
fn write_level(root: &Path, l: u32, n: u32, d: &[u16]) {
    let dir = root.join(l.to_string());
    std::fs::create_dir_all(&dir).unwrap();
    let meta = format!(
        r#"{{"zarr_format": 2, "shape": [{n}, {n}, {n}], "chunks": [16, 16, 16], "dtype": "<u2", "compressor": null, "fill_value": 0, "order": "C", "filters": null}}"#
    );
    std::fs::write(dir.join(".zarray"), meta).unwrap();
    let c = n / 16;
    for (cz, cy, cx) in (0..c).flat_map(|z| (0..c).flat_map(move |y| (0..c).map(move |x| (z, y, x)))) {
        let mut bytes = Vec::with_capacity(16 * 16 * 16 * 2);
        for z in 0..16 {
            for y in 0..16 {
                for x in 0..16 {
                    let i = (cx * 16 + x) + n * ((cy * 16 + y) + n * (cz * 16 + z));
                    bytes.extend_from_slice(&d[i as usize].to_le_bytes());
                }
            }
        }
        std::fs::write(dir.join(format!("{cz}.{cy}.{cx}")), bytes).unwrap();
    }
}

/// The pyramid; returns level 0 and the file's level 2.
fn write_pyramid(root: &Path) -> (Vec<u16>, Vec<u16>) {
    std::fs::create_dir_all(root).unwrap();
    std::fs::write(root.join(".zgroup"), r#"{"zarr_format": 2}"#).unwrap();
    let axes = r#"[{"name": "z", "type": "space", "unit": "micrometer"}, {"name": "y", "type": "space"}, {"name": "x", "type": "space"}]"#;
    let ds = |l: u32| {
        let s = (1u32 << l) as f64 / N as f64;
        let t = -0.5 + 0.5 * s;
        format!(
            r#"{{"path": "{l}", "coordinateTransformations": [{{"type": "scale", "scale": [{s}, {s}, {s}]}}, {{"type": "translation", "translation": [{t}, {t}, {t}]}}]}}"#
        )
    };
    let attrs = format!(r#"{{"multiscales": [{{"version": "0.4", "axes": {axes}, "datasets": [{}, {}, {}]}}]}}"#, ds(0), ds(1), ds(2));
    std::fs::write(root.join(".zattrs"), attrs).unwrap();
    let l0 = level0();
    let mut l1 = halve(&l0, N);
    let mut l2 = halve(&l1, N / 2);
    // The marker: in the coarse levels only.
    let m = MARKER;
    l2[(m[0] + 32 * (m[1] + 32 * m[2])) as usize] = 30000;
    for k in 0..8 {
        let (x, y, z) = (2 * m[0] + (k & 1), 2 * m[1] + ((k >> 1) & 1), 2 * m[2] + (k >> 2));
        l1[(x + 64 * (y + 64 * z)) as usize] = 30000;
    }
    write_level(root, 0, N, &l0);
    write_level(root, 1, N / 2, &l1);
    write_level(root, 2, N / 4, &l2);
    (l0, l2)
}

fn world(c: [f32; 3]) -> Vec3 {
    Vec3::from(c) / N as f32 - Vec3::splat(0.5) + Vec3::splat(0.5 / N as f32)
}

/// Orthographic, 0.4 high on 64 pixels (0.8 level-0 voxel a pixel: level 0), centred on the blob.
fn camera() -> Camera {
    let t = world(BLOB);
    Camera { eye: t + Vec3::Z * 3.0, target: t, up: Vec3::Y, projection: Projection::Orthographic { height: 0.4 } }
}

fn scene(v: Volume) -> Scene {
    let mut s = analytic_scene(64);
    s.add_volume(v, glam::Mat4::IDENTITY, vrt::TransferFunction::grey(3000.0, 60000.0, 0.8));
    // Fixed steps: with the adaptive step the sample spacing follows each macrocell's range, and
    // cells whose level-0 bricks no ray needed keep their coarse bound (see the report).
    s.settings.adaptive_step = 0.0;
    s.camera = camera();
    s
}

const BRICK_BYTES: u64 = 17 * 17 * 17 * 2;

fn level0_bytes() -> u64 {
    (N as u64).pow(3) * 2
}

fn storage(mode: BrickMode) -> StorageOptions {
    let stream = StreamOptions { gpu_bytes: level0_bytes() / 16, host_bytes: 4 * BRICK_BYTES, uploads_per_frame: 64, lod_bias: 0.0, threads: 2 };
    StorageOptions { mode, brick_size: 16, sparse: true, max_texture_3d: Some(128), stream, ..Default::default() }
}

/// Streamed through a cache of half of level 0 (213 slots), which holds every brick the view
/// needs: the resident reference.
fn resident_storage() -> StorageOptions {
    let bytes = level0_bytes() / 2;
    let stream = StreamOptions { gpu_bytes: bytes, host_bytes: bytes, uploads_per_frame: 512, lod_bias: 0.0, threads: 2 };
    StorageOptions { stream, ..storage(BrickMode::Streamed) }
}

/// The resident reference: streams `s` through `resident_storage` until nothing is missing (no
/// eviction on the way); returns its last frame, the frames it took and its macrocells then.
fn resident_frame(s: &Scene) -> (Vec<[f32; 4]>, usize, Vec<f32>) {
    let (r, q) = (shared_renderer(), &gpu().queue);
    let p = r.prepare_with(s, &resident_storage()).expect("streamed, resident");
    let mut st = Streamer::new(q, &p, s, 0, resident_storage().stream).expect("resident streamer");
    for n in 0..=MAX_FRAMES {
        let img = frame(&p, s);
        st.read_feedback(&gpu().device, q, &p).expect("feedback");
        let u = st.update(q, &p, s, &s.camera, (64, 64), true).expect("update");
        if u.tightened > 0 {
            r.reclassify_volume(&p, 0);
        }
        assert!(u.evicted == 0 && u.failed == 0, "resident reference, frame {n}: {u:?}");
        if u.missing == 0 && u.uploaded == 0 {
            return (img, n + 1, cells(&p));
        }
    }
    panic!("the resident reference still misses bricks after {MAX_FRAMES} frames");
}

/// Pixels whose f32 RGBA bits differ.
fn differing_bits(a: &[[f32; 4]], b: &[[f32; 4]]) -> usize {
    assert_eq!(a.len(), b.len());
    a.iter().zip(b).filter(|(p, q)| p.map(f32::to_bits) != q.map(f32::to_bits)).count()
}

fn frame(p: &vrt::PreparedScene, s: &Scene) -> Vec<[f32; 4]> {
    let g = gpu();
    let mut t = shared_renderer().create_target(64, 64).expect("target");
    shared_renderer().render(p, &mut t, &s.camera, &s.settings).expect("render");
    t.read_color(&g.device, &g.queue).expect("read back")
}

fn max_diff(a: &[[f32; 4]], b: &[[f32; 4]]) -> f32 {
    a.iter().zip(b).flat_map(|(p, q)| (0..4).map(move |k| (p[k] - q[k]).abs() * 255.0)).fold(0.0, f32::max)
}

/// Largest alpha in the pixel window x0..x1, y0..y1 (rows from the top).
fn window_alpha(img: &[[f32; 4]], x: std::ops::Range<usize>, y: std::ops::Range<usize>) -> f32 {
    y.flat_map(|r| x.clone().map(move |c| img[r * 64 + c][3])).fold(0.0, f32::max)
}

/// The macrocell classifications of the prepared scene: the largest extinction of an occupied
/// cell (> 0), minus the distance to one of an empty (skipped) cell.
fn cells(p: &vrt::PreparedScene) -> Vec<f32> {
    let g = gpu();
    let bytes = p.macrocell_buffer().read(&g.device, &g.queue).expect("cells");
    bytemuck::cast_slice::<u8, u32>(&bytes).iter().map(|&c| f32::from_bits(c)).collect()
}

#[test]
fn zarr_streams_from_its_own_levels() {
    let dir = std::env::temp_dir().join(format!("vrt-stream-zarr-{}", std::process::id()));
    let root = dir.join("blob.zarr");
    let (l0, l2) = write_pyramid(&root);
    let opts = vrt::io::LoadOptions { zarr: vrt::io::zarr::ZarrOptions { stream: true, ..Default::default() }, ..Default::default() };
    let before = CURRENT.load(Ordering::Relaxed);
    let v = vrt::io::load_volume_with(&root, &opts).expect("open the pyramid");
    let opened = CURRENT.load(Ordering::Relaxed).saturating_sub(before);
    eprintln!("opened: {} ({opened} bytes held)", v.format);
    assert_eq!(v.dims, [32; 3], "the coarsest level is the volume in memory");
    assert!(matches!(&v.data, VoxelData::U16(d) if *d == l2), "its voxels are the file's level 2 (marker included), not a recomputed pyramid");
    let levels = v.levels.clone().expect("streamed from the file's levels");
    assert_eq!(levels.level_dims(), &[[128; 3], [64; 3], [32; 3]]);
    assert!((opened as u64) < level0_bytes() / 16, "opening holds {opened} bytes: the coarsest level, not level 0");

    // The resident reference: level 0 in memory, normalised as the streamed volume (u16 range).
    let voxel = 1.0 / N as f32;
    let mut r = Volume::new("blob", [N; 3], VoxelData::U16(l0), Vec3::splat(-0.5 + 0.5 * voxel), Mat3::from_diagonal(Vec3::splat(voxel)), "test");
    (r.stats.min, r.stats.max) = (0.0, 65535.0);
    let (sr, ss) = (scene(r), scene(v));
    assert_eq!(ss.volumes[0].unit_to_world(), sr.volumes[0].unit_to_world(), "the coarsest level spans level 0's box");
    let renderer = shared_renderer();
    let pb = renderer.prepare_with(&sr, &storage(BrickMode::Always)).expect("bricked");
    let full = frame(&pb, &sr);
    let occupied_ref = cells(&pb).iter().filter(|&&c| c > 0.0).count();
    drop(pb);
    drop(sr);
    let (resident, resident_frames, resident_cells) = resident_frame(&ss);
    let p = renderer.prepare_with(&ss, &storage(BrickMode::Streamed)).expect("streamed");
    let mut st = Streamer::new(&gpu().queue, &p, &ss, 0, storage(BrickMode::Streamed).stream).expect("streamer");
    assert!(st.from_file() && st.levels() == 3);
    let capacity = st.capacity();
    eprintln!("pool: {} slots, {} bytes (budget {})", capacity, st.pool_bytes(), level0_bytes() / 16);
    assert!(st.pool_bytes() <= level0_bytes() / 16);

    // Pixel windows: the spike 20 voxels right of the blob (x 25 px), the marker 18 left.
    let (spike_x, spike_rows, marker_x, rows) = (50..64, 16..48, 0..12, 24..40);
    assert!(window_alpha(&full, spike_x.clone(), spike_rows.clone()) > 0.05, "the resident image shows the spike");
    assert!(window_alpha(&full, marker_x.clone(), rows.clone()) < 0.01, "level 0 has no marker");
    // The spike's macrocell (8 voxels a cell, one-voxel apron): (10, 8, 8).
    let first = p.states()[0].first_macrocell as usize;
    let spike_cells = [first + 10 + 16 * (8 + 16 * 8)];
    let spike_brick = vrt::gpu::stream::BrickKey { level: 0, index: 5 + 8 * (4 + 8 * 4) };

    let q = &gpu().queue;
    let budget = (level0_bytes() / 16) as usize;
    let mut peak = 0usize;
    let base = CURRENT.load(Ordering::Relaxed);
    let (mut first_img, mut last, mut n_frames, mut tightened) = (None, Vec::new(), 0, 0);
    let nonempty0 = cells(&p).iter().filter(|&&c| c > 0.0).count();
    for n in 0..=MAX_FRAMES {
        let img = frame(&p, &ss);
        // Outside the spike, which no coarse level shows (its mean is under the threshold).
        let in_spike = |i: usize| spike_x.contains(&(i % 64)) && spike_rows.contains(&(i / 64));
        let holes: Vec<f32> =
            full.iter().zip(&img).enumerate().filter(|(k, (f, i))| !in_spike(*k) && f[3] > 0.0 && i[3] == 0.0).map(|(_, (f, _))| f[3]).collect();
        let worst = holes.iter().fold(0.0f32, |m, &a| m.max(a));
        assert!(worst <= HOLE_ALPHA, "frame {n}: {} pixels show the background where the volume is (alpha up to {worst})", holes.len());
        if !st.resident().any(|k| k == spike_brick) {
            let c = cells(&p);
            assert!(spike_cells.iter().all(|&i| c[i] > 0.0), "frame {n}: a macrocell over the spike is skipped before its brick arrived");
        }
        if first_img.is_none() {
            first_img = Some(img.clone());
        }
        last = img;
        st.read_feedback(&gpu().device, q, &p).expect("feedback");
        PEAK.store(CURRENT.load(Ordering::Relaxed), Ordering::Relaxed);
        let u = st.update(q, &p, &ss, &ss.camera, (64, 64), true).expect("update");
        // The test's own two images (the first and the last frame) are live during the update and
        // were not at `base`: not the streamer's memory (128 KiB of the 256 KiB budget; counted,
        // the peak came within 2% of the budget and past it in 1 of 5 runs).
        let held = (first_img.as_ref().map_or(0, Vec::capacity) + last.capacity()) * std::mem::size_of::<[f32; 4]>();
        peak = peak.max(PEAK.load(Ordering::Relaxed).saturating_sub(base + held));
        if u.tightened > 0 {
            renderer.reclassify_volume(&p, 0);
        }
        tightened += u.tightened;
        eprintln!("frame {n}: {u:?}, host peak above the start {peak} bytes");
        assert!(u.failed == 0 && st.warnings.is_empty(), "{:?}", st.warnings);
        assert!(st.host_bytes() <= 4 * BRICK_BYTES && st.host_peak <= 4 * BRICK_BYTES);
        n_frames = n + 1;
        if u.missing == 0 && u.uploaded == 0 {
            break;
        }
        assert!(n < MAX_FRAMES, "still missing bricks after {MAX_FRAMES} frames");
    }
    let first_img = first_img.unwrap();
    let nonempty = cells(&p).iter().filter(|&&c| c > 0.0).count();
    let (d0, dl) = (max_diff(&first_img, &full), max_diff(&resident, &full));
    let (differ, by) = (differing_bits(&last, &resident), max_diff(&last, &resident));
    eprintln!(
        "{n_frames} frames (resident reference: {resident_frames}); first frame differs from the bricked render by {d0:.3}/255, the resident one from it by {dl:.5}/255; the last from the resident in {differ} pixels, by {by:.5}/255; {tightened} macrocells tightened, occupied {nonempty0} -> {nonempty} (bricked level 0: {occupied_ref}); host peak {peak} bytes (budget {budget}), opened {opened}"
    );
    // The macrocells tightened by the two histories agree (so do the steps and skips they give).
    let same_cells = cells(&p).iter().zip(&resident_cells).all(|(a, b)| a.to_bits() == b.to_bits());
    assert!(same_cells, "the refined macrocells differ from the resident reference's");
    assert_eq!(differ, 0, "the refined frame differs from the resident render in {differ} pixels (by up to {by}/255)");
    assert!(window_alpha(&first_img, marker_x.clone(), rows.clone()) > 0.05, "the first frame is the file's level 2: the marker shows");
    assert!(window_alpha(&first_img, spike_x.clone(), spike_rows.clone()) < 0.01, "level 2's mean hides the spike");
    assert!(window_alpha(&last, spike_x, spike_rows) > 0.05, "the spike is drawn once its brick arrives");
    assert!(window_alpha(&last, marker_x, rows) < 0.01, "the marker is gone at level 0");
    assert!(dl <= 0.01, "the resident streamed render differs from the bricked render by {dl}/255 (allowed 0.01/255)");
    assert!(tightened > 0 && nonempty < nonempty0, "macrocells tightened as level-0 bricks arrived");
    assert!(peak <= budget, "host allocation peaked {peak} bytes above the start while streaming (budget {budget})");
    assert!(level0_bytes() >= 16 * budget as u64);
    let _ = std::fs::remove_dir_all(&dir);
}
