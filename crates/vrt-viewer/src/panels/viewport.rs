//! The central view: the render texture scaled to the panel, with overlays (loading, drop hint,
//! errors) over it. Camera input is handled by `ViewerApp::view_input`.

use egui::Color32;

use crate::state::ViewerApp;

/// Draws the view into `ui`'s remaining space.
pub fn viewport(app: &mut ViewerApp, ui: &mut egui::Ui) {
    let (rect, resp) = app.view_input(ui);
    let painter = ui.painter_at(rect);
    let bg = app.scene.settings.background;
    painter.rect_filled(rect, 0.0, crate::tf_editor::to_color32([bg[0], bg[1], bg[2]], 1.0));
    // The full-resolution image, or the reduced one (scaled up by the linear sampler) while the
    // camera moves.
    if let Some(f) = app.gpu.as_ref().and_then(|g| g.shown) {
        if app.prepared.is_some() || app.frame_out() {
            painter.image(f.texture, rect, egui::Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(f.uv[0], f.uv[1])), Color32::WHITE);
        }
    }
    if let Some((build, _)) = &app.renderer_build {
        // The pipelines compile in the background (seconds on a software rasteriser).
        let text = format!("compiling shaders… {:.0} s", build.since.elapsed().as_secs_f64());
        egui::Area::new(egui::Id::unique("compiling-overlay")).fixed_pos(rect.center() - egui::vec2(110.0, 40.0)).show(ui.ctx(), |ui| {
            egui::Frame::popup(ui.style()).show(ui, |ui| {
                ui.horizontal(|ui| {
                    ui.spinner();
                    ui.label(text);
                });
            });
        });
    }
    if !app.scene_is_empty() {
        panels_overlays(app, &painter, rect);
    }
    // Overlays: loading spinner, drop hint, GPU error.
    if app.loader.busy() {
        let text = format!("loading {}…", app.loader.current.clone().unwrap_or_default());
        let c = rect.center();
        egui::Area::new(egui::Id::unique("loading-overlay")).fixed_pos(c - egui::vec2(120.0, 14.0)).show(ui.ctx(), |ui| {
            egui::Frame::popup(ui.style()).show(ui, |ui| {
                ui.horizontal(|ui| {
                    ui.spinner();
                    ui.label(text);
                });
            });
        });
    }
    // Streamed bricks still loading: a small spinner in the view's top right corner.
    if let Some(i) = app.stream.indicator().filter(|i| i.loading()) {
        let text = format!("{} bricks loading", i.missing);
        egui::Area::new(egui::Id::unique("stream-overlay")).fixed_pos(rect.right_top() + egui::vec2(-170.0, 8.0)).show(ui.ctx(), |ui| {
            egui::Frame::popup(ui.style()).show(ui, |ui| {
                ui.horizontal(|ui| {
                    ui.spinner();
                    ui.label(text);
                });
            });
        });
    }
    let hovering = ui.input(|i| !i.raw.hovered_files.is_empty());
    if hovering {
        painter.rect_filled(rect, 0.0, Color32::from_black_alpha(120));
        painter.text(
            rect.center(),
            egui::Align2::CENTER_CENTER,
            "Drop to open: volumes (.mrc .map .ccp4 .dx .cube .nrrd), models (.pdb .cif), .obj meshes, .toml scenes",
            egui::FontId::proportional(18.0),
            Color32::WHITE,
        );
    }
    if let Some(e) = app.gpu_error.clone() {
        painter.text(rect.center(), egui::Align2::CENTER_CENTER, &e, egui::FontId::proportional(14.0), Color32::LIGHT_RED);
        if app.device_lost && app.gpu.is_some() {
            // The scene is still in memory: a new device gets it uploaded again.
            let mut restart = false;
            egui::Area::new(egui::Id::unique("restart-renderer")).fixed_pos(rect.center() + egui::vec2(-70.0, 24.0)).show(ui.ctx(), |ui| {
                restart = ui.button("Restart renderer").on_hover_text("Open a new GPU device and upload the scene again").clicked();
            });
            if restart {
                app.restart_renderer();
            }
        }
    } else if app.scene_is_empty() && !app.loader.busy() {
        painter.text(
            rect.center(),
            egui::Align2::CENTER_CENTER,
            "Empty scene: open a file (path field above) or drop one here",
            egui::FontId::proportional(14.0),
            Color32::GRAY,
        );
    }
    // Toasts: confirmations (saves) for a few seconds, over the bottom of the view.
    let now = std::time::Instant::now();
    app.toasts.retain(|t| t.1 > now);
    if !app.toasts.is_empty() {
        egui::Area::new(egui::Id::unique("toasts")).fixed_pos(rect.left_bottom() + egui::vec2(8.0, -8.0 - 26.0 * app.toasts.len() as f32)).show(
            ui.ctx(),
            |ui| {
                for (text, _) in &app.toasts {
                    egui::Frame::popup(ui.style()).fill(Color32::from_rgb(30, 70, 40)).show(ui, |ui| {
                        ui.colored_label(Color32::WHITE, text);
                    });
                }
            },
        );
    }
    // No hover tooltip on the view: egui shows it at the pointer once the pointer rests, and over
    // a slow frame it then sits on top of the view and takes the next wheel or drag. The help
    // is the status bar's "?".
    let _ = resp;
}

/// The axes triad and the scale bar.
fn panels_overlays(app: &ViewerApp, painter: &egui::Painter, rect: egui::Rect) {
    let cam = app.controller.camera;
    super::overlays::axes_triad(painter, rect, &cam);
    super::overlays::scale_bar(painter, rect, &cam, &crate::scene_util::length_unit(&app.scene));
}

pub fn messages_window(app: &mut ViewerApp, ctx: &egui::Context) {
    if !app.show_messages || app.messages.is_empty() {
        return;
    }
    let mut open = true;
    let mut clear = false;
    let screen = ctx.content_rect();
    let width = (screen.width() * 0.6).clamp(120.0, 480.0);
    let height = (screen.height() * 0.3).clamp(40.0, 200.0);
    egui::Window::new("Messages").open(&mut open).default_width(width).max_width(width).anchor(egui::Align2::RIGHT_BOTTOM, egui::vec2(-8.0, -40.0)).show(
        ctx,
        |ui| {
            egui::ScrollArea::vertical().max_height(height).stick_to_bottom(true).show(ui, |ui| {
                for m in &app.messages {
                    if m.error {
                        ui.colored_label(Color32::from_rgb(255, 110, 100), &m.text);
                    } else {
                        ui.label(&m.text);
                    }
                }
            });
            if ui.button("Clear").clicked() {
                clear = true;
            }
        },
    );
    if clear {
        app.messages.clear();
    }
    if !open || clear {
        app.show_messages = false;
    }
}
