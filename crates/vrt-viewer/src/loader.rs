//! Background loading: files are parsed on worker threads (`std::thread`) and the results come
//! back over a channel, so the window keeps drawing while a large volume loads. The GPU upload
//! (`Renderer::prepare`) happens on the UI thread when a result is merged into the scene.

use std::path::{Path, PathBuf};
use std::sync::mpsc::{channel, Receiver, Sender};
use std::time::Instant;

use vrt_core::{AutoRepresentation, Mesh, Scene, Volume};

/// Number of histogram bins computed per volume.
pub const HISTOGRAM_BINS: usize = 256;

/// Value histogram of a volume over `[lo, hi]` (its finite min and max).
#[derive(Clone, Debug, Default)]
pub struct Histogram {
    pub lo: f32,
    pub hi: f32,
    pub bins: Vec<u32>,
}

impl Histogram {
    pub fn compute(v: &Volume) -> Self {
        let lo = v.stats.min;
        let hi = if v.stats.max > lo { v.stats.max } else { lo + 1.0 };
        let n = HISTOGRAM_BINS;
        let mut bins = vec![0u32; n];
        let scale = n as f32 / (hi - lo);
        v.data.for_each(|x| {
            if x.is_finite() {
                let b = ((x - lo) * scale) as isize;
                bins[b.clamp(0, n as isize - 1) as usize] += 1;
            }
        });
        Self { lo, hi, bins }
    }
}

/// What to load.
#[derive(Clone, Debug)]
pub enum Source {
    /// The built-in default scene (`vrt_core::default_scene`).
    DefaultScene,
    File(PathBuf),
    /// An OME-Zarr image (directory or `http(s)://` URL) at the level, channel and time point
    /// picked in the files panel.
    Zarr(PathBuf, vrt_core::io::zarr::ZarrOptions),
    /// A filtered copy of volume instance `instance` (its volume and transform), made on the
    /// loader thread (`vrt_core::filters`; a median of 256^3 takes seconds).
    Filtered {
        volume: std::sync::Arc<Volume>,
        filters: Vec<vrt_core::Filter>,
        instance: usize,
        transform: glam::Mat4,
    },
}

impl Source {
    pub fn label(&self) -> String {
        match self {
            Source::DefaultScene => "default scene".into(),
            Source::File(p) => p.display().to_string(),
            Source::Zarr(p, z) => format!("{} (level {})", p.display(), z.level.map_or("auto".into(), |l| l.to_string())),
            Source::Filtered { volume, filters, .. } => {
                format!("{} filtered ({})", volume.name, filters.iter().map(|f| f.text()).collect::<Vec<_>>().join(", "))
            }
        }
    }
}

/// A loaded item, ready to merge into the scene.
pub enum Item {
    /// A whole scene (scene file or the default scene): replaces the current one.
    Scene(Box<Scene>, Vec<Histogram>),
    /// A volume with its first picture (`vrt_core::auto_representation`: transfer function,
    /// display, the reason and the structure to frame): added to the scene.
    Volume(Box<Volume>, Box<AutoRepresentation>, Histogram),
    /// A mesh: added to the scene.
    Mesh(Box<Mesh>),
    /// An atomic model (PDB, mmCIF): added to the scene in its default representation.
    Molecule(Box<vrt_core::Molecule>),
    /// A filtered copy of a volume instance: added with the instance's transform, and the
    /// instance it came from is hidden (as ChimeraX does).
    Filtered { volume: Box<Volume>, auto: Box<AutoRepresentation>, histogram: Histogram, source_instance: usize, transform: glam::Mat4 },
}

pub enum Msg {
    Started(String),
    Loaded { label: String, item: Item, ms: f64 },
    Failed { label: String, error: String },
}

/// Is this path a scene file (by extension)?
pub fn is_scene_path(p: &Path) -> bool {
    p.extension().is_some_and(|e| e.eq_ignore_ascii_case("toml"))
}

/// Bytes of voxel data read so far and in all by the load in progress (every volume format;
/// both 0 for meshes, molecules and scenes), shared with the status bar's progress bar.
#[derive(Clone, Default)]
pub struct LoadProgress(pub std::sync::Arc<(std::sync::atomic::AtomicU64, std::sync::atomic::AtomicU64)>);

impl LoadProgress {
    /// (bytes read, bytes in all).
    pub fn get(&self) -> (u64, u64) {
        use std::sync::atomic::Ordering::Relaxed;
        (self.0 .0.load(Relaxed), self.0 .1.load(Relaxed))
    }
    fn set(&self, done: u64, total: u64) {
        use std::sync::atomic::Ordering::Relaxed;
        self.0 .0.store(done, Relaxed);
        self.0 .1.store(total, Relaxed);
    }
}

/// Loads one source (blocking; runs on a worker thread), reporting the voxel bytes read to
/// `progress`.
pub fn load_with(src: &Source, progress: &LoadProgress) -> Result<Item, String> {
    match src {
        Source::Filtered { volume, filters, instance, transform } => {
            let v = vrt_core::filters::apply_all(volume, filters).map_err(|e| format!("{}: {e}", volume.name))?;
            let auto = vrt_core::auto_representation(&v);
            let histogram = Histogram::compute(&v);
            Ok(Item::Filtered { volume: Box::new(v), auto: Box::new(auto), histogram, source_instance: *instance, transform: *transform })
        }
        Source::DefaultScene => {
            let s = vrt_core::default_scene();
            let h = s.volumes.iter().map(Histogram::compute).collect();
            Ok(Item::Scene(Box::new(s), h))
        }
        Source::File(p) if is_scene_path(p) => {
            let s = vrt_core::scene_file::load_scene(p).map_err(|e| e.to_string())?;
            s.validate().map_err(|e| format!("{}: {e}", p.display()))?;
            let h = s.volumes.iter().map(Histogram::compute).collect();
            Ok(Item::Scene(Box::new(s), h))
        }
        Source::File(p) if vrt_core::molecule::is_molecule_path(p) => {
            let m = vrt_core::molecule::load_molecule(p).map_err(|e| e.to_string())?;
            Ok(Item::Molecule(Box::new(m)))
        }
        Source::File(p) if vrt_core::io::is_mesh_path(p) => {
            let m = vrt_core::io::load_mesh(p).map_err(|e| e.to_string())?;
            m.validate().map_err(|e| format!("{}: {e}", p.display()))?;
            if m.positions.is_empty() || m.indices.is_empty() {
                return Err(format!("{}: the mesh has no triangles", p.display()));
            }
            Ok(Item::Mesh(Box::new(m)))
        }
        Source::File(p) => load_volume(p, Default::default(), progress),
        Source::Zarr(p, z) => load_volume(p, z.clone(), progress),
    }
}

/// A volume file (or OME-Zarr URL) with its first picture.
fn load_volume(p: &Path, zarr: vrt_core::io::zarr::ZarrOptions, progress: &LoadProgress) -> Result<Item, String> {
    if !p.exists() && !vrt_core::io::zarr::store::is_url_path(p) {
        return Err(format!("{}: no such file", p.display()));
    }
    let pr = progress.clone();
    let opts = vrt_core::io::LoadOptions { progress: vrt_core::io::Progress::new(move |d, t| pr.set(d, t)), zarr, ..Default::default() };
    let v = vrt_core::io::load_volume_with(p, &opts).map_err(|e| e.to_string())?;
    // The one first-picture rule (also `vrt render`'s), on the worker thread: it sorts a
    // sample of the values and scans the grid for the structure's bounds.
    let auto = vrt_core::auto_representation(&v);
    let h = Histogram::compute(&v);
    Ok(Item::Volume(Box::new(v), Box::new(auto), h))
}

pub struct Loader {
    tx: Sender<Msg>,
    rx: Receiver<Msg>,
    /// Sources queued or loading.
    pub pending: usize,
    /// What is loading right now (for the progress line), and since when.
    pub current: Option<String>,
    pub current_since: Option<Instant>,
    /// Results received from the worker, not yet acted on (see [`Loader::take`]).
    waiting: std::collections::VecDeque<Msg>,
    /// Bytes read of the current load (the status bar draws a bar for loads over a second).
    pub progress: LoadProgress,
    repaint: Option<egui::Context>,
}

impl Default for Loader {
    fn default() -> Self {
        Self::new(None)
    }
}

impl Loader {
    pub fn new(repaint: Option<egui::Context>) -> Self {
        let (tx, rx) = channel();
        Self { tx, rx, pending: 0, current: None, current_since: None, waiting: Default::default(), progress: LoadProgress::default(), repaint }
    }

    pub fn busy(&self) -> bool {
        self.pending > 0
    }

    /// Starts loading `sources` in order on one worker thread.
    pub fn spawn(&mut self, sources: Vec<Source>) {
        if sources.is_empty() {
            return;
        }
        // Absolute paths: error messages and saved scene files then name the real file.
        let sources: Vec<Source> = sources
            .into_iter()
            .map(|s| match s {
                Source::File(p) => Source::File(std::fs::canonicalize(&p).unwrap_or(p)),
                Source::Zarr(p, z) => Source::Zarr(std::fs::canonicalize(&p).unwrap_or(p), z),
                other => other,
            })
            .collect();
        self.pending += sources.len();
        let tx = self.tx.clone();
        let progress = self.progress.clone();
        let ctx = self.repaint.clone();
        let poke = move || {
            if let Some(c) = &ctx {
                c.request_repaint();
            }
        };
        let spawned = std::thread::Builder::new().name("vrt-loader".into()).spawn(move || {
            for src in sources {
                let label = src.label();
                progress.set(0, 0);
                let _ = tx.send(Msg::Started(label.clone()));
                poke();
                let t0 = Instant::now();
                // A panicking loader must not take the viewer down.
                let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| load_with(&src, &progress)))
                    .unwrap_or_else(|p| Err(format!("{label}: loader panicked: {}", panic_text(&p))));
                let msg = match r {
                    Ok(item) => Msg::Loaded { label, item, ms: t0.elapsed().as_secs_f64() * 1e3 },
                    Err(error) => Msg::Failed { label, error },
                };
                if tx.send(msg).is_err() {
                    return;
                }
                poke();
            }
        });
        if let Err(e) = spawned {
            // Could not start a thread: report every source as failed.
            self.pending = 0;
            let _ = self.tx.send(Msg::Failed { label: "loader".into(), error: format!("cannot start a loader thread: {e}") });
        }
    }

    /// Moves what the worker sent into the loader's own queue (non-blocking; call it every UI
    /// frame, whether or not a loaded item can be merged now).
    pub fn receive(&mut self) {
        while let Ok(m) = self.rx.try_recv() {
            if let Msg::Started(l) = &m {
                self.current = Some(l.clone());
                self.current_since = Some(Instant::now());
                continue;
            }
            self.waiting.push_back(m);
        }
    }

    /// A loaded item is waiting to be merged into the scene.
    pub fn has_loaded_waiting(&self) -> bool {
        self.waiting.iter().any(|m| matches!(m, Msg::Loaded { .. }))
    }

    /// The received results to act on now: every failure (an error is only reported), and the
    /// loaded items too when `merge` is true (they wait in the queue otherwise, in order).
    pub fn take(&mut self, merge: bool) -> Vec<Msg> {
        let mut out = Vec::new();
        let mut keep = std::collections::VecDeque::new();
        for m in self.waiting.drain(..) {
            if merge || matches!(m, Msg::Failed { .. }) {
                out.push(m);
            } else {
                keep.push_back(m);
            }
        }
        self.waiting = keep;
        self.pending = self.pending.saturating_sub(out.len());
        if self.pending == 0 {
            self.current = None;
            self.current_since = None;
        }
        out
    }
}

pub fn panic_text(p: &Box<dyn std::any::Any + Send>) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        s.to_string()
    } else if let Some(s) = p.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic".into()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn wait(l: &mut Loader, n: usize) -> Vec<Msg> {
        let t0 = Instant::now();
        let mut got = Vec::new();
        while got.iter().filter(|m| !matches!(m, Msg::Started(_))).count() < n {
            l.receive();
            got.extend(l.take(true));
            assert!(t0.elapsed().as_secs() < 60, "loader timed out");
            std::thread::sleep(std::time::Duration::from_millis(5));
        }
        got
    }

    #[test]
    fn bad_files_fail_and_good_ones_load() {
        let dir = std::env::temp_dir().join(format!("vrt-viewer-loader-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let bad = dir.join("bad.mrc");
        std::fs::write(&bad, b"not an mrc file").unwrap();
        let mut l = Loader::new(None);
        l.spawn(vec![Source::File(bad), Source::File(dir.join("missing.obj")), Source::File(dir.join("x.unknown")), Source::DefaultScene]);
        assert!(l.busy());
        let msgs = wait(&mut l, 4);
        let results: Vec<&Msg> = msgs.iter().filter(|m| !matches!(m, Msg::Started(_))).collect();
        assert!(matches!(results[0], Msg::Failed { .. }));
        assert!(matches!(results[1], Msg::Failed { .. }));
        assert!(matches!(results[2], Msg::Failed { .. }));
        match results[3] {
            Msg::Loaded { item: Item::Scene(s, h), .. } => {
                assert_eq!(s.volumes.len(), h.len());
                assert_eq!(h[0].bins.iter().map(|&c| c as u64).sum::<u64>(), s.volumes[0].voxel_count());
            }
            _ => panic!("default scene did not load"),
        }
        assert!(!l.busy());
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// While a frame is out (`take(false)`), a failure is still reported at once and a loaded
    /// item waits, in order, and keeps the loader busy; it comes out with the next `take(true)`.
    #[test]
    fn loaded_items_wait_for_a_merge_and_failures_do_not() {
        let mut l = Loader::new(None);
        let dir = std::env::temp_dir().join(format!("vrt-viewer-loader-wait-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        l.spawn(vec![Source::DefaultScene, Source::File(dir.join("missing.obj"))]);
        let t0 = Instant::now();
        while l.waiting.len() < 2 {
            l.receive();
            assert!(t0.elapsed().as_secs() < 60, "loader timed out");
            std::thread::sleep(std::time::Duration::from_millis(5));
        }
        assert!(l.has_loaded_waiting());
        let now = l.take(false);
        assert_eq!(now.len(), 1);
        assert!(matches!(&now[0], Msg::Failed { label, .. } if label.contains("missing.obj")));
        assert!(l.busy(), "the waiting scene keeps the loader busy");
        assert!(l.has_loaded_waiting());
        let later = l.take(true);
        assert!(matches!(later.as_slice(), [Msg::Loaded { item: Item::Scene(..), .. }]));
        assert!(!l.busy() && !l.has_loaded_waiting() && l.current.is_none());
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// A map's load reports its voxel bytes to the shared progress (what the status bar draws).
    #[test]
    fn a_map_load_reports_its_progress() {
        let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/betaGal.mrc");
        let progress = LoadProgress::default();
        let item = load_with(&Source::File(p), &progress).expect("betaGal loads");
        let Item::Volume(v, _, _) = item else { panic!("a volume") };
        let bytes = v.voxel_count() * 4;
        assert_eq!(progress.get(), (bytes, bytes));
    }
}
