//! Top toolbar: open a path (no native dialog), save a screenshot and the scene file, view
//! buttons.

use std::path::PathBuf;

use crate::state::ViewerApp;

fn path_of(text: &str) -> Option<PathBuf> {
    let t = text.trim().trim_matches('"').trim_matches('\'');
    (!t.is_empty()).then(|| PathBuf::from(t))
}

fn entered(resp: &egui::Response, ui: &egui::Ui) -> bool {
    resp.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter))
}

pub fn toolbar(app: &mut ViewerApp, ui: &mut egui::Ui) {
    ui.horizontal_wrapped(|ui| {
        let r = ui.selectable_label(app.show_panels, "Panels").on_hover_text("Show or hide both side panels (F1)");
        app.widget_rects.insert("panels", r.rect);
        if r.clicked() {
            app.show_panels = !app.show_panels;
        }
        ui.add_enabled_ui(app.show_panels, |ui| {
            let r = ui.selectable_label(app.show_left, "Scene").on_hover_text("Show or hide the scene panel (objects, transfer functions)");
            app.widget_rects.insert("scene-panel", r.rect);
            if r.clicked() {
                app.show_left = !app.show_left;
            }
            let r = ui.selectable_label(app.show_right, "Render").on_hover_text("Show or hide the render panel (effects, light)");
            app.widget_rects.insert("render-panel", r.rect);
            if r.clicked() {
                app.show_right = !app.show_right;
            }
        });
        let r = ui.selectable_label(app.slice_view.open, "Slices").on_hover_text("The 2D slice view: axial, coronal and sagittal slices of a volume (S)");
        app.widget_rects.insert("slices", r.rect);
        if r.clicked() {
            app.slice_view.open = !app.slice_view.open;
        }
        let r = ui.selectable_label(app.show_help, "Help").on_hover_text("Keyboard shortcuts and pointer controls (H)");
        app.widget_rects.insert("help", r.rect);
        if r.clicked() {
            app.show_help = !app.show_help;
        }
        if ui.button("Reset view").on_hover_text("Back to the camera the scene opened with (R)").clicked() {
            app.reset_view();
        }
        if ui.button("Fit").on_hover_text("Frame the whole scene (F, or double-click the view)").clicked() {
            app.fit_view();
        }
        // The path field and the save buttons stay in the toolbar whatever panels show.
        ui.separator();
        let r = ui.add(
            egui::TextEdit::singleline(&mut app.open_path)
                .hint_text("path to a volume, .zarr or its http:// URL, .obj, .pdb, .cif or .toml")
                .desired_width(180.0),
        );
        let go = ui
            .add_enabled(path_of(&app.open_path).is_some(), egui::Button::new("Open"))
            .on_hover_text("Load in the background; files can also be dropped on the window");
        if go.clicked() || entered(&r, ui) {
            if let Some(p) = path_of(&app.open_path) {
                app.open_paths(vec![p]);
            }
        }
        ui.separator();
        let r = ui.button("Save PNG…").on_hover_text("Render the view at a size you choose and save it as a PNG");
        app.widget_rects.insert("save-png", r.rect);
        if r.clicked() {
            app.save_dialog = Some(app.save_dialog.unwrap_or(app.viewport_px));
        }
        ui.separator();
        let r = ui.add(egui::TextEdit::singleline(&mut app.scene_path).desired_width(110.0));
        if ui.button("Save scene").clicked() || entered(&r, ui) {
            match path_of(&app.scene_path) {
                Some(p) => {
                    if let Err(e) = app.save_scene(&p) {
                        app.error(format!("save scene: {e}"));
                    }
                }
                None => app.error("save scene: type a file name first"),
            }
        }
    });
}

/// The Save PNG dialog: the file and the picture's size (default: the view's), then a frame of
/// that size is rendered on the render thread and written (the view keeps working).
pub fn save_dialog(app: &mut ViewerApp, ctx: &egui::Context) {
    let Some(mut size) = app.save_dialog else { return };
    let mut open = true;
    let mut save = false;
    egui::Window::new("Save PNG").open(&mut open).collapsible(false).resizable(false).show(ctx, |ui| {
        ui.horizontal(|ui| {
            ui.label("file");
            let r = ui.add(egui::TextEdit::singleline(&mut app.screenshot_path).desired_width(220.0));
            save |= entered(&r, ui);
        });
        ui.horizontal(|ui| {
            ui.label("size");
            ui.add(egui::DragValue::new(&mut size[0]).update_while_editing(false).range(16..=16384).suffix(" px"));
            ui.label("x");
            ui.add(egui::DragValue::new(&mut size[1]).update_while_editing(false).range(16..=16384).suffix(" px"));
            if ui.small_button("view size").clicked() {
                size = app.viewport_px;
            }
            if ui.small_button("x2").clicked() {
                size = [size[0] * 2, size[1] * 2];
            }
        });
        ui.weak("One frame (no AO accumulation) at this size; large sizes take long on a software rasteriser.");
        save |= ui.button("Save").clicked();
    });
    app.save_dialog = Some(size);
    if save {
        match path_of(&app.screenshot_path) {
            Some(p) => {
                app.pending_save = Some((p, size));
                open = false;
            }
            None => app.error("Save PNG: type a file name first"),
        }
    }
    if !open {
        app.save_dialog = None;
    }
}
