//! `vrt render --bricks streamed`: before the PNG is written, the streamed volumes' bricks are
//! brought in frame by frame (the loader pool fetching, uploads between frames) until the view
//! misses none, or a frame limit; each frame's counters are printed.

use std::time::Instant;

use anyhow::Result;
use vrt_core::Scene;
use vrt_gpu::stream::{StreamStats, Streamer};
use vrt_gpu::{PreparedScene, Renderer};

/// `vrt render --bricks auto` of an OME-Zarr whose level 0 (one channel and time point) is larger
/// than `--gpu-memory` and whose levels halve: why it streams from its own levels (`None` when no
/// input does). Reads the inputs' metadata only.
pub fn auto_stream(inputs: &[std::path::PathBuf], gpu_memory: u64) -> Result<Option<String>> {
    use vrt_core::io::zarr::{levels, read::memory_bytes_per_voxel, read_pyramid, AxisKind};
    for f in inputs.iter().filter(|f| vrt_core::io::volume_format(f) == Some(vrt_core::io::VolumeFormat::Zarr)) {
        let ms = read_pyramid(f)?;
        let l0 = &ms.levels[0];
        let voxels: u64 = ms.axes.iter().zip(&l0.shape).filter(|(a, _)| a.kind == AxisKind::Space).map(|(_, &n)| n).product();
        let bytes = voxels.saturating_mul(memory_bytes_per_voxel(&l0.dtype).unwrap_or(1));
        if bytes > gpu_memory && ms.levels.len() > 1 && levels::describe_streaming(&ms).starts_with("from its") {
            return Ok(Some(format!(
                "{}: level 0 ({}) is larger than --gpu-memory ({}): streamed from its {} levels (--bricks streamed; --bricks always or --zarr-level N to load one level)",
                f.display(),
                vrt_core::io::human_bytes(bytes),
                vrt_core::io::human_bytes(gpu_memory),
                ms.levels.len()
            )));
        }
    }
    Ok(None)
}

/// Frames rendered at most while bricks stream in.
pub const MAX_STREAM_FRAMES: usize = 256;

/// Streams every streamed volume of `prepared` for `scene`'s camera until nothing is missing;
/// returns the frames rendered. A no-op (0) when no volume is streamed.
pub fn refine(renderer: &Renderer, prepared: &PreparedScene, scene: &Scene) -> Result<usize> {
    let streamed: Vec<usize> = (0..scene.volumes.len()).filter(|&i| prepared.atlas().streams.get(i).is_some_and(|s| s.is_some())).collect();
    if streamed.is_empty() {
        return Ok(0);
    }
    let t0 = Instant::now();
    let opts = prepared.storage().stream;
    let mut streamers = streamed.iter().map(|&i| Streamer::new(renderer.queue(), prepared, scene, i, opts)).collect::<Result<Vec<_>, _>>()?;
    let (w, h) = (scene.settings.width, scene.settings.height);
    let mut target = renderer.create_target(w, h)?;
    let mut first = None;
    for n in 0..MAX_STREAM_FRAMES {
        renderer.render(prepared, &mut target, &scene.camera, &scene.settings)?;
        renderer.wait()?;
        if first.is_none() {
            first = Some(t0.elapsed());
        }
        let mut sum = StreamStats::default();
        for s in streamers.iter_mut() {
            s.read_feedback(renderer.device(), renderer.queue(), prepared)?;
            let u = s.update(renderer.queue(), prepared, scene, &scene.camera, (w, h), true)?;
            if u.tightened > 0 {
                renderer.reclassify_volume(prepared, s.volume());
            }
            for warning in s.warnings.drain(..) {
                eprintln!("warning: {warning}");
            }
            sum += u;
        }
        eprintln!(
            "stream frame {n}: {} bricks asked for by rays, {} wanted, {} requested, {} uploaded, {} evicted, {} missing, {} resident",
            sum.flagged, sum.wanted, sum.requested, sum.uploaded, sum.evicted, sum.missing, sum.resident
        );
        let stuck = sum.missing > 0 && sum.uploaded == 0 && sum.requested == 0;
        if stuck {
            eprintln!(
                "warning: the view needs more bricks than the brick cache holds (a larger --gpu-memory holds more of it); {} are drawn from coarser levels",
                sum.missing
            );
        }
        if (sum.missing == 0 || stuck) && sum.uploaded == 0 {
            let host: u64 = streamers.iter().map(|s| s.host_peak).max().unwrap_or(0);
            let pool: u64 = streamers.iter().map(|s| s.pool_bytes()).sum();
            eprintln!(
                "streamed: first (coarse) picture after {:.1} ms, refined in {} frames, {:.1} ms; GPU brick pool {}, host cache peak {}",
                first.unwrap_or_default().as_secs_f64() * 1e3,
                n + 1,
                t0.elapsed().as_secs_f64() * 1e3,
                vrt_core::io::human_bytes(pool),
                vrt_core::io::human_bytes(host)
            );
            return Ok(n + 1);
        }
    }
    eprintln!(
        "warning: bricks still missing after {MAX_STREAM_FRAMES} frames (a larger --gpu-memory holds more of the view); the picture shows coarser levels there"
    );
    Ok(MAX_STREAM_FRAMES)
}
