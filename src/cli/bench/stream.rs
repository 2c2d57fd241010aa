//! `vrt bench --stream-cache BYTES`: the streamed-storage row. A generated u16 volume (`--big`
//! voxels a side, Gaussian atoms) streamed (`BrickMode::Streamed`, `--brick-size`) through a
//! brick cache of BYTES: the time from the end of prepare to the first (coarse) picture, the
//! frames and time to full refinement of a still view, and per frame the bricks the rays asked
//! for, requested and uploaded (adapter-independent counters). The pipeline is compiled on a
//! throw-away prepare first, so the times hold no shader compilation.

use std::time::Instant;

use anyhow::Result;
use glam::{Mat4, Vec3};
use serde::Serialize;
use vrt_core::{Camera, Scene, Volume, VoxelData};
use vrt_gpu::stream::{StreamStats, Streamer};

use super::configs::atoms_transfer;

#[derive(Serialize, Debug)]
struct StreamRow {
    name: String,
    width: u32,
    height: u32,
    voxel_mib: f64,
    cache_mib: f64,
    cache_slots: u32,
    levels: usize,
    prepare_ms: f64,
    /// Pyramid build and coarsest-level upload (`Streamer::new`).
    streamer_ms: f64,
    first_picture_ms: f64,
    frames_to_refine: usize,
    refine_ms: f64,
    host_peak_mib: f64,
    per_frame: Vec<StreamStats>,
}

fn u16_scene(n: u32, w: u32, h: u32) -> Scene {
    let v = vrt_core::synthetic::gaussian_atoms(n, if n <= 128 { 200 } else { 4000 }, 7);
    let (lo, hi) = (v.stats.min as f32, v.stats.max as f32);
    let scale = 65535.0 / (hi - lo).max(1e-30);
    let data: Vec<u16> = (0..v.voxel_count() as usize).map(|i| ((v.data.get(i) - lo) * scale).round() as u16).collect();
    let u = Volume::new("big_u16", v.dims, VoxelData::U16(data), v.origin, v.axes, "synthetic");
    let mut s = Scene::default();
    // The atoms transfer function is on the f32 field's scale: map it to the u16 one.
    let mut tf = atoms_transfer();
    for p in tf.points.iter_mut() {
        p.value = (p.value - lo) * scale;
    }
    s.add_volume(u, Mat4::from_scale(Vec3::splat(2.0)), tf);
    // Emission-absorption only (no lights, no shadow rays): the row measures streaming.
    s.settings.shadows = false;
    s.camera = Camera::look_at(Vec3::new(0.4, 0.6, 3.2), Vec3::ZERO, Vec3::Y, 40.0);
    s.settings.width = w;
    s.settings.height = h;
    s
}

pub fn run(renderer: &vrt_gpu::Renderer, n: u32, cache: u64, quick: bool, json: bool) -> Result<()> {
    let (w, h) = if quick { (64, 48) } else { (1920, 1080) };
    let s = u16_scene(n, w, h);
    let mut storage = renderer.storage;
    storage.mode = vrt_gpu::BrickMode::Streamed;
    storage.stream.gpu_bytes = cache;
    // Warm-up: compile the pipeline on a prepare of its own.
    {
        let p = renderer.prepare_with(&s, &storage)?;
        let _st = Streamer::new(renderer.queue(), &p, &s, 0, storage.stream)?;
        let mut t = renderer.create_target(w, h)?;
        renderer.render(&p, &mut t, &s.camera, &s.settings)?;
        renderer.wait()?;
    }
    let t0 = Instant::now();
    let p = renderer.prepare_with(&s, &storage)?;
    let prepare_ms = t0.elapsed().as_secs_f64() * 1e3;
    let t1 = Instant::now();
    let mut st = Streamer::new(renderer.queue(), &p, &s, 0, storage.stream)?;
    let streamer_ms = t1.elapsed().as_secs_f64() * 1e3;
    let mut target = renderer.create_target(w, h)?;
    renderer.render(&p, &mut target, &s.camera, &s.settings)?;
    renderer.wait()?;
    let first_picture_ms = t1.elapsed().as_secs_f64() * 1e3;
    let mut per_frame = Vec::new();
    for _ in 0..crate::cli::stream::MAX_STREAM_FRAMES {
        st.read_feedback(renderer.device(), renderer.queue(), &p)?;
        let u = st.update(renderer.queue(), &p, &s, &s.camera, (w, h), true)?;
        per_frame.push(u);
        renderer.render(&p, &mut target, &s.camera, &s.settings)?;
        renderer.wait()?;
        if u.missing == 0 && u.uploaded == 0 {
            break;
        }
    }
    let row = StreamRow {
        name: format!("stream_big{n}u16_{w}x{h}"),
        width: w,
        height: h,
        voxel_mib: (s.volumes[0].voxel_count() * 2) as f64 / (1 << 20) as f64,
        cache_mib: st.pool_bytes() as f64 / (1 << 20) as f64,
        cache_slots: st.capacity(),
        levels: st.levels(),
        prepare_ms,
        streamer_ms,
        first_picture_ms,
        frames_to_refine: per_frame.len(),
        refine_ms: t1.elapsed().as_secs_f64() * 1e3,
        host_peak_mib: st.host_peak as f64 / (1 << 20) as f64,
        per_frame,
    };
    if json {
        println!("{}", serde_json::to_string_pretty(&row)?);
        return Ok(());
    }
    println!("| config | voxels MiB | cache MiB (slots) | levels | prepare ms | pyramid+coarsest ms | first picture ms | frames to refine | refine ms | host peak MiB |");
    println!("|---|---|---|---|---|---|---|---|---|---|");
    println!(
        "| {} | {:.1} | {:.2} ({}) | {} | {:.1} | {:.1} | {:.1} | {} | {:.1} | {:.1} |",
        row.name,
        row.voxel_mib,
        row.cache_mib,
        row.cache_slots,
        row.levels,
        row.prepare_ms,
        row.streamer_ms,
        row.first_picture_ms,
        row.frames_to_refine,
        row.refine_ms,
        row.host_peak_mib
    );
    println!("per frame (asked by rays / wanted / requested / uploaded / evicted / missing):");
    for (i, u) in row.per_frame.iter().enumerate() {
        println!("  {i}: {} / {} / {} / {} / {} / {}", u.flagged, u.wanted, u.requested, u.uploaded, u.evicted, u.missing);
    }
    Ok(())
}
