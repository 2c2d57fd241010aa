//! The render panel's Movie section (`crate::movie`): Record (the pictures the view shows, to a
//! PNG sequence and an MP4), and a camera path of keyframes exported into the scene file.

use crate::state::ViewerApp;

/// The recording's state for the toolbar and status bar: "REC 12 frames", or `None`.
pub fn recording_label(app: &ViewerApp) -> Option<String> {
    match (&app.recording, &app.finishing) {
        (Some(r), _) => Some(format!("REC {} frames", r.frames)),
        (None, Some(_)) => Some("writing the recording".into()),
        _ => None,
    }
}

/// The Record toggle: red while recording (the status bar says so too).
pub fn record_button(app: &mut ViewerApp, ui: &mut egui::Ui) {
    let on = app.recording.is_some();
    let text = egui::RichText::new(recording_label(app).filter(|_| on).unwrap_or_else(|| "Record".into()));
    let b = egui::Button::new(if on { text.color(egui::Color32::WHITE) } else { text }).fill(if on {
        egui::Color32::from_rgb(170, 30, 30)
    } else {
        ui.visuals().widgets.inactive.weak_bg_fill
    });
    let r = ui.add(b).on_hover_text(
        "Record the pictures the view shows (full resolution) to a numbered PNG sequence, and an MP4 when ffmpeg is on PATH; click again to stop",
    );
    app.widget_rects.insert("record", r.rect);
    if r.clicked() {
        app.toggle_recording();
    }
}

pub fn movie_panel(app: &mut ViewerApp, ui: &mut egui::Ui) {
    ui.heading("Movie");
    super::fit::row(ui, |ui| {
        record_button(app, ui);
        ui.label("into");
        ui.add_enabled(app.recording.is_none(), egui::TextEdit::singleline(&mut app.record_dir).desired_width(120.0))
            .on_hover_text("Folder of the PNG frames (a numbered one beside it when it holds files); the MP4 is FOLDER.mp4");
    });
    super::fit::row(ui, |ui| {
        let r = ui.button("Add keyframe").on_hover_text("The current camera (and volume 0's isosurface level) as the camera path's next keyframe");
        app.widget_rects.insert("add-keyframe", r.rect);
        if r.clicked() {
            app.add_keyframe();
        }
        ui.label("every");
        ui.add(egui::DragValue::new(&mut app.keyframe_spacing).range(1..=100_000).suffix(" frames")).on_hover_text("Frames from one keyframe to the next");
        if ui.add_enabled(!app.keyframes.is_empty(), egui::Button::new("clear")).clicked() {
            app.keyframes.clear();
        }
    });
    super::fit::row(ui, |ui| {
        let r = ui.add_enabled(!app.keyframes.is_empty(), egui::Button::new("Export camera path")).on_hover_text(
            "Save the scene file (the path in the toolbar) with these keyframes as its [movie] table; `vrt movie SCENE -o movie.mp4` replays it",
        );
        app.widget_rects.insert("export-camera-path", r.rect);
        if r.clicked() {
            let p = std::path::PathBuf::from(app.scene_path.trim());
            if let Err(e) = app.export_camera_path(&p) {
                app.error(format!("Export camera path: {e}"));
            }
        }
        ui.weak(format!("{} keyframes", app.keyframes.len()));
    });
}
