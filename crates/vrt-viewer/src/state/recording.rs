//! The viewer's movie recording and camera path (`crate::movie`): starting and stopping a
//! recording, handing it the pictures the view shows, keyframes of the camera and their export
//! into the scene file.

use std::path::Path;

use super::ViewerApp;

/// Frames per second of a recording's MP4 and of an exported camera path.
pub const MOVIE_FPS: f32 = 30.0;

impl ViewerApp {
    /// Starts recording into a fresh folder named by `record_dir` (own device only: the render
    /// thread hands the pixels back; on eframe's device the view never reads them).
    pub fn start_recording(&mut self) -> Result<(), String> {
        if self.recording.is_some() {
            return Ok(());
        }
        let gpu = self.gpu.as_mut().ok_or("no GPU")?;
        if !gpu.threaded() {
            return Err("Record needs --render-device own (the default)".into());
        }
        let base = self.record_dir.trim();
        let dir = crate::movie::fresh_folder(Path::new(if base.is_empty() { "vrt-recording" } else { base }));
        let r = crate::movie::Recorder::start(dir, MOVIE_FPS)?;
        gpu.keep_pixels = true;
        let abs = std::fs::canonicalize(&r.dir).unwrap_or_else(|_| r.dir.clone());
        self.recording = Some(r);
        // The picture on screen now is the first frame once it is rendered again.
        self.force_render = true;
        self.toast(format!("recording into {}", abs.display()));
        Ok(())
    }

    /// Stops recording; the frames are written (and encoded) on the recorder's thread.
    pub fn stop_recording(&mut self) {
        let Some(r) = self.recording.take() else { return };
        if let Some(g) = self.gpu.as_mut() {
            g.keep_pixels = false;
        }
        self.info(format!("recording stopped after {} frames; writing {}", r.frames, r.dir.display()));
        self.finishing = Some(r.stop());
    }

    /// Record button and `set record`.
    pub fn toggle_recording(&mut self) {
        if self.recording.is_some() {
            self.stop_recording();
        } else if let Err(e) = self.start_recording() {
            self.error(format!("Record: {e}"));
        }
    }

    /// A full-resolution picture reached the view.
    pub(crate) fn record_frame(&mut self, w: u32, h: u32, px: &[u8]) {
        if let Some(r) = self.recording.as_mut() {
            r.push(w, h, px);
        }
    }

    /// The stopped recording's outcome, once its writer has ended (`block`: wait, at exit).
    pub(crate) fn poll_recording(&mut self, block: bool) {
        let Some(f) = self.finishing.as_mut() else { return };
        let Some(result) = f.poll(block) else { return };
        self.finishing = None;
        match result {
            Ok(msg) => self.toast(msg),
            Err(e) => self.error(format!("Record: {e}")),
        }
    }

    /// "Add keyframe": the current camera (and isosurface level) at the next keyframe's frame.
    pub fn add_keyframe(&mut self) {
        let frame = self.keyframes.last().map_or(0, |k| k.frame + self.keyframe_spacing.max(1));
        let k = crate::movie::keyframe(&self.controller.camera, &self.scene, frame);
        self.keyframes.push(k);
        self.toast(format!("keyframe {} at frame {frame}", self.keyframes.len()));
    }

    /// "Export camera path": the scene file at `path` with the keyframes as its `[movie]` table.
    pub fn export_camera_path(&mut self, path: &Path) -> Result<(), String> {
        if self.keyframes.is_empty() {
            return Err("no keyframes: add some with \"Add keyframe\" first".into());
        }
        let spec = crate::movie::camera_path(&self.keyframes, MOVIE_FPS);
        crate::movie::save_scene_with_movie(&self.scene, &self.controller.camera, &spec, path)?;
        let abs = std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf());
        self.toast(format!(
            "saved scene {} with a camera path of {} keyframes over {} frames (replay: vrt movie {} -o movie.mp4)",
            abs.display(),
            self.keyframes.len(),
            self.keyframes.last().map_or(0, |k| k.frame + 1),
            abs.display()
        ));
        Ok(())
    }
}
