//! The eframe application: composes the panels around the view and drives the per-frame work of
//! the state (background results, GPU sync, the test script).

use std::time::Instant;

use crate::panels;
use crate::shortcuts::Action;
use crate::state::ViewerApp;

/// Each side panel takes at most this share of the window's width (the user can drag it wider
/// up to that), so the view keeps at least a fifth of it with both panels open.
const SIDE_PANEL_MAX_SHARE: f32 = 0.4;

/// Widths the side panels open at (points) before they grow to fit their widest rows
/// (`panels::fit`).
const LEFT_PANEL_WIDTH: f32 = 340.0;
const RIGHT_PANEL_WIDTH: f32 = 270.0;

/// Points a slider row takes besides the slider: its value field and its longest label ("volume
/// radius (voxels)", about 145 points in the default font) with the spacing between.
const SLIDER_ROW_EXTRA: f32 = 215.0;

/// egui's default longest click (s); see `frame_time_tolerant_clicks`.
const CLICK_SECONDS: f64 = 0.8;

impl ViewerApp {
    /// egui drops a click whose press and release are more than `max_click_duration` apart, and
    /// measures that between frame start times (called from `raw_input_hook`, before egui reads
    /// the frame's input). A click whose press and release straddle one
    /// slow frame (a software rasteriser can take a second or more) would be lost, so the limit
    /// grows with the last frame's duration.
    fn frame_time_tolerant_clicks(&mut self, ctx: &egui::Context) {
        let now = Instant::now();
        if let Some(t) = self.last_ui_start {
            self.last_ui_frame_s = now.duration_since(t).as_secs_f64();
        }
        self.last_ui_start = Some(now);
        let want = if self.tolerant_clicks { CLICK_SECONDS + 1.5 * self.last_ui_frame_s } else { CLICK_SECONDS };
        ctx.options_mut(|o| {
            // Shrinks back gradually after a slow frame.
            let cur = o.input_options.max_click_duration;
            o.input_options.max_click_duration = if want >= cur || !self.tolerant_clicks { want } else { (cur * 0.9).max(want) };
        });
    }
}

impl ViewerApp {
    /// Side panel `k` (0 left: the scene; 1 right: rendering): resizable, at most `max_side`
    /// wide, opened at its default width and grown to fit its widest row until the user drags its
    /// edge (`panels::fit`); its rows wrap and it scrolls only vertically.
    fn side_panel(&mut self, ui: &mut egui::Ui, k: usize, max_side: f32, add: impl FnOnce(&mut Self, &mut egui::Ui)) {
        let (id, default, left) = if k == 0 { ("scene-panel", LEFT_PANEL_WIDTH, true) } else { ("render-panel", RIGHT_PANEL_WIDTH, false) };
        let mut panel = if left { egui::Panel::left(id) } else { egui::Panel::right(id) };
        panel = panel.resizable(true).default_size(default.min(max_side)).size_range(120f32.min(max_side)..=max_side);
        let imposed = self.panel_fit[k].pending.take();
        if let Some(w) = imposed {
            panel = panel.exact_size(w.min(max_side));
        }
        let measure_rows = self.panel_fit[k].fitting();
        // At the cap (a narrow window) sliders narrow so that a slider with its value and label
        // still fits; below the cap the panel grows to them instead.
        let capped = self.panel_fit[k].outer > 0.0 && self.panel_fit[k].outer >= max_side - 0.5;
        let r = panel.show(ui, |ui| {
            egui::ScrollArea::vertical()
                .show(ui, |ui| {
                    ui.spacing_mut().slider_width = if capped { (ui.available_width() - SLIDER_ROW_EXTRA).clamp(40.0, 90.0) } else { 90.0 };
                    panels::fit::measured(ui, measure_rows, |ui| add(self, ui))
                })
                .inner
        });
        if self.panel_fit[k].observe(r.response.rect.width(), max_side, r.inner, imposed.is_some()) {
            ui.ctx().request_repaint();
        }
    }
}

impl eframe::App for ViewerApp {
    fn on_exit(&mut self) {
        // A recording's frames are all written (and encoded) before the process ends.
        self.stop_recording();
        self.poll_recording(true);
        // A frame (or a Save PNG) still out on the render thread finishes first.
        let ended = self.gpu.as_mut().is_none_or(|g| g.shutdown(std::time::Duration::from_secs(120)));
        // A pipeline build still running is inside the shader compiler: `main` then ends the
        // process without running the driver's exit handlers (see `main::exit`).
        crate::state::THREADS_IN_DRIVER.store(!ended || self.compiling(), std::sync::atomic::Ordering::SeqCst);
    }

    fn raw_input_hook(&mut self, ctx: &egui::Context, raw_input: &mut egui::RawInput) {
        self.feed_raw_input(raw_input);
        // Before egui reads this frame's input, so a release after a slow frame sees the limit.
        self.frame_time_tolerant_clicks(ctx);
    }

    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        let ctx = ui.ctx().clone();
        self.stats.frame_nr = ctx.cumulative_pass_nr();
        self.stats.ui_frame();
        if self.stats.ui_frames_total == 1 {
            let ms = crate::state::PROCESS_START.get().map(|t| t.elapsed().as_secs_f64() * 1e3).unwrap_or(0.0);
            eprintln!("vrt-viewer: first frame drawn {ms:.0} ms after start{}", if self.compiling() { " (shaders compiling)" } else { "" });
        }
        self.poll_renderer_build();
        self.poll_background(&ctx);
        self.poll_recording(false);
        for a in crate::shortcuts::pressed(&ctx) {
            match a {
                Action::TogglePanels => self.show_panels = !self.show_panels,
                Action::ToggleHelp => self.show_help = !self.show_help,
                Action::ToggleSlices => self.slice_view.open = !self.slice_view.open,
                Action::Fit => self.fit_view(),
                Action::ResetView => self.reset_view(),
                Action::Undo => self.undo(),
                Action::Redo => self.redo(),
            }
        }
        self.observe_history();

        // The toolbar always shows (path field, saves, panel toggles), the panels fold away.
        egui::Panel::top("toolbar").show(ui, |ui| panels::files::toolbar(self, ui));
        egui::Panel::bottom("status").show(ui, |ui| panels::status::status_bar(self, ui));
        let max_side = (ctx.content_rect().width() * SIDE_PANEL_MAX_SHARE).max(80.0);
        if self.show_panels && self.show_left {
            self.side_panel(ui, 0, max_side, |app, ui| {
                panels::objects::objects_panel(app, ui);
                ui.separator();
                panels::transfer::transfer_panel(app, ui);
            });
        }
        if self.show_panels && self.show_right {
            self.side_panel(ui, 1, max_side, |app, ui| {
                panels::effects::effects_panel(app, ui);
                ui.separator();
                panels::light::light_panel(app, ui);
                ui.separator();
                panels::movie::movie_panel(app, ui);
            });
        }
        if let Some((p, size)) = self.pending_save.clone() {
            match self.start_save(&p, size) {
                Ok(true) => {
                    self.pending_save = None;
                    self.toast(format!("rendering {}x{} for {}", size[0], size[1], p.display()));
                }
                Ok(false) => {}
                Err(e) => {
                    self.pending_save = None;
                    self.error(format!("Save PNG: {e}"));
                }
            }
        }
        let t_view = Instant::now();
        egui::CentralPanel::no_frame().show(ui, |ui| panels::viewport::viewport(self, ui));
        let view_ms = t_view.elapsed().as_secs_f64() * 1e3;
        panels::viewport::messages_window(self, &ctx);
        panels::slice_view::slice_window(self, &ctx);
        panels::files::save_dialog(self, &ctx);
        panels::zarr_pick::window(self, &ctx);
        if self.show_help {
            let mut open = true;
            panels::overlays::help_window(&mut open, &ctx);
            self.show_help &= open;
        }
        self.run_script(&ctx);
        if self.frame_log {
            // `VRT_VIEWER_FRAME_LOG=1`: where each frame's time goes (the previous frame's total
            // includes eframe's paint and present, which run after `ui`).
            eprintln!(
                "vrt-viewer: frame {}: previous frame {:.0} ms; view (sync + render submit) {view_ms:.0} ms, of which render call {:.0} ms (GPU {:?} ms); {}; GPU busy skips {}",
                self.stats.frame_nr,
                self.last_ui_frame_s * 1e3,
                self.stats.submit_ms,
                self.stats.gpu_ms.map(|g| g.round()),
                match self.gpu.as_ref().and_then(|g| g.shown) {
                    Some(t) => format!("showing {}x{}", t.width, t.height),
                    None => "nothing shown".into(),
                },
                self.gpu_busy_skips
            );
        }
        if let Some(ms) = self.script.as_mut().and_then(|h| h.long_frame_ms.take()) {
            // Test hook (`set debug-long-frame MS`, `click-on NAME MS`): a frame as long as a
            // slow render; input that arrives meanwhile must still count.
            std::thread::sleep(std::time::Duration::from_millis(ms));
            ctx.request_repaint();
        }
        if let Some(after) = self.repaint_after() {
            ctx.request_repaint_after(after);
        }
        if let Some(until) = self.toasts.iter().map(|t| t.1).max() {
            ctx.request_repaint_after(until.saturating_duration_since(Instant::now()));
        }
    }
}
