//! Files in and out: background loading merged into the scene, object removal, view fitting,
//! screenshots and scene files.

use std::path::{Path, PathBuf};

use glam::{Mat4, Vec3};
use vrt_core::Light;

use super::ViewerApp;
use crate::loader::{Histogram, Item, Msg, Source};
use crate::scene_util::{object_bounds, ObjectRef};
use vrt_core::camera_controller::CameraController;
use vrt_core::Scene;

impl ViewerApp {
    /// Starts loading files in the background.
    pub fn open_paths(&mut self, paths: Vec<PathBuf>) {
        if paths.is_empty() {
            return;
        }
        // An OME-Zarr image opens the level/channel/time picker first (panels/zarr_pick.rs).
        let (zarr, files): (Vec<PathBuf>, Vec<PathBuf>) =
            paths.into_iter().partition(|p| vrt_core::io::volume_format(p) == Some(vrt_core::io::VolumeFormat::Zarr));
        if let Some(z) = zarr.into_iter().last() {
            self.zarr_pick = Some(super::zarr_pick::ZarrPick::start(z, Some(self.egui_ctx.clone())));
        }
        self.loader.spawn(files.into_iter().map(Source::File).collect());
    }

    /// Starts making a filtered copy of volume instance `instance` in the background.
    pub fn filtered_copy(&mut self, instance: usize, filters: Vec<vrt_core::Filter>) {
        let Some(vi) = self.scene.volume_instances.get(instance) else { return };
        let Some(v) = self.scene.volumes.get(vi.volume) else { return };
        let source = Source::Filtered { volume: std::sync::Arc::new(v.clone()), filters, instance, transform: vi.transform };
        self.loader.spawn(vec![source]);
    }

    /// Merges a loaded item. Whole scenes replace the current one; volumes and meshes are added.
    /// If the result cannot be uploaded, the previous scene is kept.
    pub(crate) fn merge(&mut self, label: String, item: Item, ms: f64) {
        /// How to take a merge back if the GPU upload fails (no copy of the scene's voxels).
        enum Undo {
            Replace(Box<Scene>, Vec<Histogram>),
            PopVolume,
            PopMesh,
            PopMolecule,
        }
        // Files added to a scene with nothing visible: look at them (a scene file has its camera).
        let fit = !self.any_visible() && !matches!(item, Item::Scene(..));
        let old_controller = self.controller.clone();
        let old_lights = self.scene.lights.clone();
        let warnings_before = vrt_core::scene_warnings::scene_warnings(&self.scene);
        // A volume's first picture: why it shows as it does, and the structure to frame.
        let mut first_picture: Option<(String, Option<(Vec3, Vec3)>)> = None;
        let undo = match item {
            Item::Scene(s, h) => {
                let old = std::mem::replace(&mut self.scene, *s);
                let old_h = std::mem::replace(&mut self.histograms, h);
                self.controller = CameraController::new(self.scene.camera);
                if let Some((lo, hi)) = self.scene.bounds() {
                    self.controller.set_scale_from_distance((hi - lo).length() * 0.5);
                }
                Undo::Replace(Box::new(old), old_h)
            }
            Item::Volume(v, auto, h) => {
                let auto = *auto;
                let i = self.scene.add_volume(*v, Mat4::IDENTITY, auto.transfer);
                let vi = &mut self.scene.volume_instances[i];
                vi.display = auto.display;
                // The focus is in the volume's own frame: through the instance transform.
                let focus = auto.focus.map(|(lo, hi)| world_box(&vi.transform, lo, hi));
                first_picture = Some((auto.reason, focus));
                self.histograms.push(h);
                Undo::PopVolume
            }
            Item::Filtered { volume, auto, histogram, source_instance, transform } => {
                let auto = *auto;
                let i = self.scene.add_volume(*volume, transform, auto.transfer);
                self.scene.volume_instances[i].display = auto.display;
                first_picture = Some((auto.reason, None));
                self.histograms.push(histogram);
                if let Some(src) = self.scene.volume_instances.get_mut(source_instance) {
                    src.visible = false;
                }
                Undo::PopVolume
            }
            Item::Mesh(m) => {
                self.scene.add_mesh(*m, Mat4::IDENTITY);
                Undo::PopMesh
            }
            Item::Molecule(m) => {
                // The first picture (vrt_core::first_picture_molecule): cartoon by chain,
                // ligands as ball-and-stick, water hidden; AO and ambient light on.
                let (_, reason) = vrt_core::first_picture_molecule::add_molecule_first_picture(&mut self.scene, *m, Mat4::IDENTITY, None);
                first_picture = Some((reason, None));
                Undo::PopMolecule
            }
        };
        if self.scene.lights.is_empty() {
            self.scene.lights.push(Light::Directional { direction: Vec3::new(-0.4, -0.8, -0.5).normalize(), color: [1.0; 3], intensity: 1.0 });
        }
        if fit {
            // A map opened as an isosurface frames the structure inside its box, not the box.
            let focus = first_picture.as_ref().and_then(|f| f.1);
            self.controller.fit(focus.or_else(|| self.scene.bounds()), self.view_aspect());
            self.controller.home = self.controller.camera;
        }
        self.generation += 1;
        match self.prepare_now() {
            Ok(prep_ms) => {
                self.info(format!("loaded {label} in {ms:.0} ms (GPU upload {prep_ms:.0} ms)"));
                // What would leave the picture empty or wrong without an error (a level outside
                // the data, a selection matching nothing, a far molecule, the readers' notes):
                // the warnings this load added, in the messages and as a toast.
                for w in vrt_core::scene_warnings::scene_warnings(&self.scene).into_iter().filter(|w| !warnings_before.contains(w)) {
                    self.toast(format!("warning: {w}"));
                }
                if let Some((reason, _)) = first_picture {
                    let name = Path::new(&label).file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or(label.clone());
                    let note = format!("{name}: {reason}");
                    self.first_picture_note = Some(note.clone());
                    self.toast(note);
                }
            }
            Err(e) => {
                // Keep everything that was loaded before.
                match undo {
                    Undo::Replace(old, old_h) => {
                        self.scene = *old;
                        self.histograms = old_h;
                    }
                    Undo::PopVolume => {
                        self.scene.volume_instances.pop();
                        self.scene.volumes.pop();
                        self.histograms.pop();
                    }
                    Undo::PopMesh => {
                        self.scene.mesh_instances.pop();
                        self.scene.meshes.pop();
                    }
                    Undo::PopMolecule => {
                        self.scene.molecule_instances.pop();
                        self.scene.molecules.pop();
                    }
                }
                self.scene.lights = old_lights;
                self.controller = old_controller;
                self.generation += 1;
                self.error(format!("{label}: {e}"));
                if !self.scene_is_empty() {
                    if let Err(e) = self.prepare_now() {
                        self.error(format!("cannot upload the previous scene again: {e}"));
                    }
                }
            }
        }
    }

    /// Removes a volume instance (and its volume when no other instance shows it or is coloured
    /// by it).
    pub fn remove_volume_instance(&mut self, i: usize) {
        if i >= self.scene.volume_instances.len() {
            return;
        }
        let v = self.scene.volume_instances.remove(i).volume;
        if !self.scene.volume_instances.iter().any(|vi| vi.volume == v || vi.display.color_by.is_some_and(|c| c.volume == v)) {
            self.scene.volumes.remove(v);
            if v < self.histograms.len() {
                self.histograms.remove(v);
            }
            for vi in &mut self.scene.volume_instances {
                if vi.volume > v {
                    vi.volume -= 1;
                }
                if let Some(c) = vi.display.color_by.as_mut().filter(|c| c.volume > v) {
                    c.volume -= 1;
                }
            }
        }
        self.generation += 1;
    }

    /// Removes a mesh instance (and its mesh when no other instance uses it).
    pub fn remove_mesh_instance(&mut self, i: usize) {
        if i >= self.scene.mesh_instances.len() {
            return;
        }
        let m = self.scene.mesh_instances.remove(i).mesh;
        if !self.scene.mesh_instances.iter().any(|mi| mi.mesh == m) {
            self.scene.meshes.remove(m);
            for mi in &mut self.scene.mesh_instances {
                if mi.mesh > m {
                    mi.mesh -= 1;
                }
            }
        }
        self.generation += 1;
    }

    /// Removes a molecule instance (and its molecule when no other instance uses it).
    pub fn remove_molecule_instance(&mut self, i: usize) {
        if i >= self.scene.molecule_instances.len() {
            return;
        }
        let m = self.scene.molecule_instances.remove(i).molecule;
        if !self.scene.molecule_instances.iter().any(|mi| mi.molecule == m) {
            self.scene.molecules.remove(m);
            for mi in &mut self.scene.molecule_instances {
                if mi.molecule > m {
                    mi.molecule -= 1;
                }
            }
        }
        self.generation += 1;
    }

    /// Whether any object is visible.
    pub fn any_visible(&self) -> bool {
        self.scene.volume_instances.iter().any(|v| v.visible)
            || self.scene.mesh_instances.iter().any(|m| m.visible)
            || self.scene.molecule_instances.iter().any(|m| m.visible)
    }

    /// Width / height of the view (1 before the first frame).
    pub fn view_aspect(&self) -> f32 {
        let [w, h] = self.viewport_px;
        if w == 0 || h == 0 {
            1.0
        } else {
            w as f32 / h as f32
        }
    }

    /// Frames every visible object in both fields of view.
    pub fn fit_view(&mut self) {
        self.controller.fit(self.scene.bounds(), self.view_aspect());
    }

    /// Frames one object (hidden ones too).
    pub fn frame_object(&mut self, o: ObjectRef) {
        match object_bounds(&self.scene, o) {
            Some(b) => self.controller.fit(Some(b), self.view_aspect()),
            None => self.error(format!("{o} has no extent to frame")),
        }
    }

    /// Scales mesh instance `i` uniformly about its centre so that its size matches `reference`'s,
    /// and moves its centre onto the reference's centre.
    pub fn scale_mesh_to_match(&mut self, i: usize, reference: ObjectRef) {
        let (Some((lo, hi)), Some((rlo, rhi))) = (object_bounds(&self.scene, ObjectRef::Mesh(i)), object_bounds(&self.scene, reference)) else { return };
        let (size, rsize) = ((hi - lo).length(), (rhi - rlo).length());
        if !(size > 0.0 && rsize > 0.0) {
            return;
        }
        let k = rsize / size;
        let (c, rc) = ((lo + hi) * 0.5, (rlo + rhi) * 0.5);
        let mi = &mut self.scene.mesh_instances[i];
        mi.transform = Mat4::from_translation(rc) * Mat4::from_scale(Vec3::splat(k)) * Mat4::from_translation(-c) * mi.transform;
        self.info(format!("mesh {i} scaled by {k:.4} and centred on {reference}"));
        // The camera was framed for the old size: frame the scene again, or the view may be blank.
        self.fit_view();
    }

    pub fn reset_view(&mut self) {
        self.controller.reset();
    }

    // ----------------------------------------------------------------------------------------
    // Saving

    pub fn save_screenshot(&mut self, path: &Path) -> Result<(), String> {
        let gpu = self.gpu.as_ref().ok_or("no GPU")?;
        if gpu.in_flight.is_some() {
            return Err("a frame is rendering; save again when it is shown".into());
        }
        let t = gpu.target.as_ref().ok_or("nothing rendered yet")?;
        let rgba = t.read_rgba8(gpu.device(), gpu.queue()).map_err(|e| e.to_string())?;
        let (w, h, accumulated) = (t.width, t.height, t.accumulated);
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        }
        image::save_buffer_with_format(path, &rgba, w, h, image::ExtendedColorType::Rgba8, image::ImageFormat::Png)
            .map_err(|e| format!("{}: {e}", path.display()))?;
        let abs = std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf());
        self.toast(format!("saved screenshot {} ({w}x{h}, {accumulated} accumulated frames)", abs.display()));
        Ok(())
    }

    pub fn save_scene(&mut self, path: &Path) -> Result<(), String> {
        self.scene.camera = self.controller.camera;
        vrt_core::scene_file::save_scene(&self.scene, path).map_err(|e| e.to_string())?;
        let abs = std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf());
        self.toast(format!("saved scene {}", abs.display()));
        Ok(())
    }

    pub(crate) fn poll_background(&mut self, ctx: &egui::Context) {
        // A loaded item is merged (and uploaded) only while no frame is out: the uploaded scene
        // is lent to the render thread meanwhile. It waits in the loader's queue, and no new
        // accumulation frame goes out while it waits (`render_if_needed`), so it is merged as
        // soon as the frame out comes home. Errors are reported at once.
        self.loader.receive();
        let loaded = self.loader.take(!(self.frame_out() || self.compiling()));
        if self.loader.has_loaded_waiting() {
            ctx.request_repaint();
        }
        for m in loaded {
            match m {
                Msg::Started(_) => {}
                Msg::Loaded { label, item, ms } => self.merge(label, item, ms),
                Msg::Failed { label, error } => {
                    let text = if error.contains(&label) { error } else { format!("{label}: {error}") };
                    self.error(text);
                }
            }
        }
        let wgpu_errors: Vec<String> = self.gpu.as_ref().map(|g| g.take_uncaptured()).unwrap_or_default();
        for e in wgpu_errors {
            // The same validation error tends to come back every frame: report it once.
            if let Some(h) = self.script.as_mut().filter(|h| h.runner.is_some() && h.failure.is_none()) {
                h.failure = Some(format!("GPU error: {e}"));
            }
            if self.seen_gpu_errors.insert(e.clone()) {
                self.error(format!("GPU: {e}"));
            } else {
                self.repeated_gpu_errors += 1;
            }
        }
        // Drag and drop.
        let dropped: Vec<PathBuf> = ctx.input(|i| i.raw.dropped_files.iter().map(|f| f.path().to_path_buf()).collect());
        if !dropped.is_empty() {
            self.open_paths(dropped);
        }
    }
}

/// The world-space axis-aligned box of the local box `[lo, hi]` under `t`.
fn world_box(t: &Mat4, lo: Vec3, hi: Vec3) -> (Vec3, Vec3) {
    (0..8).fold((Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)), |(a, b), i| {
        let c = Vec3::new(if i & 1 == 0 { lo.x } else { hi.x }, if i & 2 == 0 { lo.y } else { hi.y }, if i & 4 == 0 { lo.z } else { hi.z });
        let p = t.transform_point3(c);
        (a.min(p), b.max(p))
    })
}
