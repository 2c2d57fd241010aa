//! How one volume instance is drawn (`VolumeInstance::display`): the transfer function's volume
//! (DVR) on or off, lit DVR, self-shadowing, up to `MAX_ISO_LEVELS` isosurfaces, each with its
//! level (data units and sigma), colour and opacity, and colouring by another loaded volume (its
//! colour map and value range). A change is uploaded by `state::gpu_sync` (the display is
//! part of its scene signature).

use vrt_core::display::MAX_ISO_LEVELS;
use vrt_core::first_picture::{enclosing_level, Quantiles, ENCLOSED_FRACTION};
use vrt_core::{ColorByVolume, ColorMap, IsoStyle, Isosurface, Volume, VolumeInstance};

use crate::level;

/// Where a new isosurface goes: the level enclosing 1% of the grid points (the first picture's
/// rule) for the first one, else halfway from the highest one to the data maximum.
fn new_level(v: &Volume, existing: &[Isosurface]) -> f32 {
    match existing.iter().map(|s| s.level).fold(None, |m: Option<f32>, l| Some(m.map_or(l, |m| m.max(l)))) {
        None => enclosing_level(v, &Quantiles::new(v), ENCLOSED_FRACTION),
        Some(top) => 0.5 * (top + v.stats.max),
    }
}

/// Colour by a second volume: which loaded volume (or none), the colour map and the value range
/// (in the colouring volume's data units, sliders over its minimum..maximum). Returns true on change.
fn color_by_ui(ui: &mut egui::Ui, i: usize, color_by: &mut Option<ColorByVolume>, volumes: &[Volume]) -> bool {
    let mut changed = false;
    super::fit::row(ui, |ui| {
        ui.label("colour by").on_hover_text(
            "Colour the DVR samples and isosurfaces by another volume sampled at the same world point \
             (e.g. a local-resolution map); outside its box the own colour is kept",
        );
        let current = color_by.map(|c| c.volume);
        let text = current.and_then(|j| volumes.get(j)).map_or("none".to_string(), |w| w.name.clone());
        egui::ComboBox::from_id_salt(("color-by", i)).selected_text(text).show_ui(ui, |ui| {
            if ui.selectable_label(current.is_none(), "none").clicked() && current.is_some() {
                *color_by = None;
                changed = true;
            }
            for (j, w) in volumes.iter().enumerate() {
                if ui.selectable_label(current == Some(j), format!("{} (volume {j})", w.name)).clicked() && current != Some(j) {
                    let map = color_by.map_or(ColorMap::Rainbow, |c| c.map);
                    *color_by = Some(ColorByVolume { volume: j, map, range: None });
                    changed = true;
                }
            }
        });
        if let Some(cb) = color_by.as_mut() {
            egui::ComboBox::from_id_salt(("color-map", i)).selected_text(cb.map.name()).show_ui(ui, |ui| {
                for m in ColorMap::ALL {
                    changed |= ui.selectable_value(&mut cb.map, m, m.name()).changed();
                }
            });
        }
    });
    if let Some(cb) = color_by.as_mut() {
        let Some(w) = volumes.get(cb.volume) else { return changed };
        let [mut lo, mut hi] = cb.effective_range(&w.stats);
        let (a, b) = (w.stats.min.min(lo), w.stats.max.max(hi));
        let (a, b) = if b > a { (a, b) } else { (a - 0.5, a + 0.5) };
        super::fit::row(ui, |ui| {
            let r0 = ui.add(egui::Slider::new(&mut lo, a..=b).text("low")).on_hover_text("Value at the colour map's low end (data units)");
            let r1 = ui.add(egui::Slider::new(&mut hi, a..=b).text("high")).on_hover_text("Value at the colour map's high end (data units)");
            if (r0.changed() || r1.changed()) && lo.is_finite() && hi.is_finite() {
                if lo >= hi {
                    let eps = (b - a) * 1e-3;
                    if r0.changed() {
                        lo = hi - eps;
                    } else {
                        hi = lo + eps;
                    }
                }
                cb.range = Some([lo, hi]);
                changed = true;
            }
            if cb.range.is_some() && ui.small_button("min..max").on_hover_text("Use the colouring volume's whole value range").clicked() {
                cb.range = None;
                changed = true;
            }
        });
    }
    changed
}

/// The representation controls of instance `i` (of volume `v`; `volumes`: every loaded volume,
/// for colouring by one). Returns true on change.
pub fn representation_ui(ui: &mut egui::Ui, i: usize, vi: &mut VolumeInstance, v: &Volume, volumes: &[Volume]) -> bool {
    let mut changed = false;
    let d = &mut vi.display;
    super::fit::row(ui, |ui| {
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
            super::fit::row(ui, |ui| {
                ui.label(format!("iso {k}"));
                let mut l = s.level;
                if ui.add(egui::DragValue::new(&mut l).update_while_editing(false).speed(speed).max_decimals(5)).on_hover_text("Level in data units").changed()
                    && l.is_finite()
                {
                    s.level = l;
                    changed = true;
                }
                let mut sg = level::to_sigma(s.level, &v.stats);
                if ui
                    .add(egui::DragValue::new(&mut sg).update_while_editing(false).speed(0.02).max_decimals(2).suffix(" σ"))
                    .on_hover_text("Level in standard deviations above the mean")
                    .changed()
                    && sg.is_finite()
                {
                    s.level = level::from_sigma(sg, &v.stats);
                    changed = true;
                }
                changed |= ui.color_edit_button_rgb(&mut s.color).on_hover_text("Surface colour").changed();
                changed |= ui.add(egui::Slider::new(&mut s.opacity, 0.0..=1.0).text("opacity")).changed();
                let mut mesh = s.style == IsoStyle::Mesh;
                if ui.checkbox(&mut mesh, "mesh").on_hover_text("Mesh style: lines where the surface crosses the voxel grid planes").changed() {
                    s.style = if mesh { IsoStyle::Mesh } else { IsoStyle::Solid };
                    changed = true;
                }
                if mesh {
                    changed |= ui
                        .add(
                            egui::DragValue::new(&mut s.line_width)
                                .update_while_editing(false)
                                .speed(0.05)
                                .range(0.25..=vrt_core::iso_style::MAX_LINE_WIDTH)
                                .suffix(" px"),
                        )
                        .on_hover_text("Line width in pixels")
                        .changed();
                }
                if ui.small_button("remove").on_hover_text("Remove this isosurface").clicked() {
                    remove = Some(k);
                }
            });
        });
    }
    if let Some(k) = remove {
        d.isosurfaces.remove(k);
        changed = true;
    }
    changed |= color_by_ui(ui, i, &mut d.color_by, volumes);
    if !d.dvr && d.isosurfaces.is_empty() {
        ui.colored_label(egui::Color32::from_rgb(255, 200, 90), "Nothing is drawn: turn DVR on or add an isosurface.");
    }
    changed
}
