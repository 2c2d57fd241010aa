//! Effects and render settings: shadows, transparency, AO, step size, empty-space skipping,
//! background colour, progressive accumulation and timing.

use crate::state::ViewerApp;
use crate::tf_editor::color_edit;

pub fn effects_panel(app: &mut ViewerApp, ui: &mut egui::Ui) {
    ui.heading("Rendering");
    path_panel(app, ui);
    let s = &mut app.scene.settings;
    ui.checkbox(&mut s.shadows, "Shadows").on_hover_text("Shadow rays from surface hits to each light");
    ui.add_enabled(s.shadows, egui::Checkbox::new(&mut s.volume_shadows, "Volumes cast shadows"))
        .on_hover_text("Shadow rays are absorbed by the volumes they cross");
    ui.checkbox(&mut s.transparency, "Transparency").on_hover_text("Honour material opacity < 1");
    ui.add_enabled(s.transparency, egui::Slider::new(&mut s.max_layers, 1..=32).text("max layers"));
    ui.checkbox(&mut s.empty_space_skipping, "Empty-space skipping");
    ui.add_enabled(s.empty_space_skipping, egui::Slider::new(&mut s.adaptive_step, 0.0..=0.2).text("adaptive step opacity"))
        .on_hover_text("Low-opacity macrocells are marched in longer steps, each compositing at most this opacity; 0 = off");
    ui.add(egui::Slider::new(&mut s.step_size, 0.05..=4.0).logarithmic(true).text("step (voxels)"));
    ui.checkbox(&mut s.preintegrate, "Pre-integrated transfer functions").on_hover_text(
        "Each step composites the integral between its two end values (exact opacity for a field linear over the step), so a longer step keeps the image",
    );
    ui.add(egui::Slider::new(&mut s.early_termination, 0.5..=1.0).text("early termination"));
    ui.add(egui::Slider::new(&mut s.ambient, 0.0..=1.0).text("ambient"));

    ui.separator();
    ui.checkbox(&mut s.ao.enabled, "Ambient occlusion");
    ui.add_enabled_ui(s.ao.enabled, |ui| {
        ui.add(egui::Slider::new(&mut s.ao.radius_voxels, 0.5..=32.0).logarithmic(true).text("volume radius (voxels)"));
        ui.add(egui::Slider::new(&mut s.ao.surface_radius, 0.01..=2.0).logarithmic(true).text("surface radius"));
        ui.add(egui::Slider::new(&mut s.ao.directions, 1..=128).text("directions"));
        ui.add(egui::Slider::new(&mut s.ao.steps, 1..=64).text("steps"));
        ui.add(egui::Slider::new(&mut s.ao.strength, 0.0..=1.0).text("strength"));
        ui.checkbox(&mut app.progressive, "Progressive").on_hover_text("A few directions per frame, accumulated while the view rests");
        ui.add_enabled_ui(app.progressive, |ui| {
            ui.add(egui::Slider::new(&mut app.directions_per_frame, 1..=16).text("directions / frame"));
            ui.add(egui::Slider::new(&mut app.max_accumulation, 1..=1024).logarithmic(true).text("frames to accumulate"));
        });
    });

    ui.separator();
    super::fit::row(ui, |ui| {
        ui.label("Background");
        let mut rgb = [s.background[0], s.background[1], s.background[2]];
        if color_edit(ui, &mut rgb) {
            // Opaque background (premultiplied RGBA with alpha 1).
            s.background = [rgb[0], rgb[1], rgb[2], 1.0];
        }
    });

    ui.separator();
    ui.add(egui::Slider::new(&mut app.render_scale, 0.25..=1.0).text("render scale"))
        .on_hover_text("Render at a fraction of the view's resolution (faster on slow GPUs); the image is scaled up");
    ui.checkbox(&mut app.continuous, "Continuous rendering").on_hover_text("Re-render every frame (to measure FPS); otherwise only after changes");
    let has_ts = app.gpu.as_ref().is_some_and(|g| g.has_timestamps);
    ui.add_enabled(has_ts, egui::Checkbox::new(&mut app.gpu_timing, "GPU timing"))
        .on_hover_text("Timestamp queries around the render pass (waits for the GPU each frame)")
        .on_disabled_hover_text("This device has no TIMESTAMP_QUERY feature");
}

/// The integrator toggle and the path tracer's settings, with the running sample count.
fn path_panel(app: &mut ViewerApp, ui: &mut egui::Ui) {
    let samples = app.gpu.as_ref().and_then(|g| g.target.as_ref()).map(|t| t.path_samples());
    let s = &mut app.scene.settings;
    ui.horizontal(|ui| {
        ui.label("Integrator");
        ui.selectable_value(&mut s.integrator, vrt_core::Integrator::Direct, "Direct").on_hover_text("Emission-absorption DVR and local shading (interactive)");
        ui.selectable_value(&mut s.integrator, vrt_core::Integrator::Path, "Path")
            .on_hover_text("Progressive path tracing: volumes scatter light; restarts on any change");
    });
    if s.integrator != vrt_core::Integrator::Path {
        return;
    }
    let p = &mut s.path;
    ui.label(match samples {
        Some(n) => format!("{n} / {} samples per pixel", p.spp),
        None => format!("? / {} samples per pixel", p.spp),
    });
    ui.add(egui::Slider::new(&mut p.spp, 1..=65536).logarithmic(true).text("samples per pixel"));
    ui.add(egui::Slider::new(&mut p.samples_per_frame, 1..=vrt_core::path_settings::MAX_SAMPLES_PER_FRAME).text("samples / frame"));
    ui.add(egui::Slider::new(&mut p.max_bounces, 0..=64).text("max bounces"));
    ui.checkbox(&mut p.denoise, "Denoise").on_hover_text("Edge-aware a-trous filter over the running estimate (blurs fine detail while few samples are in)");
    ui.add(egui::Slider::new(&mut p.albedo, 0.0..=1.0).text("volume albedo"));
    ui.add(egui::Slider::new(&mut p.g, -0.95..=0.95).text("anisotropy g"));
    ui.add(egui::Slider::new(&mut p.aperture, 0.0..=0.5).text("aperture")).on_hover_text("Thin-lens radius in world units (0: pinhole)");
    ui.add(egui::Slider::new(&mut p.focus_distance, 0.0..=1e4).logarithmic(true).text("focus distance (0: target)"));
    super::fit::row(ui, |ui| {
        let armed = app.focus.armed;
        if ui
            .selectable_label(armed, "Pick focus")
            .on_hover_text("Then click the view (or Ctrl+click it any time): focus on the depth under the pointer")
            .clicked()
        {
            app.focus.armed = !armed;
        }
        match &app.focus.last {
            Some(Ok(d)) => ui.label(format!("picked {d:.4}")),
            Some(Err(e)) => ui.label(e.as_str()),
            None if app.focus.pending.is_some() => ui.label("picking..."),
            None => ui.label("Ctrl+click the view"),
        };
    });
    if !app.environment.note.is_empty() {
        ui.label(app.environment.note.as_str());
    }
    ui.separator();
}
