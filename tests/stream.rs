//! Streamed storage (`vrt_gpu::stream`): a 128³ u16 volume (4 MiB of voxels at 16 bits) with
//! two Gaussian blobs, streamed through a brick cache of 12 bricks' bytes (9 slots of 17³ texels:
//! the volume is 35x the budget; 9 is under a fiftieth of its 512 level-0 bricks) and a host cache of 6 bricks.
//! The first frame shows the coarsest level (the blob is visible everywhere the final picture
//! shows it: never a hole); a few uploads a frame refine it; after at most N = 5 frames the image
//! equals, bit for bit (every pixel's f32 RGBA), the render of the fully resident volume: the same
//! scene streamed through a cache of 64 slots that holds every brick the views need and evicts
//! none, so its bricks sit in other slots of a pool texture of another size (a second slot
//! assignment of the same bricks). A second view of the other blob evicts the first blob's bricks
//! (least recently used), refills their slots and converges the same way. The resident render
//! stays within 0.01/255 of plain bricked storage (the sampler's filter there, the shader's for
//! streamed bricks). GPU pool and host cache bytes stay within their budgets throughout.

mod common;

use common::*;
use glam::{Mat3, Vec3};
use vrt::gpu::stream::{StreamOptions, StreamStats, Streamer};
use vrt::{BrickMode, Camera, Projection, Scene, StorageOptions, Volume, VoxelData};

const N: u32 = 128;
const BLOBS: [[f32; 3]; 2] = [[64.0, 64.0, 64.0], [32.0, 32.0, 96.0]];
/// N: the frames within which the streamed render equals the resident one.
const MAX_FRAMES: usize = 5;
/// Slots of the resident reference's cache: every brick both views need, with room to spare.
const RESIDENT_SLOTS: u64 = 64;
/// A frame may show the background only where the full volume's alpha is at most this: the faint
/// rim (measured up to 0.024 on llvmpipe) where the transfer function's ramp starts (5% of the
/// peak) and the coarse level's box means fall under it. Elsewhere a hole is a failure.
const HOLE_ALPHA: f32 = 0.03;

fn blobs() -> Volume {
    let mut d = Vec::with_capacity((N * N * N) as usize);
    for z in 0..N {
        for y in 0..N {
            for x in 0..N {
                let v: f32 = BLOBS
                    .iter()
                    .map(|c| {
                        let r2 = (x as f32 - c[0]).powi(2) + (y as f32 - c[1]).powi(2) + (z as f32 - c[2]).powi(2);
                        60000.0 * (-r2 / 50.0).exp()
                    })
                    .sum();
                d.push(v.round().min(65535.0) as u16);
            }
        }
    }
    let voxel = 1.0 / N as f32;
    Volume::new("blobs", [N; 3], VoxelData::U16(d), Vec3::splat(-0.5 + 0.5 * voxel), Mat3::from_diagonal(Vec3::splat(voxel)), "test")
}

/// World position of voxel `c`.
fn world(c: [f32; 3]) -> Vec3 {
    Vec3::from(c) / N as f32 - Vec3::splat(0.5) + Vec3::splat(0.5 / N as f32)
}

/// An orthographic view 0.24 high (0.24 / 64 < one voxel a pixel: level 0) centred on blob `k`;
/// the bricks of the other blob lie just outside it.
fn view(k: usize) -> Camera {
    let t = world(BLOBS[k]);
    Camera { eye: t + Vec3::Z * 3.0, target: t, up: Vec3::Y, projection: Projection::Orthographic { height: 0.24 } }
}

fn scene() -> Scene {
    let mut s = analytic_scene(64);
    s.add_volume(blobs(), glam::Mat4::IDENTITY, vrt::TransferFunction::grey(3000.0, 60000.0, 0.8));
    s.camera = view(0);
    s
}

fn gpu_budget() -> u64 {
    12 * 17 * 17 * 17 * 2
}

fn storage(mode: BrickMode) -> StorageOptions {
    let stream = StreamOptions { gpu_bytes: gpu_budget(), host_bytes: 6 * 17 * 17 * 17 * 2, uploads_per_frame: 3, lod_bias: 0.0, threads: 2 };
    StorageOptions { mode, brick_size: 16, sparse: true, max_texture_3d: Some(128), stream, ..Default::default() }
}

/// Streamed through a cache that holds every brick the views need (the resident reference).
fn resident_storage() -> StorageOptions {
    let bytes = RESIDENT_SLOTS * 17 * 17 * 17 * 2;
    let stream = StreamOptions { gpu_bytes: bytes, host_bytes: bytes, uploads_per_frame: 512, lod_bias: 0.0, threads: 2 };
    StorageOptions { stream, ..storage(BrickMode::Streamed) }
}

fn frame(p: &vrt::PreparedScene, s: &Scene, cam: &Camera) -> Vec<[f32; 4]> {
    let g = gpu();
    let mut t = shared_renderer().create_target(64, 64).expect("target");
    shared_renderer().render(p, &mut t, cam, &s.settings).expect("render");
    t.read_color(&g.device, &g.queue).expect("read back")
}

fn max_diff(a: &[[f32; 4]], b: &[[f32; 4]]) -> f32 {
    a.iter().zip(b).flat_map(|(p, q)| (0..4).map(move |k| (p[k] - q[k]).abs() * 255.0)).fold(0.0, f32::max)
}

/// Pixels whose f32 RGBA bits differ.
fn differing_bits(a: &[[f32; 4]], b: &[[f32; 4]]) -> usize {
    assert_eq!(a.len(), b.len());
    a.iter().zip(b).filter(|(p, q)| p.map(f32::to_bits) != q.map(f32::to_bits)).count()
}

/// Pool texel origin of every resident level-0 brick (page word below the flags) of a streamer.
fn slot_origins(st: &Streamer, p: &vrt::PreparedScene) -> Vec<(usize, [u32; 3])> {
    let g = p.atlas().pool_layouts[1].grid;
    let words = st.page_words();
    words[..(N as usize / 16).pow(3)]
        .iter()
        .enumerate()
        .filter(|(_, &w)| w & 0xc000_0000 == 0)
        .map(|(i, &s)| (i, [s % g[0], (s / g[0]) % g[1], s / (g[0] * g[1])].map(|c| c * 17)))
        .collect()
}

/// Streams `cam`'s view until nothing is missing; checks every frame for holes against `full`;
/// returns the frames rendered and the summed counters.
fn converge(
    st: &mut Streamer,
    p: &vrt::PreparedScene,
    s: &Scene,
    cam: &Camera,
    full: &[[f32; 4]],
    budget: StreamOptions,
    name: &str,
) -> (usize, StreamStats, Vec<Vec<[f32; 4]>>) {
    let q = &gpu().queue;
    let mut total = StreamStats::default();
    let mut frames = Vec::new();
    for n in 0..=MAX_FRAMES {
        let img = frame(p, s, cam);
        let holes: Vec<f32> = full.iter().zip(&img).filter(|(f, i)| f[3] > 0.0 && i[3] == 0.0).map(|(f, _)| f[3]).collect();
        let worst = holes.iter().fold(0.0f32, |m, &a| m.max(a));
        eprintln!("{name}, frame {n}: {} background pixels where the full volume has alpha > 0 (largest {worst:.4})", holes.len());
        assert!(worst <= HOLE_ALPHA, "{name}, frame {n}: {} pixels show the background where the volume is (alpha up to {worst})", holes.len());
        frames.push(img);
        st.read_feedback(&gpu().device, q, p).expect("feedback");
        let u = st.update(q, p, s, cam, (64, 64), true).expect("stream update");
        if n == 0 {
            // The rays of the first frame asked for the blob's 8 level-0 bricks, no others.
            assert_eq!((u.flagged, u.wanted, u.requested), (8, 8, 8), "{name}: feedback of the first frame");
        }
        assert!(st.pool_bytes() <= budget.gpu_bytes, "GPU pool {} over its budget", st.pool_bytes());
        assert!(st.host_bytes() <= budget.host_bytes && st.host_peak <= budget.host_bytes, "host cache over its budget");
        eprintln!("{name}, frame {n}: {u:?}");
        total.wanted = u.wanted;
        total.requested += u.requested;
        total.uploaded += u.uploaded;
        total.evicted += u.evicted;
        if u.missing == 0 && u.uploaded == 0 {
            return (n + 1, total, frames);
        }
    }
    panic!("{name}: still missing bricks after {MAX_FRAMES} frames");
}

#[test]
fn streamed_render_converges_to_the_resident_volume() {
    let s = scene();
    let r = shared_renderer();
    let volume_bytes = s.volumes[0].voxel_count() * 2;
    assert!(volume_bytes >= 16 * gpu_budget(), "the volume is at least 16x the GPU budget");
    let pb = r.prepare_with(&s, &storage(BrickMode::Always)).expect("bricked");
    let p = r.prepare_with(&s, &storage(BrickMode::Streamed)).expect("streamed");
    let pool = p.atlas().pool_layouts[1];
    assert!(pool.texels() * 2 <= gpu_budget(), "the 16-bit pool texture ({} texels) fits the budget", pool.texels());
    let mut st = Streamer::new(&gpu().queue, &p, &s, 0, storage(BrickMode::Streamed).stream).expect("streamer");
    assert_eq!(st.levels(), 4, "128, 64, 32, 16 voxels a side");
    assert_eq!(st.capacity(), 9, "12 bricks' bytes: a 3x3x1 grid of slots (3x3x2 would pass the budget)");
    // The resident reference: the same streamed scene, its cache holding every brick it needs.
    let pr = r.prepare_with(&s, &resident_storage()).expect("streamed, resident");
    let mut sr = Streamer::new(&gpu().queue, &pr, &s, 0, resident_storage().stream).expect("resident streamer");
    assert_eq!(sr.capacity() as u64, RESIDENT_SLOTS);
    let (small_grid, resident_grid) = (pool.grid, pr.atlas().pool_layouts[1].grid);
    assert_ne!(small_grid, resident_grid, "the two pools differ in size");
    for k in 0..2 {
        let cam = view(k);
        let bricked = frame(&pb, &s, &cam);
        let visible = bricked.iter().filter(|p| p[3] > 0.02).count();
        assert!(visible > 300, "blob {k} is seen ({visible} pixels)");
        let (nr, rt, rf) = converge(&mut sr, &pr, &s, &cam, &bricked, resident_storage().stream, &format!("resident, blob {k}"));
        assert_eq!((rt.uploaded, rt.evicted), (8, 0), "resident, blob {k}: the blob's 8 bricks uploaded, none evicted");
        let full = rf.last().unwrap().clone();
        let (n, total, frames) = converge(&mut st, &p, &s, &cam, &full, storage(BrickMode::Streamed).stream, &format!("blob {k}"));
        let first = max_diff(&frames[0], &full);
        let last = frames.last().unwrap();
        let (differ, by) = (differing_bits(last, &full), max_diff(last, &full));
        let to_bricked = max_diff(&full, &bricked);
        eprintln!(
            "blob {k}: {n} frames (resident: {nr}), {total:?}; first frame differs by {first:.3}/255; last: {differ} pixels differ, by {by:.5}/255; resident vs bricked {to_bricked:.5}/255"
        );
        assert!(first > 2.0, "the first frame is the coarse level's ({first}/255 from the full volume)");
        // The same bricks in other slots of a pool of another size: every pixel's bits equal.
        let (small, resident) = (slot_origins(&st, &p), slot_origins(&sr, &pr));
        let moved = small.iter().filter(|(i, o)| resident.iter().any(|(j, q)| i == j && o != q)).count();
        eprintln!("blob {k}: {moved} of {} resident level-0 bricks sit at other pool texels than in the resident cache", small.len());
        assert!(moved >= 4, "blob {k}: {moved} of the view's level-0 bricks sit at other pool texels in the two caches");
        assert_eq!(differ, 0, "blob {k}: the converged image differs from the resident one in {differ} pixels (by up to {by}/255)");
        // Plain bricked storage keeps the sampler's filter: equal up to its rounding.
        assert!(to_bricked <= 0.01, "blob {k}: the resident streamed image differs from bricked storage by {to_bricked}/255 (allowed 0.01/255)");
        assert!(n >= 3, "three uploads a frame refine over frames ({n})");
        assert_eq!((total.wanted, total.uploaded), (8, 8), "the blob's 8 bricks, each uploaded once");
        if k == 1 {
            assert_eq!(total.evicted, 8, "the second blob's bricks evict the first's ({})", total.evicted);
        }
    }
}

/// The 8-bit (R8Unorm, whose loads return the normalised value the sampler blends) and, where the
/// adapter filters them, the 32-bit float (R32Float) brick pools: blob 0 streamed through 9 slots
/// converges to the frame of a 64-slot cache holding every brick, bit for bit.
#[test]
fn eight_and_thirty_two_bit_pools_render_the_same_in_any_slot() {
    let s = scene();
    let r = shared_renderer();
    // (precision, bytes a texel, allowed difference of the resident streamed image from plain
    // bricked storage in 255ths). The level-0 texels are the same bytes in both (TexelPyramid's
    // level 0 is TexelMap::texel_bytes, as BrickGrid's); the sampler filters R8Unorm with coarse
    // weights (measured on llvmpipe: 4.26/255 after compositing, the shader's f32 weights against
    // the sampler's), R32Float in f32.
    let mut precisions = vec![(vrt::precision::Precision::U8, 1u64, 6.0)];
    if gpu().device.features().contains(wgpu::Features::FLOAT32_FILTERABLE) {
        precisions.push((vrt::precision::Precision::F32, 4, 0.01));
    } else {
        eprintln!("no FLOAT32_FILTERABLE: the 32-bit pool is not tried");
    }
    let cam = view(0);
    for (precision, bpp, allowed) in precisions {
        let brick = 17 * 17 * 17 * bpp;
        let small = StreamOptions { gpu_bytes: 12 * brick, host_bytes: 6 * brick, uploads_per_frame: 3, lod_bias: 0.0, threads: 2 };
        let resident = StreamOptions { gpu_bytes: RESIDENT_SLOTS * brick, host_bytes: RESIDENT_SLOTS * brick, uploads_per_frame: 512, ..small };
        let with = |mode, stream| StorageOptions { precision, stream, ..storage(mode) };
        let bricked = frame(&r.prepare_with(&s, &with(BrickMode::Always, small)).expect("bricked"), &s, &cam);
        let mut images = Vec::new();
        for (name, o) in [("resident", resident), ("9 slots", small)] {
            let p = r.prepare_with(&s, &with(BrickMode::Streamed, o)).expect("streamed");
            let texels = p.atlas().slots[0].expect("uploaded").texels;
            assert_eq!(texels.bytes(), bpp, "{precision:?}: the pool of its precision");
            let mut st = Streamer::new(&gpu().queue, &p, &s, 0, o).expect("streamer");
            let (n, _, frames) = converge(&mut st, &p, &s, &cam, &bricked, o, &format!("{precision:?}, {name}"));
            eprintln!("{precision:?}, {name}: {} slots, converged in {n} frames", st.capacity());
            images.push(frames.last().unwrap().clone());
        }
        let (differ, by) = (differing_bits(&images[1], &images[0]), max_diff(&images[1], &images[0]));
        let to_bricked = max_diff(&images[0], &bricked);
        eprintln!("{precision:?}: {differ} pixels differ, by {by:.5}/255; resident vs bricked {to_bricked:.5}/255");
        assert_eq!(differ, 0, "{precision:?}: the converged image differs from the resident one in {differ} pixels (by up to {by}/255)");
        assert!(to_bricked <= allowed, "{precision:?}: resident streamed against bricked storage {to_bricked}/255 (allowed {allowed}/255)");
    }
}
