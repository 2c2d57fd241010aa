//! Refining a still view of streamed volumes (`vrt render --bricks streamed`, Python's
//! `Renderer.render`): frame after frame, the rays' feedback is read, the loader threads fetch
//! the bricks the view asks for (each update waits for them) and they upload between frames,
//! until no brick the view wants is missing, the cache cannot hold more of it, or a frame limit.
//! The streamers outlive one refinement (the caller keeps them with the upload), so a second
//! view starts from the bricks already resident.

use std::time::{Duration, Instant};

use vrt_core::{Camera, RenderSettings, Scene};

use super::{StreamStats, Streamer};
use crate::{GpuError, PreparedScene, RenderTarget, Renderer};

/// Frames rendered at most while bricks stream in (the CLI's limit; Python's default).
pub const MAX_FRAMES: usize = 256;

/// One streamer for every streamed volume of `prepared` (an upload of `scene`), in volume
/// order; none when no volume streams. Made again after every full prepare.
pub fn streamers_for(renderer: &Renderer, prepared: &PreparedScene, scene: &Scene) -> Result<Vec<Streamer>, GpuError> {
    let opts = prepared.storage().stream;
    (0..scene.volumes.len())
        .filter(|&i| prepared.atlas().streams.get(i).is_some_and(|s| s.is_some()))
        .map(|i| Streamer::new(renderer.queue(), prepared, scene, i, opts))
        .collect()
}

/// Why a refinement stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RefineEnd {
    /// No brick the view wants is missing and the last update uploaded none.
    Converged,
    /// Bricks are missing but none could be asked for or uploaded: the view needs more bricks
    /// than the brick cache holds (they are drawn from coarser levels).
    CacheFull,
    /// The frame limit came first.
    FrameLimit,
}

/// What one refinement did.
#[derive(Clone, Debug)]
pub struct Refinement {
    /// Frames rendered (each followed by one update of every streamer).
    pub frames: usize,
    pub end: RefineEnd,
    /// The last update's counters, summed over the streamed volumes (`missing`, `resident`:
    /// the state the refinement ended in).
    pub last: StreamStats,
    /// Every update's counters summed over the frames and the volumes (bricks requested,
    /// uploaded, evicted, failed, macrocells tightened; its `missing` and `resident` are sums
    /// of per-frame states, use `last` for those).
    pub totals: StreamStats,
    /// Wall time until the first (coarse) frame was on the GPU, and of the whole refinement.
    pub first_frame: Duration,
    pub elapsed: Duration,
    /// GPU bytes of the streamed volumes' brick pools (their budgets, fixed at prepare).
    pub pool_bytes: u64,
    /// The largest host cache of any streamed volume after any update so far.
    pub host_peak: u64,
}

impl Refinement {
    /// Whether the last update changed what the GPU holds (bricks uploaded or macrocells
    /// reclassified): a frame rendered now differs from the last one the refinement rendered.
    pub fn changed_after_last_frame(&self) -> bool {
        self.last.uploaded > 0 || self.last.tightened > 0
    }
}

/// What a refinement reports as it goes (the CLI prints it).
pub enum Progress<'a> {
    /// A streamer's warning (a brick that failed to read, a chunk refilled from a coarser level).
    Warning(String),
    /// Frame `n` was rendered and every streamer updated; the counters summed over the volumes.
    Frame(usize, &'a StreamStats),
}

/// Renders `camera`'s view of `prepared` (an upload of `scene`) with `settings` into `target`
/// and updates `streamers` after each frame, waiting for the loaders, until the view misses no
/// brick, the cache holds no more of it, or `max_frames` (at least one frame). `target` holds the
/// last frame rendered; when [`Refinement::changed_after_last_frame`], render once more for the
/// picture of everything now resident. With no streamers: nothing rendered, 0 frames.
#[allow(clippy::too_many_arguments)]
pub fn refine(
    renderer: &Renderer,
    prepared: &PreparedScene,
    scene: &Scene,
    camera: &Camera,
    settings: &RenderSettings,
    streamers: &mut [Streamer],
    target: &mut RenderTarget,
    max_frames: usize,
    mut progress: impl FnMut(Progress<'_>),
) -> Result<Refinement, GpuError> {
    let t0 = Instant::now();
    let mut r = Refinement {
        frames: 0,
        end: RefineEnd::Converged,
        last: StreamStats::default(),
        totals: StreamStats::default(),
        first_frame: Duration::ZERO,
        elapsed: Duration::ZERO,
        pool_bytes: streamers.iter().map(|s| s.pool_bytes()).sum(),
        host_peak: 0,
    };
    if streamers.is_empty() {
        return Ok(r);
    }
    let size = (target.width, target.height);
    r.end = RefineEnd::FrameLimit;
    for n in 0..max_frames.max(1) {
        renderer.render(prepared, target, camera, settings)?;
        renderer.wait()?;
        if n == 0 {
            r.first_frame = t0.elapsed();
        }
        let mut sum = StreamStats::default();
        for s in streamers.iter_mut() {
            s.read_feedback(renderer.device(), renderer.queue(), prepared)?;
            let u = s.update(renderer.queue(), prepared, scene, camera, size, true)?;
            if u.tightened > 0 {
                renderer.reclassify_volume(prepared, s.volume());
            }
            for w in s.warnings.drain(..) {
                progress(Progress::Warning(w));
            }
            sum += u;
        }
        progress(Progress::Frame(n, &sum));
        r.frames = n + 1;
        r.last = sum;
        r.totals += sum;
        let stuck = sum.missing > 0 && sum.uploaded == 0 && sum.requested == 0;
        if (sum.missing == 0 || stuck) && sum.uploaded == 0 {
            r.end = if stuck { RefineEnd::CacheFull } else { RefineEnd::Converged };
            break;
        }
    }
    r.host_peak = streamers.iter().map(|s| s.host_peak).max().unwrap_or(0);
    r.elapsed = t0.elapsed();
    Ok(r)
}
