//! Per-volume representation and transfer functions: the representation (DVR on or off, lit
//! DVR, isosurfaces with level, colour and opacity), clipping (`panels::clipping`), the level control (one slider over the
//! histogram, in data units and in sigma, that moves the first isosurface's level or else the
//! whole transfer function, plus a width; CT windows for Hounsfield data), the point editor
//! (histogram, control points, presets, opacity scale) and undo for all of them.

use egui::{pos2, vec2, Color32, Rect, Sense, Stroke, StrokeKind};
use vrt_core::{TransferFunction, VolumeDisplay, VolumeInstance, VolumeStats};

use crate::level;
use crate::loader::Histogram;
use crate::state::ViewerApp;
use crate::tf_editor::tf_editor;

/// Undo steps kept per volume instance.
const UNDO_DEPTH: usize = 64;

/// Undo history of one instance's transfer function and display (kept in egui memory).
#[derive(Clone, Default)]
struct History {
    undo: Vec<(TransferFunction, VolumeDisplay)>,
    /// An edit gesture (a drag) is in progress: its changes form one undo step.
    in_gesture: bool,
}

/// Where the first volume's sigma field is (egui memory), for the script's `click-on level-sigma`.
const SIGMA_RECT_ID: &str = "vrt-level-sigma-rect";

pub fn transfer_panel(app: &mut ViewerApp, ui: &mut egui::Ui) {
    transfer_panel_inner(app, ui);
    if let Some(r) = ui.data(|d| d.get_temp::<egui::Rect>(egui::Id::unique(SIGMA_RECT_ID))) {
        app.widget_rects.insert("level-sigma", r);
    }
}

fn transfer_panel_inner(app: &mut ViewerApp, ui: &mut egui::Ui) {
    ui.heading("Volumes");
    if app.scene.volume_instances.is_empty() {
        ui.weak("(no volumes)");
        return;
    }
    let molecules: Vec<String> = app.scene.molecules.iter().map(|m| m.name.clone()).collect();
    let mut zone_request = None;
    let scene = &mut app.scene;
    for (i, vi) in scene.volume_instances.iter_mut().enumerate() {
        let Some(v) = scene.volumes.get(vi.volume) else { continue };
        egui::CollapsingHeader::new(format!("{} (instance {i})", v.name)).id_salt(("tf", i)).default_open(i == 0).show(ui, |ui| {
            // Changes are picked up by the app, which rewrites only this instance's LUT.
            let hid = ui.make_persistent_id(("tf-history", i));
            let mut hist: History = ui.data_mut(|d| d.get_temp::<History>(hid)).unwrap_or_default();
            let before = (vi.transfer.clone(), vi.display.clone());
            let h = app.histograms.get(vi.volume);
            let mut changed = crate::panels::representation::representation_ui(ui, i, vi, v, &scene.volumes);
            changed |= crate::panels::clipping::instance_clip_ui(ui, i, vi, v);
            if let Some(r) = crate::panels::zone::zone_ui(ui, vi.volume, v.zone.as_ref(), &molecules) {
                zone_request = Some((vi.volume, r));
            }
            ui.add_space(4.0);
            changed |= level_control(ui, vi, h, &v.stats);
            ui.add_space(4.0);
            if vi.display.dvr {
                changed |= tf_editor(ui, i, &mut vi.transfer, h, &v.stats);
            } else {
                ui.collapsing("Transfer function (DVR is off)", |ui| {
                    changed |= tf_editor(ui, i, &mut vi.transfer, h, &v.stats);
                });
            }
            let pointer_down = ui.input(|inp| inp.pointer.any_down());
            if changed && (vi.transfer != before.0 || vi.display != before.1) {
                if !hist.in_gesture {
                    hist.undo.push(before);
                    if hist.undo.len() > UNDO_DEPTH {
                        hist.undo.remove(0);
                    }
                }
                hist.in_gesture = pointer_down;
            } else if !pointer_down {
                hist.in_gesture = false;
            }
            super::fit::row(ui, |ui| {
                let undo = ui
                    .add_enabled(!hist.undo.is_empty(), egui::Button::new(format!("Undo ({})", hist.undo.len())))
                    .on_hover_text("Undo the last edit of this volume's representation or transfer function (Ctrl+Z undoes every change, camera included)");
                if undo.clicked() && !hist.undo.is_empty() {
                    (vi.transfer, vi.display) = hist.undo.pop().expect("not empty");
                    hist.in_gesture = false;
                }
            });
            ui.data_mut(|d| d.insert_temp(hid, hist));
        });
    }
    if let Some((volume, r)) = zone_request {
        app.zone_request(volume, r);
    }
}

/// The level slider with the histogram behind it, its value in data units and in sigma, the
/// width, and CT windows when the data look like Hounsfield units. On a volume that shows
/// isosurfaces it moves the first isosurface's level (no width, no CT windows); otherwise the
/// whole transfer function. Returns true on change.
pub fn level_control(ui: &mut egui::Ui, vi: &mut VolumeInstance, hist: Option<&Histogram>, stats: &VolumeStats) -> bool {
    let mut changed = false;
    let iso = level::level_target(vi) == level::LevelTarget::Isosurface;
    let (lo, hi) = match hist {
        Some(h) if h.hi > h.lo => (h.lo, h.hi),
        _ => (stats.min, if stats.max > stats.min { stats.max } else { stats.min + 1.0 }),
    };
    let lvl = level::volume_level(vi);
    let w = level::width(&vi.transfer);

    // --- the slider: histogram (log counts), the visible band and the level line ---
    let width = ui.available_width().max(120.0);
    let (rect, resp) = ui.allocate_exact_size(vec2(width, 36.0), Sense::click_and_drag());
    let plot = rect.shrink2(vec2(4.0, 2.0));
    let to_x = |v: f32| plot.min.x + ((v - lo) / (hi - lo)).clamp(0.0, 1.0) * plot.width();
    let from_x = |x: f32| lo + ((x - plot.min.x) / plot.width()).clamp(0.0, 1.0) * (hi - lo);
    let painter = ui.painter_at(rect);
    painter.rect_filled(rect, 3.0, Color32::from_gray(24));
    if let Some(h) = hist {
        let max = h.bins.iter().copied().max().unwrap_or(0).max(1) as f32;
        let lmax = (1.0 + max).ln();
        let n = h.bins.len().max(1) as f32;
        for (b, &c) in h.bins.iter().enumerate().filter(|(_, c)| **c > 0) {
            let v0 = h.lo + (h.hi - h.lo) * b as f32 / n;
            let v1 = h.lo + (h.hi - h.lo) * (b + 1) as f32 / n;
            let hgt = (1.0 + c as f32).ln() / lmax * plot.height();
            painter.rect_filled(
                Rect::from_min_max(pos2(to_x(v0), plot.max.y - hgt), pos2(to_x(v1).max(to_x(v0) + 1.0), plot.max.y)),
                0.0,
                Color32::from_gray(75),
            );
        }
    }
    if iso {
        // Every isosurface as a thin line in its colour; the first (the slider's) as the thick one.
        for s in vi.display.isosurfaces.iter().skip(1) {
            let c = crate::tf_editor::to_color32(s.color, 1.0);
            painter.line_segment([pos2(to_x(s.level), plot.min.y), pos2(to_x(s.level), plot.max.y)], Stroke::new(1.0, c));
        }
        // What lies above the level (inside the surface).
        let band = Rect::from_min_max(pos2(to_x(lvl), plot.min.y), pos2(plot.max.x, plot.max.y));
        painter.rect_filled(band, 0.0, Color32::from_rgba_unmultiplied(120, 170, 230, 40));
    } else {
        let band = Rect::from_min_max(pos2(to_x(lvl), plot.min.y), pos2(to_x(lvl + w).max(to_x(lvl) + 1.0), plot.max.y));
        painter.rect_filled(band, 0.0, Color32::from_rgba_unmultiplied(230, 170, 60, 50));
    }
    painter.line_segment([pos2(to_x(lvl), rect.min.y), pos2(to_x(lvl), rect.max.y)], Stroke::new(2.0, Color32::from_rgb(255, 200, 80)));
    painter.rect_stroke(plot, 0.0, Stroke::new(1.0, Color32::from_gray(60)), StrokeKind::Inside);
    // A click puts the level where it is; a drag moves it by the drag's share of the range
    // (with Shift a tenth of that, for fine steps), so a small drag is a small change.
    if resp.clicked() {
        if let Some(p) = resp.interact_pointer_pos() {
            changed |= level::set_volume_level(vi, stats, from_x(p.x));
        }
    } else if resp.dragged() {
        let fine = ui.input(|i| i.modifiers.shift);
        let dx = resp.drag_delta().x * if fine { 0.1 } else { 1.0 };
        if dx != 0.0 {
            let dv = dx / plot.width().max(1.0) * (hi - lo);
            changed |= level::set_volume_level(vi, stats, (lvl + dv).clamp(lo, hi));
        }
    }
    resp.on_hover_text(if iso {
        "Isosurface level: click or drag to move the first isosurface; the shaded part of the histogram lies inside it"
    } else {
        "Level: click or drag to move the whole transfer function; the shaded band is the ramp up to full opacity"
    });
    axis_labels(ui, lo, hi, stats, width);

    // --- numbers ---
    super::fit::row(ui, |ui| {
        let speed = ((hi - lo) / 500.0).max(1e-9);
        let mut l = level::volume_level(vi);
        ui.label(if iso { "iso level" } else { "level" });
        if ui.add(egui::DragValue::new(&mut l).update_while_editing(false).speed(speed).max_decimals(5)).on_hover_text("In data units").changed() {
            changed |= level::set_volume_level(vi, stats, l);
        }
        let mut k = level::to_sigma(level::volume_level(vi), stats);
        let r = ui
            .add(egui::DragValue::new(&mut k).update_while_editing(false).speed(0.02).max_decimals(2).suffix(" σ"))
            .on_hover_text("In standard deviations above the mean (typed values apply on Enter)");
        ui.data_mut(|d| d.insert_temp(egui::Id::unique(SIGMA_RECT_ID), r.rect));
        if r.changed() {
            changed |= level::set_volume_level(vi, stats, level::from_sigma(k, stats));
        }
        if !iso {
            let mut wv = level::width(&vi.transfer);
            ui.label("width");
            if ui
                .add(egui::DragValue::new(&mut wv).update_while_editing(false).speed(speed).range(speed..=f32::MAX).max_decimals(5))
                .on_hover_text("From the level to full opacity")
                .changed()
            {
                changed |= level::set_width(&mut vi.transfer, wv);
            }
        }
    });
    if iso {
        return changed;
    }
    let tf = &mut vi.transfer;
    if !level::starts_transparent(tf) {
        ui.weak("This function is opaque at its lowest value: moving the level switches to the density preset.");
    }
    if level::looks_like_hounsfield(stats) {
        super::fit::row(ui, |ui| {
            ui.label("CT window:");
            for win in level::CT_WINDOWS {
                if ui.button(win.name).on_hover_text(format!("centre {} HU, width {} HU", win.centre, win.width)).clicked() {
                    *tf = win.transfer();
                    changed = true;
                }
            }
        });
    }
    changed
}

/// The histogram's x axis: the range's ends and the mean in data units, and where the mean and
/// +-3 sigma lie.
fn axis_labels(ui: &mut egui::Ui, lo: f32, hi: f32, stats: &VolumeStats, width: f32) {
    let (rect, _) = ui.allocate_exact_size(vec2(width, 12.0), Sense::hover());
    let plot = rect.shrink2(vec2(4.0, 0.0));
    let painter = ui.painter_at(rect);
    let font = egui::FontId::proportional(10.0);
    let c = ui.visuals().weak_text_color();
    let to_x = |v: f32| plot.min.x + ((v - lo) / (hi - lo)).clamp(0.0, 1.0) * plot.width();
    painter.text(pos2(plot.min.x, rect.center().y), egui::Align2::LEFT_CENTER, fmt_value(lo), font.clone(), c);
    painter.text(pos2(plot.max.x, rect.center().y), egui::Align2::RIGHT_CENTER, fmt_value(hi), font.clone(), c);
    let m = stats.mean as f32;
    if m > lo && m < hi && (to_x(m) - plot.min.x) > 40.0 && (plot.max.x - to_x(m)) > 40.0 {
        painter.text(pos2(to_x(m), rect.center().y), egui::Align2::CENTER_CENTER, "mean", font, c);
    }
}

/// A value with about four significant digits.
fn fmt_value(v: f32) -> String {
    let a = v.abs();
    if a != 0.0 && !(1e-3..1e5).contains(&a) {
        format!("{v:.2e}")
    } else if a >= 100.0 {
        format!("{v:.0}")
    } else {
        format!("{v:.3}")
    }
}
