//! The OME-Zarr picker: opening a `.zarr` (a typed path or URL, or a dropped folder) first
//! reads its pyramid's metadata on a worker thread (no chunk), then shows its levels (shape,
//! data type, size in memory), channels and time points; "Load" loads the chosen block in the
//! background as any volume.

use crate::state::ViewerApp;

/// The picker window, while one is open.
pub fn window(app: &mut ViewerApp, ctx: &egui::Context) {
    let Some(pick) = app.zarr_pick.as_mut() else { return };
    pick.poll();
    let mut open = true;
    let mut load = false;
    let (channels, times) = (pick.channels(), pick.times());
    egui::Window::new("Open OME-Zarr").open(&mut open).collapsible(false).show(ctx, |ui| {
        ui.label(pick.path.display().to_string());
        match &pick.pyramid {
            None => {
                ui.horizontal(|ui| {
                    ui.spinner();
                    ui.label("reading the pyramid's metadata…");
                });
            }
            Some(Err(e)) => {
                ui.colored_label(egui::Color32::LIGHT_RED, e);
            }
            Some(Ok(ms)) => {
                ui.label(format!("OME-Zarr {} (Zarr v{}), {} levels", ms.version, ms.zarr_format, ms.levels.len()));
                egui::ComboBox::from_label("level").selected_text(format!("level {}", pick.level)).show_ui(ui, |ui| {
                    for (i, l) in ms.levels.iter().enumerate() {
                        let shape = l.shape.iter().map(u64::to_string).collect::<Vec<_>>().join(" x ");
                        ui.selectable_value(&mut pick.level, i, format!("level {i}: {shape} ({})", l.dtype));
                    }
                });
                if let Some(n) = channels {
                    let label = ms.channel_labels.get(pick.channel as usize).cloned().unwrap_or_default();
                    ui.add(egui::Slider::new(&mut pick.channel, 0..=n.saturating_sub(1)).text(format!("channel {label}")));
                }
                if let Some(n) = times {
                    ui.add(egui::Slider::new(&mut pick.time, 0..=n.saturating_sub(1)).text("time point"));
                }
                load = ui.button("Load").on_hover_text("Load this level, channel and time point in the background").clicked();
            }
        }
    });
    if let Some(src) = load.then(|| pick.load_source()).flatten() {
        app.zarr_pick = None;
        app.loader.spawn(vec![src]);
    } else if !open {
        app.zarr_pick = None;
    }
}
