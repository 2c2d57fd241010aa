//! `vrt render --bricks streamed`: before the PNG is written, the streamed volumes' bricks are
//! brought in frame by frame (the loader pool fetching, uploads between frames) until the view
//! misses none, or a frame limit; each frame's counters are printed.

use std::time::Instant;

use anyhow::Result;
use vrt_core::Scene;
use vrt_gpu::stream::{self, Progress, RefineEnd};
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
pub const MAX_STREAM_FRAMES: usize = vrt_gpu::stream::refine::MAX_FRAMES;

/// Streams every streamed volume of `prepared` for `scene`'s camera until nothing is missing
/// (`vrt_gpu::stream::refine`), printing each frame's counters; returns the frames rendered. A
/// no-op (0) when no volume is streamed.
pub fn refine(renderer: &Renderer, prepared: &PreparedScene, scene: &Scene) -> Result<usize> {
    // Timed from before the streamers are made (pyramids built on load, coarsest levels uploaded).
    let t0 = Instant::now();
    let mut streamers = stream::streamers_for(renderer, prepared, scene)?;
    if streamers.is_empty() {
        return Ok(0);
    }
    let mut target = renderer.create_target(scene.settings.width, scene.settings.height)?;
    let print = |p: Progress<'_>| match p {
        Progress::Warning(w) => eprintln!("warning: {w}"),
        Progress::Frame(n, sum) => eprintln!(
            "stream frame {n}: {} bricks asked for by rays, {} wanted, {} requested, {} uploaded, {} evicted, {} missing, {} resident",
            sum.flagged, sum.wanted, sum.requested, sum.uploaded, sum.evicted, sum.missing, sum.resident
        ),
    };
    let setup = t0.elapsed();
    let r = stream::refine(renderer, prepared, scene, &scene.camera, &scene.settings, &mut streamers, &mut target, MAX_STREAM_FRAMES, print)?;
    if r.end == RefineEnd::FrameLimit {
        eprintln!(
            "warning: bricks still missing after {MAX_STREAM_FRAMES} frames (a larger --gpu-memory holds more of the view); the picture shows coarser levels there"
        );
        return Ok(r.frames);
    }
    if r.end == RefineEnd::CacheFull {
        eprintln!(
            "warning: the view needs more bricks than the brick cache holds (a larger --gpu-memory holds more of it); {} are drawn from coarser levels",
            r.last.missing
        );
    }
    eprintln!(
        "streamed: first (coarse) picture after {:.1} ms, refined in {} frames, {:.1} ms; GPU brick pool {}, host cache peak {}",
        (setup + r.first_frame).as_secs_f64() * 1e3,
        r.frames,
        t0.elapsed().as_secs_f64() * 1e3,
        vrt_core::io::human_bytes(r.pool_bytes),
        vrt_core::io::human_bytes(r.host_peak)
    );
    Ok(r.frames)
}
