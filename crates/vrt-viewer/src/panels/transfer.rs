//! Per-volume transfer-function editors (histogram, control points, presets, opacity scale).

use crate::app::ViewerApp;
use crate::tf_editor::tf_editor;

pub fn transfer_panel(app: &mut ViewerApp, ui: &mut egui::Ui) {
    ui.heading("Transfer functions");
    if app.scene.volume_instances.is_empty() {
        ui.weak("(no volumes)");
        return;
    }
    let scene = &mut app.scene;
    for (i, vi) in scene.volume_instances.iter_mut().enumerate() {
        let Some(v) = scene.volumes.get(vi.volume) else { continue };
        egui::CollapsingHeader::new(format!("{} (instance {i})", v.name)).id_salt(("tf", i)).default_open(i == 0).show(ui, |ui| {
            // Changes are picked up by the app, which rewrites only this instance's LUT.
            tf_editor(ui, i, &mut vi.transfer, app.histograms.get(vi.volume), &v.stats);
        });
    }
}
