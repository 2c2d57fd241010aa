//! How one volume instance is drawn (`VolumeInstance::display`): the transfer function's volume
//! (DVR) on or off, lit DVR, self-shadowing, and up to `MAX_ISO_LEVELS` isosurfaces, each with its level (data
//! units and sigma), colour and opacity. A change is uploaded by `state::gpu_sync` (the display is
//! part of its scene signature).

use vrt_core::display::MAX_ISO_LEVELS;
use vrt_core::first_picture::{enclosing_level, Quantiles, ENCLOSED_FRACTION};
use vrt_core::{Isosurface, Volume, VolumeInstance};

use crate::level;

/// Where a new isosurface goes: the level enclosing 1% of the grid points (the first picture's
/// rule) for the first one, else halfway from the highest one to the data maximum.
fn new_level(v: &Volume, existing: &[Isosurface]) -> f32 {
    match existing.iter().map(|s| s.level).fold(None, |m: Option<f32>, l| Some(m.map_or(l, |m| m.max(l)))) {
        None => enclosing_level(v, &Quantiles::new(v), ENCLOSED_FRACTION),
        Some(top) => 0.5 * (top + v.stats.max),
    }
}

/// The representation controls of instance `i` (of volume `v`). Returns true on change.
pub fn representation_ui(ui: &mut egui::Ui, i: usize, vi: &mut VolumeInstance, v: &Volume) -> bool {
    let mut changed = false;
    let d = &mut vi.display;
    ui.horizontal_wrapped(|ui| {
        changed |= ui.checkbox(&mut d.dvr, "DVR").on_hover_text("Draw the transfer function's emission-absorption volume").changed();
        changed |= ui
            .add_enabled(d.dvr, egui::Checkbox::new(&mut d.lit, "lit"))
            .on_hover_text("Shade the DVR samples by the field's gradient from the scene's lights")
            .changed();
        changed |= ui
            .add_enabled(d.dvr, egui::Checkbox::new(&mut d.shadows, "shadows"))
            .on_hover_text("Self-shadowing: the DVR samples are shadowed by the volumes (this one included) and surfaces between them and each light")
            .changed();
        if ui
            .add_enabled(d.isosurfaces.len() < MAX_ISO_LEVELS, egui::Button::new("+ isosurface"))
            .on_hover_text(format!("Add a contour surface (at most {MAX_ISO_LEVELS}); the first one follows the level slider"))
            .clicked()
        {
            let l = new_level(v, &d.isosurfaces);
            d.isosurfaces.push(Isosurface::new(l));
            changed = true;
        }
    });
    let (lo, hi) = (v.stats.min, if v.stats.max > v.stats.min { v.stats.max } else { v.stats.min + 1.0 });
    let speed = ((hi - lo) / 500.0).max(1e-9);
    let mut remove = None;
    for (k, s) in d.isosurfaces.iter_mut().enumerate() {
        ui.push_id(("iso", i, k), |ui| {
            ui.horizontal_wrapped(|ui| {
                ui.label(format!("iso {k}"));
                let mut l = s.level;
                if ui.add(egui::DragValue::new(&mut l).speed(speed).max_decimals(5)).on_hover_text("Level in data units").changed() && l.is_finite() {
                    s.level = l;
                    changed = true;
                }
                let mut sg = level::to_sigma(s.level, &v.stats);
                if ui
                    .add(egui::DragValue::new(&mut sg).speed(0.02).max_decimals(2).suffix(" σ"))
                    .on_hover_text("Level in standard deviations above the mean")
                    .changed()
                    && sg.is_finite()
                {
                    s.level = level::from_sigma(sg, &v.stats);
                    changed = true;
                }
                changed |= ui.color_edit_button_rgb(&mut s.color).on_hover_text("Surface colour").changed();
                changed |= ui.add(egui::Slider::new(&mut s.opacity, 0.0..=1.0).text("opacity")).changed();
                if ui.small_button("✖").on_hover_text("Remove this isosurface").clicked() {
                    remove = Some(k);
                }
            });
        });
    }
    if let Some(k) = remove {
        d.isosurfaces.remove(k);
        changed = true;
    }
    if !d.dvr && d.isosurfaces.is_empty() {
        ui.colored_label(egui::Color32::from_rgb(255, 200, 90), "Nothing is drawn: turn DVR on or add an isosurface.");
    }
    changed
}
