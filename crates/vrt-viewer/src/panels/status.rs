//! Bottom status bar: loading progress, what the renderer is doing (compiling, a frame in
//! progress and for how long, at which resolution), pictures and UI frames per second, GPU time,
//! resolution, accumulation, scene size.

use crate::state::ViewerApp;

pub fn status_bar(app: &mut ViewerApp, ui: &mut egui::Ui) {
    // One line; narrow windows clip the tail rather than growing the bar.
    ui.horizontal(|ui| {
        if let Some(t) = super::movie::recording_label(app) {
            ui.colored_label(egui::Color32::from_rgb(230, 70, 60), t);
        }
        if app.loader.busy() {
            ui.spinner();
            ui.label(format!("loading {} ({} queued)", app.loader.current.clone().unwrap_or_default(), app.loader.pending));
            // A bar of the voxel bytes read, for loads that take over a second.
            let (done, total) = app.loader.progress.get();
            if total > 0 && app.loader.current_since.is_some_and(|t| t.elapsed().as_secs_f64() > 1.0) {
                let f = done as f32 / total as f32;
                ui.add(egui::ProgressBar::new(f).desired_width(160.0).text(format!("{:.0}% of {}", 100.0 * f, vrt_core::io::human_bytes(total))));
                ui.ctx().request_repaint_after(std::time::Duration::from_millis(100));
            }
            ui.separator();
        }
        // What the renderer is doing now.
        let out = app.gpu.as_ref().and_then(|g| g.in_flight);
        if let Some((b, _)) = &app.renderer_build {
            ui.spinner();
            ui.label(format!("compiling shaders {:.0} s", b.since.elapsed().as_secs_f64()))
                .on_hover_text("The render pipelines are being built (seconds on a software rasteriser); the window works meanwhile");
        } else if let Some(f) = out {
            ui.spinner();
            let secs = f.since.elapsed().as_secs_f64();
            let what = if f.full { "full frame".to_string() } else { format!("rendering at 1/{:.0}", 1.0 / f.scale.max(1e-3)) };
            ui.label(format!("{what} in progress {secs:.1} s ({}x{})", f.size[0], f.size[1]))
                .on_hover_text("A frame is rendering on the render thread (its first use of a shader variant compiles it); the window keeps working and the newest change renders next");
        } else {
            ui.label("idle").on_hover_text("Nothing changed, so nothing is re-rendered; turn on 'continuous' to measure");
        }
        if let Some(i) = app.stream.indicator() {
            if i.loading() {
                ui.spinner();
            }
            ui.label(i.text()).on_hover_text(
                "Streamed volumes (--bricks streamed): bricks the view needs but the GPU cache does not hold yet are drawn from coarser levels; the picture refines as the loader threads bring them",
            );
            ui.separator();
        }
        let pps = app.stats.pictures_per_second();
        ui.label(if pps > 0.0 && pps < 10.0 { format!("{pps:.2} pictures/s") } else { format!("{pps:.1} pictures/s") })
            .on_hover_text("Rendered pictures shown per second (over the last 2 s)");
        ui.weak(format!("UI {:.0} fps", app.stats.ui_fps())).on_hover_text("Window redraws per second (over the last 2 s)");
        ui.label(format!("last frame {:.1} ms", app.stats.submit_ms))
            .on_hover_text("Wall-clock time of the last picture: submit to display on the render thread (own device), the render call on a shared one");
        let has_ts = app.gpu.as_ref().is_some_and(|g| g.has_timestamps);
        match (app.gpu_timing && has_ts, app.stats.gpu_ms) {
            (true, Some(ms)) => {
                ui.label(format!("GPU {ms:.2} ms"));
            }
            (false, _) if !has_ts && app.gpu.is_some() => {
                ui.weak("GPU time n/a").on_hover_text("The device has no TIMESTAMP_QUERY feature; wall-clock frame time only");
            }
            _ => {}
        }
        ui.separator();
        if let Some(t) = app.gpu.as_ref().and_then(|g| g.shown) {
            ui.label(format!("{}x{}{}", t.width, t.height, if t.full { "" } else { " (reduced)" }));
            if app.scene.settings.ao.enabled && app.progressive {
                ui.label(format!("AO {}/{}", t.accumulated.min(app.max_accumulation), app.max_accumulation));
            }
        }
        ui.separator();
        let s = &app.scene;
        let atoms: usize = s.molecule_instances.iter().filter_map(|m| s.molecules.get(m.molecule)).map(|m| m.atoms.len()).sum();
        ui.label(format!(
            "{} volume(s), {} mesh(es), {} molecule(s){}",
            s.volume_instances.len(),
            s.mesh_instances.len(),
            s.molecule_instances.len(),
            if atoms > 0 { format!(" ({atoms} atoms)") } else { String::new() }
        ));
        if let Some(note) = &app.first_picture_note {
            // Short in the bar, whole on hover.
            let short: String = if note.chars().count() > 60 { note.chars().take(57).chain("...".chars()).collect() } else { note.clone() };
            ui.weak(short).on_hover_text(format!("First picture of the last opened volume: {note}"));
        }
        ui.weak("?").on_hover_text("left drag: orbit   right drag: pan   wheel: zoom   double-click: fit");
        let log_label = if app.error_count > 0 { format!("{} error(s)", app.error_count) } else { "log".to_string() };
        if !app.messages.is_empty() && ui.small_button(log_label).clicked() {
            app.show_messages = true;
        }
        if let Some(ms) = app.gpu.as_ref().and_then(|g| g.done.lock().ok().and_then(|d| d.measured.full_ms)) {
            ui.weak(format!("full frame {ms:.0} ms"))
                .on_hover_text("Submit-to-completion time of the last full-resolution frame (the GPU time when nothing else was queued)");
        }
        if let Some(g) = &app.gpu {
            ui.weak(&g.adapter);
        }
    });
}
