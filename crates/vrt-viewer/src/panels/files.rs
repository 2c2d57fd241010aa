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
        if ui.button("Reset view").clicked() {
            app.reset_view();
        }
        if ui.button("Fit").on_hover_text("Frame the whole scene (or double-click the view)").clicked() {
            app.fit_view();
        }
        // The path field and the save buttons stay in the toolbar whatever panels show.
        ui.separator();
        let r = ui.add(egui::TextEdit::singleline(&mut app.open_path).hint_text("path to a volume, .obj, .pdb, .cif or .toml").desired_width(180.0));
        let go = ui
            .add_enabled(path_of(&app.open_path).is_some(), egui::Button::new("Open"))
            .on_hover_text("Load in the background; files can also be dropped on the window");
        if go.clicked() || entered(&r, ui) {
            if let Some(p) = path_of(&app.open_path) {
                app.open_paths(vec![p]);
            }
        }
        ui.separator();
        let r = ui.add(egui::TextEdit::singleline(&mut app.screenshot_path).desired_width(110.0));
        if ui.button("Save PNG").clicked() || entered(&r, ui) {
            match path_of(&app.screenshot_path) {
                Some(p) => {
                    if let Err(e) = app.save_screenshot(&p) {
                        app.error(format!("screenshot: {e}"));
                    }
                }
                None => app.error("screenshot: type a file name first"),
            }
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
