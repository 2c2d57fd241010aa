//! The scripted test mode's runner: steps run frame by frame (see `crate::script`).

use std::collections::VecDeque;
use std::path::PathBuf;
use std::sync::atomic::Ordering;
use std::sync::{Arc, Mutex};
use std::time::Instant;

use super::input::input_batches;
use super::ViewerApp;
use crate::script::Step;

/// Where a whole-window screenshot callback leaves its result.
pub(crate) type ShotSlot = Arc<Mutex<Option<Result<(), String>>>>;

/// The scripted test mode's progress.
pub(crate) struct ScriptRunner {
    pub(crate) steps: VecDeque<Step>,
    /// Frame counter when the current `Frames` step began.
    pub(crate) frames_at_start: Option<u64>,
    /// Errors counted at the last `expect-error`.
    pub(crate) errors_seen: usize,
    pub(crate) exit_when_done: bool,
    pub(crate) started: Instant,
    /// Result of a pending whole-window screenshot.
    pub(crate) window_shot: Option<ShotSlot>,
    /// The current input step has queued its events.
    pub(crate) input_started: bool,
    /// `mark`: pictures shown and UI frames drawn then, and when.
    pub(crate) mark: Option<(u64, u64, Instant)>,
    /// The current `sleep` ends then.
    pub(crate) sleep_until: Option<Instant>,
}

impl ViewerApp {
    /// `set KEY VALUE` of the test script.
    pub(crate) fn apply_setting(&mut self, key: &str, value: &str) -> Result<(), String> {
        let on = || match value.to_ascii_lowercase().as_str() {
            "on" | "true" | "1" | "yes" => Ok(true),
            "off" | "false" | "0" | "no" => Ok(false),
            _ => Err(format!("expected on or off, got {value:?}")),
        };
        let num = || value.parse::<f32>().map_err(|_| format!("expected a number, got {value:?}"));
        let s = &mut self.scene.settings;
        match key {
            "ao" => s.ao.enabled = on()?,
            "shadows" => s.shadows = on()?,
            "volume-shadows" => s.volume_shadows = on()?,
            "transparency" => s.transparency = on()?,
            "ess" | "empty-space-skipping" => s.empty_space_skipping = on()?,
            "progressive" => self.progressive = on()?,
            "panels" => self.show_panels = on()?,
            "step" => s.step_size = num()?,
            "adaptive-step" => s.adaptive_step = num()?,
            "light-intensity" => {
                let v = num()?;
                for l in &mut self.scene.lights {
                    *l.intensity_mut() = v;
                }
            }
            "ao-radius" => s.ao.radius_voxels = num()?,
            "ao-directions" => s.ao.directions = num()? as u32,
            "ao-steps" => s.ao.steps = num()? as u32,
            "ao-strength" => s.ao.strength = num()?,
            "scale" | "render-scale" => self.render_scale = num()?.clamp(0.1, 1.0),
            "reduce-while-moving" => self.interactive_reduction = on()?,
            "gpu-timing" => self.gpu_timing = on()?,
            "tolerant-clicks" => self.tolerant_clicks = on()?,
            "debug-long-frame" => self.harness().long_frame_ms = Some(num()?.max(0.0) as u64),
            "debug-slow-render" => self.harness().slow_render_ms = num()?.max(0.0) as u64,
            "debug-no-render" => self.harness().no_render = on()?,
            "filter" => {
                // The "filtered copy" action on volume instance 0.
                let f = vrt_core::Filter::parse_list(value).map_err(|e| e.to_string())?;
                if self.scene.volume_instances.is_empty() {
                    return Err("no volume instance".into());
                }
                self.filtered_copy(0, f);
            }
            "slices" => self.slice_view.open = on()?,
            "record" => {
                // `set record DIR` starts recording into DIR (as the Record button with DIR in
                // its folder field), `set record off` stops it.
                if value.eq_ignore_ascii_case("off") {
                    self.stop_recording();
                } else {
                    self.record_dir = value.to_string();
                    self.start_recording()?;
                }
            }
            "keyframe" => match value {
                "add" => self.add_keyframe(),
                "clear" => self.keyframes.clear(),
                _ => return Err(format!("expected add or clear, got {value:?}")),
            },
            "export-camera-path" => self.export_camera_path(std::path::Path::new(value))?,
            "window-size" => {
                // The window's inner size in points, as a user's resize would set it.
                let (w, h) = value.split_once('x').ok_or("expected WxH")?;
                let n = |t: &str| t.parse::<f32>().map_err(|_| format!("bad size {value:?}"));
                self.egui_ctx.send_viewport_cmd(egui::ViewportCommand::InnerSize(egui::vec2(n(w)?, n(h)?)));
            }
            "head-light" => self.head_light = on()?,
            "save-png" => {
                // The Save PNG dialog's Save: `set save-png WxH:PATH`.
                let (size, path) = value.split_once(':').ok_or("expected WxH:PATH")?;
                let (w, h) = size.split_once('x').ok_or("expected WxH:PATH")?;
                let n = |t: &str| t.parse::<u32>().map_err(|_| format!("bad size {size:?}"));
                self.pending_save = Some((PathBuf::from(path), [n(w)?, n(h)?]));
            }
            "debug-lose-device" => {
                // Issue 14's recovery path: `mark` records a loss as the device-lost callback
                // would; `destroy` also destroys the renderer's own device (wgpu then fails every
                // call on it), as a driver reset would.
                let g = self.gpu.as_ref().ok_or("no GPU")?;
                let destroy = match value {
                    "mark" => false,
                    "destroy" if g.own.is_some() => true,
                    "destroy" => return Err("destroy needs --render-device own (destroying eframe's device ends the window)".into()),
                    _ => return Err(format!("expected mark or destroy, got {value:?}")),
                };
                g.renderer.health().mark_lost("simulated by the test script (set debug-lose-device)");
                if destroy {
                    g.renderer.device().destroy();
                }
            }
            "level" | "level-sigma" | "level-width" => {
                // The level slider of volume instance 0: its first isosurface's level when it
                // shows isosurfaces, else the whole transfer function.
                let x = num()?;
                let vi = self.scene.volume_instances.first_mut().ok_or("no volume instance")?;
                let stats = &self.scene.volumes[vi.volume].stats;
                match key {
                    "level" => crate::level::set_volume_level(vi, stats, x),
                    "level-sigma" => crate::level::set_volume_level(vi, stats, crate::level::from_sigma(x, stats)),
                    _ if crate::level::level_target(vi) == crate::level::LevelTarget::Isosurface => {
                        return Err("volume instance 0 shows isosurfaces, which have no width (set dvr on and remove them first)".into())
                    }
                    _ => crate::level::set_width(&mut vi.transfer, x),
                };
            }
            "dvr" | "lit" | "self-shadows" => {
                let v = on()?;
                let vi = self.scene.volume_instances.first_mut().ok_or("no volume instance")?;
                match key {
                    "dvr" => vi.display.dvr = v,
                    "lit" => vi.display.lit = v,
                    _ => vi.display.shadows = v,
                }
            }
            "iso" => {
                // `off`: volume instance 0 as DVR with the density preset (what the viewer showed
                // for a map before the first-picture rule); `on`: its isosurface at the 1% level.
                let v = on()?;
                let vi = self.scene.volume_instances.first_mut().ok_or("no volume instance")?;
                let vol = &self.scene.volumes[vi.volume];
                if v {
                    if vi.display.isosurfaces.is_empty() {
                        let q = vrt_core::first_picture::Quantiles::new(vol);
                        let l = vrt_core::first_picture::enclosing_level(vol, &q, vrt_core::first_picture::ENCLOSED_FRACTION);
                        vi.display.isosurfaces.push(vrt_core::Isosurface::new(l));
                    }
                } else {
                    vi.display.isosurfaces.clear();
                    vi.display.dvr = true;
                    vi.transfer = vrt_core::TransferFunction::preset(vrt_core::Preset::Density, &vol.stats);
                }
            }
            "scene-clip" => {
                // `off`, or one scene plane through the scene's centre with normal NX,NY,NZ
                // (`,surfaces`: it clips meshes and molecules too).
                if value.eq_ignore_ascii_case("off") {
                    self.scene.clip_planes.clear();
                } else {
                    let (lo, hi) = self.scene.bounds().ok_or("scene-clip: the scene is empty")?;
                    let c = (lo + hi) * 0.5;
                    let p = vrt_core::SceneClipPlane::parse(&format!("{},{},{},{value}", c.x, c.y, c.z))
                        .map_err(|e| format!("scene-clip NX,NY,NZ[,surfaces]: {e}"))?;
                    self.scene.clip_planes = vec![p];
                }
            }
            "scene-clip-offset" => {
                // Scene plane 0 moved along its normal to F times the scene's half extent along
                // it from the centre (-1: keeps everything, 1: nothing), as its offset slider.
                let f = num()?;
                let (lo, hi) = self.scene.bounds().ok_or("scene-clip-offset: the scene is empty")?;
                let p = self.scene.clip_planes.first_mut().ok_or("scene-clip-offset: no scene clipping plane (set scene-clip first)")?;
                let n = glam::Vec3::from(p.normal).normalize();
                let (c, half) = ((lo + hi) * 0.5, (hi - lo).abs().dot(n.abs()) * 0.5);
                p.point = (c + n * f * half).into();
            }
            "iso-opacity" => {
                let v = num()?;
                let vi = self.scene.volume_instances.first_mut().ok_or("no volume instance")?;
                let s = vi.display.isosurfaces.first_mut().ok_or("volume instance 0 has no isosurface")?;
                s.opacity = v.clamp(0.0, 1.0);
            }
            "mesh-scale" => {
                let k = num()?;
                if !(k.is_finite() && k > 0.0) {
                    return Err(format!("mesh-scale {k} must be > 0"));
                }
                let b = crate::scene_util::object_bounds(&self.scene, crate::scene_util::ObjectRef::Mesh(0)).ok_or("no mesh instance")?;
                let mi = &mut self.scene.mesh_instances[0];
                mi.transform = crate::scene_util::scale_about(&mi.transform, (b.0 + b.1) * 0.5, k);
            }
            "molecule-style" | "molecule-color" | "molecule-selection" | "molecule-opacity" => {
                use vrt_core::molecule::{ColorBy, Selection, Style};
                let mi = self.scene.molecule_instances.first_mut().ok_or("no molecule instance")?;
                let r = mi.representations.first_mut().ok_or("the molecule has no representation")?;
                match key {
                    "molecule-style" => {
                        r.style = Style::parse(value).ok_or_else(|| format!("unknown style {value:?}"))?;
                        r.atom_scale = r.style.default_atom_scale();
                        r.bond_radius = r.style.default_bond_radius();
                    }
                    "molecule-color" => r.color = ColorBy::parse(value).ok_or_else(|| format!("unknown colour scheme {value:?}"))?,
                    "molecule-selection" => r.selection = Selection::parse(value).map_err(|e| e.to_string())?,
                    _ => r.material.opacity = num()?.clamp(0.0, 1.0),
                }
            }
            _ => return Err(format!("unknown setting {key:?}")),
        }
        Ok(())
    }

    // ----------------------------------------------------------------------------------------
    // Script

    pub(crate) fn run_script(&mut self, ctx: &egui::Context) {
        let Some(mut sc) = self.script.as_mut().and_then(|h| h.runner.take()) else { return };
        let mut fail: Option<String> = self.harness().failure.take();
        let mut exit = false;
        while let Some(step) = sc.steps.front().cloned().filter(|_| fail.is_none()) {
            let done = match &step {
                Step::WaitLoaded => {
                    !self.loader.busy()
                        && (self.prepared.is_some() || self.frame_out() || self.scene_is_empty())
                        && self.gpu.as_ref().is_some_and(|g| g.target.is_some() || g.in_flight.is_some())
                        && (!self.force_render || self.script.as_ref().is_some_and(|h| h.no_render))
                }
                Step::Frames(n) => {
                    // Full-resolution frames (reduced ones while the camera moves do not count).
                    let start = *sc.frames_at_start.get_or_insert(self.stats.full_frames);
                    self.stats.full_frames >= start + *n as u64
                }
                Step::Expect(k, v) => {
                    let onoff = |b: bool| if b { "on".to_string() } else { "off".to_string() };
                    let vi0 = self.scene.volume_instances.first();
                    let got = match k.as_str() {
                        "panels" => Some(onoff(self.show_panels)),
                        "iso" => vi0.map(|v| onoff(!v.display.isosurfaces.is_empty())),
                        "dvr" => vi0.map(|v| onoff(v.display.dvr)),
                        "device-restarts" => Some(self.device_restarts.to_string()),
                        "prepares" => Some(self.stats.prepares.to_string()),
                        "compiling" => Some(onoff(self.compiling())),
                        "volumes" => Some(self.scene.volume_instances.len().to_string()),
                        "level-sigma" => {
                            vi0.map(|v| format!("{:.2}", crate::level::to_sigma(crate::level::volume_level(v), &self.scene.volumes[v.volume].stats)))
                        }
                        "camera-fit" => {
                            let mut c = self.controller.clone();
                            c.fit(self.scene.bounds(), self.view_aspect());
                            let d = (c.camera.eye - self.controller.camera.eye).length() + (c.camera.target - self.controller.camera.target).length();
                            let size = self.scene.bounds().map(|(lo, hi)| (hi - lo).length()).unwrap_or(1.0);
                            Some(onoff(d <= 1e-4 * size.max(1e-6)))
                        }
                        "help" => Some(onoff(self.show_help)),
                        "slice" => Some(onoff(self.slice_view.open)),
                        "camera-home" => Some(onoff(self.controller.camera == self.controller.home)),
                        "pictures-since-mark" => sc.mark.map(|m| (self.stats.frames - m.0).to_string()),
                        "frame-out" => Some(onoff(self.frame_out())),
                        "scene-clip-planes" => Some(self.scene.clip_planes.len().to_string()),
                        "size-warning" => Some(onoff(crate::scene_util::size_mismatch(&self.scene).is_some())),
                        "left-panel-fits" | "left-panel-clipped" | "right-panel-fits" | "right-panel-clipped" => {
                            // Of the last frame: the panel is at least its content's natural
                            // width (`fits`), or some control runs past its edge (`clipped`).
                            let f = &self.panel_fit[usize::from(k.starts_with("right"))];
                            let m = f.last;
                            eprintln!(
                                "vrt-viewer: script: {k}: panel {:.1} wide (cap {:.1}), content had {:.1}, took {:.1}, natural {:.1}{}",
                                f.outer,
                                f.cap,
                                m.available,
                                m.used,
                                m.natural_width(),
                                if f.user_sized { ", sized by the user" } else { "" }
                            );
                            Some(onoff(if k.ends_with("fits") { m.natural_width() <= m.available + 0.5 } else { m.overflow() > 0.5 }))
                        }
                        _ => None,
                    };
                    match got {
                        None => fail = Some(format!("expect: unknown key {k:?} (or no volume instance)")),
                        Some(g) if g != *v => fail = Some(format!("expect {k} {v}: it is {g}")),
                        Some(_) => {}
                    }
                    true
                }
                Step::Fit => {
                    self.fit_view();
                    true
                }
                Step::Frame { mesh, index } => {
                    let o = if *mesh { crate::scene_util::ObjectRef::Mesh(*index) } else { crate::scene_util::ObjectRef::Volume(*index) };
                    if crate::scene_util::object_bounds(&self.scene, o).is_none() {
                        fail = Some(format!("frame: there is no {o}"));
                    } else {
                        self.frame_object(o);
                    }
                    true
                }
                Step::ClickOn { name, hold_ms } => {
                    if !sc.input_started {
                        match self.widget_rects.get(name.as_str()).copied() {
                            Some(r) => {
                                sc.input_started = true;
                                self.harness().input_queue.extend(super::input::click_batches(r.center(), *hold_ms));
                                false
                            }
                            None => {
                                fail = Some(format!("click-on: no widget {name:?} (known: {:?})", self.widget_rects.keys().collect::<Vec<_>>()));
                                true
                            }
                        }
                    } else if self.harness().input_queue.is_empty() {
                        sc.input_started = false;
                        true
                    } else {
                        false
                    }
                }
                // The target is lent while a frame is out: the screenshot waits for it.
                Step::Screenshot(_) if self.frame_out() => false,
                Step::Screenshot(p) => {
                    if let Err(e) = self.save_screenshot(p) {
                        fail = Some(format!("screenshot: {e}"));
                    }
                    true
                }
                Step::WindowScreenshot(p) => match &sc.window_shot {
                    None => {
                        let slot = Arc::new(Mutex::new(None));
                        sc.window_shot = Some(slot.clone());
                        let path = p.clone();
                        let repaint = ctx.clone();
                        ctx.request_screenshot(move |img| {
                            let bytes: Vec<u8> = img.pixels.iter().flat_map(|c| c.to_array()).collect();
                            let r = image::save_buffer_with_format(
                                &path,
                                &bytes,
                                img.size[0] as u32,
                                img.size[1] as u32,
                                image::ExtendedColorType::Rgba8,
                                image::ImageFormat::Png,
                            )
                            .map_err(|e| format!("{}: {e}", path.display()));
                            if let Ok(mut s) = slot.lock() {
                                *s = Some(r);
                            }
                            repaint.request_repaint();
                        });
                        false
                    }
                    Some(slot) => {
                        let taken = slot.lock().ok().and_then(|mut s| s.take());
                        match taken {
                            Some(r) => {
                                if let Err(e) = r {
                                    fail = Some(format!("window-screenshot: {e}"));
                                }
                                sc.window_shot = None;
                                true
                            }
                            None => false,
                        }
                    }
                },
                Step::MouseDrag { .. } | Step::Click { .. } | Step::Scroll { .. } => {
                    if !sc.input_started {
                        sc.input_started = true;
                        self.harness().input_queue.extend(input_batches(&step).into_iter().map(|b| (b, 0)));
                        false
                    } else if self.harness().input_queue.is_empty() {
                        sc.input_started = false;
                        true
                    } else {
                        false
                    }
                }
                Step::Set(k, v) => {
                    if let Err(e) = self.apply_setting(k, v) {
                        fail = Some(format!("set {k} {v}: {e}"));
                    }
                    true
                }
                Step::Orbit(dx, dy) => {
                    self.controller.orbit(*dx, *dy);
                    true
                }
                Step::Pan(dx, dy) => {
                    self.controller.pan(*dx, *dy, self.viewport_px[1] as f32);
                    true
                }
                Step::Zoom(d) => {
                    self.controller.zoom(*d);
                    true
                }
                Step::Open(p) => {
                    self.open_paths(vec![p.clone()]);
                    true
                }
                Step::Drop(p) => {
                    self.harness().pending_drops.push(p.clone());
                    true
                }
                Step::ExpectError => {
                    if self.error_count > sc.errors_seen {
                        sc.errors_seen = self.error_count;
                    } else {
                        fail = Some("expect-error: no error was reported".into());
                    }
                    true
                }
                Step::SaveScene(p) => {
                    if let Err(e) = self.save_scene(p) {
                        fail = Some(format!("save-scene: {e}"));
                    }
                    true
                }
                Step::Type(text) => {
                    if !sc.input_started {
                        sc.input_started = true;
                        self.harness().input_queue.extend(text.chars().map(|c| (vec![egui::Event::Text(c.to_string())], 0)));
                        false
                    } else if self.harness().input_queue.is_empty() {
                        sc.input_started = false;
                        true
                    } else {
                        false
                    }
                }
                Step::Key(name) => {
                    if !sc.input_started {
                        match super::input::key_batches(name) {
                            Ok(b) => {
                                sc.input_started = true;
                                self.harness().input_queue.extend(b.into_iter().map(|e| (e, 0)));
                                false
                            }
                            Err(e) => {
                                fail = Some(e);
                                true
                            }
                        }
                    } else if self.harness().input_queue.is_empty() {
                        sc.input_started = false;
                        true
                    } else {
                        false
                    }
                }
                Step::AtLaunch => true,
                Step::Mark => {
                    sc.mark = Some((self.stats.frames, self.stats.ui_frames_total, Instant::now()));
                    true
                }
                Step::Sleep(ms) => {
                    let until = *sc.sleep_until.get_or_insert_with(|| Instant::now() + std::time::Duration::from_millis(*ms));
                    if Instant::now() >= until {
                        sc.sleep_until = None;
                        true
                    } else {
                        ctx.request_repaint_after(until - Instant::now());
                        false
                    }
                }
                Step::ExpectUiRate(min) => {
                    match sc.mark {
                        None => fail = Some("expect-ui-rate: no mark before it".into()),
                        Some((_, ui0, t0)) => {
                            let secs = t0.elapsed().as_secs_f64();
                            let rate = (self.stats.ui_frames_total - ui0) as f64 / secs.max(1e-6);
                            eprintln!("vrt-viewer: script: {} UI frames in {secs:.2} s since the mark: {rate:.1} a second", self.stats.ui_frames_total - ui0);
                            if rate < *min as f64 {
                                fail = Some(format!("expect-ui-rate {min}: the UI drew {rate:.1} frames a second since the mark"));
                            }
                        }
                    }
                    true
                }
                Step::Exit => {
                    exit = true;
                    true
                }
            };
            if !done {
                break;
            }
            eprintln!(
                "vrt-viewer: script: {step:?} done at {:.1} s (last frame {:.0} ms{})",
                sc.started.elapsed().as_secs_f64(),
                self.stats.submit_ms,
                self.stats.gpu_ms.map(|g| format!(", GPU {g:.0} ms")).unwrap_or_default()
            );
            sc.steps.pop_front();
            sc.frames_at_start = None;
            if fail.is_some() || exit {
                break;
            }
            if matches!(
                step,
                Step::Orbit(..)
                    | Step::Pan(..)
                    | Step::Zoom(..)
                    | Step::Open(_)
                    | Step::Drop(_)
                    | Step::Set(..)
                    | Step::MouseDrag { .. }
                    | Step::Click { .. }
                    | Step::Scroll { .. }
                    | Step::ClickOn { .. }
                    | Step::Fit
                    | Step::Frame { .. }
            ) {
                break; // let the next frame see the change
            }
        }
        if self.gpu.is_none() && !self.compiling() {
            fail = Some(self.gpu_error.clone().unwrap_or_else(|| "no GPU".into()));
            self.harness().exit_code.store(2, Ordering::SeqCst);
            exit = true;
        }
        if let Some(f) = fail {
            eprintln!("vrt-viewer: script failed: {f}");
            if self.harness().exit_code.load(Ordering::SeqCst) == 0 {
                self.harness().exit_code.store(1, Ordering::SeqCst);
            }
            exit = exit || sc.exit_when_done;
        }
        if exit {
            ctx.send_viewport_cmd(egui::ViewportCommand::Close);
            return;
        }
        let h = self.harness();
        h.wants_frames = matches!(sc.steps.front(), Some(Step::Frames(_)));
        // A screenshot needs the target home: no new frame goes out until it is taken.
        h.holds_frames = matches!(sc.steps.front(), Some(Step::Screenshot(_)));
        if !sc.steps.is_empty() {
            h.runner = Some(sc);
        }
    }
}
