//! The state of an open OME-Zarr picker (its window is `panels::zarr_pick`): the pyramid's
//! metadata, read on a worker thread (no chunk), and the level, channel and time chosen (kept
//! within the image's levels and axes), and the load it asks for.

use std::path::PathBuf;
use std::sync::mpsc::{channel, Receiver};

use vrt_core::io::zarr::{AxisKind, Channel, Multiscale, ZarrOptions};

use crate::loader::Source;

/// An open picker: the image and what is chosen.
pub struct ZarrPick {
    pub path: PathBuf,
    rx: Option<Receiver<Result<Multiscale, String>>>,
    pub pyramid: Option<Result<Multiscale, String>>,
    pub level: usize,
    pub channel: u64,
    pub time: u64,
}

impl ZarrPick {
    /// Starts reading the metadata of `path` in the background.
    pub fn start(path: PathBuf, repaint: Option<egui::Context>) -> Self {
        let (tx, rx) = channel();
        let p = path.clone();
        let _ = std::thread::Builder::new().name("vrt-zarr-meta".into()).spawn(move || {
            let _ = tx.send(vrt_core::io::zarr::read_pyramid(&p).map_err(|e| e.to_string()));
            if let Some(c) = repaint {
                c.request_repaint();
            }
        });
        Self { path, rx: Some(rx), pyramid: None, level: 0, channel: 0, time: 0 }
    }

    /// Takes the metadata once the worker has read it (never waits).
    pub fn poll(&mut self) {
        if let Some(rx) = &self.rx {
            match rx.try_recv() {
                Ok(r) => self.arrive(r),
                Err(std::sync::mpsc::TryRecvError::Empty) => {}
                Err(std::sync::mpsc::TryRecvError::Disconnected) => self.arrive(Err(format!("{}: the metadata reader stopped", self.path.display()))),
            }
        }
    }

    fn arrive(&mut self, r: Result<Multiscale, String>) {
        // Default level: the one a plain load would choose (the budget rule).
        if let Ok(ms) = &r {
            let opts = vrt_core::io::LoadOptions::default();
            self.level = vrt_core::io::zarr::choose_level(&self.path, ms, &ZarrOptions::default(), opts.max_bytes).map_or(ms.levels.len() - 1, |(l, _)| l);
        }
        self.pyramid = Some(r);
        self.rx = None;
    }

    /// The pyramid, once read without error.
    pub fn multiscale(&self) -> Option<&Multiscale> {
        self.pyramid.as_ref().and_then(|r| r.as_ref().ok())
    }

    fn axis_len(&self, kind: AxisKind) -> Option<u64> {
        let ms = self.multiscale()?;
        ms.axes.iter().position(|a| a.kind == kind).map(|a| ms.levels[0].shape[a])
    }

    /// Channels of the image (`None`: no channel axis).
    pub fn channels(&self) -> Option<u64> {
        self.axis_len(AxisKind::Channel)
    }

    /// Time points of the image (`None`: no time axis).
    pub fn times(&self) -> Option<u64> {
        self.axis_len(AxisKind::Time)
    }

    /// Keeps the choice inside the image: a level it has, a channel and time point its axes have.
    pub fn clamp(&mut self) {
        let Some(levels) = self.multiscale().map(|m| m.levels.len()) else { return };
        self.level = self.level.min(levels.saturating_sub(1));
        self.channel = self.channel.min(self.channels().unwrap_or(1).saturating_sub(1));
        self.time = self.time.min(self.times().unwrap_or(1).saturating_sub(1));
    }

    /// The options for the loader.
    pub fn options(&self) -> ZarrOptions {
        ZarrOptions { level: Some(self.level), channel: Some(Channel::Index(self.channel)), time: Some(self.time), ..Default::default() }
    }

    /// What "Load" hands the loader: the chosen block (clamped); `None` until the metadata has
    /// been read without error.
    pub fn load_source(&mut self) -> Option<Source> {
        self.multiscale()?;
        self.clamp();
        Some(Source::Zarr(self.path.clone(), self.options()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Writes the metadata (no chunk: the picker reads none) of an OME-NGFF 0.4 (Zarr v2)
    /// pyramid of `levels` levels, each half the last, with `t` time points and `c` channels
    /// (axes t, c, z, y, x).
    fn write_metadata(root: &std::path::Path, levels: u32, t: u64, c: u64) {
        let _ = std::fs::remove_dir_all(root);
        std::fs::create_dir_all(root).unwrap();
        std::fs::write(root.join(".zgroup"), r#"{"zarr_format": 2}"#).unwrap();
        let datasets: Vec<String> = (0..levels)
            .map(|l| {
                let f = (1u64 << l) as f64;
                format!(r#"{{"path": "{l}", "coordinateTransformations": [{{"type": "scale", "scale": [1.0, 1.0, {f}, {f}, {f}]}}]}}"#)
            })
            .collect();
        let attrs = format!(
            r#"{{"multiscales": [{{"version": "0.4", "name": "pick", "axes": [{{"name": "t", "type": "time"}}, {{"name": "c", "type": "channel"}}, {{"name": "z", "type": "space"}}, {{"name": "y", "type": "space"}}, {{"name": "x", "type": "space"}}], "datasets": [{}]}}], "omero": {{"channels": [{{"label": "dapi"}}, {{"label": "gfp"}}, {{"label": "rfp"}}]}}}}"#,
            datasets.join(", ")
        );
        std::fs::write(root.join(".zattrs"), attrs).unwrap();
        for l in 0..levels {
            let n = 32u64 >> l;
            let dir = root.join(l.to_string());
            std::fs::create_dir_all(&dir).unwrap();
            let zarray = format!(
                r#"{{"zarr_format": 2, "shape": [{t}, {c}, {n}, {n}, {n}], "chunks": [1, 1, 8, 8, 8], "dtype": "<u2", "compressor": null, "fill_value": 0, "order": "C", "filters": null, "dimension_separator": "/"}}"#
            );
            std::fs::write(dir.join(".zarray"), zarray).unwrap();
        }
    }

    fn wait(p: &mut ZarrPick) {
        let t0 = std::time::Instant::now();
        while p.pyramid.is_none() && t0.elapsed().as_secs() < 20 {
            p.poll();
            std::thread::sleep(std::time::Duration::from_millis(5));
        }
        assert!(p.pyramid.is_some(), "the metadata did not arrive in 20 s");
    }

    #[test]
    fn the_picker_lists_the_pyramid_and_loads_the_chosen_block_within_its_axes() {
        let root = std::env::temp_dir().join(format!("vrt-viewer-zarr-pick-{}.zarr", std::process::id()));
        write_metadata(&root, 3, 2, 3);
        let mut p = ZarrPick::start(root.clone(), None);
        assert!(p.load_source().is_none(), "Load before the metadata arrived");
        wait(&mut p);
        let ms = p.multiscale().expect("the pyramid reads").clone();
        assert_eq!(ms.levels.len(), 3);
        assert_eq!(ms.levels.iter().map(|l| l.shape[2]).collect::<Vec<_>>(), vec![32, 16, 8]);
        assert_eq!(ms.channel_labels, vec!["dapi", "gfp", "rfp"]);
        assert_eq!((p.channels(), p.times()), (Some(3), Some(2)));
        // 32³ u16 is far under the load budget: the finest level is preselected.
        assert_eq!(p.level, 0);
        // A choice past the axes is kept inside them.
        (p.level, p.channel, p.time) = (7, 9, 5);
        let Some(Source::Zarr(path, o)) = p.load_source() else { panic!("Load gave no zarr source") };
        assert_eq!(path, root);
        assert_eq!((o.level, o.time), (Some(2), Some(1)));
        assert!(matches!(o.channel, Some(Channel::Index(2))), "{:?}", o.channel);
        (p.level, p.channel, p.time) = (1, 1, 0);
        let Some(Source::Zarr(_, o)) = p.load_source() else { panic!() };
        assert_eq!((o.level, o.time), (Some(1), Some(0)));
        assert!(matches!(o.channel, Some(Channel::Index(1))));
        let _ = std::fs::remove_dir_all(&root);
    }

    #[test]
    fn a_bad_pyramid_shows_an_error_naming_the_file_and_loads_nothing() {
        let root = std::env::temp_dir().join(format!("vrt-viewer-zarr-bad-{}.zarr", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        std::fs::create_dir_all(&root).unwrap();
        std::fs::write(root.join(".zgroup"), r#"{"zarr_format": 2}"#).unwrap();
        std::fs::write(root.join(".zattrs"), "{ not json").unwrap();
        let mut p = ZarrPick::start(root.clone(), None);
        wait(&mut p);
        let Some(Err(e)) = &p.pyramid else { panic!("a malformed .zattrs read as a pyramid") };
        assert!(e.contains(".zattrs") || e.contains(&root.display().to_string()), "the error names no file: {e}");
        assert!(p.load_source().is_none());
        assert_eq!((p.channels(), p.times()), (None, None));
        let _ = std::fs::remove_dir_all(&root);
    }
}
