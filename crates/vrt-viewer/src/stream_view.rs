//! Streamed volumes in the viewer (`--bricks streamed`, docs/rendering-model.md "Streamed
//! bricks"): one `vrt_gpu::stream::Streamer` per streamed volume of the uploaded scene. The
//! pyramid a volume in memory streams from is built on a thread of its own
//! ([`StreamView::ensure`] starts it and makes the streamers once every pyramid is built), so a
//! new upload never stalls the UI; until then the indicator says the pyramids are building and the
//! volume is not drawn. Between frames, on the UI thread, [`StreamView::step`] reads the rays' feedback of the frames shown
//! since the last step (a small read-back) and runs the streamer's update without waiting: it
//! asks the loader threads for the bricks the view wants and uploads only the ones they have
//! finished, so the UI never waits for a load. While bricks are missing the view keeps
//! rendering (each upload changes the picture: a new frame) and shows a loading indicator
//! ([`StreamView::indicator`]) until nothing the view wants is missing.

use std::sync::Arc;
use std::thread::JoinHandle;

use vrt_core::pyramid::TexelPyramid;
use vrt_core::{Camera, Scene};
use vrt_gpu::stream::{StreamStats, Streamer};
use vrt_gpu::{GpuError, PreparedScene, Renderer};

/// A streamed volume whose streamer is not made yet: its index and the thread building its
/// pyramid (`None`: it streams from its file's levels, nothing to build).
type Pending = (usize, Option<JoinHandle<Arc<TexelPyramid>>>);

/// The viewer's streaming state.
#[derive(Default)]
pub struct StreamView {
    streamers: Vec<Streamer>,
    /// The streamed volumes of this upload while their pyramids build (empty once made).
    pending: Vec<Pending>,
    /// The streamers were just made (their coarsest levels uploaded): the next step says the
    /// picture changed.
    fresh: bool,
    /// The upload (`FrameStats::prepares`) the streamers were made for.
    prepare: Option<u64>,
    /// Pictures shown when the feedback was last read.
    frames_read: u64,
    /// The last step's counters, summed over the streamed volumes.
    pub stats: StreamStats,
    /// Steps since the last time nothing was missing.
    pub steps_refining: u64,
    /// The streamers' warnings (chunks refilled from coarser levels), for the messages panel.
    pub warnings: Vec<String>,
}

/// The indicator's numbers (bricks, summed over the streamed volumes).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct StreamIndicator {
    pub missing: u32,
    pub resident: u32,
    /// GPU brick slots (the budget in bricks).
    pub capacity: u32,
    /// GPU bytes of the brick slots (the budget).
    pub pool_bytes: u64,
    pub volumes: usize,
    /// Volumes whose pyramids are still building (off the UI thread; not drawn yet).
    pub building: usize,
    /// The last step uploaded bricks: the next frame shows more detail.
    pub refining: bool,
}

impl StreamIndicator {
    /// Not converged yet: bricks are missing, or the last step's uploads are not shown yet.
    pub fn loading(&self) -> bool {
        self.building > 0 || self.missing > 0 || self.refining
    }

    /// The status bar's text.
    pub fn text(&self) -> String {
        let budget = vrt_core::io::human_bytes(self.pool_bytes);
        if self.building > 0 {
            format!("streaming: building the pyramid of {} volume(s)", self.building)
        } else if self.missing > 0 {
            format!("streaming: {} bricks missing, {} of {} resident ({budget})", self.missing, self.resident, self.capacity)
        } else {
            format!("streamed: {} of {} bricks resident ({budget})", self.resident, self.capacity)
        }
    }
}

impl StreamView {
    /// Whether any volume streams.
    pub fn active(&self) -> bool {
        !self.streamers.is_empty()
    }

    /// Drops the streamers (a new upload without streamed volumes, a lost device).
    pub fn clear(&mut self) {
        *self = Self::default();
    }

    /// For upload number `prepare` of `scene` (a new upload replaces the GPU brick pools):
    /// starts building the pyramids of its streamed volumes on threads of their own, and once
    /// all are built makes the streamers (without waiting: called again between frames until
    /// then). Returns whether the streamers are made (and any volume streams).
    pub fn ensure(&mut self, renderer: &Renderer, prepared: &PreparedScene, scene: &Scene, prepare: u64) -> Result<bool, GpuError> {
        if self.prepare != Some(prepare) {
            self.clear();
            self.prepare = Some(prepare);
            for i in (0..scene.volumes.len()).filter(|&i| prepared.atlas().streams.get(i).is_some_and(|s| s.is_some())) {
                let job = Streamer::pyramid_job(prepared, scene, i)?;
                let build = job.map(|j| std::thread::Builder::new().name(format!("vrt pyramid {i}")).spawn(move || j.build()));
                let handle = build.transpose().map_err(|e| GpuError::Other(format!("volume {}: a thread for its pyramid: {e}", scene.volumes[i].name)))?;
                self.pending.push((i, handle));
            }
        }
        if self.pending.is_empty() || self.pending.iter().any(|(_, h)| h.as_ref().is_some_and(|h| !h.is_finished())) {
            return Ok(self.active());
        }
        let opts = prepared.storage().stream;
        for (i, h) in std::mem::take(&mut self.pending) {
            let pyramid = match h.map(JoinHandle::join).transpose() {
                Ok(p) => p,
                Err(_) => Err(GpuError::Other(format!("volume {}: building its pyramid failed (the thread panicked)", scene.volumes[i].name)))?,
            };
            match Streamer::with_pyramid(renderer.queue(), prepared, scene, i, opts, pyramid) {
                Ok(s) => self.streamers.push(s),
                Err(e) => {
                    // Not retried for this upload.
                    self.streamers.clear();
                    return Err(e);
                }
            }
        }
        self.fresh = true;
        Ok(self.active())
    }

    /// One step between frames: reads the feedback when pictures were shown since the last
    /// read (`frames_shown`, a running count), then updates every streamer without waiting for
    /// its loaders. Returns whether bricks were uploaded (the picture changed: render again).
    pub fn step(
        &mut self,
        renderer: &Renderer,
        prepared: &PreparedScene,
        scene: &Scene,
        camera: &Camera,
        size: (u32, u32),
        frames_shown: u64,
    ) -> Result<bool, GpuError> {
        let fresh = frames_shown != self.frames_read;
        self.frames_read = frames_shown;
        let mut sum = StreamStats::default();
        let mut changed = false;
        for s in &mut self.streamers {
            if fresh {
                s.read_feedback(renderer.device(), renderer.queue(), prepared)?;
            }
            let u = s.update(renderer.queue(), prepared, scene, camera, size, false)?;
            // Macrocells tightened by bricks read from the file: skipping and the picture
            // change, as when bricks upload.
            if u.tightened > 0 {
                renderer.reclassify_volume(prepared, s.volume());
                changed = true;
            }
            self.warnings.append(&mut s.warnings);
            sum += u;
        }
        self.stats = sum;
        self.steps_refining = if sum.missing > 0 { self.steps_refining + 1 } else { 0 };
        Ok(sum.uploaded > 0 || changed || std::mem::take(&mut self.fresh))
    }

    /// What the loading indicator shows; `None` when nothing streams.
    pub fn indicator(&self) -> Option<StreamIndicator> {
        (self.active() || !self.pending.is_empty()).then(|| StreamIndicator {
            missing: self.stats.missing,
            resident: self.stats.resident,
            capacity: self.streamers.iter().map(|s| s.capacity()).sum(),
            pool_bytes: self.streamers.iter().map(|s| s.pool_bytes()).sum(),
            volumes: self.streamers.len() + self.pending.len(),
            building: self.pending.iter().filter(|(_, h)| h.is_some()).count(),
            refining: self.stats.uploaded > 0,
        })
    }

    #[cfg(test)]
    pub fn streamers(&self) -> &[Streamer] {
        &self.streamers
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_indicator_says_what_is_missing_until_nothing_is() {
        let mut i = StreamIndicator { missing: 0, resident: 0, capacity: 0, pool_bytes: 0, volumes: 1, building: 1, refining: false };
        assert!(i.loading());
        assert_eq!(i.text(), "streaming: building the pyramid of 1 volume(s)");
        i = StreamIndicator { missing: 7, resident: 5, capacity: 9, pool_bytes: 9 * 17 * 17 * 17 * 2, volumes: 1, building: 0, refining: true };
        assert!(i.loading());
        assert_eq!(i.text(), "streaming: 7 bricks missing, 5 of 9 resident (86.4 KiB)");
        i.missing = 0;
        assert!(i.loading(), "the last uploads are not shown yet");
        i.refining = false;
        assert!(!i.loading());
        assert_eq!(i.text(), "streamed: 5 of 9 bricks resident (86.4 KiB)");
    }

    /// The GPU end, in the pipeline variants of the root `tests/stream.rs` (its 128³ u16 blobs
    /// through 9 brick slots, 3 uploads a step): the first step after the first frame has not
    /// waited for the loaders (bricks still missing), the indicator's counts equal the
    /// streamers' own (resident bricks, slots, pool bytes) at every step, and rendering with a
    /// step after each frame converges (nothing missing) within 200 steps to the bricked render
    /// of the whole volume (max difference 1/255).
    #[test]
    fn streaming_converges_without_waiting_and_the_indicator_counts_the_streamers() {
        use glam::{Mat3, Mat4, Vec3};
        use vrt_core::{Projection, TransferFunction, Volume, VoxelData};
        use vrt_gpu::stream::StreamOptions;
        use vrt_gpu::{BrickMode, StorageOptions};
        const N: u32 = 128;
        let blobs = [[64.0f32, 64.0, 64.0], [32.0, 32.0, 96.0]];
        let mut d = Vec::with_capacity((N * N * N) as usize);
        for z in 0..N {
            for y in 0..N {
                for x in 0..N {
                    let v: f32 = blobs
                        .iter()
                        .map(|c| 60000.0 * (-((x as f32 - c[0]).powi(2) + (y as f32 - c[1]).powi(2) + (z as f32 - c[2]).powi(2)) / 50.0).exp())
                        .sum();
                    d.push(v.round().min(65535.0) as u16);
                }
            }
        }
        let voxel = 1.0 / N as f32;
        let vol = Volume::new("blobs", [N; 3], VoxelData::U16(d), Vec3::splat(-0.5 + 0.5 * voxel), Mat3::from_diagonal(Vec3::splat(voxel)), "test");
        let mut s = Scene::default();
        s.settings.width = 64;
        s.settings.height = 64;
        s.settings.ambient = 1.0;
        s.settings.background = [0.0; 4];
        s.settings.shadows = false;
        s.settings.early_termination = 1.0;
        s.add_volume(vol, Mat4::IDENTITY, TransferFunction::grey(3000.0, 60000.0, 0.8));
        let t = Vec3::splat(64.0 / N as f32 - 0.5 + 0.5 / N as f32);
        s.camera = Camera { eye: t + Vec3::Z * 3.0, target: t, up: Vec3::Y, projection: Projection::Orthographic { height: 0.24 } };
        let storage = |mode| {
            let b = 17 * 17 * 17 * 2;
            let stream = StreamOptions { gpu_bytes: 12 * b, host_bytes: 6 * b, uploads_per_frame: 3, lod_bias: 0.0, threads: 2 };
            StorageOptions { mode, brick_size: 16, sparse: true, max_texture_3d: Some(128), stream, ..Default::default() }
        };
        let ctx = vrt_gpu::GpuContext::new(None).expect("a GPU adapter (lavapipe)");
        let r = Renderer::new(&ctx.device, &ctx.queue).expect("renderer");
        let read = |p: &PreparedScene| {
            let mut t = r.create_target(64, 64).expect("target");
            r.render(p, &mut t, &s.camera, &s.settings).expect("render");
            t.read_color(&ctx.device, &ctx.queue).expect("read back")
        };
        let full = read(&r.prepare_with(&s, &storage(BrickMode::Always)).expect("bricked"));
        let p = r.prepare_with(&s, &storage(BrickMode::Streamed)).expect("streamed");
        let mut sv = StreamView::default();
        // The pyramid builds on its own thread: ensure does not wait for it, the indicator
        // says so, and the streamers come once it is built.
        let started = std::time::Instant::now();
        while !sv.ensure(&r, &p, &s, 1).expect("streamers") {
            let i = sv.indicator().expect("a streamed volume");
            assert!(i.loading() && i.building == 1 && i.volumes == 1, "{i:?}");
            assert!(started.elapsed().as_secs() < 120, "the pyramid of a 128³ volume takes over 2 minutes");
            std::thread::sleep(std::time::Duration::from_millis(5));
        }
        assert_eq!(sv.indicator().map(|i| i.building), Some(0));
        assert!(sv.ensure(&r, &p, &s, 1).expect("same upload"), "the same upload keeps its streamers");
        let mut last = Vec::new();
        let mut uploads = 0;
        for n in 1..=200u64 {
            last = read(&p);
            sv.step(&r, &p, &s, &s.camera, (64, 64), n).expect("step");
            uploads += sv.stats.uploaded;
            let i = sv.indicator().expect("streaming");
            let st = &sv.streamers()[0];
            assert_eq!((i.resident, i.capacity, i.pool_bytes), (st.resident().count() as u32, st.capacity(), st.pool_bytes()));
            if n == 1 {
                assert!(i.missing > 0, "the first step waited for the loaders (nothing missing)");
            }
            if !i.loading() {
                eprintln!("converged after {n} steps ({uploads} uploads): {}", i.text());
                break;
            }
            std::thread::sleep(std::time::Duration::from_millis(5));
        }
        assert!(!sv.indicator().expect("streaming").loading(), "still missing after 200 steps: {:?}", sv.stats);
        // The last step uploaded nothing: the last frame shows every brick.
        let diff = full.iter().zip(&last).flat_map(|(a, b)| (0..4).map(move |k| (a[k] - b[k]).abs())).fold(0.0f32, f32::max);
        assert!(diff <= 1.0 / 255.0, "the converged streamed picture differs from the bricked one by {diff}");
    }
}
