//! The state of an open OME-Zarr picker (its window is `panels::zarr_pick`): the pyramid's
//! metadata, read on a worker thread (no chunk), and the level, channel and time chosen.

use std::path::PathBuf;
use std::sync::mpsc::{channel, Receiver};

use vrt_core::io::zarr::{Channel, Multiscale, ZarrOptions};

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

    pub fn poll(&mut self) {
        if let Some(rx) = &self.rx {
            if let Ok(r) = rx.try_recv() {
                // Default level: the one a plain load would choose (the budget rule).
                if let Ok(ms) = &r {
                    let opts = vrt_core::io::LoadOptions::default();
                    self.level =
                        vrt_core::io::zarr::choose_level(&self.path, ms, &ZarrOptions::default(), opts.max_bytes).map_or(ms.levels.len() - 1, |(l, _)| l);
                }
                self.pyramid = Some(r);
                self.rx = None;
            }
        }
    }

    /// The options for the loader.
    pub fn options(&self) -> ZarrOptions {
        ZarrOptions { level: Some(self.level), channel: Some(Channel::Index(self.channel)), time: Some(self.time), ..Default::default() }
    }
}
